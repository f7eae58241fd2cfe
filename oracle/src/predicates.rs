//! Exact orientation predicates on the integer grid.
//!
//! Every point the oracle reasons about is either a grid point (`i64` coordinates, |c| ≤ 2^52,
//! [`crate::frame::GRID_BITS`]) or
//! the crossing of two lines through grid points. Orientation of a grid point is evaluated exactly
//! in `i128`; orientation of a crossing is a degree-4 polynomial (≤ 2^218), filtered in `f64` with
//! a certified error bound and evaluated exactly in 256-bit integers when the filter cannot decide.

use ethnum::I256;

/// A grid point.
pub type P = [i64; 2];

/// `cross(a, b)` of two integer vectors, exact.
#[inline]
pub fn cross(a: P, b: P) -> i128 {
    a[0] as i128 * b[1] as i128 - a[1] as i128 * b[0] as i128
}

#[inline]
pub fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline]
pub fn add(a: P, b: P) -> P {
    [a[0] + b[0], a[1] + b[1]]
}

/// Twice the signed area of triangle (a, b, c): positive when counter-clockwise. Exact.
#[inline]
pub fn orient(a: P, b: P, c: P) -> i128 {
    cross(sub(b, a), sub(c, a))
}

/// Whether two counter-clockwise triangles have disjoint interiors (they may touch). Exact.
/// Two convex polygons with disjoint interiors have a separating line through an edge of one
/// of them, so it is enough that every corner of one lies on or right of an edge of the other.
#[inline]
pub fn apart(a: &[P; 3], b: &[P; 3]) -> bool {
    let outside = |s: &[P; 3], t: &[P; 3]| {
        (0..3).any(|k| t.iter().all(|&q| orient(s[k], s[(k + 1) % 3], q) <= 0))
    };
    outside(a, b) || outside(b, a)
}

/// The line through grid point `p` with direction `d` (itself a difference of grid points).
/// Its positive side is to the left of `d`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Line {
    pub p: P,
    pub d: P,
}

impl Line {
    pub fn through(a: P, b: P) -> Line {
        Line { p: a, d: sub(b, a) }
    }

    /// An end point (`p` or `p + d`) that the two lines share, if any. Two lines that are
    /// not parallel and share a point cross there.
    #[inline]
    pub fn shared_end(&self, o: &Line) -> Option<P> {
        let (a, b) = ([self.p, add(self.p, self.d)], [o.p, add(o.p, o.d)]);
        a.into_iter().find(|q| b.contains(q))
    }

    /// Sign of the side of grid point `x`: +1 left of the line, −1 right, 0 on it.
    #[inline]
    pub fn side_of_point(&self, x: P) -> i32 {
        sign128(cross(self.d, sub(x, self.p)))
    }

    /// Sign of the side of a point known to lie within `eta` of (x, y) in each coordinate,
    /// when that position decides it; `None` when it is too close to the line to tell.
    /// Filter: with d and p exact in f64 (grid differences below 2^53), the true value
    /// cross(d, X − p) differs from cross(d, (x, y) − p) by ≤ (|d0| + |d1|)·eta; evaluating the
    /// latter rounds each difference, product and the final difference by ≤ u = ε/2, so by
    /// ≤ ((1+u)^2 − 1 + u(1+u)^2)·M ≤ 1.51ε·M, M = |d0·(y − p1)| + |d1·(x − p0)| as computed
    /// (≥ (1 − 2u)·M); 2ε·M covers it with the evaluation of the bound.
    #[inline]
    pub fn side_of_near(&self, x: f64, y: f64, eta: f64) -> Option<i32> {
        let (d0, d1) = (self.d[0] as f64, self.d[1] as f64);
        let (a, b) = (d0 * (y - self.p[1] as f64), d1 * (x - self.p[0] as f64));
        let s = a - b;
        let err = (d0.abs() + d1.abs()) * eta + 2.0 * f64::EPSILON * (a.abs() + b.abs());
        if s > err {
            Some(1)
        } else if s < -err {
            Some(-1)
        } else {
            None
        }
    }

