//! View directions: (θ, φ) in degrees and the unit vector ω.
//!
//! θ is measured from the macro normal +z, φ from +x toward +y, and ω points from the surface
//! toward the viewer: ω = (sin θ cos φ, sin θ sin φ, cos θ). The "zenith" of the 2023 thesis
//! (`exact-visibility-thesis-2023.txt`, Table 1) is an *elevation* above the surface plane:
//! thesis zenith = 90° − θ, so its "zenith 90°" is our θ = 0 (looking straight down).

use crate::error::{Error, Param, Result};

/// A view direction in degrees.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Direction {
    pub theta_deg: f64,
    pub phi_deg: f64,
}

impl Direction {
    /// A direction above the surface: θ in [0, 90), φ finite.
    pub fn new(theta_deg: f64, phi_deg: f64) -> Result<Direction> {
        if !(theta_deg.is_finite() && (0.0..90.0).contains(&theta_deg)) {
            return Err(Error::param(
                Param::Theta,
                theta_deg,
                "θ must lie in [0, 90) degrees",
            ));
        }
        if !phi_deg.is_finite() {
            return Err(Error::param(
                Param::Phi,
                phi_deg,
                "φ must be a finite number of degrees",
            ));
        }
        Ok(Direction { theta_deg, phi_deg })
    }

    /// From the thesis's elevation ("zenith") angle and azimuth.
    pub fn from_thesis_zenith(zenith_deg: f64, azimuth_deg: f64) -> Result<Direction> {
        Direction::new(thesis_zenith(zenith_deg), azimuth_deg)
    }

    /// The thesis's "zenith" (an elevation): 90° − θ.
    pub fn thesis_zenith(&self) -> f64 {
        thesis_zenith(self.theta_deg)
    }

    /// ω, the unit vector from the surface toward the viewer.
    pub fn omega(&self) -> [f64; 3] {
        let (t, p) = (self.theta_deg.to_radians(), self.phi_deg.to_radians());
        [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
    }

    /// The direction of a vector with positive z; φ in (−180, 180], and 0 when θ = 0.
    pub fn from_omega(w: [f64; 3]) -> Option<Direction> {
        let n = crate::vector::norm(w);
        if !(n.is_finite() && n > 0.0 && w[2] > 0.0) {
            return None;
        }
        let h = w[0].hypot(w[1]);
        let theta = h.atan2(w[2]).to_degrees();
        let phi = if h == 0.0 {
            0.0
        } else {
            w[1].atan2(w[0]).to_degrees()
        };
        Some(Direction {
            theta_deg: theta,
            phi_deg: phi,
        })
    }
}

/// The one conversion between θ and the thesis's "zenith" (an elevation): each is 90° minus
/// the other.
pub fn thesis_zenith(theta_deg: f64) -> f64 {
    90.0 - theta_deg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn omega_round_trips() {
        for &(t, p) in &[
            (0.0, 0.0),
            (30.0, 45.0),
            (60.0, -120.0),
            (89.0, 180.0),
            (10.0, 90.0),
        ] {
            let d = Direction::new(t, p).unwrap();
            let back = Direction::from_omega(d.omega()).unwrap();
            assert!((back.theta_deg - t).abs() < 1e-12, "{t} {p}: {back:?}");
            if t > 0.0 {
                let dp = (back.phi_deg - p).rem_euclid(360.0);
                assert!(!(1e-9..=360.0 - 1e-9).contains(&dp), "{t} {p}: {back:?}");
            }
        }
    }

    #[test]
    fn conventions() {
        // θ = 0 looks straight down; φ = 90° tilts toward +y; ω points to the viewer.
        let w = Direction::new(0.0, 0.0).unwrap().omega();
        assert_eq!(w, [0.0, 0.0, 1.0]);
        let w = Direction::new(30.0, 90.0).unwrap().omega();
        assert!(w[0].abs() < 1e-15 && (w[1] - 0.5).abs() < 1e-15 && w[2] > 0.0);
        // The thesis's zenith 90° is our θ = 0, its 10° our 80°.
        assert_eq!(
            Direction::from_thesis_zenith(90.0, 0.0).unwrap().theta_deg,
            0.0
        );
        assert_eq!(
            Direction::from_thesis_zenith(10.0, 0.0).unwrap().theta_deg,
            80.0
        );
        assert_eq!(Direction::new(80.0, 0.0).unwrap().thesis_zenith(), 10.0);
    }

    #[test]
    fn rejects_directions_outside_the_hemisphere() {
        for t in [-1.0, 90.0, 95.0, f64::NAN] {
            assert!(Direction::new(t, 0.0).is_err());
        }
        assert!(Direction::new(10.0, f64::INFINITY).is_err());
    }
}
