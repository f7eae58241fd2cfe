//! Coarse grids, whose cells span hundreds of pixels: 0.4.0 through 0.5.1 counted a
//! single direction of them wrong by up to 90 % with no warning (two facets' pixels shared a
//! 32-bit word in the strips, 16 bits each, and a facet of over 65535 pixels carried into its
//! neighbour). Every case the issue reported, within the raster's proven bound of exact, by
//! the strategy each direction is counted with by default, single and batched. These tests
//! need a Vulkan driver.

mod common;

use common::bound::{proven_bound, snapping};
use common::gpu;
use facetvis::direction::Direction;
use facetvis::raster::Rasterizer;
use facetvis::surface::spec::{load, LoadOptions};
use facetvis::surface::Surface;
use facetvis_oracle::{visible_areas, Boundary};

/// Asserts that `s` seen from (θ, φ) at `resolution` is within the proven bound of exact,
/// counted by the default strategy alone and in a sweep's batch.
fn assert_within_bound(name: &str, s: &Surface, (t, p): (f64, f64), resolution: u32) {
    let omega = Direction::new(t, p).unwrap().omega();
    let exact = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap();
    let g_exact = exact.g1().unwrap();
    let mut r = Rasterizer::of_surface(gpu(), s, Boundary::None).unwrap();
    let c = r.count(omega, resolution).unwrap();
    let bound = proven_bound(s, &c.view, &exact, snapping(c.mode, &c.view));
    let g = c.visible_area() / c.view.projected_area;
    let err = (g - g_exact).abs();
    assert!(
        err <= bound,
        "{name} θ {t} φ {p} at {resolution}² by {:?}: G1 {g:.9} against {g_exact:.9}, \
         |ΔG1| {err:.3e} > bound {bound:.3e}",
        c.mode
    );
    let batched = r.count_totals(&[omega, omega], resolution).unwrap();
    for b in batched {
        let g = b.visible_area() / b.projected_area;
        let err = (g - g_exact).abs();
        assert!(
            err <= bound,
            "{name} θ {t} φ {p} at {resolution}², batched: |ΔG1| {err:.3e} > {bound:.3e}"
        );
    }
}

/// The table: `gaussian:n=N,alpha=0.5` at (45°, 30°), every (N, R) that was off by
/// 0.6–0.9, and the resolutions either side of each.
#[test]
fn coarse_gaussians_are_within_the_proven_bound_at_every_resolution() {
    for (n, resolutions) in [
        (2, &[512, 1024, 2048, 4096][..]),
        (4, &[1024, 2048, 4096, 8192][..]),
        (8, &[2048, 4096, 8192][..]),
        (16, &[4096, 8192][..]),
        (32, &[8192, 16384][..]),
    ] {
        let spec = format!("gaussian:n={n},alpha=0.5");
        let s = load(Some(&spec), &LoadOptions::default()).unwrap();
        for &res in resolutions {
            assert_within_bound(&spec, &s, (45.0, 30.0), res);
        }
    }
}

/// A 9 × 9-point V-groove written by hand as an OBJ (heights 0, 1, 0, 1, … along x, a unit
/// spacing), read as a user's file is: 0.5.1 gave G1 0.2227 at θ = 0 for 1.
pub fn vgroove_obj(dir: &std::path::Path) -> std::path::PathBuf {
    let n = 9;
    let mut obj = String::new();
    for j in 0..n {
        for i in 0..n {
            obj += &format!("v {i} {j} {}\n", i % 2);
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i + 1;
            obj += &format!(
                "f {a} {} {}\nf {a} {} {}\n",
                a + 1,
                a + n + 1,
                a + n + 1,
                a + n
            );
        }
    }
    let path = dir.join("vgroove-9x9.obj");
    std::fs::write(&path, obj).unwrap();
    path
}

#[test]
fn a_hand_written_vgroove_obj_is_within_the_proven_bound() {
    let dir = tempfile::tempdir().unwrap();
    let path = vgroove_obj(dir.path());
    let s = load(path.to_str(), &LoadOptions::default()).unwrap();
    for dir in [(0.0, 0.0), (30.0, 0.0), (45.0, 0.0), (60.0, 45.0)] {
        for res in [1024, 4096, 8192] {
            assert_within_bound("vgroove OBJ", &s, dir, res);
        }
    }
}

