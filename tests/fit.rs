//! `facetvis fit`: fits that recover known truth (the optimiser alone is tested in
//! `study::fit`), outputs, the other commands drawing a fit's models, and bad input.

mod common;

use common::{facetvis, facetvis_ok, scan};
use facetvis::boundary::BoundaryMode;
use facetvis::method::Method;
use facetvis::study::fit::{run, FitConfig, FitRecord, ModelFit, Target};
use facetvis::study::model::{Distribution, Form};
use facetvis::study::normals::NormalBins;
use facetvis::study::progress::Silent;
use facetvis::surface::spec::{load, LoadOptions};

/// θ 0, 10, …, 80, 85 × φ 0, 60, 120, 180, 270: 50 directions, three azimuths modulo 180°
/// (what an anisotropic model needs), fewer than the default grid so that the tests stay short.
fn config(forms: &[Form], boundary: BoundaryMode) -> FitConfig {
    FitConfig {
        thetas: (0..9).map(|k| 10.0 * k as f64).chain([85.0]).collect(),
        phis: vec![0.0, 60.0, 120.0, 180.0, 270.0],
        method: Method::Exact,
        resolution: 1024,
        target_error: None,
        boundary,
        target: Target::G1,
        models: Distribution::ALL.to_vec(),
        forms: forms.to_vec(),
        bins: NormalBins {
            n_theta: 9,
            n_phi: 12,
        },
        patches: None,
    }
}

fn fit(spec: &str, cfg: &FitConfig) -> FitRecord {
    let s = load(Some(spec), &LoadOptions::default()).unwrap();
    run(&s, spec, cfg, None, &Silent).unwrap()
}

fn the(rec: &FitRecord, d: Distribution, f: Form) -> &ModelFit {
    rec.fits
        .iter()
        .find(|x| x.model == d && x.form == f)
        .unwrap()
}

/// Every fit ends no worse than the moment match it starts from, and converges.
fn never_worse_than_the_start(rec: &FitRecord) {
    for f in &rec.fits {
        assert!(
            f.misfit.rmse <= f.moment_matched.misfit.rmse,
            "{}: {} > start {}",
            f.label(),
            f.misfit.rmse,
            f.moment_matched.misfit.rmse
        );
        assert!(f.iterations > 0, "{}: {}", f.label(), f.stop);
    }
}

#[test]
fn beckmann_fits_a_periodic_gaussian_at_its_rms_slope() {
    // Smith–Beckmann is near exact on a Gaussian surface: the fitted α is √2 × the realized
    // RMS slope per axis. Measured here: within 0.4 % (α 0.5374 against 0.5397).
    let spec = "gaussian:n=256,alpha=0.5,corr=0.0625,seed=3";
    let rec = fit(spec, &config(&[Form::Isotropic], BoundaryMode::Periodic));
    let s = &rec.info.surface;
    let want = (s.rms_slope_x.powi(2) + s.rms_slope_y.powi(2)).sqrt();
    let got = the(&rec, Distribution::Beckmann, Form::Isotropic)
        .params
        .alpha
        .unwrap();
    assert!((got / want - 1.0).abs() < 0.03, "α {got} against {want}");
    // Beckmann fits better than GGX here, and the fitted GGX much better than GGX at
    // Beckmann's α (the convention of the sweep's columns).
    let (b, g) = (
        the(&rec, Distribution::Beckmann, Form::Isotropic),
        the(&rec, Distribution::Ggx, Form::Isotropic),
    );
    assert!(b.misfit.rmse < g.misfit.rmse);
    assert!(g.misfit.rmse < 0.5 * g.moment_matched.misfit.rmse, "{g:?}");
    never_worse_than_the_start(&rec);
}

