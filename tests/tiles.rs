//! Exact G1 by tiles with halos (`masking --tiles KxL`): the tiles' sum equals the untiled
//! measurement within the two certified bounds, on a scan with holes, a window and a finite
//! generated patch, grazing views included; periodic surfaces and tiles too fine are refused.

mod common;

use common::{facetvis, scan};
use facetvis::boundary::partition::Patches;
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::exact::tiles::measure_tiled;
use facetvis::surface::spec::{load, LoadOptions};

fn agree(spec: &str, mode: BoundaryMode, tiles: Patches, dirs: &[(f64, f64)]) {
    let s = load(Some(spec), &LoadOptions::default()).unwrap();
    let b = mode.resolved(&s, spec).unwrap();
    for &(t, p) in dirs {
        let d = Direction::new(t, p).unwrap();
        let (whole, _) = facetvis::exact::measure(&s, spec, d, &b).unwrap();
        let tiled = measure_tiled(&s, spec, d, &b, tiles).unwrap();
        let m = &tiled.measurement;
        assert_eq!(
            m.counted_facets, whole.counted_facets,
            "{spec} {d:?}: each facet once"
        );
        let bound = m.g1_bound.unwrap() + whole.g1_bound.unwrap();
        let diff = (m.g1.unwrap() - whole.g1.unwrap()).abs();
        assert!(
            diff <= bound,
            "{spec} {d:?}: |ΔG1| {diff:e} > bounds {bound:e}"
        );
        let area = m.error_bound.unwrap() + whole.error_bound.unwrap();
        assert!(
            (m.visible_area - whole.visible_area).abs() <= area,
            "{spec} {d:?}"
        );
        if t <= 60.0 {
            // Grazing halos may reach across a small surface; steeper ones do not.
            assert!(
                tiled.largest_part < s.facet_count(),
                "{spec} {d:?}: a tile holds all"
            );
        }
    }
}

/// The scan with holes at 4 × 4, 12 directions up to θ = 85°, where halos are longest.
#[test]
fn tiles_of_a_scan_with_holes_sum_to_the_whole() {
    let path = scan("sample-land.x3p");
    let dirs: Vec<(f64, f64)> = [30.0, 60.0, 75.0, 85.0]
        .iter()
        .flat_map(|&t| [0.0, 130.0, 250.0].map(|p| (t, p)))
        .collect();
    agree(
        path.to_str().unwrap(),
        BoundaryMode::None,
        Patches { nx: 4, ny: 4 },
        &dirs,
    );
}

/// A window's counted facets, and a finite patch's, tiled unevenly.
#[test]
fn tiles_of_a_window_and_a_finite_patch_sum_to_the_whole() {
    let dirs = [(0.0, 0.0), (45.0, 10.0), (80.0, 200.0), (88.0, 300.0)];
    agree(
        "gaussian:n=64,seed=4",
        BoundaryMode::Window { fraction: 0.5 },
        Patches { nx: 3, ny: 2 },
        &dirs,
    );
    agree(
        "gaussian:n=48,seed=2",
        BoundaryMode::None,
        Patches { nx: 5, ny: 1 },
        &dirs,
    );
}

/// A periodic surface, tiles finer than the grid, tiles with the raster: one line, exit 2.
#[test]
fn bad_tiles_are_refused_in_one_line() {
    for (args, says) in [
        (vec!["--periodic", "--tiles", "2x2"], "periodic"),
        (vec!["--tiles", "64x2"], "at least one cell"),
        (
            vec!["--tiles", "2x2", "--method", "raster"],
            "exact method alone",
        ),
        (vec!["--tiles", "2"], "K x L"),
    ] {
        let mut a = vec!["masking", "gaussian:n=32", "--theta", "60"];
        a.extend(args);
        let o = facetvis(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("--tiles") && err.contains(says), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}
