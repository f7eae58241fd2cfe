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

use super::{entry, uniform, ComputeRaster, CountLayout, ViewWords};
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
    /// The loop limit forced, or 0; then 0, 0, 0.
    limits: [u32; 4],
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

    /// Rasterizes and counts the image (one tile): per facet (in the walk's numbering) its
    /// pixels, with the image's own count of its taken pixels to check them against
    /// ([`StripsCounts`]); `None` where a cell was too large to draw here, a packed count
    /// overflowed, or an invocation ran short even one line of cells a dispatch (then the
    /// direction must be drawn otherwise). Without `check`, the taken pixels are not summed
    /// (`covered` is 0).
    pub fn run_strips(
        &mut self,
        gpu: &Gpu,
        pipelines: &Pipelines,
        view: &StripsView,
        check: bool,
    ) -> Result<Option<StripsCounts>> {
        let (Some(mut draw), Some(sum)) =
            (self.prepare(gpu, pipelines, view)?, &pipelines.sum_taken)
        else {
            return Ok(None);
        };
        let totals = &self.covered;
        let group = sum_group(gpu, pipelines, &draw.view, totals, &self.counts);
        let tail = self.counts.size() - 8;
        loop {
            let per = self.lines_per_dispatch.min(draw.lines_out).max(1);
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            enc.clear_buffer(totals, 0, None);
            self.record(&draw, pipelines, per, &mut enc);
            if check {
                record_sum(&mut enc, sum, &group, (0, &draw));
                enc.copy_buffer_to_buffer(totals, 0, &self.counts, tail, Some(8));
            }
            if let Some(copy) = &self.readback {
                enc.copy_buffer_to_buffer(&self.counts, 0, copy, 0, None);
            }
            gpu.queue.submit([enc.finish()]);
            let from = self.readback.as_ref().unwrap_or(&self.counts);
            let (facets, layout) = (self.facets, draw.layout);
            let out = gpu.read_mapped(from, |raw| {
                let words: &[u32] = bytemuck::cast_slice(raw);
                let n = words.len();
                match Try::of(words[0]) {
                    Try::Drawn => Ok(StripsCounts {
                        counts: unpack(&words[1..n - 3], facets, layout),
                        copies: u64::from(words[n - 3]),
                        covered: u64::from(words[n - 1]),
                    }),
                    t => Err(t),
                }
            })?;
            match out {
                Ok(c) => return Ok(Some(c)),
                Err(Try::Short) if per > 1 => self.lines_per_dispatch = per / 2,
                Err(Try::Overflow) if draw.layout != self.layout => draw.layout = self.layout,
                Err(_) => return Ok(None),
            }
        }
    }

    /// Several directions in strips in one submission, each drawn, the pixels of its image
    /// summed on the GPU (`shaders/sum_taken.wgsl`: the sum of its counts) and only its flags
    /// and total read back: per direction its visible pixels, or `None` where a cell was too
    /// large to draw here (then that direction must be drawn otherwise). Directions where an
    /// invocation ran short are drawn again, together, with half as many lines a dispatch.
    /// Only for surfaces whose facets all count and that have no copies (a finite patch: the
    /// image's bits are the surface's pixels).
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
        let image = Image::of(&mut self.taken, gpu, size)?.view.clone();
        let mut draws = vec![];
        for (k, v) in views.iter().enumerate() {
            if let Some(d) = self.prepare(gpu, pipelines, v)? {
                draws.push((k, d));
            }
        }
        let (Some(sum), false) = (&pipelines.sum_taken, draws.is_empty()) else {
            return Ok(out);
        };
        let device = &gpu.device;
        let bytes = 8 * draws.len() as u64;
        let (totals, readback) = gpu.readable_storage("direction totals", bytes);
        // Every direction draws into that one image.
        let group = sum_group(gpu, pipelines, &image, &totals, &self.counts);
        loop {
            let per = draws
                .iter()
                .map(|(_, d)| self.lines_per_dispatch.min(d.lines_out).max(1))
                .collect::<Vec<_>>();
            let mut enc = device.create_command_encoder(&Default::default());
            enc.clear_buffer(&totals, 0, None);
            for (slot, ((_, d), &per)) in draws.iter().zip(&per).enumerate() {
                self.record(d, pipelines, per, &mut enc);
                record_sum(&mut enc, sum, &group, (slot as u32, d));
            }
            if let Some(copy) = &readback {
                enc.copy_buffer_to_buffer(&totals, 0, copy, 0, None);
            }
            gpu.queue.submit([enc.finish()]);
            let words: Vec<u32> = gpu.read_mapped(readback.as_ref().unwrap_or(&totals), |raw| {
                bytemuck::cast_slice(raw).to_vec()
            })?;
            let mut again = vec![];
            for (slot, ((k, d), per)) in draws.into_iter().zip(per).enumerate() {
                match Try::of(words[2 * slot]) {
                    // The total is the image's bits: a packed count that overflowed is not read.
                    Try::Drawn | Try::Overflow => out[k] = Some(u64::from(words[2 * slot + 1])),
                    Try::Short if per > 1 => {
                        self.lines_per_dispatch = self.lines_per_dispatch.min(per / 2);
                        again.push((k, d));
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
        v: &StripsView,
    ) -> Result<Option<Draw>> {
        let (tile, matrix) = (&v.tile, v.matrix);
        let (Some(lines), Some(pipeline)) = (self.lines(tile, matrix), &pipelines.raster_strips)
        else {
            return Ok(None);
        };
        let strips = tile.width.div_ceil(32);
        let mut view = ViewWords::new(tile, matrix, strips, v.bits);
        // The walk's lines of cells: rows where the strips meet fewer cells a row than a
        // column, else columns.
        let rows = lines[1].abs() >= lines[2].abs();
        let lines_out = v.order.grid[if rows { 1 } else { 0 }];
        let mut copies = vec![([0, 0], true, 0..lines_out)];
        if let Some(c) = &v.copies {
            let [px, py] = c.period;
            view.wrap = [px[0], px[1], py[0], py[1]];
            copies = c
                .order
                .iter()
                .map(|&ab| {
                    let shift = c.shift(ab);
                    let reach = self.reaching(tile, matrix, (rows, &v.order), shift);
                    (shift, ab == [0, 0], reach)
                })
                .filter(|(_, _, reach)| !reach.is_empty())
                .collect();
        }
        // Packed first; wide where that overflows (`run_strips`).
        let layout = CountLayout::Packed;
        let params = uniform(
            gpu,
            "compute raster view",
            bytemuck::bytes_of(&Params {
                view,
                lines,
                limits: [self.loop_limit, 0, 0, 0],
            }),
        );
        let order_words = v.order;
        let order = uniform(gpu, "compute raster order", bytemuck::bytes_of(&v.order));
        let snap = self.snap(gpu, pipelines, &params, v.copies.is_some());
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
        Ok(Some(Draw {
            group,
            snap,
            layout,
            view: taken.view.clone(),
            image: taken.texture.clone(),
            rows_of_image: tile.height,
            pipelines: pipeline[usize::from(order_words.grid[2] == 4)].clone(),
            rows,
            lines_out,
            strips,
            copies,
        }))
    }

    /// The lines of the walk (rows where `rows`, else columns) whose cells, moved by `shift`
    /// (1/256 pixel), can take a sample of the image: from each line's corners at the lowest
    /// and highest heights, the cells' box must reach within 1/4 pixel of the image, where the
    /// samples lie anywhere in their pixels (`super::sample_offset`; 1/4 pixel is more than
    /// the f32 positions, the snapping and the period's rounding can move a corner, see
    /// [`StripsCopies`]). A line's extremes move linearly along the walk, so those lines are
    /// one range.
    fn reaching(
        &self,
        tile: &Tile,
        matrix: [[f32; 4]; 3],
        (rows, order): (bool, &OrderWords),
        shift: [i32; 2],
    ) -> std::ops::Range<u32> {
        let (hw, hh) = (tile.width as f64 / 2.0, tile.height as f64 / 2.0);
        // Pixel column and row (down) of grid vertex (i, j) at height z: c + ci·i + cj·j + cz·z.
        let affine = |row: [f32; 4], scale: f64, flip: f64, moved: i32| {
            let [rx, ry, rz, r0] = row.map(f64::from);
            let c = scale
                + flip * scale * (rx * self.origin[0] + ry * self.origin[1] + r0)
                + f64::from(moved) / 256.0;
            let k = flip * scale;
            (
                c,
                k * rx * self.spacing[0],
                k * ry * self.spacing[1],
                k * rz,
            )
        };
        let [zlo, zhi] = self.height_range;
        let [cx, cy] = [order.grid[0], order.grid[1]].map(f64::from);
        let n_out = order.grid[if rows { 1 } else { 0 }];
        // The range of one axis over line o's corners.
        let span = |(c, ci, cj, cz): (f64, f64, f64, f64), o: u32| {
            let (along, across) = if rows { (ci * cx, cj) } else { (cj * cy, ci) };
            let o = f64::from(o);
            let lo = c
                + along.min(0.0)
                + (across * o).min(across * (o + 1.0))
                + (cz * zlo).min(cz * zhi);
            let hi = c
                + along.max(0.0)
                + (across * o).max(across * (o + 1.0))
                + (cz * zlo).max(cz * zhi);
            (lo, hi)
        };
        let x = affine(matrix[0], hw, 1.0, shift[0]);
        let y = affine(matrix[1], hh, -1.0, shift[1]);
        let meets = |(lo, hi): (f64, f64), size: u32| hi > -0.25 && lo < f64::from(size) + 0.25;
        let reaches = |o: u32| meets(span(x, o), tile.width) && meets(span(y, o), tile.height);
        let Some(first) = (0..n_out).find(|&o| reaches(o)) else {
            return 0..0;
        };
        let last = (first..n_out).rev().find(|&o| reaches(o)).unwrap_or(first);
        let flip = order.grid[3] & if rows { 2 } else { 1 } != 0;
        if flip {
            n_out - 1 - last..n_out - first
        } else {
            first..last + 1
        }
    }

    /// Records a direction into `enc`: the image and counts cleared, the corners snapped,
    /// then its lines of cells, `per` a dispatch.
    fn record(&self, d: &Draw, pipelines: &Pipelines, per: u32, enc: &mut wgpu::CommandEncoder) {
        enc.clear_texture(&d.image, &Default::default());
        enc.clear_buffer(&self.counts, 0, None);
        d.snap.record(pipelines, enc);
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&d.pipelines[usize::from(d.layout == CountLayout::Wide)]);
        pass.set_bind_group(0, &d.group, &[]);
        for (shift, counted, reach) in &d.copies {
            for w0 in reach.clone().step_by(per as usize) {
                let chunk = Chunk {
                    lines: [
                        w0,
                        (w0 + per).min(reach.end),
                        !d.rows as u32,
                        *counted as u32,
                    ],
                    shift: [shift[0], shift[1], 0, 0],
                };
                pass.set_immediates(0, bytemuck::bytes_of(&chunk));
                pass.dispatch_workgroups(d.strips.div_ceil(WORKGROUP), 1, 1);
            }
        }
    }
}

/// A direction to draw in strips: its tile (the whole image), the tile's matrix, the
/// direction's front-to-back order, and a periodic surface's copies.
#[derive(Debug, Clone)]
pub struct StripsView {
    pub tile: Tile,
    pub matrix: [[f32; 4]; 3],
    /// The snapping's subpixel bits ([`super::subpixel_bits`]).
    pub bits: u32,
    pub order: OrderWords,
    pub copies: Option<StripsCopies>,
}

/// A periodic surface's copies, drawn in strips one after another: one period along x and
/// one along y on the pixel grid (in 1/256 pixel, rounded), and the copies in whole periods
/// (a, b), front to back, the surface (0, 0) among them (its pixels alone count). A copy's
/// corners are the surface's snapped corners moved by a·period[0] + b·period[1], and the
/// surface's last column and row are its first moved by one period (`snap_wrapped`), so all
/// are points of one lattice and the copies meet without gaps. Each corner then lies within
/// (1 + |a| + |b|)/512 pixel of its exact place along x and along y (the snapping, and each
/// period's rounding).
#[derive(Debug, Clone, PartialEq)]
pub struct StripsCopies {
    pub period: [[i32; 2]; 2],
    pub order: Vec<[i32; 2]>,
}

impl StripsCopies {
    fn shift(&self, [a, b]: [i32; 2]) -> [i32; 2] {
        let [px, py] = self.period;
        [a * px[0] + b * py[0], a * px[1] + b * py[1]]
    }
}

/// A dispatch's immediates (`shaders/compute_strips.wgsl`, `Chunk`): lines [w0, w1), whether
/// they are columns, whether the copy counts; the copy's shift.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Chunk {
    lines: [u32; 4],
    shift: [i32; 4],
}

