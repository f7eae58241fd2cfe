//! Counting by the compute shader ([`CountMode::Compute`]): a grid heightfield's facets
//! rasterized and counted in its front-to-back order, in strips or by rank
//! ([`crate::raster::compute`]). Decided per direction: only square-pixel, untilted views whose
//! cells fit the kernels' edge functions at some snapping ([`compute::subpixel_bits`]), and
//! whose image fits the kernel's binding.

use std::time::Instant;

use crate::error::Result;
use crate::raster::compute::{self, ComputeRaster, Kernel, StripsCopies, StripsView};
use crate::raster::order::copies_in_order;
use crate::raster::view::{Tile, View};

use super::check::{check, Coverage};
use super::counts::CountMode;
use super::fixed::Fixed;
use super::options::RasterOptions;
use super::resident::Resident;
use super::{Counted, Job, Outcome, Strategy};

/// The compute-shader rasterizer of the surface, made on its first use, and its knobs.
pub struct Computed {
    /// `Some(None)`: the surface cannot be drawn by it (see [`ComputeRaster::new`]).
    raster: Option<Option<ComputeRaster>>,
    /// The kernel where set, else chosen per direction.
    kernel: Option<Kernel>,
    /// Lines of cells per dispatch the strips start at, where set.
    lines: Option<u32>,
    /// The loop limit forced on the strips, where set (see [`RasterOptions::loop_limit`]).
    loop_limit: Option<u32>,
    /// Two facets' counts a word, where a word a facet would fit (tests only).
    packed: bool,
}

impl Strategy for Computed {
    fn mode(&self) -> CountMode {
        CountMode::Compute
    }

    fn takes(&self, mesh: &Resident, job: &Job) -> bool {
        !job.want_ids && self.tile(mesh, job.view).is_some()
    }

    fn count(&mut self, mesh: &Resident, _: &mut Fixed, job: &Job) -> Result<Outcome> {
        let Some((tile, bits)) = self.tile(mesh, job.view) else {
            return Ok(Outcome::Declined);
        };
        let t0 = Instant::now();
        let counts = match self.counts(mesh, job.view, (&tile, bits), job.omega)? {
            Some(Ok(counts)) => counts,
            Some(Err(why)) => return Ok(Outcome::Failed(why)),
            None => return Ok(Outcome::Declined),
        };
        Ok(Outcome::Counted(Counted {
            counts,
            ids: None,
            tiles: 1,
            // Counting and reading back are within the render's seconds here.
            seconds: [t0.elapsed().as_secs_f64(), 0.0, 0.0],
            checked: mesh.check,
        }))
    }
}

impl Computed {
    pub fn new(options: &RasterOptions) -> Computed {
        Computed {
            raster: None,
            kernel: options.kernel,
            lines: options.compute_lines,
            loop_limit: options.loop_limit,
            packed: options.packed_counts,
        }
    }

    /// Lines of cells per dispatch the strips have come to (halved whenever an invocation ran
    /// short); `None` before the compute rasterizer is made, or where it cannot be.
    pub fn lines(&self) -> Option<u32> {
        match &self.raster {
            Some(Some(r)) => Some(r.lines_per_dispatch),
            _ => None,
        }
    }

    /// The tile a direction is drawn in by the compute shader and the subpixel bits its
    /// corners are snapped to ([`compute::subpixel_bits`]), where it is; `None` where it is
    /// not.
    fn tile(&self, mesh: &Resident, view: &View) -> Option<(Tile, u32)> {
        // The image is a buffer here, not a texture: one tile as large as one binding holds.
        let tile = Tile {
            x0: 0,
            y0: 0,
            width: view.grid.width,
            height: view.grid.height,
        };
        // The shader's lines assume square pixels and screen right horizontal (r has no z): a
        // view fitted to long thin facets is drawn otherwise.
        (view.grid.is_square()
            && view.r[2] == 0.0
            && (view.shifts.len() == 1 || mesh.wraps)
            && mesh.walk.is_some()
            && [Kernel::Strips, Kernel::Ranks]
                .into_iter()
                .any(|k| ComputeRaster::fits(mesh.gpu, &tile, k))
            && view.counted_front > 0)
            .then(|| compute::subpixel_bits(view).map(|bits| (tile, bits)))
            .flatten()
    }

