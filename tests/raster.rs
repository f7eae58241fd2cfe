//! The raster approximator on lavapipe (or any Vulkan adapter), checked against the exact oracle.
//! These tests need a Vulkan driver; `make test` installs lavapipe where there is none.

mod common;

use common::gpu;
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::raster::{CountMode, RasterOptions, Rasterizer};
use facetvis::surface::spec::{load, LoadOptions};
use facetvis::surface::Surface;
use facetvis_oracle::{visible_areas, Boundary};

fn surface(spec: &str) -> Surface {
    load(Some(spec), &LoadOptions::default()).unwrap()
}

/// A mesh that is not a heightfield: a floor, and a ledge overhanging it on thin posts' tops.
fn overhang() -> Surface {
    let mut pos = vec![
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
    ];
    let mut tri = vec![[0, 1, 2], [0, 2, 3]];
    // A ledge at z = 0.5 over x ∈ [0.5, 1.5], y ∈ [0.5, 1.5], with its underside facing down.
    let l = pos.len() as u32;
    pos.extend([
        [0.5, 0.5, 0.5],
        [1.5, 0.5, 0.5],
        [1.5, 1.5, 0.5],
        [0.5, 1.5, 0.5],
    ]);
    tri.extend([
        [l, l + 1, l + 2],
        [l, l + 2, l + 3],
        [l, l + 2, l + 1],
        [l, l + 3, l + 2],
    ]);
    // A tilted plate above it, partly over the ledge.
    let p = pos.len() as u32;
    pos.extend([[1.0, 0.2, 1.0], [1.9, 0.4, 1.2], [1.2, 1.8, 0.9]]);
    tri.push([p, p + 1, p + 2]);
    Surface::new("overhang", pos, tri, None).unwrap()
}

#[test]
fn gpu_counts_equal_a_cpu_recount_of_the_id_image_and_repeat_exactly() {
    let s = surface("gaussian:n=32,alpha=0.6,corr=0.1,seed=5");
    for (boundary, dir) in [
        (Boundary::None, Direction::new(50.0, 20.0).unwrap()),
        (
            Boundary::Periodic { lx: 1.0, ly: 1.0 },
            Direction::new(70.0, -60.0).unwrap(),
        ),
        (
            Boundary::Window {
                x: [0.25, 0.75],
                y: [0.2, 0.8],
            },
            Direction::new(30.0, 100.0).unwrap(),
        ),
    ] {
        let mut r = Rasterizer::of_mesh(gpu(), &s, boundary).unwrap();
        let (c, ids) = r.count_with_ids(dir.omega(), 700).unwrap();
        let g = c.view.grid;
        assert_eq!(ids.len(), (g.width * g.height) as usize);
        let mut recount = vec![0u32; s.facet_count()];
        for &id in &ids {
            if id != 0 {
                recount[id as usize - 1] += 1;
            }
        }
        assert_eq!(
            c.counts, recount,
            "{boundary:?}: GPU counts differ from the CPU recount"
        );
        assert!(c.counts.iter().any(|&k| k > 0));
        let again = r.count(dir.omega(), 700).unwrap();
        assert_eq!(again.counts, c.counts, "{boundary:?}: two runs differ");
        // The per-pixel-atomic counter agrees with the run-length one.
        let with = |count_mode, count_span| RasterOptions {
            count_mode: Some(count_mode),
            count_span,
            ..Default::default()
        };
        let pixels = with(CountMode::Pixels, None);
        let mut r = Rasterizer::new(gpu(), &s.positions, &s.triangles, boundary, pixels).unwrap();
        assert_eq!(
            r.count(dir.omega(), 700).unwrap().counts,
            c.counts,
            "{boundary:?}: counting modes differ"
        );
        // Counts bound in many parts (as a mesh beyond one storage binding is) agree too, in
        // both modes: 2 048 facets in parts of 64 ids.
        for mode in [CountMode::Pixels, CountMode::Runs] {
            let o = with(mode, Some(64));
            let mut r = Rasterizer::new(gpu(), &s.positions, &s.triangles, boundary, o).unwrap();
            assert!(r.count_parts() >= 32, "{} parts", r.count_parts());
            let c2 = r.count(dir.omega(), 700).unwrap();
            assert_eq!(c2.mode, mode);
            assert_eq!(
                c2.counts, c.counts,
                "{boundary:?} {mode:?}: counts split over bindings differ"
            );
        }
    }
}

