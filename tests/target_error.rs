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
    // The default surface meets 1.8·10⁻⁴ from 256², and 1.0·10⁻⁵ at 1024².
    for target in [1e-3, 5e-5] {
        let rec = sweep(&d.path().join(format!("{target}")), &format!("{target}"));
        let m = rec.error_model.as_ref().expect("the model is recorded");
        assert_eq!(m.target_error, target);
        assert!(m.predicted_error <= target * (1.0 + 1e-12), "{m:?}");
        // A run of five directions calibrates on all five.
        assert_eq!(m.calibration.len(), 5, "{m:?}");
        assert_eq!(rec.info.resolutions, vec![m.resolution]);
        if let (Some(c), Some(p)) = (m.c, m.p) {
            // Extrapolated: the envelope's prediction, at most one octave past the last
            // calibrated resolution, on or above the last three measured errors.
            let last = m.measured.last().unwrap().0;
            assert!(m.resolution <= 2 * last, "{m:?}");
            assert!((m.predicted_error - c * (m.resolution as f64).powf(-p)).abs() < 1e-15);
            for &(r, e) in &m.measured[m.measured.len() - 3..] {
                assert!(
                    c * (r as f64).powf(-p) >= e * (1.0 - 1e-12),
                    "{r}: {e} {m:?}"
                );
            }
        } else {
            // Measured: every calibrated resolution from the chosen one on met the target.
            assert!(m.measured.iter().any(|x| x.0 == m.resolution), "{m:?}");
            assert!(m
                .measured
                .iter()
                .filter(|x| x.0 >= m.resolution)
                .all(|x| x.1 <= target));
        }
        for r in rec.rows.iter().filter(|r| r.method == Method::Raster) {
            let e = rec
                .rows
                .iter()
                .find(|x| x.direction == r.direction && x.method == Method::Exact)
                .unwrap();
            let err = (r.g1.unwrap() - e.g1.unwrap()).abs();
            // Each row's own error, known from the exact row beside it, meets the target:
            // rows that missed it at the model's resolution were measured again finer.
            assert_eq!(r.measured_error, Some(err));
            assert!(err <= target, "θ {}: {err} > {target}", r.theta_deg);
            let res = r.resolution.unwrap();
            assert!(res >= m.resolution);
            if res == m.resolution {
                assert_eq!(r.predicted_error, Some(m.predicted_error));
            } else {
                assert_eq!(r.predicted_error, None);
            }
        }
        chosen.push(m.resolution);
    }
    assert!(
        chosen[1] > chosen[0],
        "a tighter target needs more pixels: {chosen:?}"
    );
}

/// The case on both real scans (holes, a finite patch): θ 0:85:5 × φ 0:315:45,
/// target 1e-4. Calibrated on 12 directions spread over the run (both ends of every azimuth
/// axis among them). A run of both methods holds every raster row within 1e-4 of the exact
/// one: the rows that miss it at the model's resolution are measured again finer. A run of
/// the raster alone takes the same model and resolution, and its rows, unchecked by the run,
/// meet 1e-4 too: the model predicts the run's largest error at 99 %, answering for its
/// estimate of the errors' spread from 12 directions, for grazing views that err more than the
/// rest, and extrapolating no faster a fall than R^-1.5 (`src/study/run_error.rs`).
fn every_row_of_a_sweep_meets_the_target(name: &str) {
    let d = tempfile::tempdir().unwrap();
    let scan = common::scan(name);
    let run = |method: &str| -> SweepRecord {
        let out = d.path().join(method);
        facetvis_ok(&[
            "sweep",
            scan.to_str().unwrap(),
            "--theta",
            "0:85:5",
            "--phi",
            "0:315:45",
            "--method",
            method,
            "--target-error",
            "1e-4",
            "--out",
            out.to_str().unwrap(),
        ]);
        serde_json::from_slice(&std::fs::read(out.join("sweep.json")).unwrap()).unwrap()
    };
    let rec = run("both");
    let m = rec.error_model.as_ref().unwrap();
    assert_eq!(m.calibration.len(), 12);
    for phi in [0.0, 180.0] {
        assert!(m
            .calibration
            .iter()
            .any(|c| c.phi_deg == phi && c.theta_deg == 85.0));
    }
    let raster: Vec<_> = rec
        .rows
        .iter()
        .filter(|r| r.method == Method::Raster)
        .collect();
    assert_eq!(raster.len(), 18 * 8);
    for r in &raster {
        let err = r.measured_error.unwrap();
        assert!(
            err <= 1e-4,
            "{name} ({}, {}): {err}",
            r.theta_deg,
            r.phi_deg
        );
    }
    let only = run("raster");
    assert_eq!(only.error_model.as_ref().unwrap().resolution, m.resolution);
    assert_eq!(only.rows.len(), 18 * 8);
    for r in &only.rows {
        let e = rec
            .rows
            .iter()
            .find(|x| x.direction == r.direction && x.method == Method::Exact)
            .unwrap();
        assert_eq!(r.resolution, Some(m.resolution));
        assert_eq!(r.measured_error, None);
        let err = (r.g1.unwrap() - e.g1.unwrap()).abs();
        assert!(
            err <= 1e-4,
            "{name}, raster alone ({}, {}): {err}",
            r.theta_deg,
            r.phi_deg
        );
    }
}

