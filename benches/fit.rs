//! `facetvis fit` end to end, as a user runs it: `cargo bench --bench fit`.
//!
//! 1. The exact fit of all four models (Beckmann and GGX, isotropic and anisotropic) to G1 on
//!    the default grid (θ 0:85:5 × φ 0:330:30, 216 directions) of the 131 k-facet
//!    `gaussian:n=256`, finite patch.
//! 2. The raster fit of the 0.4 M-facet `sample-land.x3p` scan (`../shared/scans`) with
//!    `--target-error 1e-3`, the same grid and models.
//!
//! 3. The same raster fit with `--patches 4x4`: its time beside the single fit's (the issue's
//!    target: within 5×), and the spread of GGX α across the patches.
//!
//! Each prints the time spent measuring G1 (for the raster its error model's calibration
//! included) and the time spent fitting, and the fits' RMSE. `FACETVIS_BENCH_FIT=exact`,
//! `raster` or `patches` runs one of them.

use std::path::Path;
use std::time::Instant;

use facetvis::boundary::BoundaryMode;
use facetvis::method::Method;
use facetvis::study::fit::{run, FitConfig, Target};
use facetvis::study::model::{Distribution, Form};
use facetvis::study::normals::NormalBins;
use facetvis::study::progress::Silent;
use facetvis::surface::spec::{load, LoadOptions};

mod common;

/// The allocator the `facetvis` binary uses, so that the figures are the ones users get.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn config(method: Method, target_error: Option<f64>) -> FitConfig {
    FitConfig {
        thetas: (0..18).map(|k| 5.0 * k as f64).collect(),
        phis: (0..12).map(|k| 30.0 * k as f64).collect(),
        method,
        resolution: 4096,
        target_error,
        boundary: BoundaryMode::None,
        target: Target::G1,
        models: Distribution::ALL.to_vec(),
        forms: vec![Form::Isotropic, Form::Anisotropic],
        bins: NormalBins {
            n_theta: 9,
            n_phi: 12,
        },
        patches: None,
    }
}

fn bench(spec: &str, method: Method, target_error: Option<f64>) -> f64 {
    bench_with(spec, method, target_error, None)
}

fn bench_with(
    spec: &str,
    method: Method,
    target_error: Option<f64>,
    patches: Option<facetvis::study::patches::Patches>,
) -> f64 {
    let s = load(Some(spec), &LoadOptions::default()).unwrap();
    let gpu = (method == Method::Raster)
        .then(|| facetvis::raster::Gpu::acquire(None).expect("a Vulkan adapter"));
    let t0 = Instant::now();
    let cfg = FitConfig {
        patches,
        ..config(method, target_error)
    };
    let rec = run(&s, spec, &cfg, gpu.as_ref(), &Silent).unwrap();
    let total = t0.elapsed().as_secs_f64();
    let name = Path::new(spec)
        .file_name()
        .map_or(spec.into(), |n| n.to_string_lossy());
    println!(
        "{name} ({} facets), {method}: {total:.1} s in all, measuring G1 {:.1} s ({:.1} %), fitting {:.3} s ({:.2} %){}",
        s.facet_count(),
        rec.measure_seconds,
        100.0 * rec.measure_seconds / total,
        rec.fit_seconds,
        100.0 * rec.fit_seconds / total,
        rec.error_model
            .as_ref()
            .map_or(String::new(), |m| format!(", raster R = {}", m.resolution))
    );
    for f in &rec.fits {
        println!(
            "  {:<15} RMSE {:.3} pp (start {:.3} pp), max {:.3} pp",
            f.label(),
            100.0 * f.misfit.rmse,
            100.0 * f.moment_matched.misfit.rmse,
            100.0 * f.misfit.max_abs_error
        );
    }
    if let Some(p) = &rec.patches {
        println!(
            "  {} patches: measured in {:.1} s, fitted in {:.2} s",
            p.patches, p.measure_seconds, p.fit_seconds
        );
        for q in p.parameters.iter().filter(|q| q.parameter == "alpha") {
            println!(
                "  {:?} α whole {:.4} ± {:.4}; patches mean {:.4}, sd {:.4}",
                q.model,
                q.whole,
                q.whole_se.unwrap_or(f64::NAN),
                q.spread.mean,
                q.spread.sd
            );
        }
    }
    total
}

fn main() {
    let which = std::env::var("FACETVIS_BENCH_FIT").unwrap_or_default();
    if which.is_empty() || which == "exact" {
        bench("gaussian:n=256", Method::Exact, None);
    }
    let land = common::scan("sample-land.x3p");
    let land = land.to_str().unwrap();
    if which.is_empty() || which == "raster" || which == "patches" {
        let single = bench(land, Method::Raster, Some(1e-3));
        if which != "raster" {
            let p = Some(facetvis::study::patches::Patches { nx: 4, ny: 4 });
            let with = bench_with(land, Method::Raster, Some(1e-3), p);
            println!(
                "--patches 4x4: {with:.1} s, {:.2}× the single fit's {single:.1} s (target ≤ 5×)",
                with / single
            );
        }
    }
}