/// A direction ready to record in strips ([`ComputeRaster::prepare`]).
struct Draw {
    group: wgpu::BindGroup,
    snap: super::Snap,
    /// How its counts hold the facets' pixels, and its kernel in each layout (packed, wide).
    layout: CountLayout,
    pipelines: [wgpu::ComputePipeline; 2],
    /// The image (as the sum of its bits reads it, and as it is cleared), and the rows of it
    /// that the direction draws.
    view: wgpu::TextureView,
    image: wgpu::Texture,
    rows_of_image: u32,
    /// Whether the walk's lines of cells are rows (else columns), and how many there are.
    rows: bool,
    lines_out: u32,
    /// Strips (invocations) across the image.
    strips: u32,
    /// The copies drawn, in order: each one's shift (1/256 pixel), whether it counts, and the
    /// lines of its walk that can reach the image.
    copies: Vec<([i32; 2], bool, std::ops::Range<u32>)>,
}

/// A direction counted in strips: per facet its pixels, the pixels its periodic copies took,
/// and the image's taken pixels as the sum of its bits counts them (`shaders/sum_taken.wgsl`).
/// Every taken pixel was taken by exactly one facet or copy, so `covered` must equal the sum
/// of the rest: the check made of every direction drawn in strips
/// (`crate::raster::rasterizer::check`).
#[derive(Debug, Clone, PartialEq)]
pub struct StripsCounts {
    pub counts: Vec<u32>,
    pub copies: u64,
    pub covered: u64,
}

