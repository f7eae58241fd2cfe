//! Results do not depend on how the same surface is written down: translation, scaling,
//! unwelding, facet order, and the rotation of each facet's vertex list.

mod common;

use common::{bumpy, dir};
use facetvis_oracle::{visible_areas, Boundary, Visibility};

/// A heightfield on dyadic coordinates (so translating by 1e6 is exact in f64).
fn dyadic() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (mut pos, tri) = bumpy(8, 11, 0.8);
    for p in &mut pos {
        p[2] = (p[2] * 1024.0).round() / 1024.0;
    }
    (pos, tri)
}

const DIRS: [(f64, f64); 5] = [
    (0.0, 0.0),
    (35.0, 20.0),
    (60.0, 90.0),
    (80.0, -135.0),
    (89.0, 10.0),
];
const MODES: [Boundary; 3] = [
    Boundary::None,
    Boundary::Periodic { lx: 1.0, ly: 1.0 },
    Boundary::Window {
        x: [0.2, 0.7],
        y: [0.3, 0.9],
    },
];

fn close(a: &Visibility, b: &Visibility, scale: f64, slack: f64, what: &str) {
    let tol = a.error_bound + b.error_bound / scale + slack;
    assert!(
        (a.visible_area - b.visible_area / scale).abs() <= tol,
        "{what}: {} vs {} (tol {tol})",
        a.visible_area,
        b.visible_area / scale
    );
    assert!(
        (a.projected_area - b.projected_area / scale).abs() <= tol,
        "{what}: projected"
    );
}

/// Translation by about a million with non-dyadic offsets: the translated input is not the
/// exact translation (each coordinate rounds, by at most half an ulp of 2e6 = 1.2e-10), so the
/// two runs differ; they must agree within both bounds plus what that rounding can move. A
/// vertex moved by at most ρ moves each facet's projection within its ρ-band, of area at most
/// 2ρ·P + 4ρ² (P the facet's perimeter); a facet's visible area changes by at most its own band
/// and those of its occluders: ≤ 2 Σ_f band(f) over all facets.
#[test]
fn translation_by_a_million() {
    let (pos, tri) = bumpy(8, 11, 0.8);
    let off = [1e6 + 1.0 / 3.0, -1e6 - 0.1, 1e6 + 0.7];
    let moved: Vec<[f64; 3]> = pos
        .iter()
        .map(|p| [p[0] + off[0], p[1] + off[1], p[2] + off[2]])
        .collect();
    assert!(
        pos.iter()
            .zip(&moved)
            .any(|(p, m)| (0..3).any(|k| (m[k] - off[k]).to_bits() != p[k].to_bits())),
        "the offsets must round (non-dyadic data)"
    );
    let rho = 0.5 * f64::EPSILON * 2e6 * 3f64.sqrt();
    let bands: f64 = tri
        .iter()
        .map(|t| {
            let per: f64 = (0..3)
                .map(|k| {
                    let (a, b) = (pos[t[k] as usize], pos[t[(k + 1) % 3] as usize]);
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                })
                .sum();
            2.0 * rho * per + 4.0 * rho * rho
        })
        .sum();
    let (mut runs, mut differ) = (0, 0);
    for b in MODES {
        let bm = match b {
            Boundary::Window { x, y } => Boundary::Window {
                x: [x[0] + off[0], x[1] + off[0]],
                y: [y[0] + off[1], y[1] + off[1]],
            },
            other => other,
        };
        for (t, p) in DIRS {
            let a = visible_areas(&pos, &tri, dir(t, p), &b).unwrap();
            let m = visible_areas(&moved, &tri, dir(t, p), &bm).unwrap();
            if matches!(b, Boundary::Window { .. }) {
                // The window's edges round too: the counted sets must still agree here.
                assert_eq!(a.counted, m.counted, "{b:?} θ={t}: counted facets differ");
            }
            close(&a, &m, 1.0, 2.0 * bands, &format!("{b:?} θ={t}"));
            runs += 1;
            differ += usize::from(a.visible_area != m.visible_area);
        }
    }
    // Bit-identical runs would test nothing (θ = 0 is one: heights do not move areas there).
    assert!(
        2 * differ >= runs,
        "only {differ} of {runs} runs differ at all"
    );
}

#[test]
fn scaling_by_a_millionth() {
    let (pos, tri) = dyadic();
    let s = 1e-6;
    let small: Vec<[f64; 3]> = pos.iter().map(|p| [p[0] * s, p[1] * s, p[2] * s]).collect();
    for b in MODES {
        let bs = match b {
            Boundary::Window { x, y } => Boundary::Window {
                x: [x[0] * s, x[1] * s],
                y: [y[0] * s, y[1] * s],
            },
            Boundary::Periodic { lx, ly } => Boundary::Periodic {
                lx: lx * s,
                ly: ly * s,
            },
            other => other,
        };
        for (t, p) in DIRS {
            let a = visible_areas(&pos, &tri, dir(t, p), &b).unwrap();
            let m = visible_areas(&small, &tri, dir(t, p), &bs).unwrap();
            // Scaling by 1e-6 rounds each coordinate (relative ε/2): the scaled input is a
            // surface within ε/2 of the exact scaling, which moves each facet's area by at most
            // ε·(perimeter·extent); 128 facets of perimeter < 0.6 over a unit extent.
            let input = f64::EPSILON * 128.0 * 0.6 * 2.0;
            close(&a, &m, s * s, input, &format!("{b:?} θ={t}"));
            assert!((a.g1().unwrap() - m.g1().unwrap()).abs() <= 1e-12);
        }
    }
}

#[test]
fn unwelding_facet_order_and_vertex_rotation() {
    let (pos, tri) = bumpy(10, 4, 0.7);
    // Unwelded: three fresh vertices per facet, listed from a rotated start.
    let mut upos = vec![];
    let mut utri = vec![];
    for (i, t) in tri.iter().enumerate() {
        let s = upos.len() as u32;
        let r = i % 3;
        upos.extend((0..3).map(|k| pos[t[(k + r) % 3] as usize]));
        utri.push([s, s + 1, s + 2]);
    }
    // Reversed facet order.
    let rtri: Vec<[u32; 3]> = tri.iter().rev().copied().collect();
    for b in MODES {
        for (t, p) in DIRS {
            let a = visible_areas(&pos, &tri, dir(t, p), &b).unwrap();
            let u = visible_areas(&upos, &utri, dir(t, p), &b).unwrap();
            let r = visible_areas(&pos, &rtri, dir(t, p), &b).unwrap();
            close(&a, &u, 1.0, 0.0, "unwelded");
            close(&a, &r, 1.0, 0.0, "reordered");
            let n = tri.len();
            for i in 0..n {
                assert!((a.visible[i] - u.visible[i]).abs() <= a.error_bound + u.error_bound);
                assert!(
                    (a.visible[i] - r.visible[n - 1 - i]).abs() <= a.error_bound + r.error_bound
                );
            }
        }
    }
}

#[test]
fn runs_are_bit_identical() {
    let (pos, tri) = bumpy(32, 9, 0.6);
    let a = visible_areas(
        &pos,
        &tri,
        dir(70.0, 33.0),
        &Boundary::Periodic { lx: 1.0, ly: 1.0 },
    )
    .unwrap();
    for _ in 0..3 {
        let b = visible_areas(
            &pos,
            &tri,
            dir(70.0, 33.0),
            &Boundary::Periodic { lx: 1.0, ly: 1.0 },
        )
        .unwrap();
        assert_eq!(a, b);
    }
}
