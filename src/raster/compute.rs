//! Rasterizing and counting a grid heightfield's small facets in a compute shader
//! (`shaders/compute_raster.wgsl`): one invocation per strip of the image, 32 pixels wide,
//! draws the cells that reach into it in the front-to-back order of [`crate::raster::order`],
//! so that the first facet to take a pixel is the nearest. The image is one bit a pixel, and
//! each facet counts the pixels it takes as it draws them: no vertex or index buffer, no
//! depth, no ids, no counting pass over the image, no atomics on the image, and no CPU work
//! per facet and direction but unpacking the counts.
//!
//! llvmpipe ends all the loops of an invocation once they have run 65535 times together
//! (`LP_MAX_TGSI_LOOP_ITERATIONS`, "shared between every loop in a shader"), silently. The
//! shader checks after each loop that it ran in full; the lines of cells are drawn in
//! several dispatches, and where an invocation ran short, the direction is drawn again with
//! half as many lines a dispatch.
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
    /// Width, height, the image's words per row (32 pixels a word: the strips), 0.
    size: [u32; 4],
    /// k0, kx, ky: grid vertex (i, j) at pixel x k0 + kx·i + ky·j; 0.
    lines: [f32; 4],
}

/// A grid heightfield on the GPU for the compute shader, with its counts and the image of the
/// last direction. Positions are relative to the mesh centre in f32, the
/// same values as the vertex buffer's, but held as a grid's: a height per vertex, an x per
/// column and a y per row (and, with cell centres, an x and a y per column and row of cells),
/// 4 bytes a vertex where xyz took 12, so that one storage binding holds 33.5 M vertices.
pub struct ComputeRaster {
    heights: wgpu::Buffer,
    axes: wgpu::Buffer,
    /// The first grid column's x and row's y, and the grid's spacing (relative to the centre).
    origin: [f64; 2],
    spacing: [f64; 2],
    /// `counts[0]`: flags (bit 0: a cell too large to draw, bit 16: an invocation ran short);
    /// then two facets' pixels a word, per cell.
    counts: wgpu::Buffer,
    readback: Option<wgpu::Buffer>,
    facets: usize,
    /// Lines of cells per dispatch: halved whenever an invocation runs short.
    pub(crate) lines_per_dispatch: u32,
    taken: Option<(wgpu::Buffer, u64)>,
}

