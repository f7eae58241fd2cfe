//! The oracle against the independent rational brute force, on seeded random small meshes.
//! A failure prints its seed; rerun one case with `FACETVIS_SEED=<seed> cargo test -p
//! facetvis-oracle --test reference`.

mod common;

use common::reference::reference_visible;
use common::{dir, heightfield};
use facetvis_oracle::{visible_areas, Boundary};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn seeds(default: std::ops::Range<u64>) -> Vec<u64> {
    match std::env::var("FACETVIS_SEED") {
        Ok(s) => vec![s.parse().expect("FACETVIS_SEED must be an integer")],
        Err(_) => default.collect(),
    }
}

/// Random direction; often an axis-aligned or dyadic-looking one to provoke degeneracies.
fn random_dir(rng: &mut ChaCha8Rng) -> [f64; 3] {
    let thetas = [0.0, 30.0, 45.0, 60.0, 80.0, 89.0];
    let phis = [0.0, 45.0, 90.0, 180.0, -90.0];
    let t = if rng.random_bool(0.5) {
        thetas[rng.random_range(0..thetas.len())]
    } else {
        rng.random_range(0.0..85.0)
    };
    let p = if rng.random_bool(0.5) {
        phis[rng.random_range(0..phis.len())]
    } else {
        rng.random_range(-180.0..180.0)
    };
    if rng.random_bool(0.15) {
        // An exactly representable direction with small integer components.
        let v = [
            rng.random_range(-2..=2) as f64,
            rng.random_range(-2..=2) as f64,
            rng.random_range(1..=3) as f64,
        ];
        return v;
    }
    dir(t, p)
}

fn compare(
    seed: u64,
    pos: &[[f64; 3]],
    tri: &[[u32; 3]],
    omega: [f64; 3],
    b: &Boundary,
    shifts: &[[f64; 2]],
) {
    let got = visible_areas(pos, tri, omega, b)
        .unwrap_or_else(|e| panic!("seed {seed}: oracle failed: {e}"));
    let want = reference_visible(pos, tri, omega, b, shifts);
    // Nothing but the certified bounds and the reference's own rounding to f64: a facet within
    // its bound plus the global part (culling, sums).
    let global = got.error_bound - got.facet_bound.iter().sum::<f64>();
    let total: f64 = want.iter().sum();
    assert!(
        (got.visible_area - total).abs() <= got.error_bound + 8.0 * f64::EPSILON * total.abs(),
        "seed {seed}: total visible {} vs reference {total} (bound {})\nomega {omega:?}\npos {pos:?}\ntri {tri:?}",
        got.visible_area,
        got.error_bound
    );
    for (i, (g, w)) in got.visible.iter().zip(&want).enumerate() {
        let tol = got.facet_bound[i] + global + 4.0 * f64::EPSILON * (g.abs() + w.abs());
        assert!(
            (g - w).abs() <= tol,
            "seed {seed}: facet {i}: {g} vs reference {w} (bound {tol:e})\nomega {omega:?}\npos {pos:?}\ntri {tri:?}",
        );
    }
    // The certified bound stays small on these ordinary inputs.
    assert!(
        got.error_bound <= 1e-9 * got.projected_area.max(1e-300) || got.projected_area < 1e-12,
        "seed {seed}: bound {} for area {}",
        got.error_bound,
        got.projected_area
    );
}

#[test]
fn heightfields_with_quantized_heights_match_the_reference() {
    for seed in seeds(0..120) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = rng.random_range(2..=3);
        // Heights on a 1/8 lattice: coplanar neighbours, collinear edges, vertex-on-edge contacts.
        let h: Vec<f64> = (0..n * n)
            .map(|_| rng.random_range(-3..=3) as f64 / 8.0)
            .collect();
        let (pos, tri) = heightfield(n, 1.0, 1.0, |i, j| h[j * n + i]);
        let omega = random_dir(&mut rng);
        compare(seed, &pos, &tri, omega, &Boundary::None, &[]);
    }
}

#[test]
fn heightfields_with_windows_match_the_reference() {
    for seed in seeds(1000..1040) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = 3;
        let h: Vec<f64> = (0..n * n).map(|_| rng.random_range(-0.2..0.2)).collect();
        let (pos, tri) = heightfield(n, 1.0, 1.0, |i, j| h[j * n + i]);
        let omega = random_dir(&mut rng);
        let b = Boundary::Window {
            x: [0.2, 0.8],
            y: [0.25, 0.75],
        };
        compare(seed, &pos, &tri, omega, &b, &[]);
    }
}

#[test]
fn periodic_heightfields_match_the_reference_with_explicit_copies() {
    for seed in seeds(2000..2010) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = 2;
        let h: Vec<f64> = (0..n * n)
            .map(|_| rng.random_range(-2..=2) as f64 / 16.0)
            .collect();
        let (pos, tri) = heightfield(n, 1.0, 1.0, |i, j| h[j * n + i]);
        let omega = dir(rng.random_range(0.0..60.0), rng.random_range(-180.0..180.0));
        // Heights span ≤ 1/4 and θ < 60°: occluders lie within 0.25·tan 60° < 1 period, so the
        // 3 × 3 copies around the cell suffice.
        let shifts: Vec<[f64; 2]> = (-1..=1)
            .flat_map(|j| (-1..=1).map(move |i| [i as f64, j as f64]))
            .collect();
        let mut ordered = vec![[0.0, 0.0]];
        ordered.extend(shifts.into_iter().filter(|s| *s != [0.0, 0.0]));
        compare(
            seed,
            &pos,
            &tri,
            omega,
            &Boundary::Periodic { lx: 1.0, ly: 1.0 },
            &ordered,
        );
    }
}

/// Disjoint triangles in separate height layers, facing any way: overlapping projections,
/// overhangs, culled facets, and (on the 1/4 lattice) shared lines and vertices in projection.
#[test]
fn layered_non_heightfield_meshes_match_the_reference() {
    for seed in seeds(3000..3100) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = rng.random_range(2..=6);
        let mut pos = vec![];
        let mut tri = vec![];
        for k in 0..m {
            let base = k as f64;
            let quant = rng.random_bool(0.6);
            let mut c = || {
                if quant {
                    rng.random_range(0..=4) as f64 / 4.0
                } else {
                    rng.random_range(0.0..1.0)
                }
            };
            let mut p: Vec<[f64; 3]> = (0..3).map(|_| [c(), c(), base + 0.4 * c()]).collect();
            if rng.random_bool(0.3) {
                p.swap(1, 2); // face down: culled from above
            }
            let s = pos.len() as u32;
            pos.extend(p);
            tri.push([s, s + 1, s + 2]);
        }
        let omega = random_dir(&mut rng);
        compare(seed, &pos, &tri, omega, &Boundary::None, &[]);
    }
}
