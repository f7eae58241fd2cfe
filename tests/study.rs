//! Sweeps, studies, shards and batches end to end on small surfaces: outputs parsed back and
//! checked against the oracle; plots are valid PNGs of the expected size.

mod common;

use std::path::Path;
use std::process::Command;

use common::{facetvis_ok as facetvis, gpu};
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::method::Method;
use facetvis::study::resolution::StudyRecord;
use facetvis::study::sweep::{SweepRecord, SweepRow};
use facetvis::surface::spec::{load, LoadOptions};

const SURFACE: &str = "gaussian:n=16,alpha=0.6,corr=0.15,seed=3";

fn record(dir: &Path) -> SweepRecord {
    serde_json::from_slice(&std::fs::read(dir.join("sweep.json")).unwrap()).unwrap()
}

fn assert_png(p: &Path) {
    let img = image::open(p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
    assert_eq!(
        (img.width(), img.height()),
        facetvis::report::plot::SIZE,
        "{p:?}"
    );
}

/// Rows without their timings, for comparing runs.
fn values(rows: &[SweepRow]) -> Vec<SweepRow> {
    rows.iter()
        .map(|r| SweepRow {
            seconds: 0.0,
            ..r.clone()
        })
        .collect()
}

#[test]
fn sweep_writes_csv_json_and_plot_that_agree_with_the_oracle() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    let o = facetvis(&[
        "sweep",
        SURFACE,
        "--theta",
        "0:60:30",
        "--phi",
        "0,90",
        "--method",
        "both",
        "--resolution",
        "512",
        "--periodic",
        "--out",
        out.to_str().unwrap(),
    ]);
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(
        table.contains("exact %") && table.contains("raster %") && table.contains("zenith"),
        "{table}"
    );
    let rec = record(&out);
    assert_eq!(rec.rows.len(), 3 * 2 * 2);
    assert_eq!(rec.info.surface.surface, SURFACE);
    assert_eq!(rec.info.surface.sha256.len(), 64);
    assert_eq!(rec.info.boundary, BoundaryMode::Periodic);
    assert_eq!(rec.info.resolutions, vec![512]);
    assert!(rec.info.adapter.is_some() && !rec.info.facetvis_version.is_empty());
    // CSV parses back to the same rows.
    let mut rd = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let csv_rows: Vec<SweepRow> = rd.deserialize().map(|r| r.unwrap()).collect();
    assert_eq!(csv_rows, rec.rows);
    assert_png(&out.join("sweep.png"));
    // Exact rows are the oracle's values; raster rows are close to them.
    let s = load(Some(SURFACE), &LoadOptions::default()).unwrap();
    let b = BoundaryMode::Periodic.resolve(&s, SURFACE).unwrap();
    for pair in rec.rows.chunks(2) {
        let (e, r) = (&pair[0], &pair[1]);
        assert_eq!((e.method, r.method), (Method::Exact, Method::Raster));
        let dir = Direction::new(e.theta_deg, e.phi_deg).unwrap();
        let v =
            facetvis_oracle::visible_areas(&s.positions, &s.triangles, dir.omega(), &b).unwrap();
        assert_eq!(e.g1, v.g1());
        assert!(
            (r.g1.unwrap() - e.g1.unwrap()).abs() < 5e-3,
            "{r:?} vs {e:?}"
        );
        // Periodic heightfield: the mesh's own Smith prediction equals G1 identically.
        assert!((e.smith_mesh - e.g1.unwrap()).abs() < 1e-9, "{e:?}");
    }
}

/// An azimuthal sweep of 12 φ: the legend fits in the plot (it once had an entry per φ and
/// series, 48 here, running off the image's top and bottom edges), so the image's edges stay
/// blank.
#[test]
fn a_sweep_of_many_azimuths_keeps_its_legend_inside_the_plot() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    facetvis(&[
        "sweep",
        SURFACE,
        "--theta",
        "70",
        "--phi",
        "0:330:30",
        "--method",
        "exact",
        "--out",
        out.to_str().unwrap(),
    ]);
    let img = image::open(out.join("sweep.png")).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    for y in (0..6).chain(h - 6..h) {
        for x in 0..w {
            assert_eq!(
                img.get_pixel(x, y).0,
                [255, 255, 255],
                "pixel ({x}, {y}) is drawn on"
            );
        }
    }
}

