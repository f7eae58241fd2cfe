//! The raster approximator per direction on lavapipe: render (binning + ID pass), count and
//! readback times, and Mpix/s, for 131 k and 2 M facets at 1024², 4096², 16384².
//! `cargo bench --bench raster` prints the compute shader's two kernels side by side
//! (`KERNELS_ONLY=1` stops there), a phase table (medians of 3), the counting choices
//! (runs against one atomic per pixel; the ID image against counting as drawn; counting as
//! drawn against the compute shader), then divan's end-to-end figures with pixels as items:
//! for any mesh (`end_to_end`, the ID image) and for a grid heightfield as `masking` draws a
//! finite patch of one (`grid_end_to_end`).

use divan::counter::ItemsCount;
use divan::Bencher;
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::raster::{CountMode, Gpu, RasterOptions, Rasterizer};

/// Options that count first by `mode`.
fn first(mode: CountMode) -> RasterOptions {
    RasterOptions {
        count_mode: Some(mode),
        ..Default::default()
    }
}
use facetvis::surface::Surface;
use facetvis_oracle::Boundary;
use std::sync::OnceLock;

mod common;
use common::median;

/// The allocator the `facetvis` binary uses, so that the figures are the ones users get.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn gpu() -> &'static Gpu {
    static G: OnceLock<Gpu> = OnceLock::new();
    G.get_or_init(|| Gpu::acquire(None).expect("a Vulkan adapter"))
}

fn surface(n: usize) -> &'static Surface {
    static S: OnceLock<Vec<(usize, Surface)>> = OnceLock::new();
    let all = S.get_or_init(|| {
        [256, 1024]
            .iter()
            .map(|&n| (n, common::gaussian(n)))
            .collect()
    });
    &all.iter().find(|(k, _)| *k == n).expect("prepared").1
}

