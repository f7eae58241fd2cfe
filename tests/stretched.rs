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
    let mut r = Rasterizer::of_mesh(gpu(), &s, Boundary::None).unwrap();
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

/// The reported case read as users bring it, an OBJ: a grid heightfield of 1025 × 5 points with
/// dx = 1/1024 and dy = 1 (cells of aspect 1:1024), heights 0.004·N(0, 1) from a fixed seed,
/// split along the main diagonal. `info` calls it a heightfield, and the exact method measures
/// it at every direction the report listed, where it used to refuse it as interpenetrating.
#[test]
fn a_needle_grid_read_from_obj_is_measured_not_refused() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (nx, ny) = (1025, 5);
    let mut obj = String::new();
    for j in 0..ny {
        for i in 0..nx {
            // Box–Muller: a standard normal height.
            let u: f64 = rng.random_range(f64::EPSILON..1.0);
            let v: f64 = rng.random_range(0.0..1.0);
            let z = 0.004 * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
            obj += &format!("v {} {} {z}\n", i as f64 / 1024.0, j as f64);
        }
    }
    let id = |i: usize, j: usize| j * nx + i + 1;
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            obj += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
        }
    }
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("needles.obj");
    std::fs::write(&p, obj).unwrap();
    let path = p.to_str().unwrap();
    let info = facetvis_ok(&["info", path, "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["heightfield"], true, "{info}");
    for (t, ph) in [(30.0, 45.0), (50.0, 137.0), (85.0, 95.0)] {
        let o = facetvis_ok(&[
            "masking",
            path,
            "--theta",
            &t.to_string(),
            "--phi",
            &ph.to_string(),
            "--json",
        ]);
        let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let g1 = m["g1"].as_f64().unwrap();
        assert!(g1 > 0.0 && g1 <= 1.0, "({t}°, {ph}°): {m}");
        assert!(m["g1_bound"].as_f64().unwrap() < 1e-6, "({t}°, {ph}°): {m}");
    }
}
