//! The certified bound where it can fail: thousands of seeded adversarial meshes, each compared
//! per facet with the exact rational reference on the **unsnapped** input. Non-dyadic
//! coordinates near the top of the grid range, far offsets, nearly edge-on facets, nearly
//! coplanar overlapping facets, and slivers that snap to zero area. Every facet stays within its
//! bound (its own plus the global terms), the projected area within its bound, and the test
//! reports how tight the bounds are. Rerun one case with `FACETVIS_SEED=<seed>`.

mod common;

use common::reference::{reference_projected, reference_visible};
use facetvis_oracle::{visible_areas, Boundary};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn seeds(default: std::ops::Range<u64>) -> Vec<u64> {
    match std::env::var("FACETVIS_SEED") {
        Ok(s) => vec![s.parse().expect("FACETVIS_SEED must be an integer")],
        Err(_) => default.collect(),
    }
}

/// A non-dyadic number in [0, 1): a ratio with a random odd denominator, so that no coordinate
/// lands on the grid by luck.
fn nd(rng: &mut ChaCha8Rng) -> f64 {
    let den = (2 * rng.random_range(1..5000) + 1) as f64 * 3.0;
    rng.random_range(0..den as u64) as f64 / den
}

fn direction(rng: &mut ChaCha8Rng) -> [f64; 3] {
    let t = (rng.random_range(0.0..87.0f64) + nd(rng)).to_radians();
    let p = (rng.random_range(-180.0..180.0f64) + nd(rng)).to_radians();
    [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// One adversarial mesh: triangles in separate height layers (so none pass through another),
/// with the case's peculiarity mixed in.
/// A mesh, its direction, and the near-coplanar offset (0 for the other families).
type Case = (Vec<[f64; 3]>, Vec<[u32; 3]>, [f64; 3], f64);

fn case(seed: u64) -> Case {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let omega = direction(&mut rng);
    let kind = seed % 5;
    let mut pos: Vec<[f64; 3]> = vec![];
    let mut tri = vec![];
    let m = rng.random_range(2..=5);
    for k in 0..m {
        let base = 0.6 * k as f64;
        let mut p: Vec<[f64; 3]> = (0..3)
            .map(|_| [nd(&mut rng), nd(&mut rng), base + 0.4 * nd(&mut rng)])
            .collect();
        if rng.random_bool(0.2) {
            p.swap(1, 2);
        }
        let s = pos.len() as u32;
        pos.extend(p);
        tri.push([s, s + 1, s + 2]);
    }
    let layer = 0.6 * m as f64;
    let mut offset = 0.0;
    match kind {
        // Nearly edge-on: a triangle whose plane holds ω up to a tilt of 1e-9…1e-15.
        0 => {
            let a = [nd(&mut rng), nd(&mut rng), layer];
            let u = [-omega[1], omega[0], 0.0];
            let n = cross(omega, u);
            let tilt = 10f64.powi(-rng.random_range(9..=15));
            let b = add(a, u, 0.5);
            let c = add(
                add(a, omega, 0.3 / omega[2].max(0.3)),
                n,
                tilt * nd(&mut rng),
            );
            let s = pos.len() as u32;
            pos.extend([a, b, c]);
            tri.push(if rng.random_bool(0.5) {
                [s, s + 1, s + 2]
            } else {
                [s, s + 2, s + 1]
            });
        }
        // Nearly coplanar: a copy of a triangle moved along its normal by 1e-10…1e-15 and in
        // its plane by a little, overlapping it without crossing it.
        1 => {
            let t = tri[rng.random_range(0..tri.len())];
            let [a, b, c] = t.map(|k| pos[k as usize]);
            let n = cross(sub(b, a), sub(c, a));
            let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            offset = 10f64.powi(-rng.random_range(10..=15));
            let off = offset / nn;
            let shift = add(sub(b, a), sub(c, a), 1.0);
            let d = 0.05 * nd(&mut rng);
            let s = pos.len() as u32;
            for p in [a, b, c] {
                pos.push(add(add(p, n, off), shift, d));
            }
            tri.push([s, s + 1, s + 2]);
        }
        // Slivers: the third vertex 1e-13…1e-17 off the first edge (zero area on the grid).
        2 => {
            let a = [nd(&mut rng), nd(&mut rng), layer];
            let b = [nd(&mut rng), nd(&mut rng), layer + 0.3 * nd(&mut rng)];
            let mid = add(a, sub(b, a), nd(&mut rng));
            let c = add(mid, [0.0, 0.0, 1.0], 10f64.powi(-rng.random_range(13..=17)));
            let s = pos.len() as u32;
            pos.extend([a, b, c]);
            tri.push([s, s + 1, s + 2]);
        }
        // Far offsets: the whole mesh translated by up to 1e9 with non-dyadic parts.
        3 => {
            let o = [
                1e9 * nd(&mut rng) + nd(&mut rng),
                -1e6 * nd(&mut rng),
                1e7 * nd(&mut rng),
            ];
            for p in &mut pos {
                *p = add(*p, o, 1.0);
            }
        }
        // The top of the grid range: a far small triangle stretches the box, so the others
        // snap to coordinates near 2^52 with non-dyadic positions.
        _ => {
            let far = 1e3 * (1.0 + nd(&mut rng));
            let a = [far, far * nd(&mut rng), layer];
            let s = pos.len() as u32;
            pos.extend([
                a,
                add(a, [1e-3, 0.0, 0.0], 1.0),
                add(a, [0.0, 1e-3, 1e-4], 1.0),
            ]);
            tri.push([s, s + 1, s + 2]);
        }
    }
    (pos, tri, omega, offset)
}

#[test]
fn every_facet_stays_within_its_bound_on_adversarial_meshes() {
    let names = [
        "edge-on",
        "near-coplanar",
        "sliver",
        "far offset",
        "top of range",
    ];
    let mut worst = [0f64; 5];
    let mut rel_bound = [0f64; 5];
    let mut nonzero = [0usize; 5];
    let mut contested_max = 0f64;
    let cases = seeds(0..2000);
    for &seed in &cases {
        let (pos, tri, omega, offset) = case(seed);
        let k = (seed % 5) as usize;
        let got = visible_areas(&pos, &tri, omega, &Boundary::None)
            .unwrap_or_else(|e| panic!("seed {seed} ({}): oracle failed: {e}", names[k]));
        let want = reference_visible(&pos, &tri, omega, &Boundary::None, &[]);
        // The global part of the bound: what is not any one facet's (wrong culling, sums).
        let global = got.error_bound - got.facet_bound.iter().sum::<f64>();
        assert!(global >= 0.0, "seed {seed}: facet bounds exceed the total");
        for (i, (&g, &w)) in got.visible.iter().zip(&want).enumerate() {
            let err = (g - w).abs();
            let tol = got.facet_bound[i] + global + 4.0 * f64::EPSILON * (g.abs() + w.abs());
            assert!(
                err <= tol,
                "seed {seed} ({}): facet {i}: {g} vs reference {w}, error {err:e} > bound {tol:e}\nomega {omega:?}\npos {pos:?}\ntri {tri:?}",
                names[k]
            );
            if got.facet_bound[i] > 0.0 {
                worst[k] = worst[k].max(err / (got.facet_bound[i] + global));
            }
            if err > 0.0 {
                nonzero[k] += 1;
            }
        }
        let total: f64 = want.iter().sum();
        assert!(
            (got.visible_area - total).abs() <= got.error_bound + 8.0 * f64::EPSILON * total.abs(),
            "seed {seed}: total {} vs {total}",
            got.visible_area
        );
        let proj = reference_projected(&pos, &tri, omega, &Boundary::None);
        assert!(
            (got.projected_area - proj).abs()
                <= got.projected_error_bound + 8.0 * f64::EPSILON * proj,
            "seed {seed} ({}): projected {} vs exact {proj} (bound {:e})",
            names[k],
            got.projected_area,
            got.projected_error_bound
        );
        if let (Some(g1), Some(b)) = (got.g1(), got.g1_bound()) {
            let exact = total / proj;
            assert!(
                (g1 - exact).abs() <= b + 1e-15,
                "seed {seed}: G1 {g1} vs {exact}"
            );
        }
        // Relative to the facets' total area (the projected area may vanish, edge-on).
        let area: f64 = tri
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| pos[v as usize]);
                let n = cross(sub(b, a), sub(c, a));
                0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
            })
            .sum();
        // Near-coplanar facets closer than the depth tolerance (about 5e-14 here: 32ε of the
        // depths and what snapping does to the planes) are contested, and their overlap is in
        // the bound; from 1e-12 apart they are decided and the bound is as small as elsewhere.
        if k != 1 || offset >= 1e-12 {
            rel_bound[k] = rel_bound[k].max(got.error_bound / area);
        } else {
            contested_max = contested_max.max(got.error_bound / area);
        }
    }
    for k in 0..5 {
        eprintln!(
            "{:>14}: largest error/bound {:.2e}, largest bound/facet area {:.2e}, {} facets with a non-zero error",
            names[k], worst[k], rel_bound[k], nonzero[k]
        );
    }
    eprintln!("near-coplanar closer than 1e-12: largest bound/facet area {contested_max:.2e}");
    if cases.len() > 1 {
        // Tight enough to mean something: below 1e-9 of the facets' area in every family.
        for k in 0..5 {
            assert!(
                rel_bound[k] < 1e-9,
                "{}: bound/area {:e}",
                names[k],
                rel_bound[k]
            );
        }
    }
}
