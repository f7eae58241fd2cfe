//! The GPU work: a surface resident on the GPU ([`resident`]), measured from any direction by
//! one of three counting strategies behind one interface ([`Strategy`]), chosen in one place
//! ([`Rasterizer`]'s `strategies`), each falling back to the next where it cannot count a
//! direction:
//!
//! - [`computed`]: the compute shader draws and counts a grid heightfield's facets (whole, or
//!   with points missing) in its front-to-back order ([`CountMode::Compute`]);
//! - [`drawn`]: the fixed-function pipeline draws a grid heightfield front to back and counts
//!   each pixel as it is drawn ([`CountMode::Drawn`]);
//! - [`id_image`]: any mesh drawn into an ID image, tile by tile, then a counting pass over
//!   it ([`CountMode::Runs`], [`CountMode::Pixels`]).
//!
//! [`fixed`] holds what the last two share (vertex buffer, targets, binned index lists, the
//! render pass); [`counts`] what a direction's count gives; [`options`] the knobs tests and
//! benches fix. A sweep asks for several directions' totals at once
//! ([`Rasterizer::count_totals`]): those drawn in strips go in one submission and only their
//! sums come back. Why each strategy is used where it is: `docs/design.md`, "The raster
//! method"; `cargo bench --bench raster` measures them against each other.

pub mod check;
pub mod computed;
pub mod counts;
pub mod drawn;
pub mod fixed;
pub mod id_image;
pub mod options;
pub mod resident;

use std::time::Instant;

use facetvis_oracle::Boundary;

use crate::error::{Error, Result};
use crate::raster::compute::StripsView;
use crate::raster::corners::Corners;
use crate::raster::device::Gpu;
use crate::raster::gaps::Walk;
use crate::raster::order::GridOrder;
use crate::raster::view::View;
use crate::surface::Surface;

pub use counts::{CountMode, RasterCounts, RasterTotal};
pub use fixed::{entry_vertices, TILE};
pub use options::RasterOptions;

use computed::Computed;
use drawn::Drawn;
use fixed::Fixed;
use id_image::IdImage;
use resident::Resident;

/// One direction to count.
pub struct Job<'v> {
    pub view: &'v View,
    pub omega: [f64; 3],
    pub resolution: u32,
    /// Whether the ID image is to be handed back too.
    pub want_ids: bool,
}

/// A strategy's count of one direction.
pub struct Counted {
    /// Pixels per facet, uncounted facets cleared.
    pub counts: Vec<u32>,
    /// The ID image, where it was asked for.
    pub ids: Option<Vec<u32>>,
    pub tiles: usize,
    /// Rendering (binning included), counting, reading back.
    pub seconds: [f64; 3],
    /// Whether the counts passed an invariant made apart from them (see
    /// [`RasterCounts::checked`]).
    pub checked: bool,
}

/// What a strategy made of a direction.
pub enum Outcome {
    Counted(Counted),
    /// It found, while drawing, that it cannot count the direction: the next strategy does.
    Declined,
    /// Its counts failed their check ([`check`]), for the reason given: the next strategy
    /// counts the direction, and where none passes, it is refused.
    Failed(String),
}

/// A way to count a direction's pixels per facet.
pub trait Strategy {
    /// What the counts it gives report.
    fn mode(&self) -> CountMode;
    /// Whether it can count `job`, decided on the CPU before anything is drawn.
    fn takes(&self, mesh: &Resident, job: &Job) -> bool;
    /// The counts of `job`, checked where the strategy can ([`Counted::checked`]).
    fn count(&mut self, mesh: &Resident, fixed: &mut Fixed, job: &Job) -> Result<Outcome>;
}

/// A surface resident on the GPU, ready to be measured from any direction.
pub struct Rasterizer<'g> {
    mesh: Resident<'g>,
    fixed: Fixed,
    computed: Computed,
    drawn: Drawn,
    id_image: IdImage,
    /// The first strategy tried.
    first: CountMode,
    /// Why the last direction's counts failed their check in a strategy, where they did.
    failed: Option<String>,
    /// Pixels every view's grid is moved by ([`Rasterizer::with_grid_moved`]).
    moved: [f64; 2],
}

