//! The view frame and the integer grid that projected vertices are snapped to once.
//!
//! The frame rows are `r = (−ωy, ωx, 0)` and `t = ω × r`, not normalised: both are exactly
//! orthogonal to the given ω (t is carried as a double-double), so the map p ↦ (p·r, p·t) is the
//! exact orthographic projection along ω followed by a scaling of the screen by (|r|, |t|). Such
//! a scaling changes no visibility decision, and areas are divided by [`Frame::area_factor`]
//! at the end. Projections are evaluated with error-free transformations (double-double), so
//! the snapped grid point is the correctly rounded image of the exact projection, up to 2^-40 of a
//! grid unit.

use crate::predicates::P;
use crate::OracleError;

/// Bits of the largest snapped coordinate: |u|, |v| ≤ 2^52, so every grid coordinate (and every
/// coordinate within a few units of the grid) is an `f64` integer exactly, differences fit 2^53,
/// and every predicate of [`crate::predicates`] fits its integer type (i128 and 256-bit).
pub const GRID_BITS: i32 = 52;

/// A value `hi + lo` with |lo| ≤ ulp(hi)/2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dd {
    pub hi: f64,
    pub lo: f64,
}

#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

#[inline]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// Compensated sum of terms: as accurate as summing in twice the precision.
#[derive(Default)]
struct Acc {
    s: f64,
    c: f64,
}

impl Acc {
    #[inline]
    fn add(&mut self, x: f64) {
        let (s, e) = two_sum(self.s, x);
        self.s = s;
        self.c += e;
    }
    #[inline]
    fn dd(&self) -> Dd {
        let (hi, lo) = two_sum(self.s, self.c);
        Dd { hi, lo }
    }
}

/// Screen frame for a view direction ω (towards the viewer). (r, t, ω) is right-handed, so a
/// facet is front-facing (n·ω > 0) exactly when its projection is counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub r: [f64; 3],
    pub t: [Dd; 3],
    /// ω normalised, for depths (used only to order facets, never for areas).
    pub w: [f64; 3],
    /// Subtracted from every position before projecting (translation invariance).
    pub centre: [f64; 3],
    /// Grid units per screen unit: a power of two, so scaling is exact.
    pub scale: f64,
    /// |r|·|t|: screen areas divided by this are true projected areas (relative error ≤ 4ε).
    pub area_factor: f64,
}

impl Frame {
    /// `omega` need not be unit length; it must be finite with a positive z component.
    pub fn new(omega: [f64; 3], centre: [f64; 3]) -> Result<Frame, OracleError> {
        let n = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
        if !n.is_finite() || n == 0.0 {
            return Err(OracleError::BadDirection(format!(
                "{omega:?} is not a finite non-zero vector"
            )));
        }
        if omega[2] <= 0.0 {
            return Err(OracleError::BadDirection(format!(
                "{omega:?} is at or below the horizon (θ ≥ 90°)"
            )));
        }
        let w = [omega[0] / n, omega[1] / n, omega[2] / n];
        let vertical = omega[0] == 0.0 && omega[1] == 0.0;
        let r = if vertical {
            [0.0, 1.0, 0.0]
        } else {
            [-omega[1], omega[0], 0.0]
        };
        // t = ω × r, exactly as double-doubles (t.z = ωx² + ωy² to 2^-106 relative).
        let dd = |(hi, lo): (f64, f64)| Dd { hi, lo };
        let t = if vertical {
            [
                Dd {
                    hi: -omega[2],
                    lo: 0.0,
                },
                Dd { hi: 0.0, lo: 0.0 },
                Dd { hi: 0.0, lo: 0.0 },
            ]
        } else {
            let (xh, xl) = two_prod(omega[0], omega[0]);
            let (yh, yl) = two_prod(omega[1], omega[1]);
            let mut z = Acc::default();
            for v in [xh, yh, xl, yl] {
                z.add(v);
            }
            [
                dd(two_prod(-omega[2], omega[0])),
                dd(two_prod(-omega[2], omega[1])),
                z.dd(),
            ]
        };
        let r2 = r[0] * r[0] + r[1] * r[1];
        Ok(Frame {
            r,
            t,
            w,
            centre,
            scale: 1.0,
            area_factor: r2 * n,
        })
    }