    /// Sign of the side of the crossing point of lines `l1` and `l2` (not parallel).
    pub fn side_of_meet(&self, l1: &Line, l2: &Line) -> i32 {
        // x = l1.p + t l1.d with t = N / D, N = cross(l2.d, l2.p − l1.p), D = cross(l2.d, l1.d).
        // cross(d3, x − p3) · D = D · cross(d3, l1.p − p3) + N · cross(d3, l1.d).
        let (p21, p13) = (sub(l2.p, l1.p), sub(l1.p, self.p));
        let (n, mn) = cross_f64(l2.d, p21);
        let (dd, md) = cross_f64(l2.d, l1.d);
        let (a, ma) = cross_f64(self.d, p13);
        let (b, mb) = cross_f64(self.d, l1.d);
        let e = dd * a + n * b;
        // Filter. Each integer converts to f64 with a relative error ≤ u = ε/2 (none below
        // 2^53); a cross c = x1·y2 − y1·x2 from them, two products and a difference, errs by
        // ≤ ((1+u)^3 − 1)·M + u·(1 + 3.0001u)·M ≤ 2.0001ε·M, M = |x1·y2| + |y1·x2| (`cross_f64`
        // returns M as computed, ≥ (1 − 4u)·M). For D·A: |D̂Â − DA| ≤
        // |D̂ − D||Â| + |D||Â − A| ≤ 4.0003ε·M_D·M_A, and its rounding ≤ u(1 + 4.1ε)·M_D·M_A;
        // likewise N·B, and the sum rounds by ≤ u·(|t1| + |t2|). In all
        // |e − E| ≤ 5.0006ε·(M_D·M_A + M_N·M_B), evaluated (with the M's own rounding, ≤ 14u
        // relative in all) below 5.1ε times the computed magnitudes. Integers cannot underflow:
        // a zero magnitude means an exact zero, which the strict comparisons send to the exact
        // path.
        let err = 5.1 * f64::EPSILON * (md * ma + mn * mb);
        let d_exact = cross(l2.d, l1.d);
        let s = if e > err {
            1
        } else if e < -err {
            -1
        } else {
            let exact = I256::from(d_exact) * I256::from(cross(self.d, p13))
                + I256::from(cross(l2.d, p21)) * I256::from(cross(self.d, l1.d));
            exact.signum128() as i32
        };
        s * sign128(d_exact)
    }

    /// `f64` coordinates of the crossing of `self` and `other`, with a bound on their error.
    pub fn meet_f64(&self, other: &Line) -> ([f64; 2], f64) {
        let n = to_f64(cross(other.d, sub(other.p, self.p)));
        let dd = to_f64(cross(other.d, self.d));
        let t = n / dd;
        let x = self.p[0] as f64 + t * self.d[0] as f64;
        let y = self.p[1] as f64 + t * self.d[1] as f64;
        // n and dd converted within ε' = ε(1 + ε/4) relative each (`to_f64`), the quotient and
        // the product rounded by ε/2 each: |t̂·d − t·d| ≤ ((1 + ε')(1 + ε/2)² / (1 − ε') − 1)·|t d|
        // ≤ 3.0001ε |t d|, and the sum rounds by ε/2 |x|, per coordinate; take the larger
        // coordinate (3.5ε leaves slack, as 2.5ε did for 2ε with exact conversions).
        let td = t.abs() * (self.d[0].abs().max(self.d[1].abs())) as f64;
        let eta = 3.5 * f64::EPSILON * td + 0.5 * f64::EPSILON * x.abs().max(y.abs());
        ([x, y], eta)
    }
}

/// `cross(a, b)` evaluated in `f64`, and the magnitude |a0·b1| + |a1·b0| as computed, for the
/// filters' error bounds.
#[inline]
fn cross_f64(a: P, b: P) -> (f64, f64) {
    let (p, q) = (a[0] as f64 * b[1] as f64, a[1] as f64 * b[0] as f64);
    (p - q, p.abs() + q.abs())
}

/// `v` in `f64` within ε(1 + ε/4)·|v| (`as f64` is within ε/2 but goes through a software
/// routine). Values that fit an `i64` convert correctly rounded in one instruction. Others
/// are hi·2^64 + lo with |hi| < 2^53 exact and lo (< 2^64) rounded by at most 2^10, which is
/// ≤ ε/2·|v| as |v| ≥ 2^63; the sum rounds by ε/2 of itself: in all ≤ (ε/2)(2 + ε/2)·|v|.
#[inline]
fn to_f64(v: i128) -> f64 {
    if let Ok(s) = i64::try_from(v) {
        return s as f64;
    }
    debug_assert!(v.unsigned_abs() < 1 << 117);
    let (hi, lo) = ((v >> 64) as i64, v as u64);
    hi as f64 * 18446744073709551616.0 + lo as f64
}