    /// One direction's counts per facet, checked against the image's own count of its covered
    /// pixels ([`check`]): in strips from the image's bits, by rank key by key beside the
    /// runs; `Err` says why they failed. `None` when the surface or one of its facets turned
    /// out unfit for the shader (see [`ComputeRaster`]).
    fn counts(
        &mut self,
        mesh: &Resident,
        view: &View,
        (tile, bits): (&Tile, u32),
        omega: [f64; 3],
    ) -> Result<Option<std::result::Result<Vec<u32>, String>>> {
        let walk = mesh.walk.as_ref().expect("computed with a walk");
        let grid = walk.order;
        let order = grid.along(omega);
        let (matrix, words) = (view.matrix(tile), grid.words(&order));
        let Some(kernel) = self.kernel_for(mesh, tile, matrix, bits)? else {
            return Ok(None);
        };
        // Periodic copies are drawn in strips only.
        let copies = strips_copies(mesh, view, omega);
        if view.shifts.len() > 1 && (copies.is_none() || kernel != Kernel::Strips) {
            return Ok(None);
        }
        let Some(Some(raster)) = self.raster.as_mut() else {
            return Ok(None);
        };
        let (gpu, pipelines) = (mesh.gpu, mesh.pipelines);
        let n = mesh.triangles.len();
        let mode = CountMode::Compute;
        let mut counts = match kernel {
            Kernel::Strips => {
                let v = StripsView {
                    tile: *tile,
                    matrix,
                    bits,
                    order: words,
                    copies,
                };
                let Some(mut c) = raster.run_strips(gpu, pipelines, &v, mesh.check)? else {
                    return Ok(None);
                };
                // One tile, under 2^32 pixels.
                let coverage = Coverage::of(c.covered, c.copies, false);
                if let Err(why) = check(mesh, mode, &mut c.counts, coverage) {
                    return Ok(Some(Err(why)));
                }
                walk.to_surface(c.counts, n)
            }
            Kernel::Ranks => {
                mesh.clear_counts();
                let parts = (&mesh.counts, n as u64 + 1, mesh.count_span);
                if !raster.run_ranks(gpu, pipelines, (tile, matrix, bits), &words, parts)? {
                    return Ok(None);
                }
                let mut by_rank = mesh.read_all_counts()?;
                let (too_large, covered) = compute::ranks_flags(by_rank[0]);
                if too_large {
                    return Ok(None);
                }
                let coverage = Coverage::of(covered, 0, false);
                if let Err(why) = check(mesh, mode, &mut by_rank[1..], coverage) {
                    return Ok(Some(Err(why)));
                }
                use rayon::prelude::*;
                (0..n)
                    .into_par_iter()
                    .with_min_len(4096)
                    .map(|f| by_rank[order.rank(f) + 1])
                    .collect()
            }
        };
        mesh.clear_uncounted(&mut counts);
        Ok(Some(Ok(counts)))
    }

    /// The compute-shader rasterizer of this surface, made on its first use; `None` where the
    /// surface cannot be drawn by it (see [`ComputeRaster::new`]).
    pub fn raster(&mut self, mesh: &Resident) -> Result<Option<&mut ComputeRaster>> {
        if self.raster.is_none() {
            let walk = mesh.walk.as_ref().expect("computed with a walk");
            let positions = walk.positions(mesh.positions);
            let mut raster = ComputeRaster::new(mesh.gpu, positions, mesh.centre, &walk.order)?;
            if let (Some(r), Some(lines)) = (raster.as_mut(), self.lines) {
                r.lines_per_dispatch = lines.max(1);
            }
            if let (Some(r), Some(limit)) = (raster.as_mut(), self.loop_limit) {
                r.loop_limit = limit.max(1);
            }
            if let (Some(r), true) = (raster.as_mut(), self.packed) {
                r.pack_counts();
            }
            self.raster = Some(raster);
        }
        Ok(self.raster.as_mut().and_then(Option::as_mut))
    }