/// A mesh whose counts exceed one storage binding of the adapter is rasterized (its counts
/// bound in parts), at the real limit rather than a lowered one: the smallest such mesh. One
/// large triangle, then one tiny triangle far from it listed as often as the binding holds
/// ids (so little is drawn over and over): the large one owns its pixels, and of the copies
/// of the tiny one only the first (the lower index, as the oracle breaks ties) may own any.
#[test]
fn a_mesh_beyond_one_counts_binding_is_rasterized() {
    let g = gpu();
    let n = (g.limits.max_storage_buffer_binding_size / 4) as usize;
    let positions = [
        [0.0, 0.0, 0.0],
        [0.5, 0.0, 0.1],
        [0.0, 0.5, 0.2],
        [1.0, 1.0, 0.0],
        [1.0 + 1e-4, 1.0, 0.0],
        [1.0, 1.0 + 1e-4, 0.0],
    ];
    let mut triangles = vec![[3u32, 4, 5]; n];
    triangles[0] = [0, 1, 2];
    let mut r = Rasterizer::new(
        g,
        &positions,
        &triangles,
        Boundary::None,
        Default::default(),
    )
    .unwrap();
    assert!(r.count_parts() >= 2, "{} parts", r.count_parts());
    let c = r
        .count(Direction::new(30.0, 20.0).unwrap().omega(), 64)
        .unwrap();
    assert_eq!(c.counts.len(), n);
    assert!(c.counts[0] > 100, "{} pixels", c.counts[0]);
    assert!(c.counts[1] <= 1, "{} pixels", c.counts[1]);
    assert!(c.counts[2..].iter().all(|&k| k == 0));
}

/// Counting as drawn (front to back, one atomic per pixel that passes the depth test) gives
/// the counts of the ID image, pixel for pixel, on grid heightfields: each split, anisotropic
/// spacing, finite (whole, and with points missing: the whole grid's order, its left-out
/// facets skipped), windowed and periodic (its copies drawn front to back too, the surface
/// among them), in every quadrant of φ and on its axes. A facet drawn out of order would
/// count the pixels it overdraws a second time; a copy drawn before the surface where it lies
/// behind it would take the surface's pixels. (Only two facets within f32 rounding of each
/// other along a ray could legitimately differ; these surfaces have none.)
#[test]
fn counting_as_drawn_equals_the_id_image_counts_on_grid_heightfields() {
    use facetvis::surface::height_grid::Split;
    let rough = common::rough_grid;
    let cases = [
        (rough(Split::Anti), BoundaryMode::None),
        (rough(Split::Main), BoundaryMode::Window { fraction: 0.6 }),
        (rough(Split::Centre), BoundaryMode::None),
        (common::holey_grid(Split::Anti), BoundaryMode::None),
        (common::holey_grid(Split::Centre), BoundaryMode::None),
        (
            surface("gaussian:n=32,alpha=0.6,corr=0.1,seed=5"),
            BoundaryMode::Periodic,
        ),
        (
            surface("gaussian:n=24,alpha=0.8,corr=0.15,seed=9"),
            BoundaryMode::Periodic,
        ),
    ];
    for (s, mode) in &cases {
        let b = mode.resolve(s, "grid").unwrap();
        // Counting as drawn at any size of the image: a window too.
        let first = |m| RasterOptions {
            count_mode: Some(m),
            window_drawn_limit: f64::INFINITY,
            ..Default::default()
        };
        let mut by_ids = Rasterizer::with_options(gpu(), s, b, first(CountMode::Runs)).unwrap();
        let mut r = Rasterizer::with_options(gpu(), s, b, first(CountMode::Drawn)).unwrap();
        for (t, p) in common::ROUGH_DIRECTIONS {
            let omega = Direction::new(t, p).unwrap().omega();
            let ids = by_ids.count(omega, 600).unwrap();
            let drawn = r.count(omega, 600).unwrap();
            assert_eq!(drawn.mode, CountMode::Drawn, "{mode:?} θ {t} φ {p}");
            if *mode == BoundaryMode::Periodic {
                assert!(drawn.view.shifts.len() > 1, "θ {t} φ {p}: no copies");
            }
            assert_eq!(ids.mode, CountMode::Runs);
            // Each pixel counts once: the counts add up to the pixels the ID image covers.
            if drawn.mode == CountMode::Drawn {
                let (_, image) = r.count_with_ids(omega, 600).unwrap();
                let all: u64 = drawn.counts.iter().map(|&c| c as u64).sum();
                let covered = image.iter().filter(|&&id| id != 0).count() as u64;
                assert_eq!(all, covered, "{mode:?} θ {t} φ {p}");
            }
            // Facets hide each other here, so a wrong order would show.
            let g1 = ids.visible_area() / ids.view.projected_area;
            assert!(g1 < 0.995, "{mode:?} θ {t} φ {p}: G1 {g1}, nothing hidden");
            assert_eq!(
                drawn.counts, ids.counts,
                "{mode:?} θ {t} φ {p}: counting as drawn differs from the ID image"
            );
        }
    }
    // A mesh with no known order is counted from the ID image whatever is asked.
    let o = overhang();
    let drawn = RasterOptions {
        count_mode: Some(CountMode::Drawn),
        ..Default::default()
    };
    let mut r = Rasterizer::with_options(gpu(), &o, Boundary::None, drawn).unwrap();
    let c = r
        .count(Direction::new(40.0, 10.0).unwrap().omega(), 200)
        .unwrap();
    assert_eq!(c.mode, CountMode::Runs);
}