    /// Screen coordinates (u, v) as double-doubles, for `p − centre + offset`.
    #[inline]
    pub fn project_dd(&self, p: [f64; 3], offset: [f64; 3]) -> [Dd; 2] {
        let (mut u, mut v) = (Acc::default(), Acc::default());
        for k in 0..3 {
            let (dh, dl) = two_sum(p[k], -self.centre[k]);
            let (dh2, dl2) = two_sum(dh, offset[k]);
            for d in [dh2, dl + dl2] {
                let (a, b) = two_prod(d, self.r[k]);
                u.add(a);
                u.add(b);
                let (a, b) = two_prod(d, self.t[k].hi);
                v.add(a);
                v.add(b);
                v.add(d * self.t[k].lo);
            }
        }
        [u.dd(), v.dd()]
    }

    /// Depth along ω (larger is nearer the viewer), `f64`.
    #[inline]
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        (p[0] - self.centre[0]) * self.w[0]
            + (p[1] - self.centre[1]) * self.w[1]
            + (p[2] - self.centre[2]) * self.w[2]
    }

    /// Choose the power-of-two scale so that screen coordinates up to `max_abs` snap within
    /// ±2^GRID_BITS.
    pub fn fit_scale(&mut self, max_abs: f64) {
        let m = if max_abs > 0.0 { max_abs } else { 1.0 };
        let e = GRID_BITS - m.log2().ceil() as i32 - 1;
        self.scale = 2f64.powi(e);
    }

    /// Round a double-double screen coordinate pair to the grid (to nearest).
    #[inline]
    pub fn snap(&self, uv: [Dd; 2]) -> P {
        uv.map(|c| {
            let h = c.hi * self.scale;
            let k = h.round();
            // h − k is exact (Sterbenz, or h itself an integer); the fraction is then tiny-error.
            (k as i64) + ((h - k) + c.lo * self.scale).round() as i64
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_rows_are_orthogonal_to_omega_and_right_handed() {
        for omega in [
            [0.0, 0.0, 1.0],
            [0.3, -0.2, 0.9],
            [-0.9, 0.1, 0.05],
            [1e-12, 0.0, 1.0],
        ] {
            let f = Frame::new(omega, [0.0; 3]).unwrap();
            let t: Vec<f64> = f.t.iter().map(|d| d.hi + d.lo).collect();
            let rt = f.r[0] * t[0] + f.r[1] * t[1] + f.r[2] * t[2];
            let rw = f.r[0] * omega[0] + f.r[1] * omega[1];
            let tw = t[0] * omega[0] + t[1] * omega[1] + t[2] * omega[2];
            assert!(
                rt.abs() < 1e-15 && rw.abs() < 1e-30 && tw.abs() < 1e-15,
                "{omega:?}"
            );
            // r × t points along ω.
            let c = [
                f.r[1] * t[2] - f.r[2] * t[1],
                f.r[2] * t[0] - f.r[0] * t[2],
                f.r[0] * t[1] - f.r[1] * t[0],
            ];
            assert!(c[0] * omega[0] + c[1] * omega[1] + c[2] * omega[2] > 0.0);
        }
        assert!(Frame::new([1.0, 0.0, 0.0], [0.0; 3]).is_err());
        assert!(Frame::new([f64::NAN, 0.0, 1.0], [0.0; 3]).is_err());
    }

    #[test]
    fn snapping_is_correctly_rounded_and_in_range() {
        let mut f = Frame::new([0.0, 0.0, 1.0], [0.0; 3]).unwrap();
        for m in [1e-9, 0.75, 1.0, 3.0, 1e6] {
            f.fit_scale(m);
            let s = f.snap([Dd { hi: m, lo: 0.0 }, Dd { hi: -m, lo: 0.0 }]);
            assert!(
                s[0] <= 1 << GRID_BITS && s[0] > 1 << (GRID_BITS - 2),
                "{m}: {s:?}"
            );
            assert_eq!(s[1], -s[0]);
        }
        f.scale = 1.0;
        // 3 + 0.49999999 rounds to 3; 2^60 + 0.75 (as hi + lo) rounds to 2^60 + 1.
        assert_eq!(
            f.snap([
                Dd {
                    hi: 3.0,
                    lo: 0.49999999
                },
                Dd {
                    hi: (1u64 << 60) as f64,
                    lo: 0.75
                }
            ]),
            [3, (1 << 60) + 1]
        );
    }
}
