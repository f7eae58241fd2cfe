//! The raster across the whole range of cell sizes, not at a few examples: cells from 1/8 to
//! 4096 pixels (powers of two) crossed with every counting strategy and kernel (each forced in
//! turn), single directions and batches, the three splits, square and anisotropic spacing,
//! the three boundary modes, steep to grazing directions, and grids with equal heights
//! (plateaus, V-grooves, quantized heights), with holes, and read from OBJ, with the pixel
//! grid where it is fitted or moved by half a pixel (the a-posteriori estimate's second
//! count). A seeded sample
//! of that product (the seed is printed; `FACETVIS_CELL_SEED` and `FACETVIS_CELL_CASES` set
//! it and its size), every result within the raster's proven bound of exact. Then the guards:
//! a count that fails its check, a packed count that would overflow, and a loop limit forced
//! small never reach a printed G1. These tests need a Vulkan driver.

mod common;

use common::bound::{proven_bound, snapping};
use common::gpu;
use facetvis::direction::Direction;
use facetvis::raster::compute::Kernel;
use facetvis::raster::estimate::MOVED_BY;
use facetvis::raster::rasterizer::options::Fault;
use facetvis::raster::view::View;
use facetvis::raster::{CountMode, RasterOptions, Rasterizer};
use facetvis::surface::height_grid::{HeightGrid, Split};
use facetvis::surface::spec::{load, LoadOptions};
use facetvis::surface::Surface;
use facetvis_oracle::{visible_areas, Boundary};
use rand::{Rng, SeedableRng};

/// The heights a grid is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Relief {
    Rough,
    /// Flat tops with steps between them: many facets of equal height.
    Plateaus,
    /// Heights 0, 1, 0, 1, … along x.
    VGrooves,
    /// Rough heights rounded to three levels.
    Quantized,
    /// Rough, with points missing.
    Holes,
    /// Rough, written as an OBJ and read back as a user's file.
    Obj,
}

const RELIEFS: [Relief; 6] = [
    Relief::Rough,
    Relief::Plateaus,
    Relief::VGrooves,
    Relief::Quantized,
    Relief::Holes,
    Relief::Obj,
];

/// Which strategy a case forces, and its kernel.
const STRATEGIES: [(Option<CountMode>, Option<Kernel>); 6] = [
    (None, None),
    (Some(CountMode::Compute), Some(Kernel::Strips)),
    (Some(CountMode::Compute), Some(Kernel::Ranks)),
    (Some(CountMode::Drawn), None),
    (Some(CountMode::Runs), None),
    (Some(CountMode::Pixels), None),
];

/// A grid of `n × n` cells of `relief`, periodic (its last row and column its first) where
/// asked, spaced `dx × dy`.
fn grid(relief: Relief, n: usize, (dx, dy): (f64, f64), split: Split, periodic: bool) -> Surface {
    let rough = |i: usize, j: usize| {
        let (i, j) = if periodic { (i % n, j % n) } else { (i, j) };
        let k = (i * 7919 + j * 104729) as f64;
        0.3 * dx.min(dy) * ((k * 1.37).sin() + (k * 0.291).cos())
    };
    let z = |i: usize, j: usize| match relief {
        Relief::VGrooves => dx.min(dy) * (i % 2) as f64,
        Relief::Plateaus => dx.min(dy) * (((i % n.max(4)) / 2 + (j % n.max(4)) / 3) % 3) as f64,
        Relief::Quantized => (rough(i, j) / (0.5 * dx.min(dy))).round() * 0.5 * dx.min(dy),
        _ => rough(i, j),
    };
    let np = n + 1;
    let mut heights: Vec<f64> = (0..np * np).map(|k| z(k % np, k / np)).collect();
    if relief == Relief::Holes {
        // A corner on the smallest grids (3 of their 4 cells stay), a few inside elsewhere.
        let holes = if n >= 4 {
            vec![np + 1, np * np / 2, np * np / 2 + 1, np * np - 2]
        } else {
            vec![0]
        };
        for k in holes {
            heights[k] = f64::NAN;
        }
    }
    let mut s = HeightGrid::new("cells", np, np, dx, dy, heights)
        .unwrap()
        .mesh("cells", split)
        .unwrap();
    if periodic {
        s.period = Some([n as f64 * dx, n as f64 * dy]);
    }
    s
}