/// |G1 raster − G1 exact| ≤ C/R: a pixel is misassigned only if it meets the boundary of some
/// facet's visible region; a boundary of L1 length ℓ with e edges meets at most ℓ/p + 2e pixels
/// of side p, so |Δ visible| ≤ p·Σℓ + 2p²·Σe, with p = √(wu·wv)/R. f32 vertex positions add a
/// shift of at most 4·2⁻²⁴ of the extent, counted as extra pixel width.
fn assert_converges(name: &str, s: &Surface, boundary: Boundary, dirs: &[(f64, f64)]) {
    let mut r = Rasterizer::of_mesh(gpu(), s, boundary).unwrap();
    let (lo, hi) = s.bounds();
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max) * 4.0;
    for &(t, p) in dirs {
        let dir = Direction::new(t, p).unwrap();
        let exact = visible_areas(&s.positions, &s.triangles, dir.omega(), &boundary).unwrap();
        let g_exact = exact.g1().unwrap();
        let l: f64 = exact.visible_boundary.iter().sum();
        let e: f64 = exact.visible_edges.iter().map(|&k| k as f64).sum();
        let mut errors = vec![];
        for res in [128u32, 256, 512, 1024, 2048] {
            let c = r.count(dir.omega(), res).unwrap();
            let proj = c.view.projected_area;
            assert!(
                (proj - exact.projected_area).abs() <= 1e-9 * proj,
                "{name}: projected areas differ"
            );
            let g_raster = c.visible_area() / proj;
            let px = c.view.grid.pixel_side() + 4.0 * extent / (1u64 << 24) as f64;
            let bound = (px * l + 2.0 * px * px * e) / proj;
            let err = (g_raster - g_exact).abs();
            assert!(
                err <= bound,
                "{name} θ={t} φ={p} R={res}: |ΔG1| = {err:.3e} > C/R bound {bound:.3e}"
            );
            errors.push(err);
            // The proven bound is loose (it sums every facet edge); this one is what the raster
            // does today, with a safety factor of 3: a bug costing a fraction of a pixel row
            // fails it.
            let today = measured(name, res);
            assert!(
                err <= 3.0 * today,
                "{name} θ={t} φ={p} R={res}: |ΔG1| = {err:.3e}, more than 3 × the {today:.3e} measured"
            );
        }
        // And it does shrink: the finest resolution beats the coarsest.
        assert!(
            errors[4] < errors[0] || errors[0] < 1e-9,
            "{name} θ={t}: errors {errors:?}"
        );
    }
}

/// The largest |ΔG1| over the tested directions, measured on lavapipe for each
/// case and resolution (they do not fall monotonically: edges alias against the pixel grid).
fn measured(name: &str, res: u32) -> f64 {
    let table: [(&str, [f64; 5]); 6] = [
        ("flat", [9.58e-5, 7.51e-5, 1.81e-5, 3.89e-6, 5.61e-7]),
        ("gaussian", [1.23e-3, 2.95e-4, 4.60e-5, 9.23e-6, 1.79e-5]),
        (
            "gaussian none",
            [1.33e-3, 2.95e-4, 4.66e-5, 2.40e-5, 1.79e-5],
        ),
        ("overhang", [1.59e-4, 5.20e-5, 1.90e-5, 1.06e-5, 2.79e-6]),
        (
            "sinusoid window",
            [4.23e-3, 4.82e-4, 4.82e-4, 4.82e-4, 4.02e-4],
        ),
        ("vgroove", [4.92e-4, 1.04e-5, 4.38e-5, 2.43e-6, 3.13e-7]),
    ];
    let k = [128, 256, 512, 1024, 2048]
        .iter()
        .position(|&r| r == res)
        .expect("a tested resolution");
    table
        .iter()
        .find(|(n, _)| *n == name)
        .expect("a measured case")
        .1[k]
}

