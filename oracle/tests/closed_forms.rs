//! Inputs whose answers are known in closed form.

mod common;

use common::{bumpy, dir, heightfield};
use facetvis_oracle::{visible_areas, Boundary};

const THETAS: [f64; 9] = [0.0, 10.0, 30.0, 45.0, 60.0, 70.0, 80.0, 85.0, 89.0];
const PHIS: [f64; 5] = [0.0, 30.0, 90.0, 180.0, -135.0];

#[test]
fn flat_plane_is_fully_visible_from_everywhere() {
    let (pos, tri) = heightfield(8, 1.0, 1.0, |_, _| 0.25);
    for b in [
        Boundary::None,
        Boundary::Periodic { lx: 1.0, ly: 1.0 },
        Boundary::Window {
            x: [0.25, 0.75],
            y: [0.1, 0.6],
        },
    ] {
        for t in THETAS {
            for p in PHIS {
                let v = visible_areas(&pos, &tri, dir(t, p), &b).unwrap();
                let g1 = v.g1().unwrap();
                assert!((g1 - 1.0).abs() <= 1e-12, "{b:?} θ={t} φ={p}: G1 = {g1}");
                if b == Boundary::None {
                    let want = t.to_radians().cos();
                    assert!(
                        (v.projected_area - want).abs() <= 1e-14 + v.error_bound,
                        "θ={t}: {} vs {want}",
                        v.projected_area
                    );
                }
            }
        }
    }
}

/// 45° V-grooves on dyadic coordinates: K = 4 grooves, vertices at x = m/8, heights 0 and 1/8.
fn vgroove45() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let m = 8;
    let mut pos = vec![];
    for j in 0..2 {
        for i in 0..=m {
            pos.push([
                i as f64 / m as f64,
                j as f64,
                if i % 2 == 1 { 0.125 } else { 0.0 },
            ]);
        }
    }
    let id = |i: usize, j: usize| (j * (m + 1) + i) as u32;
    let mut tri = vec![];
    for i in 0..m {
        tri.push([id(i, 0), id(i + 1, 0), id(i + 1, 1)]);
        tri.push([id(i, 0), id(i + 1, 1), id(i, 1)]);
    }
    (pos, tri)
}

fn vgroove_g1(tm: f64, to: f64, p: f64) -> f64 {
    let (tm, to, p) = (tm.to_radians(), to.to_radians(), p.to_radians());
    let plus = to.cos() * tm.cos() + to.sin() * p.cos() * tm.sin();
    let minus = to.cos() * tm.cos() - to.sin() * p.cos() * tm.sin();
    let (hi, lo) = if plus >= minus {
        (plus, minus)
    } else {
        (minus, plus)
    };
    2.0 * tm.cos() * to.cos() / (hi + lo.max(0.0))
}

#[test]
fn periodic_vgrooves_match_the_closed_form() {
    let (pos, tri) = vgroove45();
    for t in THETAS {
        for p in PHIS {
            let v = visible_areas(
                &pos,
                &tri,
                dir(t, p),
                &Boundary::Periodic { lx: 1.0, ly: 1.0 },
            )
            .unwrap();
            let want = vgroove_g1(45.0, t, p);
            let g1 = v.g1().unwrap();
            assert!(
                (g1 - want).abs() <= 1e-12,
                "θ={t} φ={p}: G1 {g1} vs closed form {want}"
            );
            assert!(v.error_bound <= 1e-9 * v.projected_area);
        }
    }
}

#[test]
fn periodic_heightfields_satisfy_the_projected_area_identity() {
    // Σ visible = A cos θ for any periodic heightfield (A = 1 here).
    for seed in 0..4 {
        let (pos, tri) = bumpy(24, seed, 0.6);
        for t in [0.0, 20.0, 45.0, 60.0, 75.0, 85.0] {
            for p in [0.0, 37.0, 90.0, -150.0] {
                let v = visible_areas(
                    &pos,
                    &tri,
                    dir(t, p),
                    &Boundary::Periodic { lx: 1.0, ly: 1.0 },
                )
                .unwrap();
                let want = t.to_radians().cos();
                assert!(
                    (v.visible_area - want).abs() <= v.error_bound + 4e-16,
                    "seed {seed} θ={t} φ={p}: Σ visible {} vs cos θ {want} (bound {})",
                    v.visible_area,
                    v.error_bound
                );
                assert!(
                    v.error_bound <= 1e-9 * v.projected_area,
                    "bound {}",
                    v.error_bound
                );
                // Visible never exceeds projected, per facet.
                for (a, b) in v.visible.iter().zip(&v.projected) {
                    assert!(*a <= *b + v.error_bound);
                }
            }
        }
    }
}

#[test]
fn window_counts_only_the_inner_facets_but_all_occlude() {
    let (pos, tri) = vgroove45();
    let b = Boundary::Window {
        x: [0.25, 0.75],
        y: [0.0, 1.0],
    };
    let v = visible_areas(&pos, &tri, dir(60.0, 0.0), &b).unwrap();
    // Grooves 2 and 3 of 4 lie in the window; each sees the same shadowing as the periodic case.
    let counted = v.counted.iter().filter(|&&c| c).count();
    assert!(counted > 0 && counted < tri.len());
    assert!((v.g1().unwrap() - vgroove_g1(45.0, 60.0, 0.0)).abs() <= 1e-12);
    // Without a window, the leftmost groove's near slope is not shadowed by a neighbour.
    let none = visible_areas(&pos, &tri, dir(60.0, 0.0), &Boundary::None).unwrap();
    assert!(none.g1().unwrap() > vgroove_g1(45.0, 60.0, 0.0) + 1e-3);
}
