//! The compute shader in strips (`shaders/compute_strips.wgsl`): one invocation per strip of
//! the image, 32 pixels wide, draws the cells that reach into it in the front-to-back order of
//! [`crate::raster::order`], so that the first facet to take a pixel is the nearest. The image
//! is one bit a pixel, and each facet counts the pixels it takes as it draws them: no depth,
//! no ids, no counting pass over the image, no atomics on the image, and no CPU work per facet
//! and direction but unpacking the counts (and none at all for a sweep's batch of directions,
//! recorded into one submission with each direction's counts summed on the GPU:
//! [`ComputeRaster::totals_in_strips`]). Its image is 1/32 of the keys' by rank, and it is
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
        view: (&Tile, [[f32; 4]; 3]),
        order: &OrderWords,
    ) -> Result<Option<Vec<u32>>> {
        let Some(draw) = self.prepare(gpu, pipelines, view, order)? else {
            return Ok(None);
        };
        loop {
            let per = self.lines_per_dispatch.min(draw.lines_out).max(1);
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            self.record(&draw, pipelines, per, &mut enc);
            if let Some(copy) = &self.readback {
                enc.copy_buffer_to_buffer(&self.counts, 0, copy, 0, None);
            }
            gpu.queue.submit([enc.finish()]);
            let from = self.readback.as_ref().unwrap_or(&self.counts);
            let facets = self.facets;
            let out = gpu.read_mapped(from, |raw| {
                let words: &[u32] = bytemuck::cast_slice(raw);
                match Try::of(words[0]) {
                    Try::Drawn => Ok(unpack(&words[1..], facets)),
                    t => Err(t),
                }
            })?;
            match out {
                Ok(c) => return Ok(Some(c)),
                Err(Try::Short) if per > 1 => self.lines_per_dispatch = per / 2,
                Err(_) => return Ok(None),
            }
        }
    }

    /// Several directions in strips in one submission, each drawn, the pixels of its image
    /// summed on the GPU (`shaders/sum_taken.wgsl`: the sum of its counts) and only its flags
    /// and total read back: per direction
    /// its visible pixels, or `None` where a cell was too large to draw here (then that
    /// direction must be drawn otherwise). Directions where an invocation ran short are drawn
    /// again, together, with half as many lines a dispatch. Only for surfaces whose facets
    /// all count (a finite patch: the sum is over every facet).
    pub fn totals_in_strips(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        views: &[StripsView],
    ) -> Result<Vec<Option<u64>>> {
        let mut out = vec![None; views.len()];
        // One image as large as the largest direction's, so that none is replaced while the
        // directions before it still hold it.
        let size = views.iter().fold([0, 0], |[w, h], v| {
            [w.max(v.tile.width.div_ceil(32)), h.max(v.tile.height)]
        });
        Image::of(&mut self.taken, gpu, size)?;
        let mut draws = vec![];
        for (k, v) in views.iter().enumerate() {
            if let Some(d) = self.prepare(gpu, pipelines, (&v.tile, v.matrix), &v.order)? {
                draws.push((k, d));
            }
        }
        let (Some(sum), false) = (&pipelines.sum_taken, draws.is_empty()) else {
            return Ok(out);
        };
        let device = &gpu.device;
        let bytes = 8 * draws.len() as u64;
        let (totals, readback) = gpu.readable_storage("direction totals", bytes);
        let group = |d: &Draw| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sum taken"),
                layout: &pipelines.sum_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&d.image_view),
                    },
                    entry(1, &totals),
                    entry(2, &self.counts),
                ],
            })
        };
        let mut draws: Vec<_> = draws
            .into_iter()
            .map(|(k, d)| {
                let g = group(&d);
                (k, d, g)
            })
            .collect();
        loop {
            let per = draws
                .iter()
                .map(|(_, d, _)| self.lines_per_dispatch.min(d.lines_out).max(1))
                .collect::<Vec<_>>();
            let mut enc = device.create_command_encoder(&Default::default());
            enc.clear_buffer(&totals, 0, None);
            for (slot, ((_, d, group), &per)) in draws.iter().zip(&per).enumerate() {
                self.record(d, pipelines, per, &mut enc);
                // An invocation a row of the image.
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(sum);
                pass.set_bind_group(0, group, &[]);
                let image = [slot as u32, d.strips, d.rows_of_image, 0];
                pass.set_immediates(0, bytemuck::bytes_of(&image));
                pass.dispatch_workgroups(d.rows_of_image.div_ceil(64), 1, 1);
            }
            if let Some(copy) = &readback {
                enc.copy_buffer_to_buffer(&totals, 0, copy, 0, None);
            }
            gpu.queue.submit([enc.finish()]);
            let words: Vec<u32> = gpu.read_mapped(readback.as_ref().unwrap_or(&totals), |raw| {
                bytemuck::cast_slice(raw).to_vec()
            })?;
            let mut again = vec![];
            for (slot, ((k, d, g), per)) in draws.into_iter().zip(per).enumerate() {
                match Try::of(words[2 * slot]) {
                    Try::Drawn => out[k] = Some(u64::from(words[2 * slot + 1])),
                    Try::Short if per > 1 => {
                        self.lines_per_dispatch = self.lines_per_dispatch.min(per / 2);
                        again.push((k, d, g));
                    }
                    _ => {}
                }
            }
            if again.is_empty() {
                return Ok(out);
            }
            draws = again;
        }
    }

    /// A direction's uniforms and bind groups in strips, ready to record; `None` where screen
    /// x depends on height or the device has no strips.
    fn prepare(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        (tile, matrix): (&Tile, [[f32; 4]; 3]),
        order: &OrderWords,
    ) -> Result<Option<Draw>> {
        let (Some(lines), Some(pipeline)) = (self.lines(tile, matrix), &pipelines.raster_strips)
        else {
            return Ok(None);
        };
        let strips = tile.width.div_ceil(32);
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
        let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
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
        // column, else columns.
        let rows = lines[1].abs() >= lines[2].abs();
        Ok(Some(Draw {
            group,
            snap,
            image: taken.texture.clone(),
            image_view: taken.view.clone(),
            rows_of_image: tile.height,
            pipeline: pipeline[usize::from(order_words.grid[2] == 4)].clone(),
            rows,
            lines_out: order_words.grid[if rows { 1 } else { 0 }],
            strips,
        }))
    }

    /// Records a direction into `enc`: the image and counts cleared, the corners snapped,
    /// then its lines of cells, `per` a dispatch.
    fn record(&self, d: &Draw, pipelines: &Pipelines, per: u32, enc: &mut wgpu::CommandEncoder) {
        enc.clear_texture(&d.image, &Default::default());
        enc.clear_buffer(&self.counts, 0, None);
        d.snap.record(pipelines, enc);
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&d.pipeline);
        pass.set_bind_group(0, &d.group, &[]);
        for w0 in (0..d.lines_out).step_by(per as usize) {
            let chunk = [w0, w0 + per, !d.rows as u32, 0];
            pass.set_immediates(0, bytemuck::bytes_of(&chunk));
            pass.dispatch_workgroups(d.strips.div_ceil(WORKGROUP), 1, 1);
        }
    }
}

