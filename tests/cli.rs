//! The command line end to end: outputs and the bad-input contract (one line, exit code 2).

use std::path::Path;
use std::process::{Command, Output};

fn facetvis(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facetvis"))
        .args(args)
        .env("NODEVICE_SELECT", "1")
        .output()
        .unwrap()
}

/// Asserts a one-line error naming `input` and containing `problem`, with exit code 2.
fn assert_bad(args: &[&str], input: &str, problem: &str) {
    let o = facetvis(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(o.stdout.is_empty(), "{args:?} printed output");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err}");
    assert!(
        lines[0].contains(input) && lines[0].contains(problem),
        "{args:?}: {err}"
    );
    assert!(!err.contains("panicked"));
}

fn file(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn bad_inputs_get_one_line_and_exit_code_2() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().to_str().unwrap().to_string();
    let missing = d.path().join("nope.obj").to_str().unwrap().to_string();
    assert_bad(&["info", &missing], &missing, "no such file");
    assert_bad(&["info", &dir], &dir, "is a directory");
    let empty = file(d.path(), "empty.obj", b"");
    assert_bad(&["info", &empty], &empty, "empty");
    let garbage = file(
        d.path(),
        "garbage.obj",
        &[0xff, 0xfe, 0x00, 0x9c, 0x42, 0x13, 0x37, 0x0a, 0xff],
    );
    assert_bad(&["info", &garbage], &garbage, "OBJ");
    let text = file(d.path(), "text.obj", b"hello world\nthis is not a mesh\n");
    assert_bad(&["info", &text], &text, "no faces");
    let oob = file(d.path(), "oob.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    assert_bad(&["info", &oob], &oob, "OBJ");
    let nan = file(
        d.path(),
        "nan.obj",
        b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_bad(&["info", &nan], &nan, "NaN or infinite");
    let inf = file(
        d.path(),
        "inf.obj",
        b"v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_bad(&["info", &inf], &inf, "NaN or infinite");
    let nofaces = file(d.path(), "verts.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    assert_bad(&["info", &nofaces], &nofaces, "no faces");
    let rgb = d.path().join("rgb.png");
    image::RgbImage::new(3, 3).save(&rgb).unwrap();
    let rgb = rgb.to_str().unwrap().to_string();
    assert_bad(&["info", &rgb], &rgb, "grayscale");
    let badpng = file(d.path(), "bad.png", b"\x89PNG\r\n\x1a\nnot really");
    assert_bad(&["info", &badpng], &badpng, "heightmap");
    assert_bad(
        &["info", "gaussian:n=16,sigma=2"],
        "gaussian:n=16,sigma=2",
        "unknown key 'sigma'",
    );
    assert_bad(&["info", "flat:n=-3"], "flat:n=-3", "n=-3");
    assert_bad(
        &["info", "vgroove:slope=abc,periods=2"],
        "vgroove:slope=abc,periods=2",
        "slope=abc",
    );
    assert_bad(&["info", "wobbly:n=3"], "wobbly:n=3", "not a generator");
    assert_bad(
        &["masking", "flat:n=2", "--theta", "90"],
        "--theta 90",
        "[0, 90)",
    );
    assert_bad(
        &["masking", "flat:n=2", "--theta", "-5"],
        "--theta -5",
        "[0, 90)",
    );
    assert_bad(
        &["masking", "flat:n=2", "--theta", "10", "--window", "1.5"],
        "--window 1.5",
        "(0, 1]",
    );
    let tri = file(d.path(), "tri.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert_bad(
        &["masking", &tri, "--theta", "10", "--periodic"],
        &tri,
        "no period",
    );
    assert_bad(
        &["info", &tri, "--spacing", "0,1"],
        "--spacing 0,1",
        "positive",
    );
}

#[test]
fn info_reports_the_surface() {
    let o = facetvis(&["info", "gaussian:n=32,alpha=0.3,corr=0.1,seed=3", "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["facets"], 2048);
    assert_eq!(v["heightfield"], true);
    assert_eq!(v["periodic"], true);
    let a = v["slopes"]["alpha"].as_f64().unwrap();
    assert!(a > 0.2 && a < 0.35, "realized α {a}");
    // The default surface when none is named.
    let o = facetvis(&["info"]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("gaussian:") && text.contains("32768"),
        "{text}"
    );
}

#[test]
fn masking_json_carries_the_contract_fields() {
    let o = facetvis(&[
        "masking",
        "vgroove:slope=45,periods=4",
        "--theta",
        "60",
        "--phi",
        "0",
        "--periodic",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1);
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!(v["method"], "exact");
    assert_eq!(v["theta_deg"], 60.0);
    assert_eq!(v["phi_deg"], 0.0);
    for k in [
        "g1",
        "visible_area",
        "projected_area",
        "seconds",
        "error_bound",
    ] {
        assert!(v[k].is_number(), "{k} missing in {v}");
    }
    let want = facetvis::surface::generate::VGroove::closed_form_g1(45.0, 60.0, 0.0);
    assert!((v["g1"].as_f64().unwrap() - want).abs() < 1e-12);
}

#[test]
fn both_methods_print_one_line_each_with_their_fields() {
    let o = facetvis(&[
        "masking",
        "gaussian:n=16,seed=2",
        "--theta",
        "45",
        "--phi",
        "30",
        "--method",
        "both",
        "--resolution",
        "512",
        "--periodic",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["method"], "exact");
    assert_eq!(rows[1]["method"], "raster");
    assert_eq!(rows[1]["resolution"], 512);
    assert!(rows[1]["adapter"].as_str().is_some_and(|a| !a.is_empty()));
    assert!(rows[1].get("error_bound").is_none());
    let (ge, gr) = (
        rows[0]["g1"].as_f64().unwrap(),
        rows[1]["g1"].as_f64().unwrap(),
    );
    assert!((ge - gr).abs() < 0.01, "exact {ge} vs raster {gr}");
    let (pe, pr) = (
        rows[0]["projected_area"].as_f64().unwrap(),
        rows[1]["projected_area"].as_f64().unwrap(),
    );
    assert!(
        (pe - pr).abs() <= 1e-9 * pe,
        "both methods share the analytic denominator: {pe} vs {pr}"
    );
}

#[test]
fn raster_errors_name_the_adapter_problem() {
    // No Vulkan driver: the loader finds no ICD.
    let o = Command::new(env!("CARGO_BIN_EXE_facetvis"))
        .args(["masking", "flat:n=2", "--theta", "10", "--method", "raster"])
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(
        err.lines()
            .filter(|l| l.starts_with("facetvis: error:"))
            .count(),
        1,
        "{err}"
    );
    assert!(
        err.contains("no Vulkan adapter") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
    assert_bad(
        &[
            "masking",
            "flat:n=2",
            "--theta",
            "10",
            "--method",
            "raster",
            "--adapter",
            "no-such-gpu",
        ],
        "--adapter no-such-gpu",
        "no such Vulkan adapter",
    );
    assert_bad(
        &[
            "masking",
            "flat:n=2",
            "--theta",
            "10",
            "--method",
            "raster",
            "--resolution",
            "0",
        ],
        "--resolution 0",
        "must lie in",
    );
}