/// `s` written as an OBJ and read back.
fn through_obj(s: &Surface, dir: &std::path::Path, period: Option<[f64; 2]>) -> Surface {
    let mut obj = String::new();
    for p in &s.positions {
        obj += &format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for t in &s.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let path = dir.join("cells.obj");
    std::fs::write(&path, obj).unwrap();
    let mut back = load(path.to_str(), &LoadOptions::default()).unwrap();
    back.period = period;
    back
}

/// One case of the product (its fields are read in failure messages, through `Debug`).
#[allow(dead_code)]
#[derive(Debug, Clone)]
struct Case {
    cell_log2: f64,
    cells: usize,
    resolution: u32,
    relief: Relief,
    strategy: (Option<CountMode>, Option<Kernel>),
    batched: bool,
    split: Split,
    spacing: (f64, f64),
    boundary: &'static str,
    theta: f64,
    phi: f64,
    /// Counted with the pixel grid moved by half a pixel, as the a-posteriori estimate's
    /// second count is.
    moved: bool,
}

/// Cell sizes from 2^-3 to 2^12 pixels in half powers of two, each with every strategy.
const STRATIFIED: usize = 31 * STRATEGIES.len();

/// Case `k`: stratified by cell size and strategy (every pair once in each `STRATIFIED`
/// cases), the rest drawn. Cells of 2^cell_log2 pixels on the image.
fn sample(rng: &mut rand_chacha::ChaCha8Rng, k: usize) -> Case {
    let cell_log2 = -3.0 + 0.5 * ((k / STRATEGIES.len()) % 31) as f64;
    let cell = 2f64.powf(cell_log2);
    let lo = ((16.0 / cell).ceil() as usize).max(2);
    let hi = ((8192.0 / cell) as usize).min(40).max(lo);
    let cells = rng.random_range(lo..=hi);
    let resolution = ((cells as f64 * cell).round() as u32).clamp(16, 8192);
    let relief = RELIEFS[rng.random_range(0..RELIEFS.len())];
    let boundary = match (relief, rng.random_range(0..3)) {
        (Relief::Holes, 2) => "none",
        (_, 0) => "none",
        (_, 1) => "window",
        _ => "periodic",
    };
    Case {
        cell_log2,
        cells,
        resolution,
        relief,
        strategy: STRATEGIES[k % STRATEGIES.len()],
        // Half the strategies of each size single, half batched, the other way round at the
        // next size: every size has single directions counted by each kind of strategy.
        batched: (k / STRATEGIES.len() + k) % 2 == 1,
        split: [Split::Anti, Split::Main, Split::Centre][rng.random_range(0..3)],
        spacing: [(1.0, 1.0), (2.0, 1.0), (0.125, 1.0)][rng.random_range(0..3)],
        boundary,
        theta: [0.0, 45.0, 80.0, 85.0][rng.random_range(0..4)],
        phi: [0.0, 30.0, 90.0, 137.0, 200.0, 315.0][rng.random_range(0..6)],
        moved: rng.random_range(0..2) == 1,
    }
}

/// How far a periodic copy's corners can lie from their places, in pixels: (3 + the farthest
/// copy's |a| + |b|)/512 along each axis (`StripsCopies`).
fn copies_widen(view: &View, period: [f64; 2]) -> f64 {
    let far = view
        .shifts
        .iter()
        .map(|d| (d[0] / period[0]).abs().round() + (d[1] / period[1]).abs().round())
        .fold(0.0, f64::max);
    2f64.sqrt() * (3.0 + far) / 512.0
}

/// Runs one case: `Err` with what went wrong, else its |ΔG1| and bound.
fn run(case: &Case, dir: &std::path::Path) -> Result<(f64, f64), String> {
    let periodic = case.boundary == "periodic";
    let mut s = grid(case.relief, case.cells, case.spacing, case.split, periodic);
    if case.relief == Relief::Obj {
        s = through_obj(&s, dir, s.period);
    }
    let b = match case.boundary {
        "periodic" => {
            let [lx, ly] = s.period.unwrap();
            Boundary::Periodic { lx, ly }
        }
        "window" => facetvis::boundary::BoundaryMode::Window { fraction: 0.5 }
            .resolve(&s, "cells")
            .unwrap(),
        _ => Boundary::None,
    };
    let omega = Direction::new(case.theta, case.phi).unwrap().omega();
    let exact = visible_areas(&s.positions, &s.triangles, omega, &b).unwrap();
    let Some(g_exact) = exact.g1() else {
        return Ok((0.0, 0.0));
    };
    let (mode, kernel) = case.strategy;
    let options = RasterOptions {
        count_mode: mode,
        kernel,
        ..Default::default()
    };
    let mut r = Rasterizer::with_options(gpu(), &s, b, options).map_err(|e| e.to_string())?;
    let by = if case.moved { MOVED_BY } else { [0.0, 0.0] };
    let c = r
        .with_grid_moved(by, |r| r.count(omega, case.resolution))
        .map_err(|e| e.to_string())?;
    let unmoved = r.view(omega, case.resolution).map_err(|e| e.to_string())?;
    if case.moved == (c.view.grid == unmoved.grid) {
        return Err("the grid was not moved as asked".into());
    }
    let mut widen = snapping(c.mode, &c.view);
    if let Some(p) = s.period.filter(|_| periodic) {
        widen += copies_widen(&c.view, p);
    }
    let bound = proven_bound(&s, &c.view, &exact, widen);
    // Every count is checked, and no check failed on the way.
    if !c.checked {
        return Err(format!("unchecked when counted by {:?}", c.mode));
    }
    if let Some(why) = r.failed_check() {
        return Err(format!("a check failed: {why}"));
    }
    let g = if case.batched {
        let t = r
            .with_grid_moved(by, |r| r.count_totals(&[omega], case.resolution))
            .map_err(|e| e.to_string())?;
        if !t[0].checked {
            return Err(format!("batched: unchecked by {:?}", t[0].mode));
        }
        t[0].visible_area() / t[0].projected_area
    } else {
        c.visible_area() / c.view.projected_area
    };
    let err = (g - g_exact).abs();
    if err > bound {
        return Err(format!(
            "G1 {g:.9} against exact {g_exact:.9} by {:?}: |ΔG1| {err:.3e} > bound {bound:.3e}",
            c.mode
        ));
    }
    Ok((err, bound))
}

#[test]
fn every_cell_size_strategy_split_spacing_and_boundary_is_within_the_proven_bound() {
    let seed: u64 = std::env::var("FACETVIS_CELL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(45);
    let n: usize = std::env::var("FACETVIS_CELL_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(STRATIFIED);
    println!("cell-size sweep: seed {seed}, {n} cases (FACETVIS_CELL_SEED, FACETVIS_CELL_CASES)");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let dir = tempfile::tempdir().unwrap();
    let mut failures = vec![];
    let mut tight = 0;
    for k in 0..n {
        let case = sample(&mut rng, k);
        match run(&case, dir.path()) {
            Ok((_, bound)) if bound < 0.05 => tight += 1,
            Ok(_) => {}
            Err(e) => failures.push(format!("{case:?}: {e}")),
        }
    }
    assert!(
        failures.is_empty(),
        "seed {seed}: {} of {n} cases off:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The bound must bite where the wrapped counts were: a bound of 1 passes anything.
    assert!(
        tight >= n / 4,
        "seed {seed}: only {tight} cases had a bound under 0.05"
    );
}

/// A coarse grid (cells of 512 pixels) that 0.5.1 counted 60 % low.
fn coarse() -> Surface {
    load(Some("gaussian:n=8,alpha=0.5"), &LoadOptions::default()).unwrap()
}

fn g1_of(r: &mut Rasterizer, omega: [f64; 3], res: u32) -> (f64, CountMode, bool) {
    let c = r.count(omega, res).unwrap();
    (c.visible_area() / c.view.projected_area, c.mode, c.checked)
}

/// A count that fails its check (one pixel too many, injected before it) is never used, in
/// any strategy: the direction is counted by the next one, which gives the right G1, and
/// the rasterizer says why. Where the last strategy fails too, the direction is refused
/// with its direction and each strategy's discrepancy.
#[test]
fn a_count_that_fails_its_check_is_measured_by_another_strategy() {
    let coarse = coarse();
    // Cells of 8 pixels at 512²: drawn by rank where that kernel is forced.
    let fine = load(Some("gaussian:n=64,alpha=0.5"), &LoadOptions::default()).unwrap();
    let omega = Direction::new(45.0, 30.0).unwrap().omega();
    let [lx, ly] = coarse.period.expect("a generated Gaussian is periodic");
    let periodic = Boundary::Periodic { lx, ly };
    let none = Boundary::None;
    let (drawn, runs) = (Some(CountMode::Drawn), Some(CountMode::Runs));
    let cases = [
        (&coarse, 4096, none, None, None, drawn),
        (
            &fine,
            512,
            none,
            Some(CountMode::Compute),
            Some(Kernel::Ranks),
            drawn,
        ),
        (&coarse, 4096, none, drawn, None, runs),
        (&coarse, 1024, none, runs, None, None),
        (&coarse, 1024, none, Some(CountMode::Pixels), None, None),
        // With periodic copies, as drawn: the copies' pixels by their draws' occlusion queries.
        (&coarse, 1024, periodic, drawn, None, runs),
    ];
    for (s, res, b, first, kernel, next) in cases {
        let options = |fault| RasterOptions {
            count_mode: first,
            kernel,
            fault,
            ..Default::default()
        };
        let what = format!("first {first:?}, kernel {kernel:?} at {res}², {b:?}");
        let mut ok = Rasterizer::with_options(gpu(), s, b, options(None)).unwrap();
        let (g, mode, checked) = g1_of(&mut ok, omega, res);
        assert_eq!(mode, first.unwrap_or(CountMode::Compute), "{what}");
        assert!(checked && ok.failed_check().is_none(), "{what}");
        let fault = Fault::OnePixelMoreIn(mode);
        let mut bad = Rasterizer::with_options(gpu(), s, b, options(Some(fault))).unwrap();
        match next {
            Some(next) => {
                let (g_bad, got, checked) = g1_of(&mut bad, omega, res);
                assert_eq!((got, checked), (next, true), "{what}");
                let why = bad.failed_check().expect("the failed check is kept");
                assert!(why.contains(mode.label()), "{what}: {why}");
                assert!((g_bad - g).abs() < 1e-5, "{what}: {g_bad} against {g}");
            }
            None => {
                let e = bad
                    .count(omega, res)
                    .map(|_| ())
                    .expect_err("refused")
                    .to_string();
                assert!(e.contains("θ=45") && e.contains("φ=30"), "{what}: {e}");
                assert!(e.contains("sum to"), "{what}: {e}");
            }
        }
    }
    // A fault in every strategy: the direction is refused, each discrepancy named.
    let everywhere = RasterOptions {
        fault: Some(Fault::OnePixelMoreEverywhere),
        ..Default::default()
    };
    let mut r = Rasterizer::with_options(gpu(), &coarse, Boundary::None, everywhere).unwrap();
    let e = r
        .count(omega, 4096)
        .map(|_| ())
        .expect_err("refused")
        .to_string();
    for mode in [CountMode::Compute, CountMode::Drawn, CountMode::Runs] {
        assert!(e.contains(mode.label()), "{e}");
    }
    // Each by the one pixel injected: "… sum to X pixels, the image covers Y" with X = Y + 1.
    let offs: Vec<i64> = e
        .split("sum to ")
        .skip(1)
        .map(|rest| {
            let num = |s: &str| -> i64 {
                s.chars()
                    .take_while(char::is_ascii_digit)
                    .collect::<String>()
                    .parse()
                    .unwrap()
            };
            let covers = rest.split("covers ").nth(1).unwrap();
            num(rest) - num(covers)
        })
        .collect();
    assert_eq!(offs, vec![1, 1, 1], "{e}");
}

/// Two facets a word, as a grid too large for a word a facet has them: a facet of over 65535
/// pixels is found before it carries, and the direction goes to the next strategy; a
/// sweep's batch, whose totals are the image's bits, stays in strips.
#[test]
fn a_packed_count_that_would_overflow_is_never_used() {
    let s = coarse();
    let omega = Direction::new(45.0, 30.0).unwrap().omega();
    let packed = RasterOptions {
        packed_counts: true,
        ..Default::default()
    };
    let mut r = Rasterizer::with_options(gpu(), &s, Boundary::None, packed).unwrap();
    let (g, mode, _) = g1_of(&mut r, omega, 4096);
    assert_ne!(
        mode,
        CountMode::Compute,
        "a facet of 131 k pixels packed in 16 bits"
    );
    // Refused by the overflow flag, before the counts reached their check.
    assert!(r.failed_check().is_none(), "{:?}", r.failed_check());
    assert!((g - 1.0).abs() < 1e-4, "G1 {g}");
    // At 512² the facets have 2048 pixels: packed, they are counted in strips.
    let (g, mode, checked) = g1_of(&mut r, omega, 512);
    assert_eq!((mode, checked), (CountMode::Compute, true));
    assert!((g - 1.0).abs() < 1e-3, "G1 {g}");
    let t = r.count_totals(&[omega], 4096).unwrap();
    assert_eq!(t[0].mode, CountMode::Compute);
    assert!((t[0].visible_area() / t[0].projected_area - 1.0).abs() < 1e-4);
}

/// The loop limit enforced, not described: forced down to a few hundred turns an invocation
/// (llvmpipe's is 65535), the strips stop, flag themselves short and are drawn again in
/// fewer lines a dispatch, with the same counts as unforced; forced below what one line of
/// cells needs, the direction goes to the next strategy, right all the same.
#[test]
fn a_loop_limit_forced_small_never_loses_pixels() {
    // Limits a few lines of cells a dispatch can keep to: a cell of n = 8 at 2048² (256
    // pixels) costs about 4400 turns in a strip, one of n = 64 about 550.
    for (spec, limit) in [
        ("gaussian:n=8,alpha=0.5", 20000),
        ("gaussian:n=64,alpha=0.5,seed=3", 3000),
    ] {
        let s = load(Some(spec), &LoadOptions::default()).unwrap();
        let limited = |limit| RasterOptions {
            loop_limit: limit,
            kernel: Some(Kernel::Strips),
            ..Default::default()
        };
        for (t, p) in [(45.0, 30.0), (80.0, 200.0)] {
            let omega = Direction::new(t, p).unwrap().omega();
            let mut free =
                Rasterizer::with_options(gpu(), &s, Boundary::None, limited(None)).unwrap();
            let want = free.count(omega, 2048).unwrap();
            assert_eq!(want.mode, CountMode::Compute, "{spec} θ {t}");
            let mut r =
                Rasterizer::with_options(gpu(), &s, Boundary::None, limited(Some(limit))).unwrap();
            let got = r.count(omega, 2048).unwrap();
            assert_eq!(got.mode, CountMode::Compute, "{spec} θ {t}");
            assert!(
                r.compute_lines().unwrap() < 64,
                "{spec} θ {t}: never ran short"
            );
            assert_eq!(got.counts, want.counts, "{spec} θ {t}");
            let mut tiny =
                Rasterizer::with_options(gpu(), &s, Boundary::None, limited(Some(8))).unwrap();
            let c = tiny.count(omega, 2048).unwrap();
            assert_ne!(c.mode, CountMode::Compute, "{spec} θ {t}: counted short");
            let (a, b) = (c.visible_area(), want.visible_area());
            assert!((a - b).abs() <= 1e-4 * b, "{spec} θ {t}: {a} against {b}");
        }
    }
}