fn main() {
    let omega = Direction::new(45.0, 30.0).unwrap().omega();
    println!("adapter: {}", gpu().adapter_name);
    checks();
    if std::env::var("CHECK_ONLY").is_ok() {
        return;
    }
    gaps();
    if std::env::var("GAPS_ONLY").is_ok() {
        return;
    }
    kernels();
    if std::env::var("KERNELS_ONLY").is_ok() {
        return;
    }
    println!(
        "{:>9} {:>7} {:>10} {:>10} {:>10} {:>12} {:>14}",
        "facets", "R", "render ms", "count ms", "readbk ms", "end-end Mpx/s", "render Mfacet/s"
    );
    for n in [256, 1024]
        .into_iter()
        .filter(|_| std::env::var("SKIP").is_err())
    {
        let s = surface(n);
        let mut r = Rasterizer::of_mesh(gpu(), s, Boundary::None).unwrap();
        for res in [1024u32, 4096, 16384] {
            let runs: Vec<_> = (0..3).map(|_| r.count(omega, res).unwrap()).collect();
            let px = (runs[0].view.grid.width as f64) * (runs[0].view.grid.height as f64);
            let rs = median(runs.iter().map(|c| c.render_seconds).collect());
            let cs = median(runs.iter().map(|c| c.count_seconds).collect());
            let bs = median(runs.iter().map(|c| c.readback_seconds).collect());
            let total = median(
                runs.iter()
                    .map(|c| c.render_seconds + c.count_seconds + c.readback_seconds)
                    .collect(),
            );
            println!(
                "{:>9} {:>7} {:>10.1} {:>10.1} {:>10.1} {:>12.0} {:>14.1}",
                s.facet_count(),
                res,
                rs * 1e3,
                cs * 1e3,
                bs * 1e3,
                px / total / 1e6,
                s.facet_count() as f64 / rs / 1e6
            );
        }
    }
    // Counting choice: run-length (one atomic per run) against one atomic per pixel.
    println!(
        "{:>9} {:>7} {:>14} {:>14}",
        "facets", "R", "runs count ms", "pixel count ms"
    );
    for n in [256, 1024]
        .into_iter()
        .filter(|_| std::env::var("SKIP").is_err())
    {
        let s = surface(n);
        let mut by_mode = [CountMode::Runs, CountMode::Pixels].map(|mode| {
            let o = first(mode);
            Rasterizer::new(gpu(), &s.positions, &s.triangles, Boundary::None, o).unwrap()
        });
        for res in [4096u32, 16384] {
            let mut t = vec![];
            for r in &mut by_mode {
                t.push(median(
                    (0..3)
                        .map(|_| r.count(omega, res).unwrap().count_seconds)
                        .collect(),
                ));
            }
            println!(
                "{:>9} {:>7} {:>14.1} {:>14.1}",
                s.facet_count(),
                res,
                t[0] * 1e3,
                t[1] * 1e3
            );
        }
    }
    // Counting as drawn (front to back, one atomic per visible pixel in the fragment shader,
    // no ID texture) against the ID image and its counting pass: end-to-end time per
    // direction, the two alternating, medians of 5.
    println!(
        "{:>9} {:>7} {:>8} {:>12} {:>12}",
        "facets", "R", "boundary", "ID image ms", "as drawn ms"
    );
    for n in [256, 1024] {
        let s = surface(n);
        // Periodic copies are outside the front-to-back order, so they are never counted as
        // drawn.
        for (label, mode) in [
            ("none", BoundaryMode::None),
            ("window", BoundaryMode::Window { fraction: 0.5 }),
        ] {
            let b = mode.resolve(s, "bench").unwrap();
            let mut by_ids = Rasterizer::with_options(gpu(), s, b, first(CountMode::Runs)).unwrap();
            let mut as_drawn =
                Rasterizer::with_options(gpu(), s, b, first(CountMode::Drawn)).unwrap();
            for res in [4096u32, 16384] {
                let (mut ids, mut drawn) = (vec![], vec![]);
                for _ in 0..5 {
                    for (r, mode, out) in [
                        (&mut by_ids, CountMode::Runs, &mut ids),
                        (&mut as_drawn, CountMode::Drawn, &mut drawn),
                    ] {
                        let t = std::time::Instant::now();
                        let c = r.count(omega, res).unwrap();
                        assert_eq!(c.mode, mode);
                        out.push(t.elapsed().as_secs_f64());
                    }
                }
                println!(
                    "{:>9} {:>7} {:>8} {:>12.1} {:>12.1}",
                    s.facet_count(),
                    res,
                    label,
                    median(ids) * 1e3,
                    median(drawn) * 1e3
                );
            }
        }
    }
    // The compute shader (grid heightfields, its kernel chosen per direction) against counting
    // as drawn: end-to-end time per direction, the two alternating, medians of 5, with the
    // pixels per front-facing facet (`docs/design.md`, "Strips at every size").
    println!(
        "{:>9} {:>7} {:>9} {:>12} {:>12}",
        "facets", "R", "px/facet", "as drawn ms", "compute ms"
    );
    for n in [256, 1024] {
        let s = surface(n);
        let b = Boundary::None;
        let mut as_drawn = Rasterizer::with_options(gpu(), s, b, first(CountMode::Drawn)).unwrap();
        let mut computing =
            Rasterizer::with_options(gpu(), s, b, first(CountMode::Compute)).unwrap();
        for res in [1024u32, 2048, 4096] {
            let (mut drawn, mut computed, mut per) = (vec![], vec![], 0.0);
            for _ in 0..5 {
                for (r, mode, out) in [
                    (&mut as_drawn, CountMode::Drawn, &mut drawn),
                    (&mut computing, CountMode::Compute, &mut computed),
                ] {
                    let t = std::time::Instant::now();
                    let c = r.count(omega, res).unwrap();
                    assert_eq!(c.mode, mode);
                    out.push(t.elapsed().as_secs_f64());
                    let g = c.view.grid;
                    per = g.width as f64 * g.height as f64 / c.view.counted_front as f64;
                }
            }
            println!(
                "{:>9} {:>7} {:>9.1} {:>12.1} {:>12.1}",
                s.facet_count(),
                res,
                per,
                median(drawn) * 1e3,
                median(computed) * 1e3
            );
        }
    }
    divan::main();
}