/// A direction to draw in strips: its tile (the whole image), the tile's matrix, and the
/// direction's front-to-back order.
#[derive(Debug, Clone, Copy)]
pub struct StripsView {
    pub tile: Tile,
    pub matrix: [[f32; 4]; 3],
    pub order: OrderWords,
}

/// A direction ready to record in strips ([`ComputeRaster::prepare`]).
struct Draw {
    group: wgpu::BindGroup,
    snap: super::Snap,
    /// The image, its view, and the rows of it that the direction draws.
    image: wgpu::Texture,
    image_view: wgpu::TextureView,
    rows_of_image: u32,
    pipeline: wgpu::ComputePipeline,
    /// Whether the walk's lines of cells are rows (else columns), and how many there are.
    rows: bool,
    lines_out: u32,
    /// Strips (invocations) across the image.
    strips: u32,
}

/// What one try at a direction gave, by its flags (`counts[0]`).
enum Try {
    Drawn,
    /// A cell too large for the shader: the direction is drawn otherwise.
    TooLarge,
    /// An invocation ran short of loop iterations (llvmpipe's limit, see the shader).
    Short,
}

impl Try {
    fn of(flags: u32) -> Try {
        match flags {
            0 => Try::Drawn,
            f if f & 0xffff != 0 => Try::TooLarge,
            _ => Try::Short,
        }
    }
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
