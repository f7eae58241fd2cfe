//! The raster method: WGSL shaders rasterize the projected front-facing facets into an ID buffer
//! with wgpu (Vulkan; lavapipe on machines without a GPU), and per-facet pixel counts times the
//! exact pixel area give the visible areas. The denominator of G1, the front-facing projected
//! area, is analytic (f64), so only the numerator carries the raster's error.
//!
//! - [`device`]: acquiring an adapter and a device (kept apart from the work);
//! - [`view`]: the CPU side of a direction: frame, tight pixel grid, periodic copies, tiles;
//! - [`binning`]: which facets each tile draws (CPU, tested on its own);
//! - [`corners`]: how the vertex buffer shares the corners, each facet's own entry first;
//! - [`order`]: a front-to-back draw order of grid heightfields, for counting as drawn;
//! - [`gaps`]: a grid with points missing as the compute shaders walk it, whole, with its
//!   left-out facets culled;
//! - [`compute`]: rasterizing a grid heightfield's small facets in a compute shader, by rank
//!   in that order;
//! - [`estimate`]: a count's error estimated from a second count, its pixel grid moved;
//! - [`refine`]: coarse grids drawn as finer ones, where a cell would span too many pixels;
//! - [`pipelines`]: the GPU programs and layouts, created once per device;
//! - [`rasterizer`]: the mesh on the GPU, the ID pass, the counting pass (or counting as
//!   drawn), the readback;
//! - [`shaders`]: the WGSL sources from `shaders/`.

pub mod binning;
pub mod compute;
pub mod corners;
pub mod device;
pub mod estimate;
pub mod gaps;
pub mod order;
pub mod pipelines;
pub mod rasterizer;
pub mod refine;
pub mod shaders;
pub mod view;

use std::time::Instant;

use crate::boundary::Resolved;
use crate::direction::Direction;
use crate::error::Result;
use crate::measurement::Measurement;
use crate::surface::Surface;

pub use device::Gpu;
pub use rasterizer::{CountMode, RasterCounts, RasterOptions, RasterTotal, Rasterizer};

/// Measures G1 by rasterization at resolution R: the raster's counterpart of
/// [`crate::exact::measure`], on the same resolved boundary.
pub fn measure(
    gpu: &Gpu,
    s: &Surface,
    dir: Direction,
    b: &Resolved,
    resolution: u32,
) -> Result<Measurement> {
    let mut r = Rasterizer::of_surface(gpu, s, b.boundary)?;
    measure_with(&mut r, gpu, dir, b, resolution)
}

/// As [`measure`], with a rasterizer that already holds the surface.
pub fn measure_with(
    r: &mut Rasterizer,
    gpu: &Gpu,
    dir: Direction,
    b: &Resolved,
    resolution: u32,
) -> Result<Measurement> {
    let t0 = Instant::now();
    let c = r.count(dir.omega(), resolution)?;
    let seconds = t0.elapsed().as_secs_f64();
    Ok(c.measurement(gpu, dir, b.mode, resolution, seconds))
}

/// The a-posteriori estimate of the error of a count of `dir` at resolution R that gave `g1`
/// ([`estimate`]): the direction counted again with the pixel grid moved.
pub fn estimate_with(
    r: &mut Rasterizer,
    dir: Direction,
    resolution: u32,
    g1: Option<f64>,
) -> Result<Option<f64>> {
    let Some(g1) = g1 else {
        return Ok(None);
    };
    let moved = r.with_grid_moved(estimate::MOVED_BY, |r| r.count(dir.omega(), resolution))?;
    Ok(moved.total(0.0).g1().map(|m| estimate::of_pair(g1, m)))
}
