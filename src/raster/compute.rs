//! Rasterizing a grid heightfield's small facets in a compute shader
//! (`shaders/compute_raster.wgsl`): one invocation per cell (two facets a cell) or per facet
//! (four) walks the direction's front-to-back order ([`crate::raster::order`]) by itself and
//! keeps, per pixel, the lowest rank that covers it; a second pass counts each row's runs by
//! rank. No vertex or index buffer, no depth target, no CPU work per facet and direction.
//!
//! On lavapipe the fixed-function pipeline pays mostly per triangle, so this wins where the
//! facets are small on the image (a few pixels each) and loses where they are large (a
//! facet's pixels are one invocation's loop): see [`suits`] and the README ("Raster").

use wgpu::util::DeviceExt;

use crate::error::Result;
use crate::raster::device::Gpu;
use crate::raster::order::{GridOrder, OrderWords};
use crate::raster::pipelines::Pipelines;
use crate::raster::view::Tile;

/// The most image pixels per front-facing facet at which the compute shader is used by
/// default: measured on lavapipe (README, "Raster"), it was faster than counting as drawn up
/// to about 16 pixels a facet at 4096² (and 32 at 2048²), and 1.5× slower at 128.
pub const MAX_PIXELS_PER_FACET: f64 = 16.0;

/// Whether a direction with `pixels` image pixels and `front` front-facing facets is drawn
/// by the compute shader, at most `limit` pixels a facet (see [`MAX_PIXELS_PER_FACET`]).
pub fn suits(pixels: u64, front: usize, limit: f64) -> bool {
    front > 0 && pixels as f64 <= limit * front as f64
}

/// The shader's per-direction uniform: the view's affine map to NDC x and y, and the image.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    row_x: [f32; 4],
    row_y: [f32; 4],
    /// Width, height, the keys' row stride (a multiple of 4), 0.
    size: [u32; 4],
    /// The part of the counts bound: first id, length, 0, 0.
    part: [u32; 4],
}

/// A grid heightfield's positions on the GPU, and the per-pixel keys. Positions are relative
/// to the mesh centre in f32, the same values as the vertex buffer's, but held as a grid's:
/// a height per vertex, an x per column and a y per row (and, with cell centres, an x and a y
/// per column and row of cells), 4 bytes a vertex where xyz took 12, so that one storage
/// binding holds 33.5 M vertices.
pub struct ComputeRaster {
    heights: wgpu::Buffer,
    axes: wgpu::Buffer,
    keys: Option<(wgpu::Buffer, u64)>,
}

/// The f32 coordinate k of vertex v relative to the centre, as the vertex buffer holds it.
fn relative(positions: &[[f64; 3]], centre: [f64; 3], v: usize, k: usize) -> f32 {
    (positions[v][k] - centre[k]) as f32
}

/// The x of each of `n` columns and the y of each row of a `n × m` block of vertices from
/// `first` on (row by row), when every vertex of the block has its column's x and its row's
/// y (as f32); `None` otherwise.
fn axes_of(
    positions: &[[f64; 3]],
    centre: [f64; 3],
    first: usize,
    [n, m]: [usize; 2],
) -> Option<(Vec<f32>, Vec<f32>)> {
    use rayon::prelude::*;
    let at = |v, k| relative(positions, centre, v, k);
    let xs: Vec<f32> = (0..n).map(|i| at(first + i, 0)).collect();
    let ys: Vec<f32> = (0..m).map(|j| at(first + j * n, 1)).collect();
    let on_axes = (0..n * m).into_par_iter().with_min_len(4096).all(|v| {
        at(first + v, 0).to_bits() == xs[v % n].to_bits()
            && at(first + v, 1).to_bits() == ys[v / n].to_bits()
    });
    on_axes.then_some((xs, ys))
}

