//! The compute shader in strips (`shaders/compute_strips.wgsl`): one invocation per strip of
//! the image, 32 pixels wide, draws the cells that reach into it in the front-to-back order of
//! [`crate::raster::order`], so that the first facet to take a pixel is the nearest. The image
//! is one bit a pixel, and each facet counts the pixels it takes as it draws them: no depth,
//! no ids, no counting pass over the image, no atomics on the image, and no CPU work per facet
//! and direction but unpacking the counts. Its image is 1/32 of the keys' by rank, and it is
//! the faster where the cells are large enough on the image (see [`super::Kernel`]).
//!
//! llvmpipe ends all the loops of an invocation once they have run 65535 times together
//! (`LP_MAX_TGSI_LOOP_ITERATIONS`, "shared between every loop in a shader"), silently. The
//! shader checks after each loop that it ran in full; the lines of cells are drawn in
//! several dispatches, and where an invocation ran short, the direction is drawn again with
//! half as many lines a dispatch.

use super::{entry, uniform, ComputeRaster, ViewWords};
use crate::error::Result;
use crate::raster::device::Gpu;
use crate::raster::order::OrderWords;
use crate::raster::pipelines::Pipelines;
use crate::raster::view::Tile;

/// The shader's per-direction uniform.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    /// Its stride: the image's words per row (32 pixels a word: the strips).
    view: ViewWords,
    /// k0, kx, ky: grid vertex (i, j) at pixel x k0 + kx·i + ky·j; 0.
    lines: [f32; 4],
}

/// Strips (invocations) per workgroup of `raster_strips`: one SIMD row of llvmpipe's on AVX2.
const WORKGROUP: u32 = 8;

impl ComputeRaster {
    /// k0, kx, ky: the pixel x of grid vertex (i, j) is k0 + kx·i + ky·j. `None` if screen x
    /// depended on height (it does not: the frame's r has no z).
    pub(super) fn lines(&self, tile: &Tile, matrix: [[f32; 4]; 3]) -> Option<[f32; 4]> {
        if matrix[0][2] != 0.0 {
            return None;
        }
        let hw = tile.width as f64 / 2.0;
        let [rx, ry, _, r0] = matrix[0].map(f64::from);
        Some([
            (hw * (rx * self.origin[0] + ry * self.origin[1] + r0) + hw) as f32,
            (hw * rx * self.spacing[0]) as f32,
            (hw * ry * self.spacing[1]) as f32,
            0.0,
        ])
    }

    /// Whether the image of a tile (a bit a pixel, rows of whole words) fits a texture, and the
    /// tile is at most 32768 pixels wide (the shader's bound on where a line's cells lie).
    pub fn strips_fit(gpu: &Gpu, tile: &Tile) -> bool {
        let side = gpu.limits.max_texture_dimension_2d;
        tile.width <= 32768 && tile.width.div_ceil(32) <= side && tile.height <= side
    }

    /// Rasterizes and counts the image (one tile): per facet (in the mesh's numbering) its
    /// pixels; `None` where a cell was too large to draw here (then the direction must be
    /// drawn otherwise).
    pub fn run_strips(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        (tile, matrix): (&Tile, [[f32; 4]; 3]),
        order: &OrderWords,
    ) -> Result<Option<Vec<u32>>> {
        let Some(lines) = self.lines(tile, matrix) else {
            return Ok(None);
        };
        let strips = tile.width.div_ceil(32);
        let device = &gpu.device;
        let params = uniform(
            gpu,
            "compute raster view",
            bytemuck::bytes_of(&Params {
                view: ViewWords::new(tile, matrix, strips),
                lines,
            }),
        );
        let order_words = *order;
        let order = uniform(gpu, "compute raster order", bytemuck::bytes_of(order));
        let snap = self.snap(gpu, pipelines, &params);
        let taken = Image::of(&mut self.taken, gpu, [strips, tile.height])?;
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("raster strips"),
            layout: &pipelines.strips_layout,
            entries: &[
                entry(0, &params),
                entry(1, &order),
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&taken.view),
                },
                entry(4, &self.counts),
                snap.entry(),
            ],
        });
        // The walk's lines of cells: rows where the strips meet fewer cells a row than a
        // column, else columns; and per dispatch as many as ran in full last time.
        let rows = lines[1].abs() >= lines[2].abs();
        let lines_out = order_words.grid[if rows { 1 } else { 0 }];
        let Some(pipeline) = &pipelines.raster_strips else {
            return Ok(None);
        };
        let pipeline = &pipeline[usize::from(order_words.grid[2] == 4)];
        loop {
            let per = self.lines_per_dispatch.min(lines_out).max(1);
            let mut enc = device.create_command_encoder(&Default::default());
            enc.clear_texture(&taken.texture, &Default::default());
            enc.clear_buffer(&self.counts, 0, None);
            snap.record(pipelines, &mut enc);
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
            let out = gpu.read_mapped(from, |raw| {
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

/// The image: a bit a pixel, a texel (`r32uint`) per strip and row. A storage texture, not a
/// storage buffer: on llvmpipe a texel load is one gather where a storage-buffer load is a
/// loop over the SIMD lanes, and the rows' loads and stores were a fifth of the kernel's time
/// (README, "Textures, and fewer steps in the strips").
pub(super) struct Image {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: [u32; 2],
}

impl Image {
    /// The image kept in `slot` if it holds `size` texels, else a new one, refusing first
    /// what the machine cannot hold.
    fn of<'k>(slot: &'k mut Option<Image>, gpu: &Gpu, size: [u32; 2]) -> Result<&'k Image> {
        if slot
            .as_ref()
            .is_none_or(|im| im.size[0] < size[0] || im.size[1] < size[1])
        {
            *slot = None;
            let bytes = 4 * size[0] as u64 * size[1] as u64;
            crate::memory::ensure_fits("the compute raster's image", bytes)?;
            let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("compute raster image"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: crate::raster::pipelines::IMAGE_FORMAT,
                usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            *slot = Some(Image {
                texture,
                view,
                size,
            });
        }
        Ok(slot.as_ref().expect("allocated"))
    }
}
