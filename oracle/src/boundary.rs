//! Boundary modes: which facets are counted and which occluders exist.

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
