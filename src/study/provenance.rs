//! What made a result: recorded in every output so that no number loses its parameters.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::boundary::BoundaryMode;
use crate::surface::stats::slope_stats;
use crate::surface::Surface;

/// The surface behind a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceInfo {
    /// The generator spec or file path as given.
    pub surface: String,
    /// SHA-256 of the file's bytes, or of the spec text for a generator (deterministic).
    pub sha256: String,
    pub facets: usize,
    pub heightfield: bool,
    pub period: Option<[f64; 2]>,
    /// Realized slope statistics (what Smith comparisons use).
    pub rms_slope_x: f64,
    pub rms_slope_y: f64,
    pub alpha: f64,
    /// Grid files: how the grid was meshed and what of it was left out.
    #[serde(default)]
    pub grid: Option<GridRecord>,
}

/// How a grid surface (X3P, heightmap) was meshed: its split, the facets left out because a
/// corner is a missing point (and their share of the grid's facets), the points filled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridRecord {
    pub split: crate::surface::height_grid::Split,
    pub left_out_facets: usize,
    pub left_out_share: f64,
    pub filled_points: usize,
}

impl SurfaceInfo {
    pub fn new(name: &str, s: &Surface) -> SurfaceInfo {
        // A file's hash was taken from its bytes when it was read; a generator is its spec.
        let sha256 = s
            .sha256
            .clone()
            .unwrap_or_else(|| format!("{:x}", Sha256::digest(name.as_bytes())));
        let st = slope_stats(s);
        SurfaceInfo {
            surface: name.to_string(),
            sha256,
            facets: s.facet_count(),
            heightfield: s.is_heightfield(),
            period: s.period,
            rms_slope_x: st.rms_slope_x,
            rms_slope_y: st.rms_slope_y,
            alpha: st.alpha,
            grid: s.grid.as_ref().map(|g| GridRecord {
                split: g.split,
                left_out_facets: g.left_out,
                left_out_share: s.left_out().1,
                filled_points: g.filled,
            }),
        }
    }
}

/// Every parameter of a sweep or study run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    pub facetvis_version: String,
    pub command: String,
    pub surface: SurfaceInfo,
    pub boundary: BoundaryMode,
    pub methods: Vec<crate::method::Method>,
    pub theta_deg: Vec<f64>,
    pub phi_deg: Vec<f64>,
    /// Raster resolution(s) R (R² square pixels over the measured region).
    pub resolutions: Vec<u32>,
    pub adapter: Option<String>,
}

impl RunInfo {
    /// The record of a run of `command` on surface `name`, filled the same way by every
    /// study: resolutions and adapter only where the raster ran. Directions are added with
    /// [`RunInfo::directions`].
    pub fn new(
        command: &str,
        name: &str,
        s: &Surface,
        boundary: BoundaryMode,
        methods: crate::method::Methods,
        resolutions: &[u32],
        gpu: Option<&crate::raster::Gpu>,
    ) -> RunInfo {
        RunInfo {
            facetvis_version: version(),
            command: command.into(),
            surface: SurfaceInfo::new(name, s),
            boundary,
            methods: methods.list(),
            theta_deg: vec![],
            phi_deg: vec![],
            resolutions: if methods.raster {
                resolutions.to_vec()
            } else {
                vec![]
            },
            adapter: gpu
                .filter(|_| methods.raster)
                .map(|g| g.adapter_name.clone()),
        }
    }

    /// The θ and φ lists of the run.
    pub fn directions(mut self, theta_deg: Vec<f64>, phi_deg: Vec<f64>) -> RunInfo {
        self.theta_deg = theta_deg;
        self.phi_deg = phi_deg;
        self
    }
}

pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}
