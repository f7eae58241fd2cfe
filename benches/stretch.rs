//! Stretched scans, per direction: `sample-land.x3p` with its y (or x) spacing multiplied by
//! 1, 50 and 400 (cells of 2.58 µm × 2.58 µm, 129 µm and 1.03 mm), at (30°, 0°), (60°, 45°)
//! and (80°, 135°). `cargo bench --bench stretch`.
//!
//! Printed per file and direction: the exact method's time (the median of 3) and its ratio to
//! the scan as it is, and the raster's |ΔG1| at 4096² (its pixels follow long thin facets,
//! `raster::view::PixelFit`). The copies are written to a temporary folder by rewriting the
//! increment in main.xml; the scan is read from `../shared/scans`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use facetvis::direction::Direction;
use facetvis::raster::{Gpu, Rasterizer};
use facetvis::surface::spec::{load, LoadOptions};
use facetvis_oracle::{visible_areas, Boundary};

mod common;
use common::median;

/// The tests' stretched copy of a scan, shared with them.
#[path = "../tests/common/stretch.rs"]
mod stretch;

/// The allocator the `facetvis` binary uses, so that the figures are the ones users get.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const DIRECTIONS: [(f64, f64); 3] = [(30.0, 0.0), (60.0, 45.0), (80.0, 135.0)];

fn scan() -> PathBuf {
    common::scan("sample-land.x3p")
}

/// The scan with the `axis` ("CX" or "CY") increment multiplied by `k`, written into `dir`.
fn stretched(dir: &Path, axis: &str, k: f64) -> PathBuf {
    stretch::stretched(&scan(), dir, axis, k)
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Gpu::acquire(None).expect("a Vulkan adapter");
    let mut base = [0.0; 3];
    println!("file          direction    exact s   × as scanned   raster |ΔG1| 4096²");
    for (axis, k) in [
        ("CY", 1.0),
        ("CY", 50.0),
        ("CY", 400.0),
        ("CX", 50.0),
        ("CX", 400.0),
    ] {
        let p = if k == 1.0 {
            scan()
        } else {
            stretched(dir.path(), axis, k)
        };
        let s = load(Some(p.to_str().unwrap()), &LoadOptions::default()).unwrap();
        let mut r = Rasterizer::of_mesh(&gpu, &s, Boundary::None).unwrap();
        for (i, &(t, ph)) in DIRECTIONS.iter().enumerate() {
            let omega = Direction::new(t, ph).unwrap().omega();
            let mut times = vec![];
            let mut g = 0.0;
            for _ in 0..3 {
                let t0 = Instant::now();
                let v = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap();
                times.push(t0.elapsed().as_secs_f64());
                g = v.g1().unwrap();
            }
            let m = median(times);
            if k == 1.0 {
                base[i] = m;
            }
            let c = r.count(omega, 4096).unwrap();
            let gr = c.visible_area() / c.view.projected_area;
            let name = if k == 1.0 {
                "as scanned".to_string()
            } else {
                format!("{} × {k}", &axis[1..])
            };
            println!(
                "{name:<13} ({t:>2}°, {ph:>3}°)  {m:>7.3}   {:>11.2}    {:.1e}",
                m / base[i],
                (gr - g).abs()
            );
        }
    }
}