#[test]
fn the_anisotropic_fit_finds_a_rotated_surface_s_axes() {
    // α_u = 0.4 along 30°, α_v = 0.4 × 0.03/0.12 = 0.1 across. Four azimuths modulo 180°
    // (three determine α(φ)); measured: ψ 30.0°, α_u/α_v 4.03.
    let spec = "gaussian:n=256,alpha=0.4,corr=0.03,corr_v=0.12,angle=30,seed=5";
    let mut cfg = config(&[Form::Anisotropic], BoundaryMode::Periodic);
    cfg.thetas = vec![30.0, 50.0, 65.0, 75.0, 85.0];
    cfg.phis = (0..8).map(|k| 45.0 * k as f64).collect();
    let rec = fit(spec, &cfg);
    let f = the(&rec, Distribution::Beckmann, Form::Anisotropic);
    let (au, av, psi) = (
        f.params.alpha_u.unwrap(),
        f.params.alpha_v.unwrap(),
        f.params.angle_deg.unwrap(),
    );
    assert!((psi - 30.0).abs() < 3.0, "ψ {psi}");
    assert!((au / av / 4.0 - 1.0).abs() < 0.05, "α_u/α_v {}", au / av);
    // GGX finds the same axes.
    let g = the(&rec, Distribution::Ggx, Form::Anisotropic);
    assert!((g.params.angle_deg.unwrap() - 30.0).abs() < 3.0, "{g:?}");
    never_worse_than_the_start(&rec);
}

#[test]
fn along_v_grooves_the_fitted_roughness_vanishes() {
    // The default grid, θ 0:85:5 × φ 0:330:30: a V-groove surface is cheap to measure. (On
    // θ every 10° the Beckmann α_v came out 0.06 ± 0.04: G1 of V-grooves is no Smith model, and
    // coarse θ leave α_v loosely bound.)
    let mut cfg = config(
        &[Form::Anisotropic, Form::Isotropic],
        BoundaryMode::Periodic,
    );
    cfg.thetas = (0..18).map(|k| 5.0 * k as f64).collect();
    cfg.phis = (0..12).map(|k| 30.0 * k as f64).collect();
    let rec = fit("vgroove:slope=30,periods=8", &cfg);
    for d in Distribution::ALL {
        let f = the(&rec, d, Form::Anisotropic);
        assert!(f.params.alpha_v.unwrap() < 0.02, "{f:?}");
        // The grooves run along y: u, the rough axis, is x (ψ 0° or, the same, 180°).
        let psi = f.params.angle_deg.unwrap();
        assert!(psi.min(180.0 - psi) < 1.0, "ψ {psi}");
    }
    never_worse_than_the_start(&rec);
}

#[test]
fn a_finite_patch_and_a_window_fit_too() {
    for b in [BoundaryMode::None, BoundaryMode::Window { fraction: 0.5 }] {
        let rec = fit(
            "gaussian:n=64,alpha=0.6,seed=2",
            &config(&[Form::Isotropic, Form::Anisotropic], b),
        );
        never_worse_than_the_start(&rec);
    }
}

#[test]
fn the_ndf_target_fits_the_binned_distribution() {
    let spec = "gaussian:n=256,alpha=0.5,corr=0.0625,seed=3";
    let mut cfg = config(&[Form::Isotropic], BoundaryMode::Periodic);
    cfg.target = Target::Ndf;
    cfg.bins = NormalBins {
        n_theta: 18,
        n_phi: 12,
    };
    let rec = fit(spec, &cfg);
    assert!(rec.directions.is_empty() && rec.ndf.len() == 18 * 12);
    let total: f64 = rec.ndf.iter().map(|b| b.share).sum();
    assert!((total - 1.0).abs() < 1e-12);
    let b = the(&rec, Distribution::Beckmann, Form::Isotropic);
    let want = {
        let s = &rec.info.surface;
        (s.rms_slope_x.powi(2) + s.rms_slope_y.powi(2)).sqrt()
    };
    assert!((b.params.alpha.unwrap() / want - 1.0).abs() < 0.05, "{b:?}");
    never_worse_than_the_start(&rec);
    // Both targets: G1 and D, each residual scaled by its own RMS.
    cfg.target = Target::Both;
    let rec = fit(spec, &cfg);
    let b = the(&rec, Distribution::Beckmann, Form::Isotropic);
    assert!(b.misfit.ndf_rmse.is_some() && !rec.directions.is_empty());
}