/// Strips (invocations) per workgroup of `raster_strips`: one SIMD row of llvmpipe's on AVX2.
const WORKGROUP: u32 = 8;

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
    /// its grid's axes, or its heights or counts exceed one storage binding: then the surface
    /// is never drawn by the compute shader.
    pub fn new(
        gpu: &Gpu,
        positions: &[[f64; 3]],
        centre: [f64; 3],
        grid: &GridOrder,
    ) -> Result<Option<ComputeRaster>> {
        use rayon::prelude::*;
        let [cx, cy] = grid.cells();
        let slots = if grid.centres() { 4 } else { 2 };
        let count_bytes = 4 * (1 + (cx * cy * slots / 2) as u64);
        let bytes = positions.len() as u64 * 4;
        let binding = gpu.limits.max_storage_buffer_binding_size;
        if bytes > binding || count_bytes > binding {
            return Ok(None);
        }
        crate::memory::ensure_fits(
            "the compute raster's heights and counts",
            bytes + 2 * count_bytes,
        )?;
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
        let device = &gpu.device;
        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        use wgpu::BufferUsages as U;
        let nx = cx + 1;
        let origin = [axes[0] as f64, axes[nx] as f64];
        let spacing = [
            (axes[cx] as f64 - origin[0]) / cx as f64,
            (axes[nx + cy] as f64 - origin[1]) / cy as f64,
        ];
        let buffer = |label, size, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        // Where the device's memory is the host's, the counts are read in place.
        let in_place = gpu.write_in_place;
        let counts = buffer(
            "compute raster counts",
            count_bytes,
            U::STORAGE
                | U::COPY_SRC
                | U::COPY_DST
                | if in_place { U::MAP_READ } else { U::empty() },
        );
        let readback = (!in_place).then(|| {
            buffer(
                "compute raster readback",
                count_bytes,
                U::MAP_READ | U::COPY_DST,
            )
        });
        Ok(Some(ComputeRaster {
            heights: init("grid heights", bytemuck::cast_slice(&heights), U::STORAGE),
            axes: init("grid axes", bytemuck::cast_slice(&axes), U::STORAGE),
            origin,
            spacing,
            counts,
            readback,
            facets: cx * cy * slots,
            lines_per_dispatch: 64,
            taken: None,
        }))
    }

    /// Whether the image of a tile (a bit a pixel, rows of whole words) fits one storage
    /// binding.
    pub fn fits(gpu: &Gpu, tile: &Tile) -> bool {
        image_bytes(tile) <= gpu.limits.max_storage_buffer_binding_size
    }

    /// Rasterizes and counts the image (one tile): per facet (in the mesh's numbering) its
    /// pixels; `None` where a cell was too large to draw here (then the direction must be
    /// drawn otherwise).
    pub fn run(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        (tile, matrix): (&Tile, [[f32; 4]; 3]),
        order: &OrderWords,
    ) -> Result<Option<Vec<u32>>> {
        // Screen x does not depend on height (the frame's r has no z), so a vertex's pixel x
        // follows from its column and row.
        if matrix[0][2] != 0.0 {
            return Ok(None);
        }
        let hw = tile.width as f64 / 2.0;
        let [rx, ry, _, r0] = matrix[0].map(f64::from);
        let lines = [
            (hw * (rx * self.origin[0] + ry * self.origin[1] + r0) + hw) as f32,
            (hw * rx * self.spacing[0]) as f32,
            (hw * ry * self.spacing[1]) as f32,
            0.0,
        ];
        let strips = tile.width.div_ceil(32);
        let bytes = image_bytes(tile);
        let taken = taken_of(&mut self.taken, gpu, bytes)?;
        let device = &gpu.device;
        let init = |label, contents: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::UNIFORM,
            })
        };
        let params = init(
            "compute raster view",
            bytemuck::bytes_of(&Params {
                row_x: matrix[0],
                row_y: matrix[1],
                size: [tile.width, tile.height, strips, 0],
                lines,
            }),
        );
        let order_words = *order;
        let order = init("compute raster order", bytemuck::bytes_of(order));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("raster strips"),
            layout: &pipelines.raster_strips_layout,
            entries: &[
                entry(0, &params),
                entry(1, &order),
                entry(2, &self.heights),
                entry(3, taken),
                entry(4, &self.counts),
                entry(5, &self.axes),
            ],
        });
        // The walk's lines of cells: rows where the strips meet fewer cells a row than a
        // column, else columns; and per dispatch as many as ran in full last time.
        let rows = lines[1].abs() >= lines[2].abs();
        let lines_out = order_words.grid[if rows { 1 } else { 0 }];
        let Some(pipeline) = &pipelines.raster_strips else {
            return Ok(None);
        };
        loop {
            let per = self.lines_per_dispatch.min(lines_out).max(1);
            let mut enc = device.create_command_encoder(&Default::default());
            enc.clear_buffer(taken, 0, Some(bytes));
            enc.clear_buffer(&self.counts, 0, None);
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &group, &[]);
                for w0 in (0..lines_out).step_by(per as usize) {
                    let chunk = [w0, w0 + per, !rows as u32, 0];
                    pass.set_immediates(0, bytemuck::bytes_of(&chunk));
                    pass.dispatch_workgroups(strips.div_ceil(WORKGROUP), 1, 1);
                }
            }
            if let Some(copy) = &self.readback {
                enc.copy_buffer_to_buffer(&self.counts, 0, copy, 0, None);
            }
            gpu.queue.submit([enc.finish()]);
            let from = self.readback.as_ref().unwrap_or(&self.counts);
            let facets = self.facets;
            let out = crate::raster::rasterizer::read_mapped(gpu, from, |raw| {
                let words: &[u32] = bytemuck::cast_slice(raw);
                match words[0] {
                    0 => Try::Counts(unpack(&words[1..], facets)),
                    f if f & 0xffff != 0 => Try::TooLarge,
                    _ => Try::Short,
                }
            })?;
            match out {
                Try::Counts(c) => return Ok(Some(c)),
                Try::TooLarge => return Ok(None),
                Try::Short if per == 1 => return Ok(None),
                Try::Short => self.lines_per_dispatch = per / 2,
            }
        }
    }
}

/// What one try at a direction gave.
enum Try {
    Counts(Vec<u32>),
    /// A cell too large for the shader: the direction is drawn otherwise.
    TooLarge,
    /// An invocation ran short of loop iterations (llvmpipe's limit, see the shader).
    Short,
}

/// Per facet its pixels, from two facets' a word (the even one in the low half): facet
/// 4c + s of a four-facet cell c is in word 2c + s/2, facet 2c + s of a two-facet one in c.
fn unpack(words: &[u32], facets: usize) -> Vec<u32> {
    use rayon::prelude::*;
    (0..facets)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|f| (words[f / 2] >> (16 * (f % 2))) & 0xffff)
        .collect()
}

/// The bytes of a tile's image: a bit a pixel, each row whole words.
fn image_bytes(tile: &Tile) -> u64 {
    tile.width.div_ceil(32) as u64 * 4 * tile.height as u64
}

/// The image of a tile of `bytes`, reused while large enough.
fn taken_of<'k>(
    slot: &'k mut Option<(wgpu::Buffer, u64)>,
    gpu: &Gpu,
    bytes: u64,
) -> Result<&'k wgpu::Buffer> {
    if slot.as_ref().is_none_or(|(_, cap)| *cap < bytes) {
        *slot = None;
        crate::memory::ensure_fits("the compute raster's image", bytes)?;
        let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("compute raster image"),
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