/// With the half-normal factor for a known spread (3.96), 0 rows missed 1e-4 here; at pixel
/// centres, with the largest calibration error deciding, 21 did.
#[test]
fn every_row_of_a_sweep_of_sample_land_meets_the_target() {
    every_row_of_a_sweep_meets_the_target("sample-land.x3p");
}

/// With the half-normal factor for a known spread (3.96, R = 1232), the raster alone missed
/// 1e-4 on one row, by 1.03·10⁻⁴ at (85°, 225°).
#[test]
fn every_row_of_a_sweep_of_x3p_2_meets_the_target() {
    every_row_of_a_sweep_meets_the_target("x3p-2.x3p");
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
            "does not fall to it by R = 4096",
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

/// `--method auto` measures a sweep by whichever method the target's calibration predicts
/// faster, and says which and why: the raster on a 524 k-facet Gaussian (exact about 0.15 s a
/// direction, the raster at the target's small resolution a few ms). On a 512-facet one both
/// take under a millisecond (exact 0.43 ms against 0.61 ms here when idle, but the other tests
/// running beside it have turned that round), so there the choice is held to the costs it
/// recorded; `error_model.rs` tests the rule itself. Without a target it is refused, and
/// commands that do not choose refuse it.
#[test]
fn method_auto_picks_the_faster_method_for_the_target() {
    let d = tempfile::tempdir().unwrap();
    for (spec, expect) in [
        ("gaussian:n=512,seed=3", Some(Method::Raster)),
        ("gaussian:n=16,seed=3", None),
    ] {
        let out = d.path().join(spec.replace([':', '=', ','], "_"));
        let o = facetvis_ok(&[
            "sweep",
            spec,
            "--theta",
            "0:80:20",
            "--phi",
            "0,90",
            "--method",
            "auto",
            "--target-error",
            "1e-3",
            "--out",
            out.to_str().unwrap(),
        ]);
        let table = String::from_utf8_lossy(&o.stdout);
        let rec: SweepRecord =
            serde_json::from_slice(&std::fs::read(out.join("sweep.json")).unwrap()).unwrap();
        let c = rec.method_choice.expect("the choice is recorded");
        if let Some(want) = expect {
            assert_eq!(c.chosen, want, "{spec}: {c:?}");
        }
        // The choice the run reports, its recorded costs and its rows agree.
        let want = c.chosen;
        assert!(
            c.exact_seconds > 0.0 && c.raster_seconds > 0.0,
            "{spec}: {c:?}"
        );
        assert!(
            table.contains(&format!("method auto: {}", want.name())),
            "{table}"
        );
        let faster = match want {
            Method::Raster => c.raster_seconds < c.exact_seconds,
            Method::Exact => c.exact_seconds <= c.raster_seconds,
        };
        assert!(faster, "{spec}: {c:?}");
        assert_eq!(rec.rows.len(), 10, "one row a direction");
        assert!(rec.rows.iter().all(|r| r.method == want));
    }
    for (args, want) in [
        (
            vec!["masking", "--theta", "30", "--method", "auto"],
            "--method auto: chooses the faster method for a target error: give one",
        ),
        (
            vec!["normals", "--theta", "30", "--method", "auto"],
            "only masking and sweep choose a method",
        ),
    ] {
        let o = facetvis(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want) && err.lines().count() == 1, "{err}");
    }
    // masking reports the chosen method's row.
    let rows = json_lines(&facetvis_ok(&[
        "masking",
        "gaussian:n=512,seed=3",
        "--theta",
        "60",
        "--method",
        "auto",
        "--target-error",
        "1e-3",
        "--json",
    ]));
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["method"], "raster");
    assert!(rows[0]["predicted_error"].as_f64().unwrap() <= 1e-3);
}

/// A raster-only run says that its rows carry the prediction only; a run of both methods
/// says what each row measured.
#[test]
fn a_raster_only_run_says_its_rows_are_not_measured() {
    let d = tempfile::tempdir().unwrap();
    for (method, want) in [
        ("raster", "the rows are not measured against exact"),
        ("both", "; measured on 4 rows: largest"),
    ] {
        let out = d.path().join(method);
        let o = facetvis_ok(&[
            "sweep",
            "gaussian:n=32,seed=3",
            "--theta",
            "20,40,60,75",
            "--phi",
            "30",
            "--method",
            method,
            "--target-error",
            "1e-2",
            "--out",
            out.to_str().unwrap(),
        ]);
        let table = String::from_utf8_lossy(&o.stdout);
        let line = table
            .lines()
            .find(|l| l.starts_with("target |ΔG1|"))
            .expect("the target's line");
        assert!(line.contains(want), "{method}: {line}");
    }
}
