//! Patches (`fit --patches KxL`): they partition the counted facets, a patch's G1 is what a
//! window over its rectangle measures, the spread of α across patches follows the number of
//! correlation areas a patch holds and matches the spread from one generated surface to the
//! next, and bad input is refused in one line.

mod common;

use common::{facetvis, facetvis_ok, gpu, scan};
use facetvis::boundary::{BoundaryMode, Resolved};
use facetvis::direction::Direction;
use facetvis::method::Method;
use facetvis::study::fit::{run, FitConfig, FitRecord, Target};
use facetvis::study::model::{Distribution, Form};
use facetvis::study::normals::NormalBins;
use facetvis::study::patches::{measure, Layout, Patches};
use facetvis::study::progress::Silent;
use facetvis::surface::spec::{load, LoadOptions};
use facetvis::surface::Surface;
use facetvis_oracle::Boundary;

fn surface(spec: &str) -> Surface {
    load(Some(spec), &LoadOptions::default()).unwrap()
}

fn dirs() -> Vec<Direction> {
    [(0.0, 0.0), (60.0, 30.0), (85.0, 90.0), (75.0, 200.0)]
        .map(|(t, p)| Direction::new(t, p).unwrap())
        .to_vec()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// On a scan with holes, for patchings of every shape: each counted facet lies in one patch,
/// the patches' projected and visible areas sum to the whole's (to 1e-12), and each patch's
/// areas are what the oracle measures with a window over its rectangle, an independent route.
#[test]
fn patches_partition_the_surface_and_equal_their_windows() {
    let path = scan("sample-land.x3p");
    let name = path.to_str().unwrap();
    let s = surface(name);
    let whole = BoundaryMode::None.resolved(&s, name).unwrap();
    // Facets with a missing corner are left out of the mesh; every other one counts.
    assert!(s.grid.as_ref().unwrap().left_out > 0, "a scan with holes");
    let counted = s.facet_count();
    for (nx, ny) in [(2, 1), (3, 5), (7, 4)] {
        let p = Patches { nx, ny };
        let layout = Layout::new(&s, name, &whole.boundary, p).unwrap();
        assert_eq!(layout.facets.iter().sum::<usize>(), counted, "{p}");
        let rows = measure(
            &s,
            name,
            &dirs(),
            &whole,
            &layout,
            Method::Exact,
            None,
            &Silent,
        )
        .unwrap();
        for (row, d) in rows.iter().zip(dirs()) {
            let (m, _) = facetvis::exact::measure(&s, name, d, &whole).unwrap();
            let (v, a): (f64, f64) = (row.visible.iter().sum(), row.projected.iter().sum());
            assert!(rel(a, m.projected_area) < 1e-12, "{p} {d:?}");
            assert!(rel(v, m.visible_area) < 1e-12, "{p} {d:?}");
            // Some patches, from two directions, by their windows.
            let some = if d.theta_deg >= 80.0 || d.theta_deg == 0.0 {
                0..0
            } else {
                0..p.count()
            };
            for k in some.step_by(4) {
                let (_, x, y) = layout.rect(k);
                let b = Resolved {
                    mode: BoundaryMode::Window { fraction: 1.0 },
                    boundary: Boundary::Window { x, y },
                };
                let (w, _) = facetvis::exact::measure(&s, name, d, &b).unwrap();
                assert!(
                    rel(row.projected[k], w.projected_area) < 1e-12,
                    "{p} {k} {d:?}"
                );
                assert!(
                    (row.visible[k] - w.visible_area).abs() <= 1e-12 * w.projected_area,
                    "{p} {k} {d:?}"
                );
                let g = row.g1()[k].unwrap();
                assert!(row.g1_bound[k].unwrap() >= w.g1_bound.unwrap() * 0.999);
                assert!((g - w.g1.unwrap()).abs() < 1e-12);
            }
        }
    }
}

/// The raster's patches: its per-facet pixel counts, summed by patch, give the same pixels as
/// a sweep's count of the whole, on a coarse grid both refine (the counts summed back to the
/// parent facets) and on a scan with holes.
#[test]
fn raster_patches_sum_to_the_whole_count() {
    let path = scan("sample-land.x3p");
    for spec in ["gaussian:n=8", path.to_str().unwrap()] {
        let s = surface(spec);
        let whole = BoundaryMode::None.resolved(&s, spec).unwrap();
        let layout = Layout::new(&s, spec, &whole.boundary, Patches { nx: 2, ny: 3 }).unwrap();
        let res = 2048;
        let rows = measure(
            &s,
            spec,
            &dirs(),
            &whole,
            &layout,
            Method::Raster,
            Some((gpu(), res)),
            &Silent,
        )
        .unwrap();
        for (row, d) in rows.iter().zip(dirs()) {
            let cfg = facetvis::study::sweep::SweepConfig {
                thetas: vec![d.theta_deg],
                phis: vec![d.phi_deg],
                methods: facetvis::study::Methods::only(Method::Raster),
                resolution: res,
                target_error: None,
                boundary: BoundaryMode::None,
                shard: facetvis::study::grid::Shard::WHOLE,
                models: None,
                auto: false,
                estimate: false,
            };
            let rec = facetvis::study::sweep::run(&s, spec, &cfg, Some(gpu()), &Silent).unwrap();
            let m = &rec.rows[0];
            let v: f64 = row.visible.iter().sum();
            assert!(
                rel(v, m.visible_area) < 1e-12,
                "{spec} {d:?}: {v} {}",
                m.visible_area
            );
            assert!(
                rel(row.projected.iter().sum(), m.projected_area) < 1e-12,
                "{spec}"
            );
            assert!(
                row.g1_bound.iter().all(Option::is_none),
                "the raster bounds no patch"
            );
        }
    }
}

fn config(patches: Patches) -> FitConfig {
    FitConfig {
        thetas: (1..=8).map(|k| 10.0 * k as f64).collect(),
        phis: vec![0.0, 90.0, 180.0, 270.0],
        method: Method::Exact,
        resolution: 1024,
        target_error: None,
        boundary: BoundaryMode::Periodic,
        target: Target::G1,
        models: vec![Distribution::Beckmann],
        forms: vec![Form::Isotropic],
        bins: NormalBins {
            n_theta: 9,
            n_phi: 12,
        },
        patches: Some(patches),
    }
}

fn fit(spec: &str, p: Patches) -> FitRecord {
    run(&surface(spec), spec, &config(p), None, &Silent).unwrap()
}

/// The spread of α across patches of a periodic Gaussian falls as 1/√(correlation areas a
/// patch holds): with K × K patches of a surface 32 correlation lengths wide, sd·32/K is the
/// same, within a factor of 2, at K = 4, 8 and 16.
#[test]
fn the_spread_follows_the_correlation_areas_a_patch_holds() {
    let spec = "gaussian:n=256,alpha=0.5,corr=0.03125,seed=3";
    let s = surface(spec);
    let scaled: Vec<f64> = [4, 8, 16]
        .map(|k| {
            let rec = run(&s, spec, &config(Patches { nx: k, ny: k }), None, &Silent).unwrap();
            let p = rec.patches.unwrap();
            assert_eq!(p.rows.len(), k * k);
            assert!(p.partition_error < 1e-12);
            assert!(p.bounded && p.g1.iter().all(|g| g.bound.is_some()));
            p.parameters[0].spread.sd * 32.0 / k as f64
        })
        .to_vec();
    let (lo, hi) = scaled
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(hi / lo < 2.0, "sd·√(areas) {scaled:?}");
}

/// The seeds of the issue: six n = 128 surfaces of one spec spread α by some sd; the 4 × 4
/// patches of one n = 512 surface whose patches each span as many correlation lengths as one
/// n = 128 seed spread it alike, within a factor of 2. The fit's own standard error is far
/// smaller than either.
#[test]
fn the_patches_spread_as_seeds_of_the_same_surface_do() {
    let alphas: Vec<f64> = (1..=6)
        .map(|seed| {
            let spec = format!("gaussian:n=128,alpha=0.5,corr=0.0625,seed={seed}");
            let mut cfg = config(Patches { nx: 2, ny: 1 });
            cfg.patches = None;
            let rec = run(&surface(&spec), &spec, &cfg, None, &Silent).unwrap();
            rec.fits[0].params.alpha.unwrap()
        })
        .collect();
    let mean = alphas.iter().sum::<f64>() / 6.0;
    let seeds_sd = (alphas.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / 5.0).sqrt();
    let rec = fit(
        "gaussian:n=512,alpha=0.5,corr=0.015625",
        Patches { nx: 4, ny: 4 },
    );
    let p = &rec.patches.unwrap().parameters[0];
    let ratio = p.spread.sd / seeds_sd;
    assert!(
        (0.5..2.0).contains(&ratio),
        "patches {} seeds {seeds_sd}",
        p.spread.sd
    );
    assert!(p.whole_se.unwrap() * 5.0 < p.spread.sd, "{p:?}");
    assert!(p.spread.ci95[0] < p.spread.mean && p.spread.mean < p.spread.ci95[1]);
}

/// The CLI writes patches.csv (a row a patch), patches.png and fit.json's block, and prints
/// each parameter's spread.
#[test]
fn fit_writes_the_patches_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let o = facetvis_ok(&[
        "fit",
        "gaussian:n=64",
        "--iso",
        "--theta",
        "10:80:10",
        "--phi",
        "0:270:90",
        "--patches",
        "3x2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("3x2 patches") && text.contains("bootstrap 95 %"),
        "{text}"
    );
    let csv = std::fs::read_to_string(out.join("patches.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6);
    assert!(csv.starts_with("i,j,x0,x1,y0,y1,facets,beckmann_iso_alpha,beckmann_iso_rmse"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
    assert_eq!(json["patches"]["rows"].as_array().unwrap().len(), 6);
    assert_eq!(json["patches"]["g1"].as_array().unwrap().len(), 32);
    let png = image::open(out.join("patches.png")).unwrap();
    assert!(png.width() == 900 && png.height() > 100);
}

/// Patches too fine for the grid, a single patch and a malformed name: one line, exit 2, no
/// files.
#[test]
fn bad_patches_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    for (p, says) in [
        ("64x2", "at least one cell"),
        ("1x1", "at least two"),
        ("4x", "K x L"),
    ] {
        let o = facetvis(&[
            "fit",
            "gaussian:n=32",
            "--iso",
            "--patches",
            p,
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{p}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("--patches") && err.contains(says),
            "{p}: {err}"
        );
        assert!(!out.join("fit.json").exists());
    }
}

/// `masking` and `sweep` with patches: each method's G1 per patch, whose projected-area
/// weighted mean is the whole's G1 (the patches partition it), and the files; a sharded sweep
/// is refused.
#[test]
fn masking_and_sweep_report_g1_over_patches() {
    let o = facetvis_ok(&[
        "masking",
        "gaussian:n=64",
        "--theta",
        "75",
        "--phi",
        "20",
        "--method",
        "both",
        "--patches",
        "3x2",
        "--json",
    ]);
    let lines = common::json_lines(&o);
    assert_eq!(lines.len(), 4, "two rows and two patch lines");
    for (row, p) in [(&lines[0], &lines[2]), (&lines[1], &lines[3])] {
        let p = &p["patches"];
        assert_eq!(p["method"], row["method"]);
        let d = &p["directions"][0];
        let g1: Vec<f64> = d["g1"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(g1.len(), 6);
        let mean = g1.iter().sum::<f64>() / 6.0;
        assert!((mean - d["mean"].as_f64().unwrap()).abs() < 1e-15);
        assert!((d["whole"].as_f64().unwrap() - row["g1"].as_f64().unwrap()).abs() < 1e-12);
        assert_eq!(d["bound"].is_null(), row["method"] == "raster");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    facetvis_ok(&[
        "sweep",
        "gaussian:n=32",
        "--theta",
        "0:80:40",
        "--phi",
        "0,90",
        "--patches",
        "2x2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(out.join("patches.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 6 * 2 * 4,
        "6 directions, both methods: {csv}"
    );
    let o = facetvis(&[
        "sweep",
        "gaussian:n=32",
        "--theta",
        "0:80:40",
        "--patches",
        "2x2",
        "--shard",
        "0/2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--patches"));
}

/// `area`: on a periodic Gaussian, G1's largest spread falls as the windows grow, and the
/// representative area is the smallest size within the tolerance; bad sizes and tolerances
/// are refused in one line.
#[test]
fn the_representative_area_is_the_smallest_size_within_the_tolerance() {
    let spec = "gaussian:n=128,alpha=0.5,corr=0.03125";
    let s = surface(spec);
    let b = BoundaryMode::Periodic.resolved(&s, spec).unwrap();
    let dirs: Vec<Direction> = [(80.0, 0.0), (85.0, 90.0)]
        .map(|(t, p)| Direction::new(t, p).unwrap())
        .to_vec();
    let ks = facetvis::study::area::parse_areas("1/64,1/16,1/4,1").unwrap();
    let run = |tol| facetvis::study::area::run(&s, spec, &dirs, &b, &ks, tol, &Silent).unwrap();
    let r = run(1.0);
    let sd: Vec<f64> = r.rows.iter().filter_map(|a| a.worst_sd).collect();
    assert_eq!(sd.len(), 3);
    assert!(sd[0] > sd[1] && sd[1] > sd[2], "{sd:?}");
    assert_eq!(r.rows[3].worst_sd, None, "one window has no spread");
    let between = run(0.5 * (sd[0] + sd[1]));
    assert_eq!(between.representative, Some(1.0 / 16.0));
    assert_eq!(run(0.5 * sd[2]).representative, None);
    assert!(
        r.largest_bound > 0.0 && r.largest_bound < 1e-6,
        "{}",
        r.largest_bound
    );
    for (args, says) in [
        (vec!["--areas", "1"], "--areas"),
        (vec!["--areas", "1/4,x"], "--areas"),
        (vec!["--tolerance", "0"], "--tolerance"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a");
        let mut a = vec!["area", "gaussian:n=32", "--out", out.to_str().unwrap()];
        a.extend(args);
        let o = facetvis(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(says) && err.trim().lines().count() == 1,
            "{err}"
        );
        assert!(!out.join("area.json").exists());
    }
}