#[test]
fn shards_merge_into_the_unsharded_sweep() {
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    let parts = d.path().join("parts");
    let args = |out: &Path| -> Vec<String> {
        [
            "sweep",
            SURFACE,
            "--theta",
            "0:80:20",
            "--phi",
            "0,45",
            "--method",
            "exact",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let a: Vec<String> = args(&whole);
    facetvis(&a.iter().map(String::as_str).collect::<Vec<_>>());
    for i in 0..3 {
        let mut a = args(&parts);
        a.extend(["--shard".to_string(), format!("{i}/3")]);
        facetvis(&a.iter().map(String::as_str).collect::<Vec<_>>());
    }
    assert!(
        !parts.join("sweep.json").exists(),
        "a shard alone must not look finished"
    );
    facetvis(&["merge", parts.to_str().unwrap()]);
    let (w, m) = (record(&whole), record(&parts));
    assert_eq!(m.info, w.info);
    assert_eq!(values(&m.rows), values(&w.rows));
    assert_png(&parts.join("sweep.png"));
    // A missing shard is refused with a one-line error.
    std::fs::remove_file(parts.join("shard-1-of-3.json")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_facetvis"))
        .args(["merge", parts.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("2 of 3 shards present; missing shard 1") && err.contains("--array=1"),
        "{err}"
    );
}

#[test]
fn study_reports_errors_fit_and_target() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("st");
    let o = facetvis(&[
        "study",
        SURFACE,
        "--theta",
        "40,70",
        "--phi",
        "0",
        // Resolutions the compute kernels draw this periodic surface at: from 512² its cells
        // are past what they draw with copies, and the fixed-function pipeline, which samples
        // pixel centres, draws it, with errors of 2–3·10⁻⁴ where the kernels' fall to 6·10⁻⁵.
        "--resolutions",
        "32,64,128,256",
        "--periodic",
        "--target-error",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("fit:") && text.contains("target"), "{text}");
    let rec: StudyRecord =
        serde_json::from_slice(&std::fs::read(out.join("study.json")).unwrap()).unwrap();
    assert_eq!(rec.rows.len(), 2 * 4);
    let s = load(Some(SURFACE), &LoadOptions::default()).unwrap();
    let b = BoundaryMode::Periodic.resolve(&s, SURFACE).unwrap();
    for r in &rec.rows {
        let v = facetvis_oracle::visible_areas(
            &s.positions,
            &s.triangles,
            Direction::new(r.theta_deg, r.phi_deg).unwrap().omega(),
            &b,
        )
        .unwrap();
        assert_eq!(Some(r.g1_exact), v.g1());
        // The raster value recorded is what the raster gives for this direction and
        // resolution, measured again here through the library; its error is within the
        // raster's proven bound (tests/raster.rs).
        let mut ras = facetvis::raster::Rasterizer::of_surface(gpu(), &s, b).unwrap();
        let c = ras
            .count(
                Direction::new(r.theta_deg, r.phi_deg).unwrap().omega(),
                r.resolution,
            )
            .unwrap();
        assert_eq!(r.g1_raster, c.visible_area() / c.view.projected_area);
        let px = c.view.grid.pixel_side();
        let l: f64 = v.visible_boundary.iter().sum();
        let e: f64 = v.visible_edges.iter().map(|&k| k as f64).sum();
        assert!(r.abs_error <= (px * l + 2.0 * px * px * e) / v.projected_area);
        assert!(r.raster_seconds > 0.0 && r.exact_seconds > 0.0);
    }
    let p = rec.summary.p.expect("a fit");
    assert!(p > 0.3 && p < 3.0, "error ∝ R^-{p}");
    let worst_at = |res: u32| {
        rec.summary
            .per_resolution
            .iter()
            .find(|x| x.0 == res)
            .unwrap()
            .1
    };
    assert!(worst_at(256) < worst_at(32));
    if let Some(r) = rec.summary.resolution_for_target {
        assert!(worst_at(r) <= 0.01);
    }
    let mut rd = csv::Reader::from_path(out.join("study.csv")).unwrap();
    assert_eq!(
        rd.deserialize::<facetvis::study::resolution::StudyRow>()
            .count(),
        rec.rows.len()
    );
    assert_png(&out.join("study_error.png"));
    assert_png(&out.join("study_tradeoff.png"));
}

#[test]
fn an_interrupted_batch_resumes_without_redoing_finished_work() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("batch.toml");
    std::fs::write(
        &file,
        format!(
            r#"
out = "{out}"

[[sweep]]
name = "first"
surface = "{SURFACE}"
theta = "0:60:30"
method = "exact"
boundary = "periodic"

[[sweep]]
name = "second"
surface = "vgroove:slope=45,periods=4"
theta = "10,50"
phi = "0,30"
method = "both"
resolution = 256
boundary = "window"
window = 0.5
"#,
            out = d.path().join("out").display()
        ),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    // Interrupted after one job (as a cluster time limit would).
    let o = facetvis(&["batch", f, "--limit", "1"]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("done     first") && text.contains("deferred second"),
        "{text}"
    );
    let first = d.path().join("out/first/sweep.json");
    let stamp = std::fs::metadata(&first).unwrap().modified().unwrap();
    let bytes = std::fs::read(&first).unwrap();
    assert!(!d.path().join("out/second").exists());
    // The rerun skips the finished job and completes the other.
    let o = facetvis(&["batch", f]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("finished first (skipped)") && text.contains("done     second"),
        "{text}"
    );
    assert_eq!(
        std::fs::metadata(&first).unwrap().modified().unwrap(),
        stamp
    );
    assert_eq!(std::fs::read(&first).unwrap(), bytes);
    // It ends with the same files as an uninterrupted run.
    let fresh = d.path().join("fresh");
    facetvis(&["batch", f, "--out", fresh.to_str().unwrap()]);
    for job in ["first", "second"] {
        let mut a: Vec<_> = std::fs::read_dir(d.path().join("out").join(job))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        let mut b: Vec<_> = std::fs::read_dir(fresh.join(job))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
        let (x, y) = (
            record(&d.path().join("out").join(job)),
            record(&fresh.join(job)),
        );
        assert_eq!(x.info, y.info);
        assert_eq!(values(&x.rows), values(&y.rows));
    }
    // Nothing half-written: no temporary files are left.
    for e in walk(d.path()) {
        let n = e.file_name().unwrap().to_string_lossy().to_string();
        assert!(!n.starts_with(".tmp"), "left behind: {e:?}");
    }
}

fn walk(p: &Path) -> Vec<std::path::PathBuf> {
    let mut v = vec![];
    for e in std::fs::read_dir(p).unwrap().flatten() {
        let q = e.path();
        if q.is_dir() {
            v.extend(walk(&q));
        } else {
            v.push(q);
        }
    }
    v
}

#[test]
fn unwritable_output_folders_are_refused_before_any_work() {
    let d = tempfile::tempdir().unwrap();
    let blocker = d.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let out = blocker.join("sub");
    let o = Command::new(env!("CARGO_BIN_EXE_facetvis"))
        .args([
            "sweep",
            "flat:n=2",
            "--theta",
            "10",
            "--method",
            "exact",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("output folder"), "{err}");
}

#[test]
fn batch_studies_get_the_same_checks_as_the_command_line() {
    let d = tempfile::tempdir().unwrap();
    for (bad, problem) in [
        (
            "resolutions = []",
            "job s: resolutions: give at least one resolution",
        ),
        (
            "resolutions = [256]\ntarget_error = -1.0",
            "job s: target_error = -1: must be a positive number",
        ),
        (
            "resolutions = [256]\nboundary = \"none\"\nwindow = 0.5",
            "job s: boundary = none: a window fraction is set",
        ),
    ] {
        let f = d.path().join("b.toml");
        std::fs::write(
            &f,
            format!("[[study]]\nname = \"s\"\nsurface = \"flat:n=2\"\ntheta = \"30\"\n{bad}\n"),
        )
        .unwrap();
        let o = common::facetvis(&[
            "batch",
            f.to_str().unwrap(),
            "--out",
            d.path().join("o").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(problem) && err.lines().count() == 1,
            "{bad}: {err}"
        );
    }
}
