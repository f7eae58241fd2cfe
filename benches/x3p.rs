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

/// The instruments' formats: each real file of `../shared/scans/formats/` loaded from disk as
/// `read_and_mesh` loads an X3P (read, detect, decode, mesh, hash), in points a second.
#[divan::bench(
    args = ["sur-2.sur", "plu-1.plu", "opd-1.opd", "metropro-1.dat", "al3d-1.al3d", "tmd-1.tmd", "frt-1.frt", "mnt-1.mnt"],
    sample_count = 5,
    sample_size = 1
)]
fn load_instrument_file(bencher: Bencher, file: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/scans/formats")
        .join(file);
    let path = path.to_str().unwrap().to_string();
    let s = load(Some(&path), &LoadOptions::default()).unwrap();
    let points = s.grid.as_ref().map_or(0, |g| g.grid.nx * g.grid.ny);
    bencher
        .counter(ItemsCount::new(points))
        .bench(|| load(Some(&path), &LoadOptions::default()).unwrap());
}

/// The instruments' readers alone, from bytes in memory (no meshing), in points a second.
#[divan::bench(
    args = ["sur-2.sur", "plu-1.plu", "opd-1.opd", "metropro-1.dat", "al3d-1.al3d", "tmd-1.tmd", "frt-1.frt", "mnt-1.mnt"],
    sample_count = 5,
    sample_size = 1
)]
fn decode_instrument_file(bencher: Bencher, file: &str) {
    use facetvis::surface::{al3d, frt, metropro, mnt, opd, plu, sur, tmd};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/scans/formats")
        .join(file);
    let bytes = std::fs::read(path).unwrap();
    let read = match file.rsplit('.').next().unwrap() {
        "sur" => sur::read_sur,
        "plu" => plu::read_plu,
        "opd" => opd::read_opd,
        "dat" => metropro::read_metropro,
        "tmd" => tmd::read_tmd,
        "frt" => frt::read_frt,
        "mnt" => mnt::read_mnt,
        _ => al3d::read_al3d,
    };
    let g = read(file, &bytes).unwrap().grid;
    bencher
        .counter(ItemsCount::new(g.nx * g.ny))
        .bench(|| read(file, &bytes).unwrap());
}
