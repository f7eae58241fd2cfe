//! `--target-error E` for `masking` and `sweep`: the raster's resolution picked by an error
//! model measured on the surface against the exact method, reported in every row.

mod common;

use common::{facetvis, facetvis_ok, json_lines};
use facetvis::method::Method;
use facetvis::study::sweep::SweepRecord;

fn sweep(dir: &std::path::Path, target: &str) -> SweepRecord {
    facetvis_ok(&[
        "sweep",
        "--theta",
        "0:80:20",
        "--phi",
        "30",
        "--method",
        "both",
        "--periodic",
        "--target-error",
        target,
        "--out",
        dir.to_str().unwrap(),
    ]);
    serde_json::from_slice(&std::fs::read(dir.join("sweep.json")).unwrap()).unwrap()
}

#[test]
fn a_sweep_picks_its_resolution_from_the_measured_model_and_meets_the_target() {
    let d = tempfile::tempdir().unwrap();
    let mut chosen = vec![];
    for target in [1e-3, 2e-4] {
        let rec = sweep(&d.path().join(format!("{target}")), &format!("{target}"));
        let m = rec.error_model.as_ref().expect("the model is recorded");
        assert_eq!(m.target_error, target);
        assert!(
            m.predicted_error <= target && m.predicted_error > 0.0,
            "{m:?}"
        );
        assert_eq!(m.calibration.len(), 3, "0°, 40°, 80°");
        assert_eq!(rec.info.resolutions, vec![m.resolution]);
        let (c, p) = (m.c.unwrap(), m.p.unwrap());
        assert!((m.predicted_error - c * (m.resolution as f64).powf(-p)).abs() < 1e-15);
        // The envelope lies on or above what was measured.
        for &(r, e) in &m.measured {
            assert!(
                c * (r as f64).powf(-p) >= e * (1.0 - 1e-12),
                "{r}: {e} {m:?}"
            );
        }
        for r in rec.rows.iter().filter(|r| r.method == Method::Raster) {
            assert_eq!(r.resolution, Some(m.resolution));
            assert_eq!(r.predicted_error, Some(m.predicted_error));
            let e = rec
                .rows
                .iter()
                .find(|x| x.direction == r.direction && x.method == Method::Exact)
                .unwrap();
            let err = (r.g1.unwrap() - e.g1.unwrap()).abs();
            // A model, not a bound: on the calibrated directions the error stays within twice
            // the target (errors oscillate about the power law by less than that here).
            if m.calibration
                .iter()
                .any(|c| c.theta_deg == r.theta_deg && c.phi_deg == r.phi_deg)
            {
                assert!(err <= 2.0 * target, "θ {}: {err} > 2·{target}", r.theta_deg);
            }
        }
        chosen.push(m.resolution);
    }
    assert!(
        chosen[1] > chosen[0],
        "a tighter target needs more pixels: {chosen:?}"
    );
}

#[test]
fn masking_reports_the_chosen_resolution_and_the_predicted_error() {
    let o = facetvis_ok(&[
        "masking",
        "--theta",
        "75",
        "--periodic",
        "--method",
        "both",
        "--target-error",
        "3e-4",
        "--json",
    ]);
    let rows = json_lines(&o);
    let (e, r) = (&rows[0], &rows[1]);
    assert_eq!(r["method"], "raster");
    let predicted = r["predicted_error"].as_f64().unwrap();
    assert!(predicted <= 3e-4 && r["resolution"].as_u64().unwrap() >= 256);
    let err = (r["g1"].as_f64().unwrap() - e["g1"].as_f64().unwrap()).abs();
    assert!(err <= 6e-4, "{err}");
    assert!(
        e.get("predicted_error").is_none(),
        "the exact row predicts nothing"
    );
}

#[test]
fn a_target_without_the_raster_or_out_of_range_is_refused_on_one_line() {
    for (args, want) in [
        (
            vec![
                "masking",
                "--theta",
                "30",
                "--method",
                "raster",
                "--target-error",
                "0",
            ],
            "--target-error 0: must be a positive number",
        ),
        (
            vec![
                "sweep",
                "--theta",
                "30",
                "--method",
                "exact",
                "--target-error",
                "1e-3",
            ],
            "--target-error: picks the raster's resolution; the run has no raster method",
        ),
        (
            vec![
                "masking",
                "--theta",
                "30",
                "--method",
                "raster",
                "--target-error",
                "1e-12",
            ],
            "beyond 131072",
        ),
    ] {
        let o = facetvis(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(want) && err.lines().count() == 1,
            "{args:?}: {err}"
        );
    }
}
