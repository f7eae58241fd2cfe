//! The command line end to end: outputs and the bad-input contract (one line, exit code 2).

mod common;

use common::{facetvis, json_lines};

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
    let rows = json_lines(&o);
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