#[test]
fn raster_converges_to_exact_on_gaussian_vgroove_flat_and_overhang() {
    let periodic = Boundary::Periodic { lx: 1.0, ly: 1.0 };
    let dirs = [(0.0, 0.0), (45.0, 30.0), (75.0, -100.0)];
    assert_converges(
        "gaussian",
        &surface("gaussian:n=24,alpha=0.5,corr=0.1,seed=2"),
        periodic,
        &dirs,
    );
    assert_converges(
        "gaussian none",
        &surface("gaussian:n=24,alpha=0.5,corr=0.1,seed=2"),
        Boundary::None,
        &dirs,
    );
    assert_converges(
        "vgroove",
        &surface("vgroove:slope=50,periods=6"),
        periodic,
        &dirs,
    );
    assert_converges("flat", &surface("flat:n=4"), Boundary::None, &dirs);
    assert_converges(
        "overhang",
        &overhang(),
        Boundary::None,
        &[(20.0, 10.0), (60.0, 200.0)],
    );
    let s = surface("sinusoid:amplitude=0.05,wavelength=0.25,n=32");
    let (lo, hi) = s.bounds();
    let w = BoundaryMode::Window { fraction: 0.5 }
        .resolve(&s, "sinusoid")
        .unwrap();
    assert!(matches!(w, Boundary::Window { .. }) && lo[0] < hi[0]);
    assert_converges("sinusoid window", &s, w, &[(60.0, 0.0)]);
}

#[test]
fn tiles_partition_the_image() {
    let s = surface("gaussian:n=16,alpha=0.5,corr=0.15,seed=4");
    let b = Boundary::Periodic { lx: 1.0, ly: 1.0 };
    let dir = Direction::new(55.0, 35.0).unwrap().omega();
    let mut one = Rasterizer::of_mesh(gpu(), &s, b).unwrap();
    let whole = one.count(dir, 1000).unwrap();
    assert_eq!(whole.tiles, 1);
    let small = RasterOptions {
        tile_side: Some(256),
        ..Default::default()
    };
    let mut tiled = Rasterizer::new(gpu(), &s.positions, &s.triangles, b, small).unwrap();
    let parts = tiled.count(dir, 1000).unwrap();
    assert!(parts.tiles >= 16, "{} tiles", parts.tiles);
    assert_eq!(parts.view.grid, whole.view.grid);
    // Each tile maps its own rectangle to NDC in f32: pixels whose centres lie within rounding of
    // an edge may change hands, nothing more.
    let diff: u64 = whole
        .counts
        .iter()
        .zip(&parts.counts)
        .map(|(a, b)| (*a as i64 - *b as i64).unsigned_abs())
        .sum();
    let total: u64 = whole.counts.iter().map(|&c| c as u64).sum();
    assert!(
        diff * 1000 < total,
        "{diff} of {total} pixels changed between tiled and whole"
    );
}

#[test]
fn resolutions_above_the_texture_limit_are_tiled() {
    let s = surface("flat:n=1");
    let mut r = Rasterizer::of_mesh(gpu(), &s, Boundary::None).unwrap();
    let limit = gpu().limits.max_texture_dimension_2d;
    let res = limit + 500;
    let c = r.count([0.0, 0.0, 1.0], res).unwrap();
    assert!(c.tiles > 1);
    assert!(c.view.grid.width > limit);
    let g1 = c.visible_area() / c.view.projected_area;
    assert!(
        (g1 - 1.0).abs() < 1e-6,
        "G1 of a flat square at {res}²: {g1}"
    );
}

#[test]
fn bad_resolutions_are_refused_before_any_work() {
    let s = surface("flat:n=2");
    let mut r = Rasterizer::of_mesh(gpu(), &s, Boundary::None).unwrap();
    for bad in [0, u32::MAX] {
        let e = r.count([0.0, 0.0, 1.0], bad).unwrap_err();
        assert_eq!(
            e,
            facetvis::Error::param(
                facetvis::error::Param::Resolution,
                bad,
                format!("must lie in 1..={}", facetvis::raster::view::MAX_RESOLUTION)
            )
        );
    }
}
