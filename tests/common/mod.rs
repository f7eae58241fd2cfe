//! Helpers shared by the integration tests: the one GPU, the CLI runner, the real scans.
#![allow(dead_code)]

pub mod bound;
pub mod mnt;
pub mod stretch;

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;

use facetvis::raster::Gpu;

/// The Vulkan adapter, acquired once per test binary. A missing adapter fails the test: a
/// skipped GPU test is never counted as passed.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| Gpu::acquire(None).expect("a Vulkan adapter (install mesa-vulkan-drivers)"))
}

/// Runs the facetvis binary.
pub fn facetvis(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_facetvis"))
        .args(args)
        .env("NODEVICE_SELECT", "1")
        .output()
        .unwrap()
}

/// Runs the facetvis binary and requires success (the failure's stderr in the message).
pub fn facetvis_ok(args: &[&str]) -> Output {
    let o = facetvis(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The JSON objects a `--json` run printed, one per line.
pub fn json_lines(o: &Output) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A real scan in `../shared/scans/` (read there, never copied into the repository).
pub fn scan(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/scans")
        .join(name);
    assert!(
        p.is_file(),
        "{} is missing: the real scans live in ../shared/scans",
        p.display()
    );
    p
}

/// A 24 × 19 grid heightfield rough enough that facets hide each other at grazing angles, with
/// anisotropic spacing (1 × 0.6), cut by `split`.
pub fn rough_grid(split: facetvis::surface::height_grid::Split) -> facetvis::surface::Surface {
    let z: Vec<f64> = (0..24 * 19)
        .map(|k| 0.8 * ((k as f64 * 1.37).sin() + (k as f64 * 0.29).cos()))
        .collect();
    facetvis::surface::height_grid::HeightGrid::new("grid", 24, 19, 1.0, 0.6, z)
        .unwrap()
        .mesh("grid", split)
        .unwrap()
}

/// `rough_grid` with points missing: single points, a hole of 3 × 2 points, an edge's run,
/// a corner, and an infinite height (missing too).
pub fn holey_grid(split: facetvis::surface::height_grid::Split) -> facetvis::surface::Surface {
    let (nx, ny) = (24, 19);
    let mut z: Vec<f64> = (0..nx * ny)
        .map(|k| 0.8 * ((k as f64 * 1.37).sin() + (k as f64 * 0.29).cos()))
        .collect();
    let mut gone = vec![0, 25, 77, 200, 201, 202, 224, 225, 226, 455, 300];
    gone.extend(nx * 10..nx * 10 + 5);
    for k in gone {
        z[k] = f64::NAN;
    }
    z[333] = f64::INFINITY;
    facetvis::surface::height_grid::HeightGrid::new("holes", nx, ny, 1.0, 0.6, z)
        .unwrap()
        .mesh("holes", split)
        .unwrap()
}

/// (θ, φ) in degrees: grazing and steep, one in every quadrant, where `rough_grid`'s facets
/// hide each other.
pub const ROUGH_DIRECTIONS: [(f64, f64); 6] = [
    (60.0, 0.0),
    (75.0, 35.0),
    (80.0, 90.0),
    (70.0, 160.0),
    (85.0, 250.0),
    (50.0, 300.0),
];
