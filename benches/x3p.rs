//! Loading a scan: reading and meshing an X3P file of N × N points from disk (unzip, MD5 check,
//! decode, mesh with the anti split), in points per second. `cargo bench --bench x3p`.
//! The file is written once per size by this benchmark (heights with 5 % missing points).

use divan::counter::ItemsCount;
use divan::Bencher;
use facetvis::surface::height_grid::HeightGrid;
use facetvis::surface::spec::{load, LoadOptions};

/// The allocator the `facetvis` binary uses, so that the figures are the ones users get.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    divan::main();
}

fn scan_file(n: usize) -> tempfile::NamedTempFile {
    let z = (0..n * n)
        .map(|k| {
            let (i, j) = ((k % n) as f64, (k / n) as f64);
            if (k * 2654435761) % 20 == 0 {
                f64::NAN
            } else {
                1e-6 * ((0.05 * i).sin() + (0.031 * j).cos())
            }
        })
        .collect();
    let g = HeightGrid::new("bench", n, n, 1e-6, 1.3e-6, z).unwrap();
    let f = tempfile::Builder::new().suffix(".x3p").tempfile().unwrap();
    std::fs::write(
        f.path(),
        facetvis::surface::x3p::write_x3p(&g, [0.0; 3], "bench").unwrap(),
    )
    .unwrap();
    f
}

#[divan::bench(args = [1024, 4096], sample_count = 3, sample_size = 1)]
fn read_and_mesh(bencher: Bencher, n: usize) {
    let f = scan_file(n);
    let path = f.path().to_str().unwrap().to_string();
    bencher
        .counter(ItemsCount::new(n * n))
        .bench(|| load(Some(&path), &LoadOptions::default()).unwrap());
}
