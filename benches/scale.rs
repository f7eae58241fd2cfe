//! Both methods at scale: Gaussian heightfields of 2 M, 8 M and 33.5 M facets (n = 1024, 2048,
//! 4096), finite patch, θ = 70°, φ = 30°, the raster at 4096². `cargo bench --bench scale`.
//!
//! Printed first, per surface: generation time; the exact method's time for the direction (the
//! median of 3) and facets/s; the raster's end-to-end time per direction (what a sweep pays:
//! CPU view, binning, render, count, readback; the median of 3 after one warm-up) and Mpix/s;
//! the same direction in a sweep's batch of 8 (`batch s`, a direction's share of
//! `Rasterizer::count_totals` on 8 copies of it, where its totals are summed on the GPU: the
//! median of 3 batches after the warm-up) and Mpix/s; and beside them the same direction
//! counted from the ID image (`ID img s`, how non-grid meshes are counted); |ΔG1|; and each
//! method's peak resident memory in bytes per facet, measured as
//! a user gets it: a fresh process of this bench generates the surface and runs a sweep of the
//! one direction by the one method (the raster's with its Vulkan device, the exact one's
//! without), Smith's predictions included, like `facetvis sweep`.
//! Rasterizer set-up is timed apart, and the first direction (the warm-up, where the mesh or
//! the compute shader's positions are uploaded) is left out: a sweep pays those once.
//! `FACETVIS_BENCH_SIZES=1024,2048` picks the surfaces (n per side). Then divan times the two
//! methods per direction at 2 M facets, the exact one also at θ = 30° and 85°, and the exact
//! one at 131 k facets at all three.

use std::time::Instant;

use divan::counter::ItemsCount;
use divan::Bencher;
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::method::Methods;
use facetvis::raster::{CountMode, Gpu, RasterOptions, Rasterizer};
use facetvis::study::grid::Shard;
use facetvis::study::progress::Silent;
use facetvis::study::sweep::{self, SweepConfig};
use facetvis::surface::Surface;
use facetvis_oracle::{visible_areas, Boundary};

mod common;
use common::{gaussian, median};

/// The allocator the `facetvis` binary uses, so that the figures are the ones users get.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const RES: u32 = 4096;

fn omega() -> [f64; 3] {
    Direction::new(70.0, 30.0).unwrap().omega()
}

/// Resident-set high-water mark in bytes (VmHWM) of this process.
fn peak_rss() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// The environment variable that makes this bench a child measuring one method's peak.
const CHILD: &str = "FACETVIS_BENCH_PEAK_OF";

/// In a child (`CHILD=exact:N` or `raster:N`): generates the surface, sweeps the one direction
/// by the method, prints the process's peak resident bytes and exits.
fn child(spec: &str) -> ! {
    let (method, n) = spec.split_once(':').expect("METHOD:N");
    let n: usize = n.parse().expect("N");
    let raster = method == "raster";
    let gpu = raster.then(|| Gpu::acquire(None).expect("a Vulkan adapter"));
    let s = gaussian(n);
    let cfg = SweepConfig {
        thetas: vec![70.0],
        phis: vec![30.0],
        methods: if raster {
            Methods::RASTER
        } else {
            Methods::EXACT
        },
        resolution: RES,
        target_error: None,
        boundary: BoundaryMode::None,
        shard: Shard::WHOLE,
        models: None,
        auto: false,
        estimate: false,
    };
    let record = sweep::run(&s, "bench", &cfg, gpu.as_ref(), &Silent).unwrap();
    assert_eq!(record.rows.len(), 1);
    println!("{}", peak_rss());
    std::process::exit(0)
}

/// The peak resident bytes of a fresh process that runs `method` once on the n² surface.
fn peak_of(method: &str, n: usize) -> u64 {
    let out = std::process::Command::new(std::env::current_exe().expect("this bench"))
        .env(CHILD, format!("{method}:{n}"))
        .stderr(std::process::Stdio::inherit())
        .output()
        .expect("the child runs");
    assert!(out.status.success(), "{method}:{n} child failed");
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("a byte count")
}