    /// The kernel for a direction drawn in `tile` by `matrix`: the one set where it can draw
    /// the tile, else the one chosen for it ([`ComputeRaster::kernel`]); `None` where the
    /// surface or the tile cannot be drawn by either.
    fn kernel_for(
        &mut self,
        mesh: &Resident,
        tile: &Tile,
        matrix: [[f32; 4]; 3],
        bits: u32,
    ) -> Result<Option<Kernel>> {
        let set = self.kernel;
        // In strips only: a grid with gaps, since by rank the keys are the counts buffer's
        // entries, one a facet of the surface, and the whole grid has more; and a view snapped
        // to under 2^-7 pixel, whose cells (128 to 1024 pixels a side) could be one
        // invocation's loop past llvmpipe's 65535 turns, which by rank nothing detects (the
        // strips check theirs and draw again in smaller parts). At 2^-7 a cell is under 128
        // pixels a side: at most 16384 turns.
        let strips_only = mesh.walk.as_ref().is_some_and(|w| w.gaps.is_some()) || bits < 7;
        let allowed =
            |k| ComputeRaster::fits(mesh.gpu, tile, k) && !(strips_only && k == Kernel::Ranks);
        let Some(raster) = self.raster(mesh)? else {
            return Ok(None);
        };
        Ok(match set {
            Some(k) => allowed(k).then_some(k),
            None if strips_only => allowed(Kernel::Strips).then_some(Kernel::Strips),
            None => raster.kernel(mesh.gpu, tile, matrix),
        })
    }

    /// Where a direction is drawn in strips with every facet counted, so that its counts can
    /// be summed on the GPU (a sweep's batch): its tile and matrix, and its order.
    pub fn strips_of(
        &mut self,
        mesh: &Resident,
        view: &View,
        omega: [f64; 3],
    ) -> Result<Option<StripsView>> {
        // The image's bits are the surface's pixels only without copies.
        if !mesh.all_counted || mesh.pipelines.sum_taken.is_none() || view.shifts.len() > 1 {
            return Ok(None);
        }
        let Some((tile, bits)) = self.tile(mesh, view) else {
            return Ok(None);
        };
        let matrix = view.matrix(&tile);
        if self.kernel_for(mesh, &tile, matrix, bits)? != Some(Kernel::Strips) {
            return Ok(None);
        }
        let grid = mesh.walk.as_ref().expect("computed with a walk").order;
        let order = grid.words(&grid.along(omega));
        Ok(Some(StripsView {
            tile,
            matrix,
            bits,
            order,
            copies: None,
        }))
    }
}

/// A periodic surface's copies in a view, as the strips draw them ([`StripsCopies`]): its
/// period on the pixel grid, and the copies front to back ([`copies_in_order`]); `None`
/// where the view has no copies or the grid does not wrap exactly.
fn strips_copies(mesh: &Resident, view: &View, omega: [f64; 3]) -> Option<StripsCopies> {
    let period = mesh
        .copies_period
        .filter(|_| mesh.wraps && view.shifts.len() > 1)?;
    // The compute shader draws only square-pixel views with screen right horizontal.
    debug_assert!(view.grid.is_square());
    let pixel = view.grid.pixel[0];
    let on_grid = |s: [f64; 2]| {
        let [du, dv] = view.shift_offset(s);
        [
            (256.0 * du / pixel).round() as i32,
            (-256.0 * dv / pixel).round() as i32,
        ]
    };
    let order = copies_in_order(&view.shifts, period, omega)
        .into_iter()
        .map(|(_, ab)| ab)
        .collect();
    Some(StripsCopies {
        period: [on_grid([period[0], 0.0]), on_grid([0.0, period[1]])],
        order,
    })
}
