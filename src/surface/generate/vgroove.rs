//! `vgroove:slope=DEG,periods=K[,angle=DEG]` — symmetric V-grooves.
//!
//! K grooves across the unit cell, running along y; each groove is two planar facets tilted by
//! ±`slope` about the y axis (valleys at x = m/K, ridges at x = (m + ½)/K, heights 0 and
//! tan(slope)/(2K)). `angle` rotates the whole surface about the cell centre by that many
//! degrees counter-clockwise. A multiple of 90° keeps it periodic; any other angle makes it a
//! finite patch (an axis-aligned cell no longer tiles it), which `info` reports.

use crate::error::{Error, Result};
use crate::surface::Surface;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VGroove {
    pub slope_deg: f64,
    pub periods: usize,
    pub angle_deg: f64,
}

impl VGroove {
    pub fn build(&self, name: &str) -> Result<Surface> {
        if !(self.slope_deg >= 0.0 && self.slope_deg < 90.0) {
            return Err(Error::new(name, "slope must lie in [0, 90) degrees"));
        }
        let k = self.periods;
        let h = self.slope_deg.to_radians().tan() / (2 * k) as f64;
        let m = 2 * k;
        let mut pos = Vec::with_capacity(2 * (m + 1));
        for j in 0..2 {
            for i in 0..=m {
                let x = if i == m { 1.0 } else { i as f64 / m as f64 };
                pos.push([x, j as f64, if i % 2 == 1 { h } else { 0.0 }]);
            }
        }
        let id = |i: usize, j: usize| (j * (m + 1) + i) as u32;
        let mut tri = Vec::with_capacity(2 * m);
        for i in 0..m {
            tri.push([id(i, 0), id(i + 1, 0), id(i + 1, 1)]);
            tri.push([id(i, 0), id(i + 1, 1), id(i, 1)]);
        }
        let quarter = self.angle_deg.rem_euclid(90.0) == 0.0;
        let mut period = Some([1.0, 1.0]);
        if self.angle_deg != 0.0 {
            let a = self.angle_deg.to_radians();
            let (s, c) = if quarter {
                // Exact for multiples of 90°.
                let q = (self.angle_deg / 90.0).rem_euclid(4.0) as i32;
                [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0)][q as usize]
            } else {
                a.sin_cos()
            };
            for p in &mut pos {
                let (x, y) = (p[0] - 0.5, p[1] - 0.5);
                p[0] = 0.5 + c * x - s * y;
                p[1] = 0.5 + s * x + c * y;
            }
            if !quarter {
                period = None;
            }
        }
        Surface::new(name, pos, tri, period)
    }

    /// The closed-form G1 of the periodic V-groove surface (no rotation) seen from (θo, φ):
    /// G1 = 2 cos θm cos θo / (o·m⁺ + max(0, o·m⁻)), o·m± = cos θo cos θm ± sin θo cos φ sin θm,
    /// with φ measured from the grooves' cross direction (x for an unrotated surface).
    pub fn closed_form_g1(slope_deg: f64, theta_deg: f64, phi_deg: f64) -> f64 {
        let (tm, to, p) = (
            slope_deg.to_radians(),
            theta_deg.to_radians(),
            phi_deg.to_radians(),
        );
        let plus = to.cos() * tm.cos() + to.sin() * p.cos() * tm.sin();
        let minus = to.cos() * tm.cos() - to.sin() * p.cos() * tm.sin();
        let (hi, lo) = if plus >= minus {
            (plus, minus)
        } else {
            (minus, plus)
        };
        2.0 * tm.cos() * to.cos() / (hi + lo.max(0.0))
    }
}
