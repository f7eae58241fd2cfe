//! Boundary modes: which facets are counted and which occluders exist.

use rayon::prelude::*;

use crate::OracleError;

/// How the edges of the measured patch are treated. The same definition serves the exact oracle
/// and the raster approximator (which calls [`Boundary::counts`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    /// A finite patch: every facet is counted, every front-facing facet occludes.
    None,
    /// Only facets whose centroid `(cx, cy)` lies in `[x0, x1) × [y0, y1)` are counted; every
    /// front-facing facet occludes.
    Window { x: [f64; 2], y: [f64; 2] },
    /// Occluders wrap around the period `(lx, ly)`: every front-facing facet also occludes as its
    /// copies translated by `(i·lx, j·ly, 0)`, so a periodic surface behaves as an infinite one.
    Periodic { lx: f64, ly: f64 },
}

impl Boundary {
    /// Whether a facet with this xy centroid is counted in the totals.
    pub fn counts(&self, centroid: [f64; 2]) -> bool {
        match *self {
            Boundary::Window { x, y } => {
                centroid[0] >= x[0]
                    && centroid[0] < x[1]
                    && centroid[1] >= y[0]
                    && centroid[1] < y[1]
            }
            Boundary::None | Boundary::Periodic { .. } => true,
        }
    }

    /// Per facet, whether it is counted ([`Boundary::counts`] of its xy centroid): the one
    /// definition both methods and every study use.
    pub fn counted(&self, positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<bool> {
        triangles
            .par_iter()
            .with_min_len(4096)
            .map(|t| self.counts(centroid_xy(t.map(|k| positions[k as usize]))))
            .collect()
    }

    /// The xy offsets (i·lx, j·ly), (i, j) ≠ (0, 0), of the periodic copies whose screen box
    /// can meet the surface's; empty unless periodic. The surface spans `extent` = (wu, wv) on
    /// a screen whose u axis is the unit horizontal `r` (scaled by `scale`) and whose v axis
    /// foreshortens the horizontal by cos θ (`cos_theta` = ω_z/|ω|): an offset d shows at least
    /// |d|·scale·cos θ long, so |i·lx|, |j·ly| ≤ reach = √((wu/scale)² + (wv/(scale·cos θ))²).
    /// Each method keeps the candidates whose box does meet (its own, exact or f64, test).
    /// Both methods draw their copies from here, so they wrap the same lattice.
    pub fn copy_offsets(&self, extent: [f64; 2], scale: f64, cos_theta: f64) -> Vec<[f64; 2]> {
        let Boundary::Periodic { lx, ly } = *self else {
            return Vec::new();
        };
        let reach =
            ((extent[0] / scale).powi(2) + (extent[1] / (scale * cos_theta)).powi(2)).sqrt();
        let (ki, kj) = (
            (reach / lx).ceil() as i64 + 1,
            (reach / ly).ceil() as i64 + 1,
        );
        let mut out = Vec::new();
        for j in -kj..=kj {
            for i in -ki..=ki {
                if i != 0 || j != 0 {
                    out.push([i as f64 * lx, j as f64 * ly]);
                }
            }
        }
        out
    }

    pub(crate) fn validate(&self) -> Result<(), OracleError> {
        match *self {
            Boundary::None => Ok(()),
            Boundary::Window { x, y } => {
                if x.iter().chain(y.iter()).all(|v| v.is_finite()) && x[0] < x[1] && y[0] < y[1] {
                    Ok(())
                } else {
                    Err(OracleError::BadBoundary(format!(
                        "window [{}, {}) x [{}, {}) is empty or not finite",
                        x[0], x[1], y[0], y[1]
                    )))
                }
            }
            Boundary::Periodic { lx, ly } => {
                if lx.is_finite() && ly.is_finite() && lx > 0.0 && ly > 0.0 {
                    Ok(())
                } else {
                    Err(OracleError::BadBoundary(format!(
                        "period ({lx}, {ly}) must be finite and positive"
                    )))
                }
            }
        }
    }
}

/// The xy centroid of a triangle.
pub fn centroid_xy(p: [[f64; 3]; 3]) -> [f64; 2] {
    [
        (p[0][0] + p[1][0] + p[2][0]) / 3.0,
        (p[0][1] + p[1][1] + p[2][1]) / 3.0,
    ]
}