impl ComputeRaster {
    /// Uploads the positions of a grid heightfield laid out as `grid`, once per surface,
    /// refusing first what the machine cannot hold. `None` where its vertices do not lie on
    /// its grid's axes, or its heights exceed one storage binding: then the surface is never
    /// drawn by the compute shader.
    pub fn new(
        gpu: &Gpu,
        positions: &[[f64; 3]],
        centre: [f64; 3],
        grid: &GridOrder,
    ) -> Result<Option<ComputeRaster>> {
        use rayon::prelude::*;
        let bytes = positions.len() as u64 * 4;
        if bytes > gpu.limits.max_storage_buffer_binding_size {
            return Ok(None);
        }
        crate::memory::ensure_fits("the compute raster's heights", bytes)?;
        let [cx, cy] = grid.cells();
        let Some((mut axes, ys)) = axes_of(positions, centre, 0, [cx + 1, cy + 1]) else {
            return Ok(None);
        };
        axes.extend(ys);
        if grid.centres() {
            let Some((xc, yc)) = axes_of(positions, centre, (cx + 1) * (cy + 1), [cx, cy]) else {
                return Ok(None);
            };
            axes.extend(xc.into_iter().chain(yc));
        }
        let heights: Vec<f32> = (0..positions.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|v| relative(positions, centre, v, 2))
            .collect();
        let init = |label, contents: &[u8]| {
            gpu.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: wgpu::BufferUsages::STORAGE,
                })
        };
        Ok(Some(ComputeRaster {
            heights: init("grid heights", bytemuck::cast_slice(&heights)),
            axes: init("grid axes", bytemuck::cast_slice(&axes)),
            keys: None,
        }))
    }

    /// Whether the keys of a tile fit one storage binding (rows padded to 4 keys).
    pub fn fits(gpu: &Gpu, tile: &Tile) -> bool {
        tile.width.next_multiple_of(4) as u64 * tile.height as u64 * 4
            <= gpu.limits.max_storage_buffer_binding_size
    }

    /// Rasterizes and counts the image (one tile): `counts[k + 1]` gets the pixels of the
    /// facet of rank k, `counts[0]` the facets too large to draw here (then the counts are
    /// incomplete and the direction must be drawn otherwise). `counts` (`ids` entries, bound
    /// in parts of `span`, a multiple of the offset alignment) must be cleared. `false`, with
    /// nothing done, for a grid whose rows the dispatch cannot span.
    pub fn run(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        (tile, matrix): (&Tile, [[f32; 4]; 3]),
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
        let keys = keys_of(&mut self.keys, gpu, pixels)?;
        let device = &gpu.device;
        let init = |label, contents: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::UNIFORM,
            })
        };
        // Per part of the counts: its uniform and its slice.
        let parts: Vec<(wgpu::Buffer, wgpu::BufferBinding)> = (0..ids.div_ceil(span))
            .map(|k| {
                let (base, len) = (k * span, span.min(ids - k * span));
                let params = init(
                    "compute raster view",
                    bytemuck::bytes_of(&Params {
                        row_x: matrix[0],
                        row_y: matrix[1],
                        size: [tile.width, tile.height, stride, 0],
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
        let order = init("compute raster order", bytemuck::bytes_of(order));
        let raster = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("raster ranks"),
            layout: &pipelines.raster_ranks_layout,
            entries: &[
                entry(0, &parts[0].0),
                entry(1, &order),
                entry(2, &self.heights),
                entry(3, keys),
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::Buffer(parts[0].1.clone()),
                },
                entry(6, &self.axes),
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

/// The keys of a tile of `pixels`, reused while large enough.
fn keys_of<'k>(
    slot: &'k mut Option<(wgpu::Buffer, u64)>,
    gpu: &Gpu,
    pixels: u64,
) -> Result<&'k wgpu::Buffer> {
    let bytes = pixels * 4;
    if slot.as_ref().is_none_or(|(_, cap)| *cap < bytes) {
        *slot = None;
        crate::memory::ensure_fits("the compute raster's image", bytes)?;
        let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("compute raster keys"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        *slot = Some((buf, bytes));
    }
    Ok(&slot.as_ref().expect("allocated").0)
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_facets_suit_and_large_ones_do_not() {
        let m = MAX_PIXELS_PER_FACET;
        assert!(suits(16_777_216, 2_097_152, m));
        assert!(!suits(16_777_216, 32_768, m));
        assert!(suits(16_777_216, 32_768, f64::INFINITY));
        assert!(!suits(100, 0, f64::INFINITY));
    }
}
