//! The GPU work: the mesh uploaded once, then per direction an ID buffer rendered tile by tile,
//! per-facet pixel counts accumulated on the GPU, and only the counts read back.

use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use facetvis_oracle::{centroid_xy, Boundary};
use rayon::prelude::*;

use crate::error::{Error, Param, Result};
use crate::raster::device::Gpu;
use crate::raster::shaders;
use crate::raster::view::{Tile, View};

/// Tiles are at most this many pixels on a side (and at most the adapter's texture limit):
/// 8192² × (4 B id + 4 B depth) = 512 MiB of targets.
pub const TILE: u32 = 8192;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    id: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Instance {
    shift: [f32; 2],
    /// 1 for the surface itself, whose pixels are counted; 0 for a periodic copy, which only
    /// occludes.
    original: u32,
    _pad: u32,
}

/// How the counting pass reads the ID buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountMode {
    /// Runs of equal ids along a row, one atomic per run (the default: fewer atomics).
    Runs,
    /// One atomic per pixel (kept to measure the choice against).
    Pixels,
}

/// Per-facet pixel counts for one direction, with what produced them.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterCounts {
    /// Pixels won by each facet (0 for uncounted facets).
    pub counts: Vec<u32>,
    pub view: View,
    pub tiles: usize,
    pub render_seconds: f64,
    pub count_seconds: f64,
    pub readback_seconds: f64,
}

impl RasterCounts {
    /// Σ visible area of the counted facets: pixels × the exact pixel area.
    pub fn visible_area(&self) -> f64 {
        self.counts.iter().map(|&c| c as f64).sum::<f64>() * self.view.grid.pixel_area()
    }
}

struct Targets {
    width: u32,
    height: u32,
    ids: wgpu::Texture,
    depth: wgpu::Texture,
}

/// A surface resident on the GPU, ready to be measured from any direction.
pub struct Rasterizer<'g> {
    gpu: &'g Gpu,
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    counted: Vec<bool>,
    boundary: Boundary,
    centre: [f64; 3],
    vertices: wgpu::Buffer,
    counts: wgpu::Buffer,
    readback: wgpu::Buffer,
    uniform: wgpu::Buffer,
    ids_pipeline: wgpu::RenderPipeline,
    count_runs: wgpu::ComputePipeline,
    count_pixels: wgpu::ComputePipeline,
    count_mode: CountMode,
    view_group: wgpu::BindGroup,
    count_layout: wgpu::BindGroupLayout,
    targets: Option<Targets>,
    indices: Option<(wgpu::Buffer, u64)>,
    instances: Option<(wgpu::Buffer, u64)>,
    tile_side: u32,
    /// Ids per counts binding (a multiple of the storage offset alignment).
    count_span: u64,
}

/// The most ids one storage binding of the counts holds, aligned for binding offsets.
fn default_count_span(gpu: &Gpu) -> u64 {
    let align = (gpu.limits.min_storage_buffer_offset_alignment as u64 / 4).max(1);
    let span = gpu.limits.max_storage_buffer_binding_size / 4;
    (span / align * align).max(align)
}

