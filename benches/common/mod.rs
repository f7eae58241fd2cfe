//! Helpers shared by the benches: the Gaussian heightfield they all measure, the real scans,
//! and medians.
#![allow(dead_code)]

use facetvis::surface::generate::Gaussian;
use facetvis::surface::Surface;

/// The benches' surface: a Gaussian heightfield of n × n cells (2n² facets), α = 0.5,
/// correlation length 0.0625, seed 1.
pub fn gaussian(n: usize) -> Surface {
    Gaussian {
        n,
        alpha: 0.5,
        corr: 0.0625,
        seed: 1,
        corr_v: None,
        angle_deg: 0.0,
    }
    .build("bench")
    .unwrap()
}

/// The median of some timings (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A real scan of `../shared/scans/` (read there, never copied into the repository).
pub fn scan(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/scans")
        .join(name)
}