/// What one try at a direction gave, by its flags (`counts[0]`).
enum Try {
    Drawn,
    /// A cell too large for the shader: the direction is drawn otherwise.
    TooLarge,
    /// An invocation ran short of loop iterations (llvmpipe's limit, see the shader).
    Short,
    /// A facet's packed 16-bit count would have passed 65535 ([`CountLayout::Packed`]).
    Overflow,
}

impl Try {
    fn of(flags: u32) -> Try {
        match flags {
            0 => Try::Drawn,
            f if f & 0xffff != 0 => Try::TooLarge,
            f if f & 0x10000 != 0 => Try::Short,
            _ => Try::Overflow,
        }
    }
}

/// Per facet its pixels from the facets' words ([`CountLayout`]): a word each, or two facets
/// a word (the even one in the low half: facet 4c + s of a four-facet cell c is in word
/// 2c + s/2, facet 2c + s of a two-facet one in c).
fn unpack(words: &[u32], facets: usize, layout: CountLayout) -> Vec<u32> {
    use rayon::prelude::*;
    match layout {
        CountLayout::Wide => words[..facets].to_vec(),
        CountLayout::Packed => (0..facets)
            .into_par_iter()
            .with_min_len(1 << 14)
            .map(|f| (words[f / 2] >> (16 * (f % 2))) & 0xffff)
            .collect(),
    }
}

