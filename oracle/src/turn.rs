//! The frame the occluder index boxes facets in: the grid's own axes, or turned so that long
//! thin facets lying at an angle on the screen get boxes of their own shape.
//!
//! A needle of aspect 1:k seen diagonally has an axis-aligned box k/2 times its area, which
//! meets the boxes of some k of its neighbours across it: every one a candidate, cut or proven
//! apart exactly (a bullet-land scan with its y spacing stretched 400× took 17× as long at
//! (60°, 45°) as at (30°, 0°), where the needles lie along a screen axis). Boxes taken in axes
//! turned to the needles' direction are tight again.
//!
//! **Soundness.** The turn is T = (1/2^10)·[[c, s], [−s, c]], c and s the rounded 2^10·cos α
//! and 2^10·sin α: a rotation scaled by ρ = √(c² + s²)/2^10 ∈ [1 − 2^-10, 1 + 2^-10]. Two
//! snapped triangles within Euclidean distance d of each other have images within ρ·d, and a
//! box here holds the exact image of its triangle (its corners rounded outwards). So a pair
//! that can meet before snapping (d ≤ 2δ < 2.83) has turned boxes within 2.83·ρ < 3 + 1 of each
//! other: the index, queried with the turned box grown by `MARGIN + 1`, misses none of them.
//! Filtering by the turned boxes only drops pairs that cannot meet, as the axis-aligned filter
//! does, so the bound's occluder term (the crate docs, proof step 4) holds unchanged.

use crate::index::Rect;
use crate::predicates::P;

/// Bits of the turn's fixed-point coefficients.
const BITS: u32 = 10;

/// A turn of the screen by α, in fixed point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Turn {
    c: i64,
    s: i64,
}

impl Turn {
    /// The turn that maps direction α (radians) onto the u axis.
    pub fn new(alpha: f64) -> Turn {
        let k = (1i64 << BITS) as f64;
        Turn {
            c: (alpha.cos() * k).round() as i64,
            s: (alpha.sin() * k).round() as i64,
        }
    }

    /// The box of the exact turned image of a triangle, corners rounded outwards. Grid
    /// coordinates are below 2^53, so the products fit i128 with room to spare.
    pub fn rect(&self, p: &[P; 3]) -> Rect {
        let (c, s) = (self.c as i128, self.s as i128);
        let mut lo = [i128::MAX; 2];
        let mut hi = [i128::MIN; 2];
        for q in p {
            let (x, y) = (q[0] as i128, q[1] as i128);
            let t = [c * x + s * y, -s * x + c * y];
            for k in 0..2 {
                lo[k] = lo[k].min(t[k]);
                hi[k] = hi[k].max(t[k]);
            }
        }
        let down = |v: i128| (v >> BITS) as i64;
        let up = |v: i128| (-((-v) >> BITS)) as i64;
        Rect {
            min: [down(lo[0]), down(lo[1])],
            max: [up(hi[0]), up(hi[1])],
        }
    }
}

/// The turn for these triangles (a sample of the front-facing ones suffices), or `None` where
/// the grid's own axes box them as tightly: the axial mean direction of their longest edges
/// (doubled angles, weighted by squared length), taken only where it halves the boxes' total
/// area.
pub(crate) fn choose(triangles: impl Iterator<Item = [P; 3]> + Clone) -> Option<Turn> {
    let (mut sc, mut ss) = (0f64, 0f64);
    for p in triangles.clone() {
        let e = (0..3)
            .map(|k| {
                let (a, b) = (p[k], p[(k + 1) % 3]);
                ((b[0] - a[0]) as f64, (b[1] - a[1]) as f64)
            })
            .max_by(|a, b| (a.0 * a.0 + a.1 * a.1).total_cmp(&(b.0 * b.0 + b.1 * b.1)))?;
        sc += e.0 * e.0 - e.1 * e.1;
        ss += 2.0 * e.0 * e.1;
    }
    if sc == 0.0 && ss == 0.0 {
        return None;
    }
    let turn = Turn::new(0.5 * ss.atan2(sc));
    let area = |r: Rect| (r.max[0] - r.min[0]) as f64 * (r.max[1] - r.min[1]) as f64;
    let (mut plain, mut turned) = (0f64, 0f64);
    for p in triangles {
        plain += area(Rect::of(&p));
        turned += area(turn.rect(&p));
    }
    (turned < 0.5 * plain).then_some(turn)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turned_box_holds_the_turned_triangle_and_needles_turn() {
        // A needle of aspect ~1:100 at 45°.
        let p = [[0, 0], [1000, 1000], [1010, 990]];
        let t = choose(std::iter::once(p)).expect("a diagonal needle turns");
        let r = t.rect(&p);
        // Its turned box is thin: about 1414 long and 14 across.
        assert!((r.max[0] - r.min[0] - 1414).abs() <= 3, "{r:?}");
        assert!(r.max[1] - r.min[1] <= 16, "{r:?}");
        // Every corner's exact image lies inside (here by floating point, far from rounding).
        let k = 1024.0;
        for q in p {
            let x = (t.c as f64 * q[0] as f64 + t.s as f64 * q[1] as f64) / k;
            let y = (-t.s as f64 * q[0] as f64 + t.c as f64 * q[1] as f64) / k;
            assert!(r.min[0] as f64 <= x && x <= r.max[0] as f64);
            assert!(r.min[1] as f64 <= y && y <= r.max[1] as f64);
        }
        // Negative coordinates round outwards too.
        let n = [[-7, -3], [-1, -9], [-5, -5]];
        let b = Turn::new(0.3).rect(&n);
        for q in n {
            let x = (Turn::new(0.3).c * q[0] + Turn::new(0.3).s * q[1]) as f64 / k;
            assert!(b.min[0] as f64 <= x && x <= b.max[0] as f64);
        }
        // Square cells along the axes keep the grid's axes.
        let cells = (0..10).flat_map(|i| {
            [
                [[i * 10, 0], [i * 10 + 10, 0], [i * 10, 10]],
                [[i * 10 + 10, 0], [i * 10 + 10, 10], [i * 10, 10]],
            ]
        });
        assert_eq!(choose(cells), None);
    }
}
