//! Realized statistics of a surface: what `info` reports and what Smith comparisons must use.

use serde::Serialize;

use crate::surface::Surface;

/// Slope statistics over the up-facing facets (n_z > 0), weighted by horizontal (xy) area.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlopeStats {
    /// RMS of ∂z/∂x and ∂z/∂y.
    pub rms_slope_x: f64,
    pub rms_slope_y: f64,
    /// Beckmann α realized by the mesh: √(rms_x² + rms_y²) (per-axis RMS slope α/√2).
    pub alpha: f64,
    /// Area-weighted mean slopes (zero for a periodic surface).
    pub mean_slope_x: f64,
    pub mean_slope_y: f64,
    /// Σ horizontal area of the up-facing facets.
    pub horizontal_area: f64,
    /// Facets with n_z ≤ 0 (overhangs, walls), left out of the statistics.
    pub non_upward_facets: usize,
}

pub fn slope_stats(s: &Surface) -> SlopeStats {
    let (mut w, mut sx, mut sy, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut skipped = 0;
    for i in 0..s.facet_count() {
        let a = s.area_vector(i);
        if a[2] <= 0.0 {
            skipped += 1;
            continue;
        }
        // Slopes of the facet's plane: ∂z/∂x = −n_x/n_z, ∂z/∂y = −n_y/n_z; weight = a_z.
        let (gx, gy) = (-a[0] / a[2], -a[1] / a[2]);
        w += a[2];
        sx += a[2] * gx;
        sy += a[2] * gy;
        sxx += a[2] * gx * gx;
        syy += a[2] * gy * gy;
    }
    let d = if w > 0.0 { w } else { 1.0 };
    let (rx, ry) = ((sxx / d).sqrt(), (syy / d).sqrt());
    SlopeStats {
        rms_slope_x: rx,
        rms_slope_y: ry,
        alpha: (rx * rx + ry * ry).sqrt(),
        mean_slope_x: sx / d,
        mean_slope_y: sy / d,
        horizontal_area: w,
        non_upward_facets: skipped,
    }
}
