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
    /// Slope covariance about the mean slopes, [σxx, σxy, σyy] (unit-free): the second
    /// moments that anisotropic (striated) surfaces differ in.
    pub covariance: [f64; 3],
    /// Principal axes of the covariance: RMS slope along each (largest first) and the azimuth
    /// of the first from +x toward +y, in degrees in (−90, 90].
    pub principal_rms: [f64; 2],
    pub principal_azimuth_deg: f64,
    /// Σ horizontal area of the up-facing facets.
    pub horizontal_area: f64,
    /// Facets with n_z ≤ 0 (overhangs, walls), left out of the statistics.
    pub non_upward_facets: usize,
}

/// What `info` reports.
#[derive(Debug, Serialize)]
pub struct Info {
    pub surface: String,
    pub facets: usize,
    pub vertices: usize,
    pub bounds_min: [f64; 3],
    pub bounds_max: [f64; 3],
    pub heightfield: bool,
    pub periodic: bool,
    pub period: Option<[f64; 2]>,
    pub slopes: SlopeStats,
    /// The height grid of a grid surface (X3P, heightmap, grid generator).
    pub grid: Option<GridInfo>,
    /// What an X3P file says about itself.
    pub scan: Option<crate::surface::scan_info::ScanInfo>,
}

/// A grid surface's grid, in the file's length unit (metres for X3P).
#[derive(Debug, Serialize)]
pub struct GridInfo {
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
    pub split: crate::surface::height_grid::Split,
    pub missing_points: usize,
    pub filled_points: usize,
    pub left_out_facets: usize,
    pub left_out_share: f64,
    /// Found in a mesh read as triangles (an OBJ file): measured as a grid is.
    pub from_mesh: bool,
}

pub fn info(name: &str, s: &Surface) -> Info {
    let (lo, hi) = s.bounds();
    Info {
        surface: name.to_string(),
        facets: s.facet_count(),
        vertices: s.positions.len(),
        bounds_min: lo,
        bounds_max: hi,
        heightfield: s.is_heightfield(),
        periodic: s.period.is_some(),
        period: s.period,
        slopes: slope_stats(s),
        grid: s.grid.as_ref().map(|g| GridInfo {
            nx: g.grid.nx,
            ny: g.grid.ny,
            dx: g.grid.dx,
            dy: g.grid.dy,
            split: g.split,
            missing_points: g.grid.missing(),
            filled_points: g.filled,
            left_out_facets: g.left_out,
            left_out_share: s.left_out().1,
            from_mesh: g.from_mesh,
        }),
        scan: s.grid.as_ref().and_then(|g| g.scan.clone()),
    }
}

pub fn slope_stats(s: &Surface) -> SlopeStats {
    slope_stats_where(s, |_| true)
}

/// The slopes of a facet's plane and its weight, from its area vector a: ∂z/∂x = −a_x/a_z,
/// ∂z/∂y = −a_y/a_z, weight a_z (its horizontal area); `None` for a facet that does not face up.
/// Every slope statistic (here and Smith's α) is built on this one definition.
pub fn facet_slope(a: [f64; 3]) -> Option<(f64, f64, f64)> {
    (a[2] > 0.0).then(|| (-a[0] / a[2], -a[1] / a[2], a[2]))
}

/// Slope statistics over the up-facing facets that `keep` accepts (those a boundary counts).
pub fn slope_stats_where(s: &Surface, keep: impl Fn(usize) -> bool) -> SlopeStats {
    let (mut w, mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut skipped = 0;
    for i in (0..s.facet_count()).filter(|&i| keep(i)) {
        let Some((gx, gy, wi)) = facet_slope(s.area_vector(i)) else {
            skipped += 1;
            continue;
        };
        w += wi;
        sx += wi * gx;
        sy += wi * gy;
        sxx += wi * gx * gx;
        syy += wi * gy * gy;
        sxy += wi * gx * gy;
    }
    let d = if w > 0.0 { w } else { 1.0 };
    let (rx, ry) = ((sxx / d).sqrt(), (syy / d).sqrt());
    let (mx, my) = (sx / d, sy / d);
    let cov = [sxx / d - mx * mx, sxy / d - mx * my, syy / d - my * my];
    let (l1, l2, az) = principal(cov);
    SlopeStats {
        rms_slope_x: rx,
        rms_slope_y: ry,
        alpha: (rx * rx + ry * ry).sqrt(),
        // (rms_slope_x, rms_slope_y are raw moments; the covariance is central.)
        mean_slope_x: mx,
        mean_slope_y: my,
        covariance: cov,
        principal_rms: [l1.max(0.0).sqrt(), l2.max(0.0).sqrt()],
        principal_azimuth_deg: az,
        horizontal_area: w,
        non_upward_facets: skipped,
    }
}

/// Eigenvalues (largest first) of the symmetric 2 × 2 matrix [[a, b], [b, c]] and the azimuth
/// of the first eigenvector in degrees, in (−90, 90].
fn principal([a, b, c]: [f64; 3]) -> (f64, f64, f64) {
    let mean = 0.5 * (a + c);
    let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let az = 0.5 * (2.0 * b).atan2(a - c);
    let mut deg = az.to_degrees();
    if deg <= -90.0 {
        deg += 180.0;
    }
    (mean + r, mean - r, deg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_axes_of_a_rotated_diagonal_matrix() {
        // diag(4, 1) rotated by 30°: R diag R^T.
        let (s, c) = 30f64.to_radians().sin_cos();
        let m = [4.0 * c * c + s * s, 3.0 * s * c, 4.0 * s * s + c * c];
        let (l1, l2, az) = principal(m);
        assert!((l1 - 4.0).abs() < 1e-12 && (l2 - 1.0).abs() < 1e-12);
        assert!((az - 30.0).abs() < 1e-9, "{az}");
        let (_, _, az) = principal([1.0, 0.0, 3.0]);
        assert!((az - 90.0).abs() < 1e-12, "{az}");
    }
}
