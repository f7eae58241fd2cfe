//! Facets proven wholly hidden by the horizon of the surface in front of them (not cut; the
//! oracle reports them with area 0 and a bound of exactly 0) against the independent rational
//! brute force: each must be hidden there too, to the last bit. The meshes are ones where the
//! proof has work to do: rough heightfields at grazing angles, with holes, with a plate floating
//! in front that the ground is seen under, and with facets that are not a graph over xy.

mod common;

use common::reference::reference_visible;
use common::{dir, heightfield};
use facetvis_oracle::{visible_areas, Boundary};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Checks every facet against the reference; returns how many were proven hidden.
fn proven_hidden_ones_are_hidden(
    name: &str,
    pos: &[[f64; 3]],
    tri: &[[u32; 3]],
    omega: [f64; 3],
    b: &Boundary,
) -> usize {
    let got = visible_areas(pos, tri, omega, b).unwrap_or_else(|e| panic!("{name}: {e}"));
    let want = reference_visible(pos, tri, omega, b, &[]);
    // The global part of the bound (culling, sums); the subtraction may round it below 0.
    let global = (got.error_bound - got.facet_bound.iter().sum::<f64>()).max(0.0);
    let mut proven = 0;
    for (f, (g, w)) in got.visible.iter().zip(&want).enumerate() {
        if got.counted[f] && got.facet_bound[f] == 0.0 {
            assert_eq!(*g, 0.0, "{name}: facet {f}: a zero bound with area {g}");
            assert_eq!(
                *w, 0.0,
                "{name}: facet {f} proven hidden, but {w} of it is visible"
            );
            proven += 1;
        }
        let tol = got.facet_bound[f] + global + 4.0 * f64::EPSILON * (g.abs() + w.abs());
        assert!(
            (g - w).abs() <= tol,
            "{name}: facet {f}: {g} vs reference {w} (bound {tol:e})"
        );
    }
    proven
}

/// An n × n grid heightfield over the unit square seen from +x: low random ground, a plateau of
/// height `plateau` over the two columns of vertices next to the front (x = 1), and an outline
/// lowered below everything, so that slices end low and the ground behind the plateau is hidden.
fn ground_and_plateau(
    n: usize,
    plateau: f64,
    rng: &mut ChaCha8Rng,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let h: Vec<f64> = (0..(n + 1) * (n + 1))
        .map(|_| rng.random_range(0.0..0.05))
        .collect();
    let (mut pos, tri) = heightfield(n, 1.0, 1.0, |_, _| 0.0);
    for (k, p) in pos.iter_mut().enumerate() {
        let (i, j) = (k % (n + 1), k / (n + 1));
        p[2] = if i == 0 || i == n || j == 0 || j == n {
            -0.2
        } else if i + 2 >= n {
            plateau
        } else {
            h[k]
        };
    }
    (pos, tri)
}

/// Directions from the +x side, grazing.
fn towards_x(rng: &mut ChaCha8Rng) -> [f64; 3] {
    dir(rng.random_range(70.0..89.0), rng.random_range(-40.0..40.0))
}

#[test]
fn behind_a_plateau() {
    let mut proven = 0;
    for seed in 0..6 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (pos, tri) = ground_and_plateau(6, rng.random_range(0.1..0.4), &mut rng);
        let omega = towards_x(&mut rng);
        let name = format!("plateau {seed}");
        proven += proven_hidden_ones_are_hidden(&name, &pos, &tri, omega, &Boundary::None);
    }
    // 28 of the 79 facets hidden in truth when this was written.
    assert!(
        proven >= 20,
        "only {proven} facets proven hidden: the proof no longer works"
    );
}

#[test]
fn with_holes_and_facets_that_are_not_graphs_and_a_window() {
    let mut proven = 0;
    for seed in 10..14 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (pos, mut tri) = ground_and_plateau(6, rng.random_range(0.1..0.4), &mut rng);
        // In the ground, holes, whose outlines end slices; and facets turned over (not graphs
        // over xy, and culled), whose neighbours' edges end them too.
        let ground = |t: &[u32; 3]| t.iter().all(|&k| pos[k as usize][0] < 0.6);
        tri.retain(|t| !ground(t) || rng.random_bool(0.8));
        for t in tri.iter_mut() {
            if ground(t) && rng.random_bool(0.15) {
                t.swap(1, 2);
            }
        }
        let omega = towards_x(&mut rng);
        let b = if seed % 2 == 0 {
            Boundary::None
        } else {
            Boundary::Window {
                x: [0.1, 0.7],
                y: [0.2, 0.9],
            }
        };
        proven += proven_hidden_ones_are_hidden(&format!("holes {seed}"), &pos, &tri, omega, &b);
    }
    assert!(proven >= 5, "only {proven} facets proven hidden");
}

/// The ground is seen under a plate floating in front of it, high: the plate lies above the
/// ground on the screen, but its front edge does too, so slices end above the ground. A proof
/// that forgot the border would call the ground hidden.
#[test]
fn not_under_a_floating_plate() {
    for seed in 20..24 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut pos, mut tri) = ground_and_plateau(5, 0.02, &mut rng);
        let z = rng.random_range(0.25..0.35);
        let k = pos.len() as u32;
        pos.extend([[1.1, 0.1, z], [1.4, 0.1, z], [1.4, 0.9, z], [1.1, 0.9, z]]);
        tri.extend([[k, k + 1, k + 2], [k, k + 2, k + 3]]);
        let omega = dir(rng.random_range(78.0..82.0), rng.random_range(-10.0..10.0));
        let name = format!("plate {seed}");
        proven_hidden_ones_are_hidden(&name, &pos, &tri, omega, &Boundary::None);
    }
}
