//! Boundary modes as the user names them, resolved against a surface into the one definition
//! both methods use ([`facetvis_oracle::Boundary`]).

pub mod partition;

use facetvis_oracle::Boundary;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Param, Result};
use crate::surface::Surface;

/// none: a finite patch; window F: count only facets whose centroid lies in the centred inner
/// rectangle of fraction F of the xy extent, all facets occlude; periodic: occluders wrap around
/// the surface's period (Lx, Ly), so a periodic surface behaves as an infinite one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "lowercase")]
pub enum BoundaryMode {
    None,
    Window { fraction: f64 },
    Periodic,
}

/// A boundary mode resolved for one surface, once a run: the mode as asked (what records and
/// rows name) and the boundary both methods measure with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolved {
    pub mode: BoundaryMode,
    pub boundary: Boundary,
}

impl BoundaryMode {
    /// The mode resolved for surface `s` (`surface_name` names it in errors).
    pub fn resolved(&self, s: &Surface, surface_name: &str) -> Result<Resolved> {
        Ok(Resolved {
            mode: *self,
            boundary: self.resolve(s, surface_name)?,
        })
    }

    /// The mode from its two settings: a window fraction, or periodic, or neither.
    pub fn from_settings(window: Option<f64>, periodic: bool) -> Result<BoundaryMode> {
        match (window, periodic) {
            (Some(_), true) => Err(Error::param(
                Param::Boundary,
                "",
                "choose one boundary mode, not both",
            )),
            (Some(f), false) if !(f > 0.0 && f <= 1.0) => Err(Error::param(
                Param::Window,
                f,
                "the window fraction must lie in (0, 1]",
            )),
            (Some(f), false) => Ok(BoundaryMode::Window { fraction: f }),
            (None, true) => Ok(BoundaryMode::Periodic),
            (None, false) => Ok(BoundaryMode::None),
        }
    }

    /// The concrete boundary for this surface.
    pub fn resolve(&self, s: &Surface, surface_name: &str) -> Result<Boundary> {
        match *self {
            BoundaryMode::None => Ok(Boundary::None),
            BoundaryMode::Periodic => match s.period {
                Some([lx, ly]) => Ok(Boundary::Periodic { lx, ly }),
                None => Err(Error::param(
                    Param::Periodic,
                    "",
                    format!("needs a periodic surface, and {surface_name} has no period"),
                )),
            },
            BoundaryMode::Window { fraction } => {
                let (lo, hi) = s.bounds();
                let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
                let (hx, hy) = (
                    0.5 * fraction * (hi[0] - lo[0]),
                    0.5 * fraction * (hi[1] - lo[1]),
                );
                if fraction == 1.0 {
                    // The whole extent, closed on its far edges.
                    return Ok(Boundary::Window {
                        x: [lo[0], next_up(hi[0])],
                        y: [lo[1], next_up(hi[1])],
                    });
                }
                Ok(Boundary::Window {
                    x: [cx - hx, cx + hx],
                    y: [cy - hy, cy + hy],
                })
            }
        }
    }

    /// How a plot's title names the mode.
    pub fn description(&self) -> String {
        match self {
            BoundaryMode::None => "finite patch".into(),
            BoundaryMode::Window { fraction } => format!("window {fraction}"),
            BoundaryMode::Periodic => "periodic".into(),
        }
    }

    pub fn label(&self) -> String {
        match self {
            BoundaryMode::None => "none".into(),
            BoundaryMode::Window { fraction } => format!("window {fraction}"),
            BoundaryMode::Periodic => "periodic".into(),
        }
    }
}

/// Per facet, whether the boundary counts it (by its xy centroid): the facets whose statistics
/// and areas a result is about. Front-facing is decided per direction, not here.
pub fn counted_facets(s: &Surface, b: &Boundary) -> Vec<bool> {
    b.counted(&s.positions, &s.triangles)
}

fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::MIN_POSITIVE
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}