/// The raster's own figures on coarse grids: `study` fits its error as a power law that
/// falls (p > 0.8) on `gaussian:n=N` for N = 2 to 64. Before the coarse grids were drawn
/// refined (`facetvis::raster::refine`), the kernels snapped their large cells to 1/8–1/32
/// pixel and the error stopped falling (N = 2: 3–8·10⁻⁵ rms from 1024² to 4096²); before the
/// fit went through each resolution's rms, a direction counted exactly at one resolution
/// flattened it to p = 0.26.
#[test]
fn study_fits_a_falling_power_law_on_coarse_grids() {
    use facetvis::boundary::BoundaryMode;
    use facetvis::study::progress::Silent;
    use facetvis::study::resolution::{run, StudyConfig};
    let cfg = StudyConfig {
        thetas: vec![17.0, 51.0, 85.0],
        phis: vec![0.0, 45.0, 90.0, 135.0],
        resolutions: vec![256, 512, 1024, 2048, 4096],
        boundary: BoundaryMode::None,
        target_error: None,
    };
    for n in [2, 3, 4, 8, 16, 64] {
        let spec = format!("gaussian:n={n},alpha=0.5");
        let s = load(Some(&spec), &LoadOptions::default()).unwrap();
        let rec = run(&s, &spec, &cfg, gpu(), &Silent).unwrap();
        let p = rec.summary.p.expect("a fit");
        println!("{spec}: |ΔG1| ∝ R^-{p:.3}");
        assert!(p > 0.8, "{spec}: |ΔG1| ∝ R^-{p:.3}");
    }
}

/// `--target-error 1e-4` with the raster alone on the 144-direction sweep (θ 0:85:5 × φ
/// 0:315:45): the model alone missed it on `gaussian:n=3` (1.31·10⁻⁴ at 15°/90°, on the
/// grid's axis, where the pixel rows line up with the cells' edges and err together) and on
/// `n=4` (1.24·10⁻⁴ at 10°/0°). With `--estimate`, a row whose estimate exceeds the target is
/// measured again finer, and every row meets it, held here against the exact oracle.
#[test]
fn a_raster_only_target_with_estimates_is_met_on_every_row() {
    use facetvis::study::sweep::SweepRecord;
    for n in [3, 4] {
        let spec = format!("gaussian:n={n},alpha=0.5");
        let d = tempfile::tempdir().unwrap();
        common::facetvis_ok(&[
            "sweep",
            &spec,
            "--theta",
            "0:85:5",
            "--phi",
            "0:315:45",
            "--method",
            "raster",
            "--target-error",
            "1e-4",
            "--estimate",
            "--out",
            d.path().to_str().unwrap(),
        ]);
        let rec: SweepRecord =
            serde_json::from_slice(&std::fs::read(d.path().join("sweep.json")).unwrap()).unwrap();
        let chosen = rec.error_model.as_ref().unwrap().resolution;
        let s = load(Some(&spec), &LoadOptions::default()).unwrap();
        let mut refined = 0;
        for row in &rec.rows {
            let omega = Direction::new(row.theta_deg, row.phi_deg).unwrap().omega();
            let exact = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None)
                .unwrap()
                .g1()
                .unwrap();
            let err = (row.g1.unwrap() - exact).abs();
            assert!(
                err <= 1e-4,
                "{spec} θ {} φ {} at {:?}²: |ΔG1| {err:.3e} (estimated {:?})",
                row.theta_deg,
                row.phi_deg,
                row.resolution,
                row.estimated_error
            );
            assert!(row.estimated_error.is_some_and(|e| e <= 1e-4));
            refined += usize::from(row.resolution != Some(chosen));
        }
        println!("{spec}: R {chosen}, {refined} rows measured again finer");
        assert!(refined > 0, "{spec}: no row's estimate exceeded the target");
    }
}