/// What the check of each direction's counts costs (`RasterOptions::check`, `docs/design.md`,
/// "Coarse cells: the counts that wrapped"): one direction at 4096², end to end, checked and
/// not, the two alternating, medians of 21, per strategy (the one chosen, counting as drawn,
/// the ID image), on `gaussian:n=256` and `sample-land.x3p` (where present). The ID image's
/// tally, made within its counting pass, is in both columns (`CHECK_ONLY=1` stops here).
fn checks() {
    let mut surfaces = vec![("gaussian:n=256", common::gaussian(256))];
    let path = common::scan("sample-land.x3p");
    if path.exists() {
        let load = facetvis::surface::spec::LoadOptions::default();
        let s = facetvis::surface::spec::load(path.to_str(), &load).expect("the scan");
        surfaces.push(("sample-land", s));
    }
    println!(
        "{:>15} {:>10} {:>11} {:>11} {:>13} {:>7}",
        "surface", "direction", "strategy", "checked ms", "unchecked ms", "cost"
    );
    for (name, s) in &surfaces {
        for mode in [None, Some(CountMode::Drawn), Some(CountMode::Runs)] {
            let with = |check| RasterOptions {
                count_mode: mode,
                check,
                ..Default::default()
            };
            let b = Boundary::None;
            let mut on = Rasterizer::with_options(gpu(), s, b, with(true)).unwrap();
            let mut off = Rasterizer::with_options(gpu(), s, b, with(false)).unwrap();
            for (theta, phi) in [(60.0, 30.0), (30.0, 200.0)] {
                let omega = Direction::new(theta, phi).unwrap().omega();
                let (mut t_on, mut t_off) = (vec![], vec![]);
                let mut counted = None;
                for _ in 0..21 {
                    for (r, out, want) in
                        [(&mut on, &mut t_on, true), (&mut off, &mut t_off, false)]
                    {
                        let t = std::time::Instant::now();
                        let c = r.count(omega, 4096).unwrap();
                        out.push(t.elapsed().as_secs_f64());
                        assert_eq!(c.checked, want);
                        counted = Some(c.mode);
                    }
                }
                let (a, b) = (median(t_on), median(t_off));
                println!(
                    "{:>15} {:>10} {:>11} {:>11.1} {:>13.1} {:>6.1}%",
                    name,
                    format!("{theta}/{phi}"),
                    format!("{:?}", counted.unwrap()),
                    a * 1e3,
                    b * 1e3,
                    100.0 * (a / b - 1.0)
                );
            }
        }
    }
}

/// A scan with holes (`sample-land.x3p`, 13 % of its facets left out): the ID image, counting
/// as drawn (front to back over the whole grid's walk, the left-out facets skipped:
/// `facetvis::raster::gaps`) and the default choice (in strips, snapped more coarsely where
/// facets are large, else as drawn: `compute::subpixel_bits`), end to end per direction,
/// the three alternating, medians of 5 over three directions; with the pixels per
/// front-facing facet and how many of the directions the default drew in strips
/// (`GAPS_ONLY=1` stops after this table; skipped where the scan is absent).
fn gaps() {
    let path = common::scan("sample-land.x3p");
    if !path.exists() {
        println!("no {}: the scan with holes is skipped", path.display());
        return;
    }
    let load = facetvis::surface::spec::LoadOptions::default();
    let s = facetvis::surface::spec::load(path.to_str(), &load).expect("the scan");
    let b = Boundary::None;
    let mut ids = Rasterizer::with_options(gpu(), &s, b, first(CountMode::Runs)).unwrap();
    let mut drawn = Rasterizer::with_options(gpu(), &s, b, first(CountMode::Drawn)).unwrap();
    let mut chosen = Rasterizer::of_surface(gpu(), &s, b).unwrap();
    println!(
        "{:>12} {:>6} {:>9} {:>11} {:>10} {:>10} {:>7}",
        "scan", "R", "px/facet", "ID image ms", "drawn ms", "chosen ms", "strips"
    );
    let dirs = [(30.0, 45.0), (60.0, 200.0), (80.0, 300.0)];
    for res in [1024u32, 2048, 4096] {
        let mut t = [vec![], vec![], vec![]];
        let (mut per, mut strips) = (0.0, 0);
        for round in 0..5 {
            for (theta, phi) in dirs {
                let omega = Direction::new(theta, phi).unwrap().omega();
                for (k, r) in [&mut ids, &mut drawn, &mut chosen].into_iter().enumerate() {
                    let t0 = std::time::Instant::now();
                    let c = r.count(omega, res).unwrap();
                    t[k].push(t0.elapsed().as_secs_f64());
                    let g = c.view.grid;
                    per = g.width as f64 * g.height as f64 / c.view.counted_front as f64;
                    if k == 2 && round == 0 && c.mode == CountMode::Compute {
                        strips += 1;
                    }
                }
            }
        }
        let [a, b, c] = t.map(|v| median(v) * 1e3);
        println!(
            "{:>12} {:>6} {:>9.1} {:>11.1} {:>10.1} {:>10.1} {:>5}/{}",
            "sample-land",
            res,
            per,
            a,
            b,
            c,
            strips,
            dirs.len()
        );
    }
}