impl<'g> Rasterizer<'g> {
    /// Uploads the mesh once: three vertices per facet carrying the facet's id (+1) as a flat
    /// attribute (0 for facets outside the boundary's window).
    pub fn new(
        gpu: &'g Gpu,
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        boundary: Boundary,
    ) -> Result<Rasterizer<'g>> {
        let n = triangles.len();
        // One buffer for all counts; it is bound in parts of at most one storage binding each
        // (see `count_span`), so the binding size is no ceiling on the facet count.
        let counts_bytes = (n as u64 + 1) * 4;
        if counts_bytes > gpu.limits.max_buffer_size {
            return Err(Error::new(
                &gpu.adapter_name,
                format!(
                    "{n} facets need a {counts_bytes}-byte counts buffer, above the adapter's largest buffer ({} bytes)",
                    gpu.limits.max_buffer_size
                ),
            ));
        }
        let vbytes = n as u64 * 3 * std::mem::size_of::<Vertex>() as u64;
        crate::memory::ensure_fits(
            &format!("raster method ({n} facets)"),
            vbytes + counts_bytes * 2 + n as u64 * 8,
        )?;
        if vbytes > gpu.limits.max_buffer_size {
            return Err(Error::new(
                &gpu.adapter_name,
                format!(
                    "{n} facets need a {vbytes}-byte vertex buffer, above the adapter's {}",
                    gpu.limits.max_buffer_size
                ),
            ));
        }
        let centre = facetvis_oracle::bounds_centre(positions);
        let counted: Vec<bool> = triangles
            .iter()
            .map(|t| boundary.counts(centroid_xy(t.map(|k| positions[k as usize]))))
            .collect();
        let mut verts = Vec::with_capacity(3 * n);
        for (f, t) in triangles.iter().enumerate() {
            let id = if counted[f] { f as u32 + 1 } else { 0 };
            for &k in t {
                let p = positions[k as usize];
                verts.push(Vertex {
                    position: [
                        (p[0] - centre[0]) as f32,
                        (p[1] - centre[1]) as f32,
                        (p[2] - centre[2]) as f32,
                    ],
                    id,
                });
            }
        }
        let device = &gpu.device;
        use wgpu::util::DeviceExt;
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("facet vertices"),
            contents: bytemuck::cast_slice(&verts),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let counts = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("counts"),
            size: counts_bytes,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("counts readback"),
            size: counts_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view"),
            size: 48,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let ids_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ids.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shaders::IDS.into()),
        });
        let count_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("count.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shaders::COUNT.into()),
        });
        let view_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let count_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("count"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Uint,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: false },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let ids_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ids"),
            bind_group_layouts: &[Some(&view_layout)],
            immediate_size: 0,
        });
        let count_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("count"),
            bind_group_layouts: &[Some(&count_layout)],
            immediate_size: 0,
        });
        let vertex_layouts = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32],
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![2 => Float32x2, 3 => Uint32],
            }),
        ];
        let ids_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("ids"),
            layout: Some(&ids_layout),
            vertex: wgpu::VertexState {
                module: &ids_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &vertex_layouts,
            },
            // Counter-clockwise on screen ⇔ n·ω > 0: back faces are culled, as in the oracle.
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &ids_module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::R32Uint,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let count_runs = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("count runs"),
            layout: Some(&count_pl),
            module: &count_module,
            entry_point: Some("count_runs"),
            compilation_options: Default::default(),
            cache: None,
        });
        let count_pixels = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("count pixels"),
            layout: Some(&count_pl),
            module: &count_module,
            entry_point: Some("count_pixels"),
            compilation_options: Default::default(),
            cache: None,
        });
        let view_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view"),
            layout: &view_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        gpu.check()?;
        Ok(Rasterizer {
            gpu,
            positions: positions.to_vec(),
            triangles: triangles.to_vec(),
            counted,
            boundary,
            centre,
            vertices,
            counts,
            readback,
            uniform,
            ids_pipeline,
            count_runs,
            count_pixels,
            count_mode: CountMode::Runs,
            view_group,
            count_layout,
            targets: None,
            indices: None,
            instances: None,
            tile_side: TILE.min(gpu.limits.max_texture_dimension_2d),
            count_span: default_count_span(gpu),
        })
    }

    /// The view for a direction (CPU only).
    pub fn view(&self, omega: [f64; 3], resolution: u32) -> Result<View> {
        View::new(
            &self.positions,
            &self.triangles,
            &self.counted,
            self.centre,
            omega,
            &self.boundary,
            resolution,
        )
    }

    fn tile_side(&self) -> u32 {
        self.tile_side
    }

    /// Chooses how the counting pass reads the ID buffer (for measuring the choice).
    pub fn set_count_mode(&mut self, mode: CountMode) {
        self.count_mode = mode;
    }

    /// Binds the counts in parts of `ids` ids (rounded down to the offset alignment, capped by
    /// one binding): what a mesh larger than one binding gets, here on demand for tests.
    pub fn set_count_span(&mut self, ids: u64) {
        let align = (self.gpu.limits.min_storage_buffer_offset_alignment as u64 / 4).max(1);
        self.count_span = (ids / align * align).clamp(align, default_count_span(self.gpu));
    }

    /// How many parts the counts are bound in (one counting pass over the image each).
    pub fn count_parts(&self) -> u64 {
        (self.triangles.len() as u64 + 1).div_ceil(self.count_span)
    }

    /// Renders in tiles of at most `side` pixels (capped by the adapter's limit).
    pub fn set_tile_side(&mut self, side: u32) {
        self.tile_side = side.clamp(1, self.gpu.limits.max_texture_dimension_2d);
    }

    /// Refuses, before allocating, what the machine cannot hold: the targets of a tile, the
    /// per-direction index and binning lists, and the ID image when it is read back.
    fn check_memory(&self, w: u32, h: u32, resolution: u32, ids: bool) -> Result<()> {
        let px = w as u64 * h as u64;
        let n = self.triangles.len() as u64;
        let bytes =
            px * 8 + if ids { px * 8 } else { 0 } + n * 40 + self.positions.len() as u64 * 24;
        crate::memory::ensure_fits("the raster's targets", bytes).map_err(|e| {
            Error::param(
                Param::Resolution,
                format!("{resolution} ({w} × {h} tile)"),
                e.problem(),
            )
        })
    }

    fn ensure_targets(&mut self, w: u32, h: u32) -> Result<()> {
        if let Some(t) = &self.targets {
            if t.width >= w && t.height >= h {
                return Ok(());
            }
        }
        self.targets = None;
        let make = |label, format, usage| {
            self.gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let ids = make(
            "ids",
            wgpu::TextureFormat::R32Uint,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = make(
            "depth",
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        self.gpu.check()?;
        self.targets = Some(Targets {
            width: w,
            height: h,
            ids,
            depth,
        });
        Ok(())
    }

    fn upload(
        slot: &mut Option<(wgpu::Buffer, u64)>,
        gpu: &Gpu,
        data: &[u8],
        usage: wgpu::BufferUsages,
        label: &str,
    ) {
        let need = (data.len() as u64).max(16).next_multiple_of(4);
        if slot.as_ref().is_none_or(|(_, cap)| *cap < need) {
            let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: need,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            *slot = Some((buf, need));
        }
        gpu.queue
            .write_buffer(&slot.as_ref().expect("allocated").0, 0, data);
    }

    /// Measures one direction: per-facet pixel counts at resolution R (R² square pixels over the
    /// measured region, tiled past the texture limit).
    pub fn measure(&mut self, omega: [f64; 3], resolution: u32) -> Result<RasterCounts> {
        self.run(omega, resolution, false).map(|(c, _)| c)
    }

    /// As [`Rasterizer::measure`], and also reads back the whole ID image (rendered as one tile, so
    /// up to the adapter's texture limit): for G2 and for checking the counts against a CPU recount.
    pub fn measure_with_ids(
        &mut self,
        omega: [f64; 3],
        resolution: u32,
    ) -> Result<(RasterCounts, Vec<u32>)> {
        let (c, ids) = self.run(omega, resolution, true)?;
        Ok((c, ids.expect("requested")))
    }

    fn run(
        &mut self,
        omega: [f64; 3],
        resolution: u32,
        want_ids: bool,
    ) -> Result<(RasterCounts, Option<Vec<u32>>)> {
        let view = self.view(omega, resolution)?;
        // Reading the ID image back needs it whole: one tile up to the adapter's limit.
        let side = if want_ids {
            self.gpu.limits.max_texture_dimension_2d
        } else {
            self.tile_side()
        };
        let tiles = view.tiles(side);
        if want_ids && tiles.len() != 1 {
            return Err(Error::param(
                Param::Resolution,
                resolution,
                "reading back the ID image needs a single tile",
            ));
        }
        let tw = tiles.iter().map(|t| t.width).max().unwrap_or(1);
        let th = tiles.iter().map(|t| t.height).max().unwrap_or(1);
        self.check_memory(tw, th, resolution, want_ids)?;
        self.ensure_targets(tw, th)?;
        let n = self.triangles.len();

        // Bin the facets that can matter (front-facing, box meets the tile) per tile and copy.
        let t_bin = Instant::now();
        let mut indices: Vec<u32> = Vec::new();
        let mut draws: Vec<Vec<(u32, std::ops::Range<u32>)>> = vec![Vec::new(); tiles.len()];
        let rects: Vec<[f64; 4]> = tiles.iter().map(|t| view.tile_rect(t)).collect();
        if view.projected_area > 0.0 {
            let offsets: Vec<[f64; 2]> =
                view.shifts.iter().map(|s| view.shift_offset(*s)).collect();
            let buckets = rects.len() * offsets.len();
            // Chunks of facets in parallel, each filling every (tile, copy) bucket in facet
            // order; concatenated chunk by chunk, so the draw order is the facet order.
            let facets: Vec<u32> = (0..n as u32).collect();
            let parts: Vec<Vec<Vec<u32>>> = facets
                .par_chunks(1 << 15)
                .map(|chunk| {
                    let mut out = vec![Vec::new(); buckets];
                    for &f in chunk {
                        if !view.front[f as usize] {
                            continue;
                        }
                        let b = view.facet_box(self.triangles[f as usize]);
                        for (ti, r) in rects.iter().enumerate() {
                            for (s, o) in offsets.iter().enumerate() {
                                if b[0] + o[0] <= r[2]
                                    && b[2] + o[0] >= r[0]
                                    && b[1] + o[1] <= r[3]
                                    && b[3] + o[1] >= r[1]
                                {
                                    out[ti * offsets.len() + s].extend_from_slice(&[
                                        3 * f,
                                        3 * f + 1,
                                        3 * f + 2,
                                    ]);
                                }
                            }
                        }
                    }
                    out
                })
                .collect();
            for ti in 0..rects.len() {
                for s in 0..offsets.len() {
                    let start = indices.len() as u32;
                    for p in &parts {
                        indices.extend_from_slice(&p[ti * offsets.len() + s]);
                    }
                    if indices.len() as u32 > start {
                        draws[ti].push((s as u32, start..indices.len() as u32));
                    }
                }
            }
        }
        let instances: Vec<Instance> = view
            .shifts
            .iter()
            .enumerate()
            .map(|(i, s)| Instance {
                shift: [s[0] as f32, s[1] as f32],
                original: (i == 0) as u32,
                _pad: 0,
            })
            .collect();
        Self::upload(
            &mut self.indices,
            self.gpu,
            bytemuck::cast_slice(&indices),
            wgpu::BufferUsages::INDEX,
            "indices",
        );
        Self::upload(
            &mut self.instances,
            self.gpu,
            bytemuck::cast_slice(&instances),
            wgpu::BufferUsages::VERTEX,
            "copies",
        );
        let mut render_seconds = t_bin.elapsed().as_secs_f64();
        let mut count_seconds = 0.0;

        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&self.counts, 0, None);
        self.gpu.queue.submit([enc.finish()]);
        let targets = self.targets.as_ref().expect("allocated");
        let ids_view = targets.ids.create_view(&Default::default());
        let depth_view = targets.depth.create_view(&Default::default());
        // One bind group per part of the counts: its slice of the buffer and its id range.
        let total = self.triangles.len() as u64 + 1;
        let parts: Vec<(wgpu::Buffer, u64, u64)> = (0..self.count_parts())
            .map(|k| {
                let base = k * self.count_span;
                let len = self.count_span.min(total - base);
                use wgpu::util::DeviceExt;
                let u = self
                    .gpu
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("count part"),
                        contents: bytemuck::cast_slice(&[base as u32, len as u32, 0, 0]),
                        usage: wgpu::BufferUsages::UNIFORM,
                    });
                (u, base, len)
            })
            .collect();
        let count_groups: Vec<wgpu::BindGroup> = parts
            .iter()
            .map(|(u, base, len)| {
                self.gpu
                    .device
                    .create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("count"),
                        layout: &self.count_layout,
                        entries: &[
                            wgpu::BindGroupEntry {
                                binding: 0,
                                resource: wgpu::BindingResource::TextureView(&ids_view),
                            },
                            wgpu::BindGroupEntry {
                                binding: 1,
                                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                    buffer: &self.counts,
                                    offset: base * 4,
                                    size: std::num::NonZeroU64::new(len * 4),
                                }),
                            },
                            wgpu::BindGroupEntry {
                                binding: 2,
                                resource: u.as_entire_binding(),
                            },
                        ],
                    })
            })
            .collect();
        let mut ids_out = None;
        for (ti, tile) in tiles.iter().enumerate() {
            let t0 = Instant::now();
            let m = view.matrix(tile);
            self.gpu
                .queue
                .write_buffer(&self.uniform, 0, bytemuck::cast_slice(&m));
            let mut enc = self.gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("ids"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &ids_view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &depth_view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Discard,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_viewport(0.0, 0.0, tile.width as f32, tile.height as f32, 0.0, 1.0);
                pass.set_scissor_rect(0, 0, tile.width, tile.height);
                pass.set_pipeline(&self.ids_pipeline);
                pass.set_bind_group(0, &self.view_group, &[]);
                pass.set_vertex_buffer(0, self.vertices.slice(..));
                pass.set_vertex_buffer(1, self.instances.as_ref().expect("uploaded").0.slice(..));
                pass.set_index_buffer(
                    self.indices.as_ref().expect("uploaded").0.slice(..),
                    wgpu::IndexFormat::Uint32,
                );
                for (s, range) in &draws[ti] {
                    pass.draw_indexed(range.clone(), 0, *s..*s + 1);
                }
            }
            self.gpu.queue.submit([enc.finish()]);
            self.gpu.wait()?;
            render_seconds += t0.elapsed().as_secs_f64();

            let t1 = Instant::now();
            let mut enc = self.gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                for group in &count_groups {
                    pass.set_bind_group(0, group, &[]);
                    match self.count_mode {
                        CountMode::Runs => {
                            pass.set_pipeline(&self.count_runs);
                            let chunks = tile.width.div_ceil(64);
                            pass.dispatch_workgroups(chunks.div_ceil(64), tile.height, 1);
                        }
                        CountMode::Pixels => {
                            pass.set_pipeline(&self.count_pixels);
                            pass.dispatch_workgroups(tile.width.div_ceil(64), tile.height, 1);
                        }
                    }
                }
            }
            self.gpu.queue.submit([enc.finish()]);
            self.gpu.wait()?;
            count_seconds += t1.elapsed().as_secs_f64();
            if want_ids {
                ids_out = Some(self.read_ids(tile)?);
            }
        }

        let t2 = Instant::now();
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&self.counts, 0, &self.readback, 0, None);
        self.gpu.queue.submit([enc.finish()]);
        let raw = read_mapped(self.gpu, &self.readback)?;
        let counts: Vec<u32> = bytemuck::cast_slice::<u8, u32>(&raw)[1..].to_vec();
        let readback_seconds = t2.elapsed().as_secs_f64();
        Ok((
            RasterCounts {
                counts,
                view,
                tiles: tiles.len(),
                render_seconds,
                count_seconds,
                readback_seconds,
            },
            ids_out,
        ))
    }

    /// Copies the ID texture (rows padded to 256 bytes) and strips the padding.
    fn read_ids(&self, tile: &Tile) -> Result<Vec<u32>> {
        let targets = self.targets.as_ref().expect("allocated");
        let row = (tile.width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let buf = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ids readback"),
            size: row as u64 * tile.height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &targets.ids,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(tile.height),
                },
            },
            wgpu::Extent3d {
                width: tile.width,
                height: tile.height,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([enc.finish()]);
        let raw = read_mapped(self.gpu, &buf)?;
        let mut out = Vec::with_capacity((tile.width * tile.height) as usize);
        for y in 0..tile.height as usize {
            let line = &raw[y * row as usize..y * row as usize + tile.width as usize * 4];
            out.extend_from_slice(bytemuck::cast_slice::<u8, u32>(line));
        }
        Ok(out)
    }
}

/// Maps a buffer for reading (the callback fires inside `poll`) and copies its contents out.
fn read_mapped(gpu: &Gpu, buf: &wgpu::Buffer) -> Result<Vec<u8>> {
    let slice = buf.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.wait()?;
    rx.recv()
        .map_err(|_| Error::new(&gpu.adapter_name, "buffer mapping never completed"))?
        .map_err(|e| {
            Error::new(
                &gpu.adapter_name,
                format!("cannot map a readback buffer ({e})"),
            )
        })?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| {
            Error::new(
                &gpu.adapter_name,
                format!("cannot read a mapped buffer ({e})"),
            )
        })?
        .to_vec();
    buf.unmap();
    Ok(data)
}
