//! What a direction's count gives: per-facet pixels ([`RasterCounts`]) or only their sum
//! ([`RasterTotal`], what a sweep keeps), with the counting strategy that produced them
//! ([`CountMode`]).

use crate::raster::device::Gpu;
use crate::raster::view::View;

/// How the pixels are counted: one strategy each, chosen in one place
/// ([`crate::raster::Rasterizer`]'s `strategies`), each falling back to the next where it
/// cannot count a direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountMode {
    /// A counting pass over the ID image: runs of equal ids along a row, one atomic per run
    /// (the default for other meshes and boundaries: fewer atomics than one per pixel).
    Runs,
    /// As they are drawn, front to back, with no ID image and no pass over it: each pixel
    /// counts once, for the first facet drawn over it, by one atomic in the fragment shader
    /// (grid heightfields, see [`crate::raster::order`]). Where it cannot be used (a mesh with
    /// no known front-to-back order, periodic copies whose period does not cover the grid,
    /// counts in several parts, the ID image asked for, a device that cannot test depth
    /// first), the count is by `Runs`.
    Drawn,
    /// One atomic per pixel of the ID image (kept to measure the choice against).
    Pixels,
    /// Rasterized and counted in a compute shader, by rank in the front-to-back order (grid
    /// heightfields, see [`crate::raster::compute`]; the default for a finite patch of one).
    /// Used where the cells fit its edge functions ([`crate::raster::compute::subpixel_bits`]),
    /// the image fits one storage binding and the surface's vertices lie on its grid's axes;
    /// elsewhere, and where a facet turns out too large for the shader, the direction is
    /// counted as drawn (or, where that cannot be used either, by `Runs`).
    Compute,
}

impl CountMode {
    /// Its name in messages.
    pub fn label(self) -> &'static str {
        match self {
            CountMode::Runs => "the ID image's runs",
            CountMode::Drawn => "counting as drawn",
            CountMode::Pixels => "the ID image's pixels",
            CountMode::Compute => "the compute shader",
        }
    }
}

/// Per-facet pixel counts for one direction, with what produced them.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterCounts {
    /// Pixels won by each facet (0 for uncounted facets).
    pub counts: Vec<u32>,
    pub view: View,
    pub tiles: usize,
    /// How the pixels were counted (`Compute` falls back to `Drawn`, and `Drawn` to `Runs`,
    /// where it cannot be used).
    pub mode: CountMode,
    /// Binning and rendering (CPU binning included).
    pub render_seconds: f64,
    pub count_seconds: f64,
    pub readback_seconds: f64,
    /// Whether the counts passed an invariant made apart from them: in strips, their sum (with
    /// the periodic copies' pixels) equals the covered pixels of the image, counted from its
    /// bits (`docs/design.md`, "Coarse cells: the counts that wrapped"). Every front-facing
    /// pixel is taken by exactly one facet or copy, so a count that wrapped, carried, was lost
    /// or was added twice shows. `false` where the strategy has no such check yet (counting as
    /// drawn, from the ID image, and by rank).
    pub checked: bool,
}

impl RasterCounts {
    /// Σ visible area of the counted facets: pixels × the exact pixel area.
    pub fn visible_area(&self) -> f64 {
        self.total(0.0).visible_area()
    }

    /// What G1 needs of these counts: their sum, with the view's pixel and projected areas;
    /// `seconds` is what the direction took.
    pub fn total(&self, seconds: f64) -> RasterTotal {
        // Summed as integers (exact, vectorised, in parallel and in any order): the same value
        // as summing the counts as f64, whose partial sums are integers below 2^53.
        use rayon::prelude::*;
        let pixels: u64 = self
            .counts
            .par_iter()
            .with_min_len(1 << 16)
            .map(|&c| u64::from(c))
            .sum();
        let mut t = RasterTotal::of(&self.view, pixels, self.mode, seconds);
        t.checked = self.checked;
        t
    }

    /// The G1 measurement these counts give (the denominator is the view's analytic one).
    pub fn measurement(
        &self,
        gpu: &Gpu,
        dir: crate::direction::Direction,
        mode: crate::boundary::BoundaryMode,
        resolution: u32,
        seconds: f64,
    ) -> crate::measurement::Measurement {
        self.total(seconds).measurement(gpu, dir, mode, resolution)
    }
}

/// One direction's visible pixels, with what G1 needs of its view: what a sweep keeps of a
/// direction ([`crate::raster::Rasterizer::count_totals`]), with no per-facet counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterTotal {
    /// Pixels won by the counted facets.
    pub pixels: u64,
    /// The exact area of a pixel, and Σ projected area of the counted front-facing facets
    /// (analytic, f64).
    pub pixel_area: f64,
    pub projected_area: f64,
    /// How many facets are counted and front-facing.
    pub counted_front: usize,
    pub mode: CountMode,
    /// The direction's seconds (in a batch, its share of the batch's).
    pub seconds: f64,
    /// As [`RasterCounts::checked`]; in a sweep's batch drawn in strips the total is the
    /// image's covered pixels itself, summed from its bits, so no per-facet count enters it,
    /// and its flags (a cell too large, a run short) are read.
    pub checked: bool,
}

impl RasterTotal {
    pub(crate) fn of(view: &View, pixels: u64, mode: CountMode, seconds: f64) -> RasterTotal {
        RasterTotal {
            pixels,
            pixel_area: view.grid.pixel_area(),
            projected_area: view.projected_area,
            counted_front: view.counted_front,
            mode,
            seconds,
            checked: false,
        }
    }

    /// Σ visible area of the counted facets: pixels × the exact pixel area.
    pub fn visible_area(&self) -> f64 {
        self.pixels as f64 * self.pixel_area
    }

    /// Σ visible / Σ projected area; `None` where nothing counted faces the viewer.
    pub fn g1(&self) -> Option<f64> {
        (self.projected_area > 0.0).then(|| self.visible_area() / self.projected_area)
    }

    /// The G1 measurement of this direction (the denominator is the view's analytic one).
    pub fn measurement(
        &self,
        gpu: &Gpu,
        dir: crate::direction::Direction,
        mode: crate::boundary::BoundaryMode,
        resolution: u32,
    ) -> crate::measurement::Measurement {
        let visible = self.visible_area();
        let projected = self.projected_area;
        crate::measurement::Measurement {
            method: crate::method::Method::Raster,
            theta_deg: dir.theta_deg,
            phi_deg: dir.phi_deg,
            g1: self.g1(),
            visible_area: visible,
            projected_area: projected,
            seconds: self.seconds,
            error_bound: None,
            g1_bound: None,
            resolution: Some(resolution),
            predicted_error: None,
            estimated_error: None,
            adapter: Some(gpu.adapter_name.clone()),
            checked: Some(self.checked),
            boundary: mode.label(),
            counted_facets: self.counted_front,
        }
    }
}
