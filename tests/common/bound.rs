//! The raster's proven bound on |ΔG1| against the exact oracle (derived in tests/raster.rs,
//! `assert_converges`): p·Σℓ + 2p²·Σe over
//! the projected area, Σℓ the exact visible boundary's length and Σe its edges, with the pixel
//! p widened by the corners' snapping and by the f32 positions' shift.

use facetvis::raster::compute::mirror::bits_of;
use facetvis::raster::view::View;
use facetvis::raster::CountMode;
use facetvis::surface::Surface;
use facetvis_oracle::Visibility;

/// How far a corner's snapping can move it, in pixels along a diagonal, for a direction
/// counted by `mode`: the compute kernels snap to 2^-bits of a pixel (`subpixel_bits`), the
/// fixed-function pipeline to 1/256 (Vulkan's subpixel precision on lavapipe: 8 bits).
pub fn snapping(mode: CountMode, view: &View) -> f64 {
    let bits = match mode {
        CountMode::Compute => bits_of(view),
        _ => 8,
    };
    2f64.sqrt() / f64::from(2u32 << bits)
}

/// The bound on |ΔG1| for `view` against the exact visibility, the pixel widened by `widen`
/// of itself.
pub fn proven_bound(s: &Surface, view: &View, exact: &Visibility, widen: f64) -> f64 {
    let (lo, hi) = s.bounds();
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max) * 4.0;
    let l: f64 = exact.visible_boundary.iter().sum();
    let e: f64 = exact.visible_edges.iter().map(|&k| k as f64).sum();
    let px = view.grid.pixel_side() * (1.0 + widen) + 4.0 * extent / (1u64 << 24) as f64;
    (px * l + 2.0 * px * px * e) / view.projected_area
}