#[inline]
fn sign128(v: i128) -> i32 {
    (v > 0) as i32 - (v < 0) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orient_signs() {
        assert!(orient([0, 0], [1, 0], [0, 1]) > 0);
        assert!(orient([0, 0], [0, 1], [1, 0]) < 0);
        assert_eq!(orient([0, 0], [1, 1], [2, 2]), 0);
    }

    #[test]
    fn apart_triangles() {
        let a = [[0, 0], [4, 0], [0, 4]];
        // Sharing the edge (4, 0)–(0, 4) from the other side: apart.
        assert!(apart(&a, &[[4, 0], [4, 4], [0, 4]]));
        // Sharing a corner, wedges apart.
        assert!(apart(&a, &[[0, 0], [-1, -3], [3, -1]]));
        assert!(apart(&[[0, 0], [-1, -3], [3, -1]], &a));
        // Sharing a corner, wedges overlapping.
        assert!(!apart(&a, &[[0, 0], [3, -1], [1, 1]]));
        // Crossing without any corner inside the other (a star of David).
        let up = [[0, 0], [6, 0], [3, 6]];
        let down = [[0, 4], [3, -2], [6, 4]];
        assert!(!apart(&up, &down) && !apart(&down, &up));
        // Far apart, and one inside the other.
        assert!(apart(&a, &[[10, 10], [12, 10], [10, 12]]));
        assert!(!apart(&a, &[[1, 1], [2, 1], [1, 2]]));
    }

    #[test]
    fn conversion_to_f64_within_its_bound() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut edges = vec![0i128, 1, -1, i64::MAX as i128, i64::MIN as i128];
        edges.extend([
            i64::MAX as i128 + 1,
            i64::MIN as i128 - 1,
            (1 << 107) - 1,
            -(1 << 107),
        ]);
        for bits in 1..=107u32 {
            for _ in 0..200 {
                let m: i128 = rng.random_range(0..(1i128 << bits));
                edges.push(if rng.random() { m } else { -m });
            }
        }
        let mut inexact = 0;
        for v in edges {
            let f = to_f64(v);
            // `as f64` rounds correctly; |f − v| ≤ ε|v| puts f on it or on a neighbour.
            let exact = v as f64;
            let err = (f - exact).abs();
            assert!(
                err <= f64::EPSILON * exact.abs(),
                "{v}: {f} against {exact}"
            );
            if i64::try_from(v).is_ok() {
                assert_eq!(f, exact, "{v}");
            }
            inexact += (f != exact) as u32;
        }
        assert!(inexact < 1000, "{inexact} off by an ulp");
    }

    #[test]
    fn meet_side_exact_on_huge_coordinates() {
        let big = 1i64 << 49;
        // Lines y = x and y = −x + 2·big meet at (big, big), which lies exactly on x = big.
        let l1 = Line::through([0, 0], [big, big]);
        let l2 = Line::through([0, 2 * big], [2 * big, 0]);
        let vertical = Line::through([big, -big], [big, big]);
        assert_eq!(vertical.side_of_meet(&l1, &l2), 0);
        let right = Line::through([big + 1, -big], [big + 1, big]);
        // (big, big) is left of an upward line at x = big + 1.
        assert_eq!(right.side_of_meet(&l1, &l2), 1);
        let left = Line::through([big - 1, big], [big - 1, -big]);
        assert_eq!(left.side_of_meet(&l1, &l2), 1);
        let left_up = Line::through([big - 1, -big], [big - 1, big]);
        assert_eq!(left_up.side_of_meet(&l1, &l2), -1);
    }

    #[test]
    fn meet_side_filters_agree_with_point_side_at_random_grid_crossings() {
        // Lines through a common grid point c, each given by two other grid points on it,
        // c − e and c + m·e (m in 1..16, so that c is not at a round parameter), at every
        // scale up to the top of the grid range: the crossing is c, so its side is the exact
        // point predicate's. Probes through c and one unit beside it make |E| tiny against
        // the filters' magnitudes; the position filter gets the rounded crossing.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut zeros, mut total, mut decided) = (0, 0, 0);
        for bits in [4u32, 20, 40, 47] {
            let r = 1i64 << bits;
            for _ in 0..3000 {
                let c = [rng.random_range(-r..r), rng.random_range(-r..r)];
                let line = |rng: &mut rand_chacha::ChaCha8Rng| {
                    let e = [rng.random_range(-r..r) >> 4, rng.random_range(-r..r) >> 4];
                    let m = rng.random_range(1..16);
                    (Line::through(sub(c, e), add(c, [m * e[0], m * e[1]])), e)
                };
                let ((l1, e1), (l2, e2), (probe, e3)) =
                    (line(&mut rng), line(&mut rng), line(&mut rng));
                if cross(e1, e2) == 0 || e3 == [0, 0] {
                    continue;
                }
                let ([x, y], eta) = l1.meet_f64(&l2);
                for probe in [
                    probe,
                    Line {
                        p: add(probe.p, [1, 0]),
                        ..probe
                    },
                    Line {
                        p: add(probe.p, [0, -1]),
                        ..probe
                    },
                ] {
                    let s = probe.side_of_point(c);
                    assert_eq!(
                        probe.side_of_meet(&l1, &l2),
                        s,
                        "{c:?} {l1:?} {l2:?} {probe:?}"
                    );
                    if let Some(near) = probe.side_of_near(x, y, eta) {
                        assert_eq!(near, s, "near: {c:?} {l1:?} {l2:?} {probe:?}");
                        decided += 1;
                    }
                    zeros += (s == 0) as u32;
                    total += 1;
                }
            }
        }
        assert!(zeros > total / 4, "{zeros} of {total} on the line");
        assert!(
            decided > total / 4,
            "the position decided {decided} of {total}"
        );
    }

    #[test]
    fn meet_side_agrees_with_point_side_at_grid_crossings() {
        // Crossings at grid points: compare with the point predicate.
        let l1 = Line::through([-7, 3], [5, 3]);
        let l2 = Line::through([2, -9], [2, 11]);
        for probe in [
            Line::through([0, 0], [4, 6]),
            Line::through([2, 3], [9, 1]),
            Line::through([-3, -3], [-3, 8]),
        ] {
            assert_eq!(probe.side_of_meet(&l1, &l2), probe.side_of_point([2, 3]));
        }
        let (x, eta) = l1.meet_f64(&l2);
        assert_eq!(x, [2.0, 3.0]);
        assert!(eta < 1e-12);
    }
}