fn main() {
    if let Ok(spec) = std::env::var(CHILD) {
        child(&spec);
    }
    let sizes: Vec<usize> = std::env::var("FACETVIS_BENCH_SIZES")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![1024, 2048, 4096]);
    let gpu = gpu();
    println!(
        "adapter: {}, {} threads",
        gpu.adapter_name,
        rayon::current_num_threads()
    );
    println!(
        "{:>9} {:>7} | {:>8} {:>9} {:>6} | {:>7} {:>8} {:>8} {:>7} {:>8} {:>6} {:>8} | {:>8}",
        "facets",
        "gen s",
        "exact s",
        "Mfacet/s",
        "B/fct",
        "setup s",
        "raster s",
        "Mpix/s",
        "batch s",
        "Mpix/s",
        "B/fct",
        "ID img s",
        "|dG1|"
    );
    for n in sizes {
        let t = Instant::now();
        let s = gaussian(n);
        let gen = t.elapsed().as_secs_f64();
        let f = s.facet_count() as f64;
        // The exact method's direction: the median of 3 (one sample swung by ±20 % here).
        let mut g_exact = 0.0;
        let exact = median(
            (0..3)
                .map(|_| {
                    let t = Instant::now();
                    let v = visible_areas(&s.positions, &s.triangles, omega(), &Boundary::None)
                        .unwrap();
                    let dt = t.elapsed().as_secs_f64();
                    g_exact = v.g1().unwrap();
                    dt
                })
                .collect(),
        );
        let t = Instant::now();
        let mut r = Rasterizer::of_surface(gpu, &s, Boundary::None).unwrap();
        let setup = t.elapsed().as_secs_f64();
        let mut times = vec![];
        let mut g_raster = 0.0;
        let mut pixels = 0.0;
        for k in 0..4 {
            let t = Instant::now();
            let c = r.count(omega(), RES).unwrap();
            let dt = t.elapsed().as_secs_f64();
            g_raster = c.visible_area() / c.view.projected_area;
            pixels = c.view.grid.width as f64 * c.view.grid.height as f64;
            if k > 0 {
                times.push(dt);
            }
        }
        let raster = median(times);
        let eight = [omega(); 8];
        let batch = median(
            (0..3)
                .map(|_| {
                    let t = Instant::now();
                    let totals = r.count_totals(&eight, RES).unwrap();
                    let dt = t.elapsed().as_secs_f64() / eight.len() as f64;
                    let g = totals[0].visible_area() / totals[0].projected_area;
                    assert_eq!(g, g_raster, "a batch's total is the direction's own");
                    dt
                })
                .collect(),
        );
        // The same direction counted from the ID image instead (the count for other meshes and
        // boundaries), for the ratio: medians of 3.
        drop(r);
        let by_ids = RasterOptions {
            count_mode: Some(CountMode::Runs),
            ..Default::default()
        };
        let mut r = Rasterizer::with_options(gpu, &s, Boundary::None, by_ids).unwrap();
        let ids = median(
            (0..3)
                .map(|_| {
                    let t = Instant::now();
                    r.count(omega(), RES).unwrap();
                    t.elapsed().as_secs_f64()
                })
                .collect(),
        );
        drop(r);
        let (exact_peak, raster_peak) = (peak_of("exact", n), peak_of("raster", n));
        println!(
            "{:>9} {:>7.2} | {:>8.2} {:>9.2} {:>6.0} | {:>7.2} {:>8.3} {:>8.0} {:>7.3} {:>8.0} {:>6.0} {:>8.3} | {:>8.1e}",
            s.facet_count(),
            gen,
            exact,
            f / exact / 1e6,
            exact_peak as f64 / f,
            setup,
            raster,
            pixels / raster / 1e6,
            batch,
            pixels / batch / 1e6,
            raster_peak as f64 / f,
            ids,
            (g_raster - g_exact).abs()
        );
    }
    divan::main();
}

/// The Vulkan device, acquired once for the table and the divan benches.
fn gpu() -> &'static Gpu {
    static G: std::sync::OnceLock<Gpu> = std::sync::OnceLock::new();
    G.get_or_init(|| Gpu::acquire(None).expect("a Vulkan adapter"))
}

fn two_million() -> &'static Surface {
    static S: std::sync::OnceLock<Surface> = std::sync::OnceLock::new();
    S.get_or_init(|| gaussian(1024))
}

/// The exact method at 2 M facets from θ = 30°, 70° (the table's direction) and 85° (the most
/// grazing that the 1 M facets/s asks for), φ = 30°.
#[divan::bench(consts = [30, 70, 85], sample_count = 3, sample_size = 1)]
fn exact_2m<const THETA: u32>(bencher: Bencher) {
    let s = two_million();
    let omega = Direction::new(THETA as f64, 30.0).unwrap().omega();
    bencher
        .counter(ItemsCount::new(s.facet_count()))
        .bench(|| visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap());
}

/// The smallest surface of the range, 131 k facets (n = 256), where fixed costs weigh most.
#[divan::bench(consts = [30, 70, 85], sample_count = 9, sample_size = 1)]
fn exact_131k<const THETA: u32>(bencher: Bencher) {
    let s = gaussian(256);
    let omega = Direction::new(THETA as f64, 30.0).unwrap().omega();
    bencher
        .counter(ItemsCount::new(s.facet_count()))
        .bench(|| visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap());
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn raster_2m_4096(bencher: Bencher) {
    let gpu = gpu();
    let s = two_million();
    let mut r = Rasterizer::of_surface(gpu, s, Boundary::None).unwrap();
    let px = r.view(omega(), RES).unwrap().grid;
    r.count(omega(), RES).unwrap();
    bencher
        .counter(ItemsCount::new(px.width as usize * px.height as usize))
        .bench_local(|| r.count(omega(), RES).unwrap());
}

/// A sweep's batch at 2 M facets, as `facetvis sweep` draws it: 8 directions (θ = 70°, φ every
/// 45°) in one `Rasterizer::count_totals`; the pixels counted are the 8 directions'.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn raster_2m_4096_sweep_batch(bencher: Bencher) {
    let gpu = gpu();
    let s = two_million();
    let mut r = Rasterizer::of_surface(gpu, s, Boundary::None).unwrap();
    let omegas: Vec<[f64; 3]> = (0..8)
        .map(|k| Direction::new(70.0, 45.0 * k as f64).unwrap().omega())
        .collect();
    let pixels: usize = omegas
        .iter()
        .map(|&o| {
            let g = r.view(o, RES).unwrap().grid;
            g.width as usize * g.height as usize
        })
        .sum();
    r.count_totals(&omegas, RES).unwrap();
    bencher
        .counter(ItemsCount::new(pixels))
        .bench_local(|| r.count_totals(&omegas, RES).unwrap());
}
