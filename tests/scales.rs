//! Scales (`fit --scales 1,2,4`): down-sampling is every s-th point, bit for bit; a smooth
//! surface keeps its α and a rough one loses it; the outputs and bad input.

mod common;

use common::{facetvis, facetvis_ok, scan};
use facetvis::boundary::BoundaryMode;
use facetvis::method::Method;
use facetvis::study::fit::{run, FitConfig, Target};
use facetvis::study::model::{Distribution, Form};
use facetvis::study::normals::NormalBins;
use facetvis::study::progress::Silent;
use facetvis::study::scales::Scales;
use facetvis::surface::height_grid::HeightGrid;
use facetvis::surface::sampling::down_sampled;
use facetvis::surface::spec::{load, LoadOptions};
use facetvis::surface::Surface;

fn surface(spec: &str) -> Surface {
    load(Some(spec), &LoadOptions::default()).unwrap()
}

/// The scan with holes down-sampled by 2, 3 and 5 is the mesh of the grid built by hand from
/// every s-th point (its holes left out by the same rule), bit for bit.
#[test]
fn down_sampling_is_every_sth_point_bit_for_bit() {
    let path = scan("sample-land.x3p");
    let name = path.to_str().unwrap();
    let s = surface(name);
    let g = s.grid.as_ref().unwrap();
    for k in [2, 3, 5] {
        let d = down_sampled(&s, name, k).unwrap();
        let mut z = vec![];
        let (mut nx, mut ny) = (0, 0);
        for j in (0..g.grid.ny).step_by(k) {
            ny += 1;
            nx = 0;
            for i in (0..g.grid.nx).step_by(k) {
                nx += 1;
                z.push(g.grid.z[j * g.grid.nx + i]);
            }
        }
        let dx = g.grid.dx * k as f64;
        let dy = g.grid.dy * k as f64;
        let hand = HeightGrid::new(name, nx, ny, dx, dy, z)
            .unwrap()
            .mesh(name, g.split)
            .unwrap();
        assert_eq!(d.positions, hand.positions, "s = {k}");
        assert_eq!(d.triangles, hand.triangles, "s = {k}");
        assert!(
            d.grid.as_ref().unwrap().left_out > 0,
            "the holes stay holes"
        );
    }
    // A periodic generator stays periodic, its cell whole.
    let p = surface("gaussian:n=64");
    let d = down_sampled(&p, "gaussian:n=64", 4).unwrap();
    assert_eq!(d.period, p.period);
    assert_eq!(d.facet_count(), 2 * 16 * 16);
    assert!(down_sampled(&p, "gaussian:n=64", 3).is_err());
    assert!(down_sampled(&p, "gaussian:n=64", 128).is_err());
}

fn config() -> FitConfig {
    FitConfig {
        thetas: (1..=8).map(|k| 10.0 * k as f64).collect(),
        phis: vec![0.0, 45.0, 90.0, 135.0],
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
        patches: None,
    }
}

fn alphas(spec: &str, scales: &str) -> Vec<f64> {
    let s = surface(spec);
    let cfg = config();
    let whole = run(&s, spec, &cfg, None, &Silent).unwrap();
    let k: Scales = scales.parse().unwrap();
    let r = facetvis::study::scales::run(&s, spec, &cfg, &k, &whole, None, &Silent).unwrap();
    assert_eq!(r.scales.len(), k.0.len());
    assert_eq!(
        r.scales[0].fits[0].value,
        whole.fits[0].params.alpha.unwrap()
    );
    r.scales.iter().map(|x| x.fits[0].value).collect()
}

/// A sinusoid of 256 samples a wavelength keeps its α to 1e-3 sampled at 128 and 64.
#[test]
fn a_smooth_surface_keeps_its_alpha() {
    let a = alphas("sinusoid:amplitude=0.06,wavelength=1,n=256", "1,2,4");
    for v in &a[1..] {
        assert!((v - a[0]).abs() < 1e-3, "{a:?}");
    }
    assert!(a[0] > 0.2, "{a:?}");
}

/// A Gaussian surface correlated over 2 cells loses slope, and α, as it is sampled coarser.
#[test]
fn a_rough_surface_loses_alpha_when_sampled_coarser() {
    let a = alphas("gaussian:n=128,alpha=0.5,corr=0.015625", "1,2,4");
    assert!(a[1] < 0.9 * a[0] && a[2] < 0.9 * a[1], "{a:?}");
}

/// The CLI: with patches, each parameter per scale, β, and whether it converged; the files;
/// bad scales refused in one line with exit 2.
#[test]
fn fit_scales_writes_its_files_and_refuses_bad_scales() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let o = facetvis_ok(&[
        "fit",
        "gaussian:n=64",
        "--iso",
        "--models",
        "ggx",
        "--theta",
        "10:80:10",
        "--phi",
        "0:270:90",
        "--patches",
        "2x2",
        "--scales",
        "1,2,4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("s = 4") && text.contains("β"), "{text}");
    assert!(text.contains("yes (Δ") || text.contains("no (Δ"), "{text}");
    let csv = std::fs::read_to_string(out.join("scales.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("scales.json")).unwrap()).unwrap();
    assert!(json["trends"][0]["beta"].is_number());
    assert!(json["trends"][0]["converged"].is_boolean());
    assert!(image::open(out.join("scales.png")).unwrap().width() > 100);
    for (k, says) in [
        ("2,4", "from 1"),
        ("1,64", "fewer than 2 × 2"),
        ("1,x", "≥ 1"),
    ] {
        let o = facetvis(&[
            "fit",
            "gaussian:n=32",
            "--iso",
            "--scales",
            k,
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{k}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(says), "{k}: {err}");
    }
}