#[test]
fn both_real_scans_fit_to_completion() {
    for name in ["sample-land.x3p", "x3p-2.x3p"] {
        let path = scan(name);
        let p = path.to_str().unwrap();
        let mut cfg = config(&[Form::Isotropic, Form::Anisotropic], BoundaryMode::None);
        cfg.thetas = vec![0.0, 30.0, 60.0, 75.0, 85.0];
        let rec = fit(p, &cfg);
        assert_eq!(rec.fits.len(), 4);
        for f in &rec.fits {
            assert!(f.misfit.rmse.is_finite() && f.converged, "{name}: {f:?}");
        }
        never_worse_than_the_start(&rec);
    }
}

#[test]
fn the_command_writes_its_files_and_other_commands_draw_its_models() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("fit");
    let o = facetvis_ok(&[
        "fit",
        "gaussian:n=32,seed=4",
        "--theta",
        "0:80:20",
        "--phi",
        "0,60,120",
        "--periodic",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    for label in ["Beckmann iso", "Beckmann aniso", "GGX iso", "GGX aniso"] {
        assert!(text.contains(label), "{text}");
    }
    for f in ["fit.csv", "fit.json", "fit.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // fit.png: a row of panels (curves, heat map) per model, 420 pixels each.
    let png = image::open(out.join("fit.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1600, 4 * 420));
    let rec: FitRecord =
        serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
    assert_eq!(rec.info.command, "fit");
    assert_eq!(rec.directions.len(), 15);
    // fit.csv: a row per direction, the measured G1 and each model's prediction.
    let csv = std::fs::read_to_string(out.join("fit.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "theta_deg,phi_deg,g1,predicted_error,beckmann_iso,beckmann_aniso,ggx_iso,ggx_aniso"
    );
    assert_eq!(lines.count(), 15);
    // --json prints the fits.
    let o = facetvis_ok(&[
        "fit",
        "gaussian:n=32,seed=4",
        "--theta",
        "0:80:20",
        "--phi",
        "0,60,120",
        "--periodic",
        "--iso",
        "--models",
        "ggx",
        "--json",
        "--out",
        d.join("j").to_str().unwrap(),
    ]);
    let fits: Vec<ModelFit> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(fits.len(), 1);
    assert_eq!(
        (fits[0].model, fits[0].form),
        (Distribution::Ggx, Form::Isotropic)
    );
    // A sweep draws the best fit of each model beside the moment-matched ones.
    let fit_json = out.join("fit.json");
    let sw = d.join("sweep");
    let o = facetvis_ok(&[
        "sweep",
        "gaussian:n=32,seed=4",
        "--theta",
        "0:80:20",
        "--phi",
        "0",
        "--method",
        "exact",
        "--periodic",
        "--models",
        fit_json.to_str().unwrap(),
        "--out",
        sw.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("GGX fit %"));
    let rec: facetvis::study::sweep::SweepRecord =
        serde_json::from_slice(&std::fs::read(sw.join("sweep.json")).unwrap()).unwrap();
    let fits: FitRecord = serde_json::from_slice(&std::fs::read(&fit_json).unwrap()).unwrap();
    let ggx = fits.best(Distribution::Ggx).unwrap().roughness();
    for r in &rec.rows {
        let dir = facetvis::direction::Direction::new(r.theta_deg, r.phi_deg).unwrap();
        let g = Distribution::Ggx.g1(&ggx, dir);
        assert_eq!(r.fit_ggx, Some(g));
        assert!(r.fit_beckmann.is_some());
    }
    // normals and g2 bin and pair them too.
    let nd = d.join("normals");
    facetvis_ok(&[
        "normals",
        "gaussian:n=32,seed=4",
        "--theta",
        "60",
        "--models",
        fit_json.to_str().unwrap(),
        "--out",
        nd.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(nd.join("normals.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("fit_ggx_ndf"));
    let o = facetvis_ok(&[
        "g2",
        "gaussian:n=32,seed=4",
        "--view",
        "40,0",
        "--light",
        "60,180",
        "--json",
        "--models",
        fit_json.to_str().unwrap(),
    ]);
    let row: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (g2, fitted) = (
        row["g2"].as_f64().unwrap(),
        row["fit_beckmann_correlated"].as_f64().unwrap(),
    );
    assert!(
        fitted > 0.0 && fitted <= 1.0 && (fitted - g2).abs() < 0.1,
        "{row}"
    );
}

#[test]
fn a_batch_fits_then_sweeps_with_the_fit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let toml = format!(
        r#"
out = "{}"
[[fit]]
name = "f"
surface = "gaussian:n=32,seed=4"
theta = "0:80:20"
phi = "0,90"
forms = "iso"
boundary = "periodic"
[[sweep]]
name = "s"
surface = "gaussian:n=32,seed=4"
theta = "0:80:40"
boundary = "periodic"
models = "{}"
"#,
        out.display(),
        out.join("f/fit.json").display()
    );
    let file = dir.path().join("b.toml");
    std::fs::write(&file, toml).unwrap();
    let o = facetvis_ok(&["batch", file.to_str().unwrap()]);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "done     f\ndone     s\n"
    );
    let o = facetvis_ok(&["batch", file.to_str().unwrap()]);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "finished f (skipped)\nfinished s (skipped)\n"
    );
    let rec: facetvis::study::sweep::SweepRecord =
        serde_json::from_slice(&std::fs::read(out.join("s/sweep.json")).unwrap()).unwrap();
    assert!(rec.models.is_some() && rec.rows.iter().all(|r| r.fit_ggx.is_some()));
}

/// A one-line error naming the input, exit code 2, nothing on stdout.
fn refused(args: &[&str], input: &str, problem: &str) {
    let o = facetvis(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(o.stdout.is_empty());
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("facetvis: error: ") && err.contains(input) && err.contains(problem),
        "{args:?}: {err}"
    );
}

#[test]
fn bad_fits_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    refused(
        &[
            "fit", "flat:n=4", "--theta", "0,30", "--phi", "0,90", "--out", o,
        ],
        "--theta",
        "2 directions with θ > 0 cannot fit 3 parameters",
    );
    refused(
        &["fit", "flat:n=4", "--aniso", "--phi", "0,180", "--out", o],
        "--phi",
        "3 azimuths distinct modulo 180°",
    );
    refused(
        &["fit", "flat:n=4", "--models", "ggx,phong", "--out", o],
        "--models ggx,phong",
        "unknown model 'phong'",
    );
    refused(
        &["fit", "flat:n=4", "--target", "brdf", "--out", o],
        "--target brdf",
        "expected g1, ndf or both",
    );
    refused(
        &["fit", "flat:n=4", "--method", "both", "--out", o],
        "--method both",
        "exact or raster",
    );
    // A surface facing down: no front-facing area from any direction, no up-facing normals.
    let obj = dir.path().join("down.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 3 2\n").unwrap();
    let p = obj.to_str().unwrap();
    refused(&["fit", p, "--out", o], p, "no front-facing area");
    refused(
        &["fit", p, "--target", "ndf", "--out", o],
        p,
        "no up-facing area",
    );
    refused(
        &[
            "sweep", "flat:n=4", "--theta", "10", "--models", p, "--out", o,
        ],
        p,
        "not a fit record",
    );
    assert!(!out.join("fit.json").exists());
}
