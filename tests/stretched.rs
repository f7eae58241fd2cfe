//! Stretched scans: `sample-land.x3p` with its x or y spacing multiplied by 400, so that the
//! same heights sit on cells of 2.58 µm × 1.03 mm, as stylus and line-scan instruments write
//! them. The copy is made here by rewriting the increment in main.xml. Both methods measure it
//! as they measure the scan as it is: the oracle never refuses it, and the raster, whose
//! pixels follow the long thin facets, errs about as much as on the scan itself at the same
//! pixel count (with square pixels it erred 3.1e-3 and 6.7e-3 at (60°, 45°), 4096²).

mod common;

use std::path::{Path, PathBuf};

use common::{facetvis_ok, gpu, scan};
use facetvis::direction::Direction;
use facetvis::method::Method;
use facetvis::raster::Rasterizer;
use facetvis::study::sweep::SweepRecord;
use facetvis::surface::spec::{load, LoadOptions};
use facetvis_oracle::{visible_areas, Boundary};

/// `sample-land.x3p` with the `axis` ("CX" or "CY") increment multiplied by `k`, in `dir`.
fn stretched(dir: &Path, axis: &str, k: f64) -> PathBuf {
    common::stretch::stretched(&scan("sample-land.x3p"), dir, axis, k)
}

const DIRECTIONS: [(f64, f64); 3] = [(30.0, 0.0), (60.0, 45.0), (80.0, 135.0)];

/// Per direction: exact G1 with its bound, and the raster's |ΔG1| at `res`² with its proven
/// bound (a pixel is misassigned only where it meets a visible boundary).
fn measure(path: &Path, res: u32) -> Vec<(f64, f64, f64)> {
    let s = load(Some(path.to_str().unwrap()), &LoadOptions::default()).unwrap();
    let mut r = Rasterizer::new(gpu(), &s.positions, &s.triangles, Boundary::None).unwrap();
    DIRECTIONS
        .iter()
        .map(|&(t, p)| {
            let omega = Direction::new(t, p).unwrap().omega();
            let v = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None)
                .unwrap_or_else(|e| panic!("{} ({t}°, {p}°): {e}", path.display()));
            let g = v.g1().unwrap();
            let bound = v.g1_bound().unwrap();
            assert!(bound < 1e-7, "({t}°, {p}°): bound {bound:e}");
            let c = r.count(omega, res).unwrap();
            let gr = c.visible_area() / c.view.projected_area;
            let px = c.view.grid.pixel_side();
            let l: f64 = v.visible_boundary.iter().sum();
            let e: f64 = v.visible_edges.iter().map(|&k| k as f64).sum();
            let pixel_bound = (px * l + 2.0 * px * px * e) / v.projected_area;
            assert!(
                (gr - g).abs() <= pixel_bound + bound,
                "{} ({t}°, {p}°): raster {gr}, exact {g}, bound {pixel_bound:e}",
                path.display()
            );
            (g, bound, (gr - g).abs())
        })
        .collect()
}

#[test]
fn both_methods_measure_the_scan_stretched_400_times_in_either_axis() {
    let d = tempfile::tempdir().unwrap();
    let res = 2048;
    let plain = measure(&scan("sample-land.x3p"), res);
    let worst_plain = plain.iter().map(|m| m.2).fold(0.0, f64::max);
    for axis in ["CX", "CY"] {
        let got = measure(&stretched(d.path(), axis, 400.0), res);
        let worst = got.iter().map(|m| m.2).fold(0.0, f64::max);
        println!("{axis} × 400: largest |ΔG1| {worst:e}, as scanned {worst_plain:e}");
        // About the scan's own error at the same pixel count: measured 2.3e-4 (x) and 1.0e-4
        // (y) against 7.9e-5 as scanned, where square pixels erred by up to 6.7e-3.
        assert!(
            worst <= 5.0 * worst_plain.max(3e-5),
            "{axis}: {worst:e} against {worst_plain:e} as scanned"
        );
    }
}

#[test]
fn the_target_error_holds_on_the_stretched_scan() {
    let d = tempfile::tempdir().unwrap();
    let p = stretched(d.path(), "CY", 400.0);
    let out = d.path().join("sweep");
    facetvis_ok(&[
        "sweep",
        p.to_str().unwrap(),
        "--theta",
        "30,60,80",
        "--phi",
        "0,45,135",
        "--method",
        "both",
        "--target-error",
        "1e-3",
        "--out",
        out.to_str().unwrap(),
    ]);
    let rec: SweepRecord =
        serde_json::from_slice(&std::fs::read(out.join("sweep.json")).unwrap()).unwrap();
    let m = rec.error_model.as_ref().unwrap();
    assert!(m.predicted_error <= 1e-3, "{m:?}");
    for r in rec.rows.iter().filter(|r| r.method == Method::Raster) {
        let e = rec
            .rows
            .iter()
            .find(|x| x.direction == r.direction && x.method == Method::Exact)
            .unwrap();
        let err = (r.g1.unwrap() - e.g1.unwrap()).abs();
        assert!(
            err <= 1e-3,
            "({}°, {}°) at R = {}: |ΔG1| = {err:e}",
            r.theta_deg,
            r.phi_deg,
            m.resolution
        );
    }
}
