//! The exact method: the oracle crate applied to a surface and a direction.

use std::time::Instant;

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::measurement::Measurement;
use crate::surface::Surface;

/// Measures G1 exactly; also returns the oracle's per-facet result.
pub fn measure(
    s: &Surface,
    surface_name: &str,
    dir: Direction,
    mode: BoundaryMode,
) -> Result<(Measurement, facetvis_oracle::Visibility)> {
    let boundary = mode.resolve(s, surface_name)?;
    // Periodic copies multiply the candidates; 9 covers the usual reach.
    let copies = if matches!(mode, BoundaryMode::Periodic) {
        9
    } else {
        1
    };
    crate::memory::ensure_fits(
        &format!("exact method on {surface_name}"),
        facetvis_oracle::estimated_bytes(s.positions.len(), s.facet_count(), copies),
    )?;
    let t0 = Instant::now();
    let v = facetvis_oracle::visible_areas(&s.positions, &s.triangles, dir.omega(), &boundary)
        .map_err(|e| Error::new(surface_name, e.to_string()))?;
    let seconds = t0.elapsed().as_secs_f64();
    let m = Measurement {
        method: crate::method::Method::Exact,
        theta_deg: dir.theta_deg,
        phi_deg: dir.phi_deg,
        g1: v.g1(),
        visible_area: v.visible_area,
        projected_area: v.projected_area,
        seconds,
        error_bound: Some(v.error_bound),
        g1_bound: v.g1_bound(),
        resolution: None,
        predicted_error: None,
        adapter: None,
        boundary: mode.label(),
        counted_facets: v.counted.iter().filter(|&&c| c).count(),
    };
    Ok((m, v))
}
