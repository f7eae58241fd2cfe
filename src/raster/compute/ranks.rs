//! The compute shader by rank (`shaders/compute_ranks.wgsl`): one invocation per cell (two
//! facets a cell) or per facet (four) walks the direction's front-to-back order
//! ([`crate::raster::order`]) by itself and keeps, per pixel, the lowest rank that covers it
//! (one `atomicMax` of `~rank`); a second pass counts each row's runs by rank. Fully parallel,
//! it is the faster where the cells are small on the image (see [`super::Kernel`]).

use super::{entry, image_of, uniform, ComputeRaster, ViewWords};
use crate::error::Result;
use crate::raster::device::Gpu;
use crate::raster::order::OrderWords;
use crate::raster::pipelines::Pipelines;
use crate::raster::view::Tile;

/// The shader's per-direction uniform.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    /// Its stride: the keys' row stride (a multiple of 4).
    view: ViewWords,
    /// The part of the counts bound: first id, length, 0, 0.
    part: [u32; 4],
}

/// The top bit of `counts[0]` by rank: a facet too large to draw there.
const TOO_LARGE: u32 = 1 << 31;

/// `counts[0]` after a direction by rank: whether a facet was too large to draw there (then
/// the direction is drawn otherwise), and the image's covered pixels as the counting pass
/// counted them key by key (an image that fits one binding has fewer than 2^31).
pub fn ranks_flags(word: u32) -> (bool, u64) {
    (word & TOO_LARGE != 0, u64::from(word & !TOO_LARGE))
}

impl ComputeRaster {
    /// Whether the keys of a tile fit one storage binding (rows padded to 4 keys).
    pub fn ranks_fit(gpu: &Gpu, tile: &Tile) -> bool {
        tile.width.next_multiple_of(4) as u64 * tile.height as u64 * 4
            <= gpu.limits.max_storage_buffer_binding_size
    }

    /// Rasterizes and counts the image (one tile): `counts[k + 1]` gets the pixels of the
    /// facet of rank k, `counts[0]` the flag and the covered pixels of [`ranks_flags`]. `counts` (`ids` entries, bound
    /// in parts of `span`, a multiple of the offset alignment) must be cleared. `false`, with
    /// nothing done, for a grid whose rows the dispatch cannot span.
    pub fn run_ranks(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        (tile, matrix, bits): (&Tile, [[f32; 4]; 3], u32),
        order: &OrderWords,
        (counts, ids, span): (&wgpu::Buffer, u64, u64),
    ) -> Result<bool> {
        // One row of workgroups per row of cells; with two facets a cell, one invocation per
        // cell, else one per facet.
        let by_cell = order.grid[2] == 2;
        let per_row = order.grid[0] as u64 * if by_cell { 1 } else { order.grid[2] as u64 };
        let groups = [per_row.div_ceil(64), order.grid[1] as u64];
        let max = gpu.limits.max_compute_workgroups_per_dimension as u64;
        if groups.iter().any(|&g| g > max) {
            return Ok(false);
        }
        let stride = tile.width.next_multiple_of(4);
        let pixels = stride as u64 * tile.height as u64;
        let device = &gpu.device;
        // Per part of the counts: its uniform and its slice.
        let parts: Vec<(wgpu::Buffer, wgpu::BufferBinding)> = (0..ids.div_ceil(span))
            .map(|k| {
                let (base, len) = (k * span, span.min(ids - k * span));
                let params = uniform(
                    gpu,
                    "compute raster view",
                    bytemuck::bytes_of(&Params {
                        view: ViewWords::new(tile, matrix, stride, bits),
                        part: [base as u32, len as u32, 0, 0],
                    }),
                );
                let slice = wgpu::BufferBinding {
                    buffer: counts,
                    offset: base * 4,
                    size: std::num::NonZeroU64::new(len * 4),
                };
                (params, slice)
            })
            .collect();
        let order = uniform(gpu, "compute raster order", bytemuck::bytes_of(order));
        let snap = self.snap(gpu, pipelines, &parts[0].0, false);
        let keys = image_of(&mut self.keys, gpu, ("compute raster keys", pixels * 4))?;
        let raster = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("raster ranks"),
            layout: &pipelines.raster_layout,
            entries: &[
                entry(0, &parts[0].0),
                entry(1, &order),
                entry(3, keys),
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::Buffer(parts[0].1.clone()),
                },
                snap.entry(),
            ],
        });
        let counting: Vec<wgpu::BindGroup> = parts
            .iter()
            .map(|(params, slice)| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("count ranks"),
                    layout: &pipelines.count_ranks_layout,
                    entries: &[
                        entry(0, params),
                        wgpu::BindGroupEntry {
                            binding: 4,
                            resource: wgpu::BindingResource::Buffer(slice.clone()),
                        },
                        entry(5, keys),
                    ],
                })
            })
            .collect();
        let mut enc = device.create_command_encoder(&Default::default());
        enc.clear_buffer(keys, 0, Some(pixels * 4));
        snap.record(pipelines, &mut enc);
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(if by_cell {
                &pipelines.raster_cells
            } else {
                &pipelines.raster_ranks
            });
            pass.set_bind_group(0, &raster, &[]);
            pass.dispatch_workgroups(groups[0] as u32, groups[1] as u32, 1);
            pass.set_pipeline(&pipelines.count_ranks);
            for group in &counting {
                pass.set_bind_group(0, group, &[]);
                pass.dispatch_workgroups((stride / 4).div_ceil(16 * 64), tile.height, 1);
            }
        }
        gpu.queue.submit([enc.finish()]);
        gpu.wait()?;
        Ok(true)
    }
}
