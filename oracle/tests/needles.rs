//! Needle cells: grid heightfields whose spacing differs 4…4096× between the axes, as stylus
//! and line-scan instruments write them. A heightfield cannot pass through itself, so the
//! oracle never refuses one, and every facet stays within its bound of the exact rational
//! reference on the unsnapped input, up to views of 89°.

mod common;

use common::dir;
use common::reference::{reference_projected, reference_visible};
use facetvis_oracle::{visible_areas, Boundary};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A standard normal sample (Box–Muller): the heights of a rough scan.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// A grid heightfield of nx × ny points at (i·dx, j·dy), heights `sigma`·N(0, 1), each cell
/// split along its main diagonal (i, j)–(i+1, j+1) or along the other one.
fn grid(
    nx: usize,
    ny: usize,
    [dx, dy]: [f64; 2],
    sigma: f64,
    main: bool,
    seed: u64,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pos = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            pos.push([i as f64 * dx, j as f64 * dy, sigma * normal(&mut rng)]);
        }
    }
    let id = |i: usize, j: usize| (j * nx + i) as u32;
    let mut tri = Vec::with_capacity(2 * (nx - 1) * (ny - 1));
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if main {
                tri.push([a, b, c]);
                tri.push([a, c, d]);
            } else {
                tri.push([a, b, d]);
                tri.push([b, c, d]);
            }
        }
    }
    (pos, tri)
}

/// The case of the report: 1025 × 5 points, dx = 1/1024, dy = 1, heights 0.004·N(0, 1), main
/// diagonal: every cell a needle of aspect 1:1024. It was refused as interpenetrating at five
/// to eight of these ten directions, whatever the seed (neighbours' rounding noise near a
/// shared corner read as a crossing).
#[test]
fn a_needle_grid_of_aspect_1_to_1024_is_never_refused() {
    let (pos, tri) = grid(1025, 5, [1.0 / 1024.0, 1.0], 0.004, true, 1);
    let dirs = [
        (30.0, 45.0),
        (50.0, 137.0),
        (85.0, 95.0),
        (60.0, 10.0),
        (70.0, 200.0),
        (40.0, 300.0),
        (80.0, 250.0),
        (20.0, 170.0),
        (65.0, 60.0),
        (89.0, 315.0),
    ];
    for (t, p) in dirs {
        let v = visible_areas(&pos, &tri, dir(t, p), &Boundary::None)
            .unwrap_or_else(|e| panic!("({t}°, {p}°): {e}"));
        let g1 = v.g1().unwrap();
        assert!(g1 > 0.0 && g1 <= 1.0 + v.g1_bound().unwrap());
        // The bound stays small: contested overlaps are the exception, not the rule.
        assert!(
            v.g1_bound().unwrap() < 1e-6,
            "({t}°, {p}°): bound {:?}",
            v.g1_bound()
        );
    }
}

/// Aspects 1:4 … 1:4096 stretched in x and in y, both splits, views up to 89°: every facet
/// within its bound of the rational reference. Prints the largest error/bound ratio per aspect.
#[test]
fn needle_grids_meet_the_rational_reference_within_their_bounds() {
    let mut cases = 0;
    for (k, &aspect) in [4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0].iter().enumerate() {
        let mut worst: f64 = 0.0;
        for axis in 0..2 {
            for main in [true, false] {
                let seed = 100 + 4 * k as u64 + 2 * axis as u64 + main as u64;
                // Few cells across the needles, more along them; the long side 1.
                let (nx, ny, d) = if axis == 0 {
                    (4, 7, [1.0 / aspect, 1.0])
                } else {
                    (7, 4, [1.0, 1.0 / aspect])
                };
                // Slopes across the needles of about 3: a rough scan.
                let (pos, tri) = grid(nx, ny, d, 3.0 / aspect, main, seed);
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                for _ in 0..4 {
                    let t = rng.random_range(20.0..89.0f64);
                    let p = rng.random_range(0.0..360.0f64);
                    let omega = dir(t, p);
                    let v = visible_areas(&pos, &tri, omega, &Boundary::None)
                        .unwrap_or_else(|e| panic!("1:{aspect} ({t}°, {p}°): {e}"));
                    let truth = reference_visible(&pos, &tri, omega, &Boundary::None, &[]);
                    // The global terms (culling, sums) spread over the facets as the bound says.
                    let global = v.error_bound - v.facet_bound.iter().sum::<f64>();
                    assert!(global >= 0.0);
                    for (f, &r) in truth.iter().enumerate() {
                        let err = (v.visible[f] - r).abs();
                        let bound = v.facet_bound[f]
                            + global
                            + 4.0 * f64::EPSILON * (r.abs() + v.visible[f].abs());
                        assert!(
                            err <= bound,
                            "1:{aspect} axis {axis} main {main} ({t}°, {p}°) facet {f}: \
                             |{} − {r}| = {err:e} > {bound:e}",
                            v.visible[f]
                        );
                        if bound > 0.0 {
                            worst = worst.max(err / bound);
                        }
                    }
                    let a = reference_projected(&pos, &tri, omega, &Boundary::None);
                    assert!((v.projected_area - a).abs() <= v.projected_error_bound + 4e-16 * a);
                    cases += 1;
                }
            }
        }
        println!("aspect 1:{aspect}: largest error/bound {worst:.3e}");
    }
    println!("{cases} cases");
    assert_eq!(cases, 6 * 2 * 2 * 4);
}
