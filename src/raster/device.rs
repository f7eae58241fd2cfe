//! Device acquisition, kept apart from the work that uses a device: a headless Vulkan adapter
//! (lavapipe on machines without a GPU), its own limits, and an error sink.

use std::sync::{Arc, Mutex};

use crate::error::{Error, Param, Result};

/// A device ready for work, with the adapter it came from.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// The adapter's name, as every raster result reports it.
    pub adapter_name: String,
    pub limits: wgpu::Limits,
    /// Buffers are mapped in place, with no staging copy: vertices and indices written, counts
    /// read. On adapters whose memory is the host's (a CPU device such as lavapipe, or an
    /// integrated GPU) that can map them.
    pub write_in_place: bool,
    errors: Arc<Mutex<Vec<String>>>,
    /// The raster's programs, created on first use, once per device.
    pipelines: std::sync::OnceLock<crate::raster::pipelines::Pipelines>,
}

impl Gpu {
    /// The first Vulkan adapter whose name contains `name` (case-insensitive), or the first one.
    pub fn acquire(name: Option<&str>) -> Result<Gpu> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
        if adapters.is_empty() {
            return Err(Error::device(
                "Vulkan",
                "no Vulkan adapter found; the Debian package mesa-vulkan-drivers provides a software one (lavapipe)",
            ));
        }
        let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
        let adapter = match name {
            None => adapters.into_iter().next().expect("non-empty"),
            Some(want) => {
                let w = want.to_lowercase();
                adapters
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&w))
                    .ok_or_else(|| {
                        Error::param(
                            Param::Adapter,
                            want,
                            format!("no such Vulkan adapter (found: {})", names.join(", ")),
                        )
                    })?
            }
        };
        let info = adapter.get_info();
        // The adapter's own limits: wgpu's defaults would cap textures at 8192.
        let limits = adapter.limits();
        let unified = matches!(
            info.device_type,
            wgpu::DeviceType::Cpu | wgpu::DeviceType::IntegratedGpu
        );
        // Counting as drawn needs the depth test forced before the fragment shader, the
        // compute shader in strips immediates and cleared textures; buffers are written and
        // read in place where the device's memory is the host's.
        let mut features = adapter.features()
            & (wgpu::Features::SHADER_EARLY_DEPTH_TEST
                | wgpu::Features::IMMEDIATES
                | wgpu::Features::CLEAR_TEXTURE);
        if unified {
            features |= adapter.features() & wgpu::Features::MAPPABLE_PRIMARY_BUFFERS;
        }
        let write_in_place = features.contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("facetvis"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| Error::device(&info.name, format!("cannot open the device ({e})")))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().expect("error sink").push(e.to_string());
        }));
        Ok(Gpu {
            device,
            queue,
            adapter_name: info.name,
            write_in_place,
            limits,
            errors,
            pipelines: std::sync::OnceLock::new(),
        })
    }

    /// A storage buffer of `bytes` that the host reads back, and where the device cannot map
    /// it in place (its memory is not the host's), the buffer to copy it into first.
    pub fn readable_storage(
        &self,
        label: &str,
        bytes: u64,
    ) -> (wgpu::Buffer, Option<wgpu::Buffer>) {
        use wgpu::BufferUsages as U;
        let buffer = |label: String, usage| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&label),
                size: bytes,
                usage,
                mapped_at_creation: false,
            })
        };
        let in_place = if self.write_in_place {
            U::MAP_READ
        } else {
            U::empty()
        };
        let storage = buffer(
            label.to_string(),
            U::STORAGE | U::COPY_SRC | U::COPY_DST | in_place,
        );
        let readback = (!self.write_in_place)
            .then(|| buffer(format!("{label} readback"), U::MAP_READ | U::COPY_DST));
        (storage, readback)
    }

    /// Maps a buffer for reading (the callback fires inside `poll`) and reads it in place.
    pub(crate) fn read_mapped<T>(
        &self,
        buf: &wgpu::Buffer,
        read: impl FnOnce(&[u8]) -> T,
    ) -> Result<T> {
        let slice = buf.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| Error::device(&self.adapter_name, "buffer mapping never completed"))?
            .map_err(|e| {
                Error::device(
                    &self.adapter_name,
                    format!("cannot map a readback buffer ({e})"),
                )
            })?;
        let data = read(&slice.get_mapped_range().map_err(|e| {
            Error::device(
                &self.adapter_name,
                format!("cannot read a mapped buffer ({e})"),
            )
        })?);
        buf.unmap();
        Ok(data)
    }

    /// The usage that lets a buffer created mapped be written in place (see
    /// [`Gpu::write_in_place`]); without it wgpu writes a zeroed staging copy of the same size
    /// first.
    pub fn in_place_usage(&self) -> wgpu::BufferUsages {
        if self.write_in_place {
            wgpu::BufferUsages::MAP_WRITE
        } else {
            wgpu::BufferUsages::empty()
        }
    }

    /// The raster's programs on this device (created on the first call).
    pub fn pipelines(&self) -> &crate::raster::pipelines::Pipelines {
        self.pipelines
            .get_or_init(|| crate::raster::pipelines::Pipelines::new(&self.device))
    }

    /// Waits for all submitted work; fails if the device reported an error meanwhile.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| {
                Error::device(
                    &self.adapter_name,
                    format!("device lost while waiting ({e})"),
                )
            })?;
        self.check()
    }

    /// Fails with the first error the device reported since the last check.
    pub fn check(&self) -> Result<()> {
        let mut errs = self.errors.lock().expect("error sink");
        if errs.is_empty() {
            return Ok(());
        }
        // wgpu's message is several lines ("Validation Error", "Caused by:", the call, the
        // reason): one line keeps the reason.
        let first = errs[0]
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && *l != "Caused by:")
            .collect::<Vec<_>>()
            .join(": ");
        let n = errs.len();
        errs.clear();
        Err(Error::device(
            &self.adapter_name,
            format!(
                "GPU error: {first}{}",
                if n > 1 {
                    format!(" (and {} more)", n - 1)
                } else {
                    String::new()
                }
            ),
        ))
    }
}