/// The bind group that sums the bits of `image` into `totals` (a direction's flags and taken
/// pixels a slot, `shaders/sum_taken.wgsl`).
fn sum_group(
    gpu: &Gpu,
    pipelines: &Pipelines,
    image: &wgpu::TextureView,
    totals: &wgpu::Buffer,
    counts: &wgpu::Buffer,
) -> wgpu::BindGroup {
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sum taken"),
        layout: &pipelines.sum_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(image),
            },
            entry(1, totals),
            entry(2, counts),
        ],
    })
}

/// Records the sum of a drawn direction's image into slot `slot` of the totals: an invocation
/// a row of the image.
fn record_sum(
    enc: &mut wgpu::CommandEncoder,
    sum: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    (slot, d): (u32, &Draw),
) {
    let mut pass = enc.begin_compute_pass(&Default::default());
    pass.set_pipeline(sum);
    pass.set_bind_group(0, group, &[]);
    let size = [slot, d.strips, d.rows_of_image, 0];
    pass.set_immediates(0, bytemuck::bytes_of(&size));
    pass.dispatch_workgroups(d.rows_of_image.div_ceil(64), 1, 1);
}

/// The image: a bit a pixel, a texel (`r32uint`) per strip and row. A storage texture, not a
/// storage buffer: on llvmpipe a texel load is one gather where a storage-buffer load is a
/// loop over the SIMD lanes, and the rows' loads and stores were a fifth of the kernel's time
/// (`docs/design.md`, "Textures, and fewer steps in the strips").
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
