//! An independent, slow, exact reference: rational arithmetic and a brute-force slab sweep.
//!
//! The screen is cut into vertical slabs at every projected vertex and every crossing of two
//! projected edges; inside a slab no two edges cross, so the edges spanning it are ordered and
//! cut it into trapezoids, each covered by a fixed set of front-facing triangles. The nearest
//! one (exact rational depth; lower index on ties) owns the trapezoid, whose exact area is its
//! width times its mid-height. It shares no code with the oracle but `Boundary::counts`, the
//! definition of the window.
#![allow(dead_code)]

use facetvis_oracle::{centroid_xy, Boundary};
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{Signed, ToPrimitive, Zero};

type Q = BigRational;

fn q(x: f64) -> Q {
    Q::from_float(x).expect("finite")
}

struct Tri {
    /// Owner facet (index into the input) and whether it is counted.
    owner: usize,
    counted: bool,
    p: [(Q, Q); 3],
    w: [Q; 3],
    umin: Q,
    umax: Q,
}

/// Per-facet exact visible areas (true projected-area units), as f64.
pub fn reference_visible(
    pos: &[[f64; 3]],
    tri: &[[u32; 3]],
    omega: [f64; 3],
    boundary: &Boundary,
    shifts: &[[f64; 2]],
) -> Vec<f64> {
    let w: [Q; 3] = omega.map(q);
    let vertical = omega[0] == 0.0 && omega[1] == 0.0;
    let r: [Q; 3] = if vertical {
        [Q::zero(), Q::from_integer(BigInt::from(1)), Q::zero()]
    } else {
        [-w[1].clone(), w[0].clone(), Q::zero()]
    };
    let t = [
        &w[1] * &r[2] - &w[2] * &r[1],
        &w[2] * &r[0] - &w[0] * &r[2],
        &w[0] * &r[1] - &w[1] * &r[0],
    ];
    let dot = |a: &[Q; 3], b: &[Q; 3]| &a[0] * &b[0] + &a[1] * &b[1] + &a[2] * &b[2];
    let mut tris = Vec::new();
    let copies: Vec<[f64; 2]> = if shifts.is_empty() {
        vec![[0.0, 0.0]]
    } else {
        shifts.to_vec()
    };
    for (ci, s) in copies.iter().enumerate() {
        for (i, t3) in tri.iter().enumerate() {
            let pts: Vec<[Q; 3]> = t3
                .iter()
                .map(|&k| {
                    let p = pos[k as usize];
                    [q(p[0] + s[0]), q(p[1] + s[1]), q(p[2])]
                })
                .collect();
            // Shifted copies are formed in f64 above only when the shift keeps them exact.
            let uv: Vec<(Q, Q)> = pts.iter().map(|p| (dot(p, &r), dot(p, &t))).collect();
            let o = orient(&uv[0], &uv[1], &uv[2]);
            if !o.is_positive() {
                continue;
            }
            let counted = ci == 0 && {
                let c = t3.map(|k| pos[k as usize]);
                boundary.counts(centroid_xy(c))
            };
            let umin = uv.iter().map(|p| p.0.clone()).min().unwrap();
            let umax = uv.iter().map(|p| p.0.clone()).max().unwrap();
            tris.push(Tri {
                owner: i,
                counted,
                p: [uv[0].clone(), uv[1].clone(), uv[2].clone()],
                w: [dot(&pts[0], &w), dot(&pts[1], &w), dot(&pts[2], &w)],
                umin,
                umax,
            });
        }
    }
    // Events: vertex u's and crossings of edges.
    let mut xs: Vec<Q> = tris
        .iter()
        .flat_map(|t| t.p.iter().map(|p| p.0.clone()))
        .collect();
    let edges: Vec<((Q, Q), (Q, Q))> = tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t.p[k].clone(), t.p[(k + 1) % 3].clone())))
        .collect();
    for i in 0..edges.len() {
        for j in i + 1..edges.len() {
            if let Some(x) = crossing_u(&edges[i], &edges[j]) {
                xs.push(x);
            }
        }
    }
    xs.sort();
    xs.dedup();
    let mut area = vec![Q::zero(); tri.len()];
    let two = Q::from_integer(BigInt::from(2));
    for k in 0..xs.len().saturating_sub(1) {
        let (a, b) = (&xs[k], &xs[k + 1]);
        let m = (a + b) / &two;
        // Boundary values at m of every edge spanning the slab.
        let mut vs: Vec<Q> = Vec::new();
        let mut spans: Vec<(usize, Q, Q)> = Vec::new(); // (tri, lower v, upper v) at m
        for (ti, t) in tris.iter().enumerate() {
            if !(t.umin <= *a && t.umax >= *b) {
                continue;
            }
            let mut at: Vec<Q> = Vec::new();
            for e in 0..3 {
                let (p0, p1) = (&t.p[e], &t.p[(e + 1) % 3]);
                let (lo, hi) = if p0.0 < p1.0 { (p0, p1) } else { (p1, p0) };
                if lo.0 <= *a && hi.0 >= *b && lo.0 != hi.0 {
                    at.push(&lo.1 + (&hi.1 - &lo.1) * (&m - &lo.0) / (&hi.0 - &lo.0));
                }
            }
            at.sort();
            let (l, h) = (at[0].clone(), at[at.len() - 1].clone());
            vs.push(l.clone());
            vs.push(h.clone());
            spans.push((ti, l, h));
        }
        vs.sort();
        vs.dedup();
        let width = b - a;
        for c in 0..vs.len().saturating_sub(1) {
            let (lo, hi) = (&vs[c], &vs[c + 1]);
            let mid = (lo + hi) / &two;
            let mut best: Option<(Q, usize)> = None;
            for (ti, l, h) in &spans {
                if *l < mid && mid < *h {
                    let d = depth_at(&tris[*ti], &m, &mid);
                    let better = match &best {
                        None => true,
                        Some((bd, bi)) => {
                            d > *bd || (d == *bd && tie_key(&tris, *ti) < tie_key(&tris, *bi))
                        }
                    };
                    if better {
                        best = Some((d, *ti));
                    }
                }
            }
            if let Some((_, ti)) = best {
                if tris[ti].counted {
                    area[tris[ti].owner] += &width * (hi - lo);
                }
            }
        }
    }
    let r2 = (&r[0] * &r[0] + &r[1] * &r[1]).to_f64().unwrap();
    let wn = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
    area.iter()
        .map(|a| a.to_f64().unwrap() / (r2 * wn))
        .collect()
}

