//! One direction measured by one method: what `masking --json` prints, one object per line.

use serde::Serialize;

/// The result of measuring G1 for one direction with one method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measurement {
    pub method: crate::method::Method,
    pub theta_deg: f64,
    pub phi_deg: f64,
    /// Σ visible / Σ projected over counted front-facing facets (null if nothing faces the viewer).
    pub g1: Option<f64>,
    pub visible_area: f64,
    pub projected_area: f64,
    /// Wall time of this direction's measurement (no process start, no surface loading).
    pub seconds: f64,
    /// Exact method: certified bound on |visible_area − exact|, the exact value being that of
    /// the f64 input mesh.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<f64>,
    /// Exact method: certified bound on |g1 − exact G1|, the denominator's error included.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g1_bound: Option<f64>,
    /// Raster method: the ID buffer's side in pixels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resolution: Option<u32>,
    /// Raster method with a target error: the error the measured model predicts at this
    /// resolution.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub predicted_error: Option<f64>,
    /// Raster method with `--estimate`: the error estimated a posteriori from a second count
    /// with the pixel grid moved by half a pixel (`crate::raster::estimate`): an estimate of
    /// the error's spread, not a bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimated_error: Option<f64>,
    /// Raster method: the adapter used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adapter: Option<String>,
    /// Raster method: whether the count passed an invariant made apart from it (the counted
    /// pixels equal the covered pixels of the image, `RasterCounts::checked`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub checked: Option<bool>,
    /// Boundary mode label.
    pub boundary: String,
    /// Facets counted (front-facing and inside the boundary's window).
    pub counted_facets: usize,
}
