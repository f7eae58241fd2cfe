//! The exact method: the oracle crate applied to a surface and a direction, whole or by
//! tiles ([`tiles`]).

pub mod tiles;

use std::time::Instant;

use crate::boundary::Resolved;
use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::measurement::Measurement;
use crate::surface::Surface;

/// Measures G1 exactly; also returns the oracle's per-facet result.
pub fn measure(
    s: &Surface,
    surface_name: &str,
    dir: Direction,
    b: &Resolved,
) -> Result<(Measurement, facetvis_oracle::Visibility)> {
    let (mode, boundary) = (b.mode, b.boundary);
    // Periodic copies multiply the candidates; 9 covers the usual reach.
    let copies = if matches!(mode, crate::boundary::BoundaryMode::Periodic) {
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
        estimated_error: None,
        adapter: None,
        checked: None,
        boundary: mode.label(),
        counted_facets: v.counted.iter().filter(|&&c| c).count(),
    };
    Ok((m, v))
}

/// Exact measurements of one run (one surface, one boundary mode), each direction measured
/// once: the error model's calibration and the run's own exact rows share them.
#[derive(Debug, Default)]
pub struct Memo {
    done: Vec<(Direction, Measurement)>,
}

impl Memo {
    /// The exact measurement for `dir`, made now unless this memo already holds it.
    pub fn measure(
        &mut self,
        s: &Surface,
        surface_name: &str,
        dir: Direction,
        b: &Resolved,
    ) -> Result<Measurement> {
        if let Some((_, m)) = self.done.iter().find(|(d, _)| *d == dir) {
            return Ok(m.clone());
        }
        let (m, _) = measure(s, surface_name, dir, b)?;
        self.done.push((dir, m.clone()));
        Ok(m)
    }

    /// Keeps a measurement of `dir` made elsewhere (with its per-facet result).
    pub fn insert(&mut self, dir: Direction, m: Measurement) {
        if !self.done.iter().any(|(d, _)| *d == dir) {
            self.done.push((dir, m));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::spec::{load, LoadOptions};

    #[test]
    fn a_memo_measures_each_direction_once() {
        let s = load(Some("gaussian:n=16,seed=2"), &LoadOptions::default()).unwrap();
        let mut memo = Memo::default();
        let (a, b) = (
            Direction::new(60.0, 10.0).unwrap(),
            Direction::new(70.0, 10.0).unwrap(),
        );
        let none = crate::boundary::BoundaryMode::None
            .resolved(&s, "s")
            .unwrap();
        let first = memo.measure(&s, "s", a, &none).unwrap();
        let other = memo.measure(&s, "s", b, &none).unwrap();
        let again = memo.measure(&s, "s", a, &none).unwrap();
        // A second measurement would differ at least in its time.
        assert_eq!(again.seconds.to_bits(), first.seconds.to_bits());
        assert_eq!(again, first);
        assert_eq!(other.theta_deg, 70.0);
        assert_eq!(memo.done.len(), 2);
        let fresh = measure(&s, "s", a, &none).unwrap().0;
        assert_eq!(fresh.g1, first.g1);
    }
}