/// The compute shader's two kernels on the same directions, end to end per direction at
/// 4096² (θ = 70°, five azimuths, the two alternating, medians), on Gaussians of 2.1 M and
/// 8.4 M facets (`docs/design.md`, "Strips").
fn kernels() {
    use facetvis::raster::compute::Kernel;
    println!(
        "{:>9} {:>7} {:>12} {:>12}",
        "facets", "R", "by rank ms", "strips ms"
    );
    // Cells 3.5–4 pixels wide on the image at 2 M facets and 4096², 1.7–2 at 8.4 M facets,
    // and half as wide at each halving of R: both sides of the crossover (0.4 pixel).
    for (n, resolutions) in [
        (1024, &[4096, 2048, 1024, 512, 256][..]),
        (2048, &[4096][..]),
    ] {
        let s = common::gaussian(n);
        let with = |kernel| RasterOptions {
            kernel: Some(kernel),
            ..Default::default()
        };
        let b = Boundary::None;
        let mut by_rank = Rasterizer::with_options(gpu(), &s, b, with(Kernel::Ranks)).unwrap();
        let mut in_strips = Rasterizer::with_options(gpu(), &s, b, with(Kernel::Strips)).unwrap();
        for &res in resolutions {
            let (mut ranks, mut strips) = (vec![], vec![]);
            for phi in [30.0, 0.0, 45.0, 120.0, 250.0] {
                let omega = Direction::new(70.0, phi).unwrap().omega();
                for (r, out) in [(&mut by_rank, &mut ranks), (&mut in_strips, &mut strips)] {
                    r.count(omega, res).unwrap();
                    let t = std::time::Instant::now();
                    let c = r.count(omega, res).unwrap();
                    assert_eq!(c.mode, CountMode::Compute);
                    out.push(t.elapsed().as_secs_f64());
                }
            }
            println!(
                "{:>9} {:>7} {:>12.1} {:>12.1}",
                s.facet_count(),
                res,
                median(ranks) * 1e3,
                median(strips) * 1e3
            );
        }
    }
}

#[divan::bench(args = [1024, 4096], consts = [256, 1024], sample_count = 3, sample_size = 1)]
fn end_to_end<const N: usize>(bencher: Bencher, res: u32) {
    let s = surface(N);
    let omega = Direction::new(45.0, 30.0).unwrap().omega();
    let mut r = Rasterizer::of_mesh(gpu(), s, Boundary::None).unwrap();
    let px = r.view(omega, res).unwrap().grid;
    bencher
        .counter(ItemsCount::new(px.width as usize * px.height as usize))
        .bench_local(|| r.count(omega, res).unwrap());
}

/// One direction of a finite grid as `masking` draws it at 4096², its counts checked or not
/// (`RasterOptions::check`).
#[divan::bench(args = [true, false], sample_count = 21, sample_size = 1)]
fn grid_checked(bencher: Bencher, check: bool) {
    let s = surface(256);
    let omega = Direction::new(60.0, 30.0).unwrap().omega();
    let options = RasterOptions {
        check,
        ..Default::default()
    };
    let mut r = Rasterizer::with_options(gpu(), s, Boundary::None, options).unwrap();
    bencher.bench_local(|| r.count(omega, 4096).unwrap());
}

#[divan::bench(args = [1024, 4096], consts = [256, 1024], sample_count = 3, sample_size = 1)]
fn grid_end_to_end<const N: usize>(bencher: Bencher, res: u32) {
    let s = surface(N);
    let omega = Direction::new(45.0, 30.0).unwrap().omega();
    let mut r = Rasterizer::of_surface(gpu(), s, Boundary::None).unwrap();
    let px = r.view(omega, res).unwrap().grid;
    bencher
        .counter(ItemsCount::new(px.width as usize * px.height as usize))
        .bench_local(|| r.count(omega, res).unwrap());
}