impl Rasterizer<'_> {
    /// Why the last direction counted failed its check in a strategy and went to the next;
    /// `None` where the first strategy that counted it passed.
    pub fn failed_check(&self) -> Option<&str> {
        self.failed.as_deref()
    }
}

/// The strategies tried from `first` on, in order: the choice among them, made here only.
fn strategies<'a>(
    first: CountMode,
    computed: &'a mut Computed,
    drawn: &'a mut Drawn,
    id_image: &'a mut IdImage,
) -> Vec<&'a mut dyn Strategy> {
    match first {
        CountMode::Compute => vec![computed, drawn, id_image],
        CountMode::Drawn => vec![drawn, id_image],
        CountMode::Runs | CountMode::Pixels => vec![id_image],
    }
}

impl<'g> Rasterizer<'g> {
    /// Borrows the mesh for the views, refusing first what the adapter or the machine cannot
    /// hold; the programs are the device's. The mesh is uploaded once, when first drawn by the
    /// fixed-function pipeline. It is counted from the ID image unless `options` say otherwise.
    pub fn new(
        gpu: &'g Gpu,
        positions: &'g [[f64; 3]],
        triangles: &'g [[u32; 3]],
        boundary: Boundary,
        options: RasterOptions,
    ) -> Result<Rasterizer<'g>> {
        let n = triangles.len();
        let counts_bytes = (n as u64 + 1) * 4;
        let corners = Corners::of(triangles, positions.len());
        let vbytes = Fixed::vertex_bytes(&corners);
        let corner_bytes = positions.len() as u64 * Corners::BYTES_PER_VERTEX;
        resident::check_sizes(gpu, n, counts_bytes, vbytes, corner_bytes)?;
        let counted = boundary.counted(positions, triangles);
        let (counts, readback) = gpu.readable_storage("counts", counts_bytes);
        let drawn = Drawn::new(gpu, &counts, counts_bytes, options.window_drawn_limit);
        let fixed = Fixed::new(gpu, corners, options.tile_side);
        gpu.check()?;
        let first = options.count_mode.unwrap_or(CountMode::Runs);
        Ok(Rasterizer {
            mesh: Resident {
                gpu,
                pipelines: gpu.pipelines(),
                positions,
                triangles,
                all_counted: counted.iter().all(|&k| k),
                counted,
                boundary,
                centre: facetvis_oracle::bounds_centre(positions),
                counts,
                readback,
                count_span: resident::count_span(gpu, options.count_span),
                walk: None,
                copies_period: None,
                wraps: false,
                pixel_fit: options.pixel_fit,
                check: options.check,
                fault: options.fault,
            },
            fixed,
            computed: Computed::new(&options),
            drawn,
            id_image: IdImage {
                per_pixel: first == CountMode::Pixels,
            },
            first,
            failed: None,
            moved: [0.0, 0.0],
        })
    }

    /// As [`Rasterizer::new`] for a surface's mesh as any mesh is counted: from the ID image,
    /// whatever the surface's layout (to check the grid strategies against, and to measure them).
    pub fn of_mesh(gpu: &'g Gpu, s: &'g Surface, boundary: Boundary) -> Result<Rasterizer<'g>> {
        Rasterizer::new(
            gpu,
            &s.positions,
            &s.triangles,
            boundary,
            RasterOptions::default(),
        )
    }

    /// As [`Rasterizer::new`] for a surface, with the default options.
    pub fn of_surface(gpu: &'g Gpu, s: &'g Surface, boundary: Boundary) -> Result<Rasterizer<'g>> {
        Rasterizer::with_options(gpu, s, boundary, RasterOptions::default())
    }

    /// As [`Rasterizer::new`] for a surface, with its front-to-back order when it is a grid
    /// heightfield, whole or with points missing (`crate::raster::gaps`). Unless `options`
    /// say otherwise, a finite patch of one, or a window of it, is then counted by the
    /// compute shader where its cells fit it, else as drawn, both faster than the ID image
    /// on lavapipe. A whole periodic one whose period covers its grid is
    /// counted as drawn, its copies front to back too (by the compute shader where the grid
    /// wraps exactly); a periodic one with points missing from the ID image
    /// (`docs/design.md`, "The raster method"; `cargo bench --bench raster`).
    pub fn with_options(
        gpu: &'g Gpu,
        s: &'g Surface,
        boundary: Boundary,
        options: RasterOptions,
    ) -> Result<Rasterizer<'g>> {
        let mut r = Rasterizer::new(gpu, &s.positions, &s.triangles, boundary, options)?;
        let order = GridOrder::of(s);
        // A grid with points missing is walked whole, its left-out facets culled or skipped
        // (`crate::raster::gaps`); not with periodic copies, which the strategies draw front
        // to back only for a whole grid.
        let copies = matches!(boundary, Boundary::Periodic { .. });
        r.mesh.walk = match (order, copies) {
            (Some(o), _) => Some(Walk::whole(o)),
            (None, false) => Walk::with_gaps(s),
            _ => None,
        };
        let mut chosen = CountMode::Runs;
        if r.mesh.walk.is_some() && !copies {
            chosen = CountMode::Compute;
        }
        if let (Some(_), Boundary::Periodic { lx, ly }) = (order, boundary) {
            let (lo, hi) = s.bounds();
            if hi[0] - lo[0] <= lx && hi[1] - lo[1] <= ly {
                r.mesh.copies_period = Some([lx, ly]);
                r.mesh.wraps = resident::wraps(s, [lx, ly]);
                chosen = if r.mesh.wraps {
                    CountMode::Compute
                } else {
                    CountMode::Drawn
                };
            }
        }
        r.first = options.count_mode.unwrap_or(chosen);
        Ok(r)
    }

    /// The view for a direction (CPU only).
    pub fn view(&self, omega: [f64; 3], resolution: u32) -> Result<View> {
        let mut view = self.mesh.view(omega, resolution)?;
        if self.moved != [0.0, 0.0] {
            view.grid = view.grid.moved(self.moved);
        }
        Ok(view)
    }

    /// Runs `f` with every view's pixel grid moved by `by` pixels
    /// ([`crate::raster::view::PixelGrid::moved`]): the second count of an a-posteriori
    /// estimate ([`crate::raster::estimate`]).
    pub fn with_grid_moved<T>(
        &mut self,
        by: [f64; 2],
        f: impl FnOnce(&mut Self) -> Result<T>,
    ) -> Result<T> {
        let before = std::mem::replace(&mut self.moved, by);
        let out = f(self);
        self.moved = before;
        out
    }

    /// How many parts the counts are bound in (one counting pass over the image each).
    pub fn count_parts(&self) -> u64 {
        self.mesh.count_parts()
    }

    /// Lines of cells per dispatch the compute shader's strips have come to (halved whenever
    /// an invocation ran short); `None` before it was first used, or where it cannot be.
    pub fn compute_lines(&self) -> Option<u32> {
        self.computed.lines()
    }

    /// Measures one direction: per-facet pixel counts at resolution R (R² square pixels over the
    /// measured region, tiled past the texture limit).
    pub fn count(&mut self, omega: [f64; 3], resolution: u32) -> Result<RasterCounts> {
        let view = self.view(omega, resolution)?;
        self.count_view(view, omega, resolution, false, self.first)
            .map(|(c, _)| c)
    }

    /// As [`Rasterizer::count`], and also reads back the whole ID image (rendered as one tile, so
    /// up to the adapter's texture limit): for G2 and for checking the counts against a CPU recount.
    pub fn count_with_ids(
        &mut self,
        omega: [f64; 3],
        resolution: u32,
    ) -> Result<(RasterCounts, Vec<u32>)> {
        let view = self.view(omega, resolution)?;
        let (c, ids) = self.count_view(view, omega, resolution, true, self.first)?;
        let mut ids = ids.expect("the ID image strategy hands it back");
        for id in ids.iter_mut().filter(|id| **id != 0) {
            if !self.mesh.counted[*id as usize - 1] {
                *id = 0;
            }
        }
        Ok((c, ids))
    }

    /// Several directions at resolution R, per direction its visible pixels (not its
    /// per-facet counts): what a sweep needs. The directions drawn in strips by the compute
    /// shader, with every facet counted, go to the GPU in one submission, their counts
    /// summed there ([`crate::raster::compute::ComputeRaster::totals_in_strips`]); the others,
    /// and any the strips could not draw, one by one as [`Rasterizer::count`] draws them. The
    /// totals are `count`'s, direction by direction; each direction's seconds are an equal
    /// share of the whole call's.
    pub fn count_totals(
        &mut self,
        omegas: &[[f64; 3]],
        resolution: u32,
    ) -> Result<Vec<RasterTotal>> {
        let t0 = Instant::now();
        let mut totals = Vec::with_capacity(omegas.len());
        let mut batch = vec![];
        for &omega in omegas {
            // Only what G1 needs is kept of each view: a view holds a flag a facet.
            let view = self.view(omega, resolution)?;
            let strips = match self.first {
                CountMode::Compute => self.computed.strips_of(&self.mesh, &view, omega)?,
                _ => None,
            };
            if let Some(strips) = strips {
                batch.push((totals.len(), strips));
                // Its total is the image's covered pixels, its flags read (see `checked`).
                let mut t = RasterTotal::of(&view, 0, CountMode::Compute, 0.0);
                t.checked = self.mesh.check;
                totals.push(t);
            } else {
                let (c, _) = self.count_view(view, omega, resolution, false, self.first)?;
                totals.push(c.total(0.0));
            }
        }
        if !batch.is_empty() {
            let (at, views): (Vec<usize>, Vec<StripsView>) = batch.into_iter().unzip();
            let (gpu, pipelines) = (self.mesh.gpu, self.mesh.pipelines);
            // Strips were chosen for these, so the compute rasterizer exists.
            let pixels = match self.computed.raster(&self.mesh)? {
                Some(raster) => raster.totals_in_strips(gpu, pipelines, &views)?,
                None => vec![None; views.len()],
            };
            for (i, p) in at.into_iter().zip(pixels) {
                match p {
                    Some(p) => totals[i].pixels = p,
                    None => {
                        // What the strips could not draw goes to the next strategy.
                        let view = self.view(omegas[i], resolution)?;
                        let next = CountMode::Drawn;
                        let (c, _) = self.count_view(view, omegas[i], resolution, false, next)?;
                        totals[i] = c.total(0.0);
                    }
                }
            }
        }
        let share = t0.elapsed().as_secs_f64() / omegas.len().max(1) as f64;
        for t in &mut totals {
            t.seconds = share;
        }
        Ok(totals)
    }

    /// One direction from its view: the first strategy from `first` on that takes it and
    /// counts it.
    fn count_view(
        &mut self,
        view: View,
        omega: [f64; 3],
        resolution: u32,
        want_ids: bool,
        first: CountMode,
    ) -> Result<(RasterCounts, Option<Vec<u32>>)> {
        let job = Job {
            view: &view,
            omega,
            resolution,
            want_ids,
        };
        self.failed = None;
        let (mesh, fixed) = (&self.mesh, &mut self.fixed);
        let chain = strategies(
            first,
            &mut self.computed,
            &mut self.drawn,
            &mut self.id_image,
        );
        let mut failures = vec![];
        for s in chain {
            if !s.takes(mesh, &job) {
                continue;
            }
            let c = match s.count(mesh, fixed, &job)? {
                Outcome::Counted(c) => c,
                Outcome::Declined => continue,
                Outcome::Failed(why) => {
                    failures.push(why);
                    continue;
                }
            };
            self.failed = failures.first().cloned();
            let counts = RasterCounts {
                counts: c.counts,
                view,
                tiles: c.tiles,
                mode: s.mode(),
                render_seconds: c.seconds[0],
                count_seconds: c.seconds[1],
                readback_seconds: c.seconds[2],
                checked: c.checked,
            };
            return Ok((counts, c.ids));
        }
        // The ID image takes every direction and declines none: it failed its check too.
        Err(refused(self.mesh.gpu, omega, resolution, &failures))
    }
}

/// The error of a direction that no strategy counted to its check: the direction, and each
/// strategy's discrepancy.
fn refused(gpu: &Gpu, omega: [f64; 3], resolution: u32, failures: &[String]) -> Error {
    let theta = omega[2].clamp(-1.0, 1.0).acos().to_degrees();
    let phi = omega[1].atan2(omega[0]).to_degrees().rem_euclid(360.0);
    Error::device(
        &gpu.adapter_name,
        format!(
            "θ={theta:.6} φ={phi:.6} at {resolution}²: no strategy's counts passed their \
             check, so no G1 is given ({})",
            failures.join("; ")
        ),
    )
}
