//! The a-posteriori estimate of the raster's error (`facetvis::raster::estimate`): over a
//! run of directions it follows the error actually made, held against the exact oracle, and
//! `masking --estimate` reports it. These tests need a Vulkan driver.

mod common;

use common::{facetvis_ok, gpu, json_lines};
use facetvis::direction::Direction;
use facetvis::raster::{estimate_with, Rasterizer};
use facetvis::surface::spec::{load, LoadOptions};
use facetvis_oracle::{visible_areas, Boundary};

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Over 56 directions of a rough surface, the estimates' rms lies within a factor 1.6 of the
/// errors' rms, measured against exact, and the estimate covers most errors at 3×: an
/// estimate that ignored the moved grid would give 0, one off by its √2 would fall outside.
#[test]
fn over_a_run_the_estimate_follows_the_error_made() {
    for (spec, res) in [
        ("gaussian:n=48,alpha=0.5", 512),
        ("gaussian:n=8,alpha=0.5", 1024),
    ] {
        let s = load(Some(spec), &LoadOptions::default()).unwrap();
        let mut r = Rasterizer::of_surface(gpu(), &s, Boundary::None).unwrap();
        let (mut errors, mut estimates) = (vec![], vec![]);
        for theta in [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0] {
            for phi in [0.0, 30.0, 75.0, 120.0, 165.0, 210.0, 255.0, 300.0] {
                let d = Direction::new(theta, phi).unwrap();
                let exact = visible_areas(&s.positions, &s.triangles, d.omega(), &Boundary::None)
                    .unwrap()
                    .g1()
                    .unwrap();
                let g1 = r.count(d.omega(), res).unwrap().total(0.0).g1();
                errors.push((g1.unwrap() - exact).abs());
                estimates.push(estimate_with(&mut r, d, res, g1).unwrap().unwrap());
            }
        }
        let ratio = rms(&estimates) / rms(&errors);
        let covered = errors
            .iter()
            .zip(&estimates)
            .filter(|(e, s)| **e <= 3.0 * **s)
            .count();
        println!(
            "{spec} at {res}²: rms error {:.2e}, estimate/error {ratio:.2}, {covered} of {} within 3×",
            rms(&errors),
            errors.len()
        );
        assert!(
            (1.0 / 1.6..=1.6).contains(&ratio),
            "{spec}: ratio {ratio:.2}"
        );
        assert!(
            covered * 4 >= errors.len() * 3,
            "{spec}: {covered} within 3×"
        );
    }
}

/// `masking --estimate` gives the raster row an estimated error, near its actual one, and
/// says nothing of an estimate on the exact row.
#[test]
fn masking_reports_the_estimate_on_the_raster_row() {
    let o = facetvis_ok(&[
        "masking",
        "gaussian:n=16,alpha=0.5",
        "--theta",
        "50",
        "--phi",
        "20",
        "--method",
        "both",
        "--resolution",
        "1024",
        "--estimate",
        "--json",
    ]);
    let rows = json_lines(&o);
    assert_eq!(rows.len(), 2);
    assert!(rows[0].get("estimated_error").is_none(), "{}", rows[0]);
    let e = rows[1]["estimated_error"].as_f64().unwrap();
    let err = (rows[1]["g1"].as_f64().unwrap() - rows[0]["g1"].as_f64().unwrap()).abs();
    assert!(e > 0.0 && e < 1e-3, "estimate {e:.2e}");
    assert!(err < 20.0 * e, "error {err:.2e} against estimate {e:.2e}");
}