fn tie_key(_tris: &[Tri], ti: usize) -> usize {
    // Triangles were pushed copy by copy (the surface first), facets in index order: the same
    // order a depth test with `Less` draws them in, so the earlier one is in front.
    ti
}

fn orient(a: &(Q, Q), b: &(Q, Q), c: &(Q, Q)) -> Q {
    (&b.0 - &a.0) * (&c.1 - &a.1) - (&b.1 - &a.1) * (&c.0 - &a.0)
}

/// u of the proper or touching crossing of two segments, if they are not parallel.
fn crossing_u(e: &((Q, Q), (Q, Q)), f: &((Q, Q), (Q, Q))) -> Option<Q> {
    let (p, p2) = e;
    let (s, s2) = f;
    let d1 = (&p2.0 - &p.0, &p2.1 - &p.1);
    let d2 = (&s2.0 - &s.0, &s2.1 - &s.1);
    let den = &d1.0 * &d2.1 - &d1.1 * &d2.0;
    if den.is_zero() {
        return None;
    }
    let ds = (&s.0 - &p.0, &s.1 - &p.1);
    let tnum = &ds.0 * &d2.1 - &ds.1 * &d2.0;
    let unum = &ds.0 * &d1.1 - &ds.1 * &d1.0;
    let t = &tnum / &den;
    let u = &unum / &den;
    let zero = Q::zero();
    let one = Q::from_integer(BigInt::from(1));
    if t < zero || t > one || u < zero || u > one {
        return None;
    }
    Some(&p.0 + &t * &d1.0)
}

fn depth_at(t: &Tri, x: &Q, y: &Q) -> Q {
    let (a, b, c) = (&t.p[0], &t.p[1], &t.p[2]);
    let det = orient(a, b, c);
    let l1 = orient(a, &(x.clone(), y.clone()), c) / &det;
    let l2 = orient(a, b, &(x.clone(), y.clone())) / &det;
    let l0 = Q::from_integer(BigInt::from(1)) - &l1 - &l2;
    l0 * &t.w[0] + l1 * &t.w[1] + l2 * &t.w[2]
}

/// Σ exact projected area of the counted front-facing facets, from the exact value of n·ω on
/// the input (rationals), divided by |ω| in f64 (relative error ≤ 3ε): the reference's own
/// G1 denominator.
pub fn reference_projected(
    pos: &[[f64; 3]],
    tri: &[[u32; 3]],
    omega: [f64; 3],
    boundary: &Boundary,
) -> f64 {
    let w = omega.map(q);
    let mut total = Q::zero();
    for t in tri {
        if !boundary.counts(centroid_xy(t.map(|k| pos[k as usize]))) {
            continue;
        }
        let [a, b, c] = t.map(|k| pos[k as usize].map(q));
        let u = [&b[0] - &a[0], &b[1] - &a[1], &b[2] - &a[2]];
        let v = [&c[0] - &a[0], &c[1] - &a[1], &c[2] - &a[2]];
        let n = [
            &u[1] * &v[2] - &u[2] * &v[1],
            &u[2] * &v[0] - &u[0] * &v[2],
            &u[0] * &v[1] - &u[1] * &v[0],
        ];
        let nw = &n[0] * &w[0] + &n[1] * &w[1] + &n[2] * &w[2];
        if nw.is_positive() {
            total += nw;
        }
    }
    let wn = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
    0.5 * total.to_f64().unwrap() / wn
}
