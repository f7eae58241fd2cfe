//! G2 on the real scans, both methods: view (60°, 45°), light (70°, 200°), the case of
//! thin walls under a grazing light. `cargo bench --bench g2`.
//!
//! Per scan: the exact G2 and its time (the median of 3); then the raster at each resolution,
//! end to end as one `facetvis g2` call pays it (`first s`: a fresh rasterizer's first call,
//! the upload of the mesh included, set-up apart) and as each further light of a sweep pays
//! it (`warm s`, the median of 3), with |ΔG2| against exact, the predicted error, and the
//! speed-up of a first call over exact.

use std::time::Instant;

use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::raster::{Gpu, Rasterizer};
use facetvis::study::g2::{exact, raster};
use facetvis::surface::spec::{load, LoadOptions};

mod common;
use common::median;

/// The allocator the `facetvis` binary uses, so that the figures are the ones users get.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const RESOLUTIONS: [u32; 3] = [512, 1024, 2048];

fn main() {
    let gpu = Gpu::acquire(None).expect("a Vulkan adapter");
    let (v, l) = (
        Direction::new(60.0, 45.0).unwrap(),
        Direction::new(70.0, 200.0).unwrap(),
    );
    println!(
        "adapter: {}, {} threads",
        gpu.adapter_name,
        rayon::current_num_threads()
    );
    println!(
        "{:<16} {:>9} {:>8} | {:>5} {:>8} {:>8} {:>9} {:>10} {:>8}",
        "scan", "exact G2", "exact s", "R", "first s", "warm s", "|dG2|", "predicted", "speed-up"
    );
    for name in ["sample-land.x3p", "x3p-2.x3p"] {
        let path = common::scan(name);
        let path = path.to_str().unwrap();
        let s = load(Some(path), &LoadOptions::default()).unwrap();
        let mut g = 0.0;
        let te = median(
            (0..3)
                .map(|_| {
                    let (row, _) = exact(&s, name, v, l, BoundaryMode::None).unwrap();
                    g = row.g2.unwrap();
                    row.seconds
                })
                .collect(),
        );
        let b = BoundaryMode::None.resolve(&s, name).unwrap();
        for res in RESOLUTIONS {
            let mut r = Rasterizer::of_surface(&gpu, &s, b).unwrap();
            let t0 = Instant::now();
            let first = raster(&mut r, &s, v, l, &b, res).unwrap();
            let t_first = t0.elapsed().as_secs_f64();
            let warm = median(
                (0..3)
                    .map(|_| raster(&mut r, &s, v, l, &b, res).unwrap().seconds)
                    .collect(),
            );
            println!(
                "{:<16} {:>9.6} {:>8.3} | {:>5} {:>8.3} {:>8.3} {:>9.1e} {:>10.1e} {:>7.1}×",
                name,
                g,
                te,
                res,
                t_first,
                warm,
                (first.g2.unwrap() - g).abs(),
                first.predicted_error.unwrap(),
                te / t_first
            );
        }
    }
}
