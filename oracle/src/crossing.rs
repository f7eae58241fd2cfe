//! Whether two triangles of the input pass through each other, decided exactly.
//!
//! The depth test on the grid can only say that two facets *may* cross: its signs carry the
//! snapping and rounding tolerances. The oracle refuses a mesh only when the crossing is proven
//! here, in rational arithmetic on the `f64` input, so a heightfield (whose facets lie over
//! disjoint cells and cannot cross) is never refused, whatever its aspect. Where a crossing is
//! not proven, the contested overlap goes into the bound instead (`visibility.rs`, `in_front`).
//!
//! **Criterion.** Two front-facing triangles T and S with non-parallel planes pass through each
//! other when their relative interiors meet. Then near a common interior point X each has
//! points strictly on both sides of the other's plane, and all of them project inside the
//! other's projection (X is interior to both and neither is edge-on), so the sign of the depth
//! difference changes inside their overlap. Conversely, if the relative interiors do not meet,
//! the triangles only touch along their boundaries and one lies on one side of the other near
//! every common point: no crossing.
//!
//! **Test.** The relative interiors meet iff each triangle has corners strictly on both sides of
//! the other's plane and the open chords T ∩ plane(S) and S ∩ plane(T), both segments of the
//! line L = plane(T) ∩ plane(S), overlap in more than a point. With strict signs on both sides a
//! chord runs from boundary to boundary through the interior, so its open part is interior. The
//! chords' ends are measured along L's direction n_T × n_S. Rationals are slow, but this runs
//! only where the grid's depth signs disagree, which a valid mesh almost never provokes.
//!
//! Only for the surface itself: the periodic copies' offsets are rounded products, so a
//! crossing with a copy is left unproven (and bounded).

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{Signed, Zero};

type Q = BigRational;
type V = [Q; 3];

fn q(x: f64) -> Q {
    // The input is validated finite before any facet is worked on.
    Q::from_float(x).unwrap_or_else(|| Q::from_integer(BigInt::zero()))
}

fn sub(a: &V, b: &V) -> V {
    [&a[0] - &b[0], &a[1] - &b[1], &a[2] - &b[2]]
}

fn dot(a: &V, b: &V) -> Q {
    &a[0] * &b[0] + &a[1] * &b[1] + &a[2] * &b[2]
}

fn cross(a: &V, b: &V) -> V {
    [
        &a[1] * &b[2] - &a[2] * &b[1],
        &a[2] * &b[0] - &a[0] * &b[2],
        &a[0] * &b[1] - &a[1] * &b[0],
    ]
}

fn normal(t: &[V; 3]) -> V {
    cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]))
}

/// Whether triangles `t` and `s` (corners as given, `omega` towards the viewer) face the viewer
/// and pass through each other, exactly.
pub(crate) fn pass_through(t: [[f64; 3]; 3], s: [[f64; 3]; 3], omega: [f64; 3]) -> bool {
    let (t, s) = (t.map(|p| p.map(q)), s.map(|p| p.map(q)));
    let w = omega.map(q);
    let (nt, ns) = (normal(&t), normal(&s));
    if !dot(&nt, &w).is_positive() || !dot(&ns, &w).is_positive() {
        return false;
    }
    let along = cross(&nt, &ns);
    if along.iter().all(Zero::is_zero) {
        return false;
    }
    let (Some(a), Some(b)) = (chord(&t, &s[0], &ns, &along), chord(&s, &t[0], &nt, &along)) else {
        return false;
    };
    a.0.max(b.0) < a.1.min(b.1)
}

/// The chord of triangle `t` on the plane through `o` with normal `n`, as its ends' positions
/// along `along`; `None` unless `t` has corners strictly on both sides of the plane.
fn chord(t: &[V; 3], o: &V, n: &V, along: &V) -> Option<(Q, Q)> {
    let side: Vec<Q> = t.iter().map(|p| dot(&sub(p, o), n)).collect();
    if !side.iter().any(Signed::is_positive) || !side.iter().any(Signed::is_negative) {
        return None;
    }
    let mut ends = Vec::with_capacity(2);
    for k in 0..3 {
        let (a, b) = (k, (k + 1) % 3);
        if side[a].is_zero() {
            ends.push(dot(&t[a], along));
        } else if (side[a].is_positive() && side[b].is_negative())
            || (side[a].is_negative() && side[b].is_positive())
        {
            // The edge crosses the plane at a + (b − a)·s_a/(s_a − s_b).
            let f = &side[a] / (&side[a] - &side[b]);
            let d = sub(&t[b], &t[a]);
            let x = [
                &t[a][0] + &d[0] * &f,
                &t[a][1] + &d[1] * &f,
                &t[a][2] + &d[2] * &f,
            ];
            ends.push(dot(&x, along));
        }
    }
    let lo = ends.iter().min()?.clone();
    let hi = ends.iter().max()?.clone();
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    const UP: [f64; 3] = [0.0, 0.0, 1.0];

    #[test]
    fn crossing_triangles_are_proven_even_through_their_edges() {
        // The planes z = x/2 and z = 1 − x/2 meet on x = 1, where both chords end on edges.
        let t = [[0.0, 0.0, 0.0], [2.0, 0.0, 1.0], [0.0, 2.0, 0.0]];
        let s = [[0.0, 0.0, 1.0], [2.0, 0.0, 0.0], [0.0, 2.0, 1.0]];
        assert!(pass_through(t, s, UP));
        assert!(pass_through(s, t, UP));
    }

    #[test]
    fn touching_triangles_do_not_cross() {
        // Sharing an edge, folded either way: neighbours of a heightfield.
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.3]];
        let s = [[1.0, 0.0, 0.0], [1.0, 1.0, -0.2], [0.0, 1.0, 0.3]];
        assert!(!pass_through(t, s, UP));
        // A corner resting on the other's interior, the rest above it.
        let t = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0]];
        let s = [[1.0, 1.0, 0.0], [3.0, 1.0, 1.0], [1.0, 3.0, 1.0]];
        assert!(!pass_through(t, s, UP));
        // Chords on one line that only meet at a point.
        let t = [[0.0, 0.0, -1.0], [1.0, 0.0, 1.0], [0.0, 1.0, -1.0]];
        let s = [[1.0, -1.0, 1.0], [3.0, 0.0, -1.0], [1.0, 1.0, 1.0]];
        assert!(!pass_through(t, s, UP));
    }

    #[test]
    fn a_piercing_edge_is_a_crossing_and_a_back_face_is_not() {
        let t = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0]];
        let s = [[1.0, 1.0, -1.0], [3.0, 1.0, 1.0], [1.0, 2.0, 1.0]];
        assert!(pass_through(t, s, UP));
        let back = [[1.0, 1.0, -1.0], [1.0, 2.0, 1.0], [3.0, 1.0, 1.0]];
        assert!(!pass_through(t, back, UP));
    }
}
