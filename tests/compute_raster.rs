//! The compute-shader rasterizer of grid heightfields (`CountMode::Compute`): against a CPU
//! mirror of its rule, against the exact oracle within the proven C/R bound, and its fallback
//! where a facet is too large for it. These tests need a Vulkan driver.

mod common;

use common::bound::proven_bound;
use common::gpu;
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::raster::compute::mirror::{bits_of, mirror, mirror_of, snapper};
use facetvis::raster::compute::Kernel;
use facetvis::raster::order::GridOrder;
use facetvis::raster::view::View;
use facetvis::raster::{CountMode, RasterOptions, RasterTotal, Rasterizer};
use facetvis::surface::height_grid::Split;
use facetvis::surface::spec::{load, LoadOptions};
use facetvis::surface::Surface;
use facetvis_oracle::{visible_areas, Boundary};

/// Options with the compute shader's kernel `kernel` where set, counting first by `mode`.
fn choosing(mode: Option<CountMode>, kernel: Option<Kernel>) -> RasterOptions {
    RasterOptions {
        count_mode: mode,
        kernel,
        ..Default::default()
    }
}

/// A rasterizer of `s` counting by the compute shader first, by `kernel` where set.
fn computing<'g>(s: &'g Surface, b: Boundary, kernel: Option<Kernel>) -> Rasterizer<'g> {
    Rasterizer::with_options(gpu(), s, b, choosing(None, kernel)).unwrap()
}

/// A periodic grid's copies drawn in strips: the copies front to back (`copies_in_order`),
/// each the surface moved by whole periods on the pixel grid (one period there rounded to
/// 1/256 pixel, `StripsCopies`), the surface's last column and row its first moved by one
/// period, and only the surface's own pixels counted. The counts are the mirror of that rule,
/// pixel for pixel, on two periodic Gaussians, from every quadrant; and the copies hide some
/// of the surface in most of those directions, so copies left out, drawn out of order or
/// with gaps at their seams would show.
#[test]
fn periodic_copies_in_strips_count_what_a_cpu_mirror_counts() {
    use facetvis::boundary::BoundaryMode;
    use facetvis::raster::order::copies_in_order;
    let mut hidden = 0;
    for spec in [
        "gaussian:n=24,alpha=0.8,corr=0.15,seed=9",
        "gaussian:n=32,alpha=0.6,corr=0.1,seed=5",
    ] {
        let s = load(Some(spec), &LoadOptions::default()).unwrap();
        let b = BoundaryMode::Periodic.resolve(&s, spec).unwrap();
        let Boundary::Periodic { lx, ly } = b else {
            panic!("{spec} is periodic");
        };
        let nx = GridOrder::of(&s).unwrap().cells()[0] + 1;
        let ny = s.positions.len() / nx;
        let mut r = computing(&s, b, None);
        for (t, p) in common::ROUGH_DIRECTIONS {
            let omega = Direction::new(t, p).unwrap().omega();
            let c = r.count(omega, 256).unwrap();
            assert_eq!(c.mode, CountMode::Compute, "{spec} θ {t} φ {p}");
            let view = &c.view;
            assert!(view.shifts.len() > 1, "{spec} θ {t} φ {p}: no copies");
            let snap = snapper(&s, view);
            let on_grid = |d: [f64; 2]| {
                let [du, dv] = view.shift_offset(d);
                let px = view.grid.pixel_side();
                [
                    (256.0 * du / px).round() as i64,
                    (-256.0 * dv / px).round() as i64,
                ]
            };
            let (px, py) = (on_grid([lx, 0.0]), on_grid([0.0, ly]));
            // The last column and row: the first, moved by one period.
            let corner = |v: u32| {
                let (i, j) = (v as usize % nx, v as usize / nx);
                let (wi, wj) = (i == nx - 1, j == ny - 1);
                let base = snap((if wj { 0 } else { j } * nx + if wi { 0 } else { i }) as u32);
                let (a, b) = (wi as i64, wj as i64);
                [
                    base[0] + a * px[0] + b * py[0],
                    base[1] + a * px[1] + b * py[1],
                ]
            };
            let copies: Vec<([i64; 2], bool)> = copies_in_order(&view.shifts, [lx, ly], omega)
                .into_iter()
                .map(|(k, _)| {
                    let [dx, dy] = view.shifts[k];
                    let (a, b) = ((dx / lx).round() as i64, (dy / ly).round() as i64);
                    ([a * px[0] + b * py[0], a * px[1] + b * py[1]], k == 0)
                })
                .collect();
            let want = mirror_of(&s, view, omega, &copies, &corner);
            assert_eq!(c.counts, want, "{spec} θ {t} φ {p}");
            let alone = mirror_of(&s, view, omega, &[([0, 0], true)], &corner);
            let sum = |c: &[u32]| c.iter().map(|&k| u64::from(k)).sum::<u64>();
            if sum(&want) < sum(&alone) {
                hidden += 1;
            }
        }
    }
    assert!(
        hidden >= 6,
        "the copies hide something in only {hidden} directions"
    );
}

/// Cells under 2 pixels wide on the image, where a strip meets a dozen of them a line: the
/// strips find every cell that reaches into them (the ends of each line's range of cells are
/// rounded inwards, within a margin), so their counts are the mirror's.
#[test]
fn the_strips_find_every_cell_that_reaches_into_them_where_cells_are_small() {
    let (nx, ny) = (150, 110);
    let z: Vec<f64> = (0..nx * ny)
        .map(|k| 0.8 * ((k as f64 * 1.37).sin() + (k as f64 * 0.29).cos()))
        .collect();
    let s = facetvis::surface::height_grid::HeightGrid::new("fine", nx, ny, 1.0, 0.6, z)
        .unwrap()
        .mesh("fine", Split::Anti)
        .unwrap();
    let mut r = computing(&s, Boundary::None, Some(Kernel::Strips));
    for (t, p) in common::ROUGH_DIRECTIONS {
        let omega = Direction::new(t, p).unwrap().omega();
        let c = r.count(omega, 256).unwrap();
        assert_eq!(c.mode, CountMode::Compute, "θ {t} φ {p}");
        assert_eq!(c.counts, mirror(&s, &c.view, omega), "θ {t} φ {p}");
    }
}

/// The GPU's counts are the mirror's, pixel for pixel summed per facet, by either kernel, for
/// every split and a direction in every quadrant, by rank with the counts in one binding or
/// in many; and they are the compute shader's, not a fallback's.
#[test]
fn the_compute_shader_counts_what_a_cpu_mirror_of_its_rule_counts() {
    let mut hidden = 0;
    for split in [Split::Anti, Split::Main, Split::Centre] {
        let s = common::rough_grid(split);
        let mut by_rank = computing(&s, Boundary::None, Some(Kernel::Ranks));
        let mut r = computing(&s, Boundary::None, Some(Kernel::Strips));
        // By rank, the counts bound in parts of 64 ids, as a mesh beyond one binding has them.
        let o = RasterOptions {
            count_span: Some(64),
            ..choosing(None, Some(Kernel::Ranks))
        };
        let mut in_parts = Rasterizer::with_options(gpu(), &s, Boundary::None, o).unwrap();
        assert!(in_parts.count_parts() > 10);
        for (t, p) in common::ROUGH_DIRECTIONS {
            let omega = Direction::new(t, p).unwrap().omega();
            let ranks = by_rank.count(omega, 160).unwrap();
            let c = r.count(omega, 160).unwrap();
            assert_eq!(c.mode, CountMode::Compute, "{split:?} θ {t} φ {p}");
            assert_eq!(ranks.mode, CountMode::Compute, "{split:?} θ {t} φ {p}");
            let want = mirror(&s, &c.view, omega);
            assert_eq!(c.counts, want, "{split:?} θ {t} φ {p}, in strips");
            assert_eq!(ranks.counts, want, "{split:?} θ {t} φ {p}, by rank");
            let parts = in_parts.count(omega, 160).unwrap();
            assert_eq!(parts.mode, CountMode::Compute);
            assert_eq!(parts.counts, want, "{split:?} θ {t} φ {p}, in parts");
            let g1 = c.visible_area() / c.view.projected_area;
            if g1 < 0.995 {
                hidden += 1;
            }
        }
    }
    // Facets hide each other in most of them, so a wrong order would show.
    assert!(hidden >= 12, "only {hidden} directions hide anything");
    // Seen from above, a flat grid of 5-pixel cells puts its corners on pixel corners and its
    // diagonals through pixel centres: the top-left rule decides those, and every pixel
    // belongs to exactly one facet.
    let flat = load(Some("flat:n=4"), &LoadOptions::default()).unwrap();
    let mut r = computing(&flat, Boundary::None, None);
    for phi in [0.0, 90.0, 180.0, 270.0] {
        let omega = Direction::new(0.0, phi).unwrap().omega();
        let c = r.count(omega, 20).unwrap();
        assert_eq!(c.mode, CountMode::Compute);
        assert_eq!((c.view.grid.width, c.view.grid.height), (20, 20));
        assert_eq!(c.counts, mirror(&flat, &c.view, omega), "φ {phi}");
        assert_eq!(c.counts.iter().sum::<u32>(), 400, "φ {phi}");
    }
}

/// A grid with points missing is drawn by the compute shader in strips, the whole grid with
/// its left-out facets culled (`facetvis::raster::gaps`): its counts are the mirror's, pixel
/// for pixel, for every split and a direction in every quadrant, and the surface's own
/// facets get them. By rank it is not drawn (its keys would need the whole grid's facets).
#[test]
fn a_grid_with_points_missing_is_drawn_in_strips_as_the_mirror_draws_it() {
    let mut hidden = 0;
    for split in [Split::Anti, Split::Main, Split::Centre] {
        let s = common::holey_grid(split);
        let left_out = s.grid.as_ref().unwrap().left_out;
        assert!(left_out > 20, "{split:?}: {left_out} facets left out");
        assert_eq!(GridOrder::of(&s), None);
        let mut r = computing(&s, Boundary::None, None);
        let mut by_rank = computing(&s, Boundary::None, Some(Kernel::Ranks));
        // A window counts only its facets; every facet still occludes.
        let window = BoundaryMode::Window { fraction: 0.6 }
            .resolve(&s, "holes")
            .unwrap();
        let counted = facetvis::boundary::counted_facets(&s, &window);
        let mut windowed = computing(&s, window, None);
        for (t, p) in common::ROUGH_DIRECTIONS {
            let omega = Direction::new(t, p).unwrap().omega();
            let c = r.count(omega, 160).unwrap();
            assert_eq!(c.mode, CountMode::Compute, "{split:?} θ {t} φ {p}");
            assert_eq!(c.counts.len(), s.triangles.len());
            assert_eq!(
                c.counts,
                mirror(&s, &c.view, omega),
                "{split:?} θ {t} φ {p}"
            );
            let w = windowed.count(omega, 160).unwrap();
            assert_eq!(w.mode, CountMode::Compute, "{split:?} θ {t} φ {p}, window");
            let mut want = mirror(&s, &w.view, omega);
            for (n, &k) in want.iter_mut().zip(&counted) {
                *n *= u32::from(k);
            }
            assert!(want.iter().sum::<u32>() > 1000);
            assert_eq!(w.counts, want, "{split:?} θ {t} φ {p}, window");
            assert_ne!(by_rank.count(omega, 160).unwrap().mode, CountMode::Compute);
            // The strips sample a sheared lattice and the ID image pixel centres: each is
            // within the proven bound of the exact visible area.
            let ids = Rasterizer::of_mesh(gpu(), &s, Boundary::None)
                .unwrap()
                .count(omega, 160)
                .unwrap();
            let exact = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap();
            let snap = 2f64.sqrt() / f64::from(2u32 << bits_of(&c.view));
            let bound = proven_bound(&s, &c.view, &exact, snap) * c.view.projected_area;
            for (how, a) in [
                ("in strips", c.visible_area()),
                ("from the ID image", ids.visible_area()),
            ] {
                let err = (a - exact.visible_area).abs();
                assert!(
                    err <= bound,
                    "{split:?} θ {t} φ {p}: {how} off by {err:.3e} > {bound:.3e}"
                );
            }
            let a = c.visible_area();
            if a / c.view.projected_area < 0.995 {
                hidden += 1;
            }
        }
    }
    assert!(hidden >= 12, "only {hidden} directions hide anything");
}

/// A real scan with holes and spikes (`sample-land.x3p`): at grazing views a few facets are
/// hundreds of pixels long, and the shader snaps the direction more coarsely rather than
/// giving it away; its counts are still the mirror's, pixel for pixel, and its G1 near the
/// oracle's.
#[test]
fn a_scan_with_spikes_is_drawn_in_strips_at_a_coarser_snapping() {
    let path = common::scan("sample-land.x3p");
    let s = load(path.to_str(), &LoadOptions::default()).unwrap();
    let mut r = Rasterizer::of_surface(gpu(), &s, Boundary::None).unwrap();
    // At 1024², facets of 74 and 103 pixels at the grazing views, under 32 at (20°, 45°).
    for (t, p, coarse) in [
        (70.0, 300.0, true),
        (80.0, 300.0, true),
        (20.0, 45.0, false),
    ] {
        let omega = Direction::new(t, p).unwrap().omega();
        let c = r.count(omega, 1024).unwrap();
        assert_eq!(c.mode, CountMode::Compute, "θ {t} φ {p}");
        let largest = c.view.largest_facet / c.view.grid.pixel[0];
        assert_eq!(bits_of(&c.view) < 8, coarse, "θ {t} φ {p}: {largest} px");
        assert_eq!(c.counts, mirror(&s, &c.view, omega), "θ {t} φ {p}");
        let exact = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap();
        let g = c.visible_area() / c.view.projected_area;
        let err = (g - exact.g1().unwrap()).abs();
        assert!(err < 1e-3, "θ {t} φ {p}: |ΔG1| {err:.2e}");
    }
}

/// The proven bound holds with points missing, against the oracle on the surface's own
/// facets: a culled facet neither counts nor hides anything. The finest image meets 1e-3, not
/// 1e-4: seen from above, the grid's diagonals pass through rows of pixel centres (cells of
/// 10⅔ pixels), and where a diagonal bounds a hole the top-left rule gives each of those
/// pixels wholly to one side, an error of a fixed fraction of a pixel per unit of the holes'
/// boundary (measured: 5.6e-3 at 128², halving with every doubling of R to 6.9e-4 at 1024²,
/// within the bound). A facet drawn into a hole, or hiding from it, would be off by percent.
#[test]
fn a_grid_with_points_missing_converges_to_exact_within_the_proven_bound() {
    let s = load(
        Some("gaussian:n=96,alpha=0.5,corr=0.1,seed=4"),
        &LoadOptions::default(),
    )
    .unwrap();
    let g = s.grid.as_ref().unwrap().grid.clone();
    let (nx, ny) = (g.nx, g.ny);
    let mut z = g.z.clone();
    // Holes of every size: single points, a disc of radius 6, a band along one column.
    for k in (0..nx * ny).filter(|k| k % 97 == 5) {
        z[k] = f64::NAN;
    }
    for j in 0..ny {
        for i in 0..nx {
            let (a, b) = (i as f64 - 30.0, j as f64 - 60.0);
            if a * a + b * b < 36.0 || i == 70 {
                z[j * nx + i] = f64::NAN;
            }
        }
    }
    let s = facetvis::surface::height_grid::HeightGrid::new("holes", nx, ny, g.dx, g.dy, z)
        .unwrap()
        .mesh("holes", Split::Anti)
        .unwrap();
    let dirs = [(0.0, 0.0), (45.0, 30.0), (75.0, -100.0), (85.0, 200.0)];
    let resolutions = [128, 256, 512, 1024];
    let snap = |v: &View| 2f64.sqrt() / f64::from(2u32 << bits_of(v));
    let all = errors_within_bound(&s, Boundary::None, &dirs, &resolutions, &snap, 1e-3);
    for ((t, _), errors) in dirs.iter().zip(all) {
        assert!(
            errors[3] < errors[0] || errors[0] < 1e-9,
            "θ {t}: errors {errors:?}"
        );
    }
}

/// llvmpipe ends every loop of an invocation once they have run 65535 times in all: a strip
/// drawn in one dispatch over a 512² grid at 2048² runs far more, and must come out as it does
/// in dispatches of one line of cells each (which run a few hundred), by running again in
/// smaller parts, not short.
#[test]
fn a_strip_that_runs_short_is_drawn_again_in_smaller_parts() {
    let s = load(Some("gaussian:n=512,seed=2"), &LoadOptions::default()).unwrap();
    let lines = |n| RasterOptions {
        compute_lines: Some(n),
        ..choosing(None, Some(Kernel::Strips))
    };
    for (t, p) in [(70.0, 30.0), (60.0, 0.0)] {
        let omega = Direction::new(t, p).unwrap().omega();
        let mut one = Rasterizer::with_options(gpu(), &s, Boundary::None, lines(1)).unwrap();
        let mut r = Rasterizer::with_options(gpu(), &s, Boundary::None, lines(512)).unwrap();
        assert_eq!(r.compute_lines(), None, "made on first use");
        assert_eq!(r.count(omega, 256).unwrap().mode, CountMode::Compute);
        let parts = one.count(omega, 2048).unwrap();
        assert_eq!(parts.mode, CountMode::Compute);
        assert_eq!(
            one.compute_lines(),
            Some(1),
            "θ {t} φ {p}: the lines asked for"
        );
        let whole = r.count(omega, 2048).unwrap();
        assert_eq!(whole.mode, CountMode::Compute);
        let came_to = r.compute_lines().unwrap();
        assert!(came_to < 512, "θ {t} φ {p}: never ran short");
        assert_eq!(whole.counts, parts.counts, "θ {t} φ {p}");
        assert!(whole.counts.iter().any(|&c| c > 0));
    }
}

/// Asserts |G1 compute − G1 exact| within the raster's proven bound (see tests/raster.rs,
/// `assert_converges`) from each direction at each resolution, all drawn by the compute
/// shader: p·Σℓ + 2p²·Σe over the projected area, with the pixel p widened by `widen(view)` of
/// itself (the corners' snapping) and by the f32 positions' shift. Per direction, its errors
/// by resolution.
fn errors_within_bound(
    s: &Surface,
    boundary: Boundary,
    dirs: &[(f64, f64)],
    resolutions: &[u32],
    widen: &dyn Fn(&View) -> f64,
    finest_within: f64,
) -> Vec<Vec<f64>> {
    let mut r = computing(s, boundary, None);
    let mut all = vec![];
    for &(t, p) in dirs {
        let dir = Direction::new(t, p).unwrap();
        let exact = visible_areas(&s.positions, &s.triangles, dir.omega(), &boundary).unwrap();
        let g_exact = exact.g1().unwrap();
        let mut errors = vec![];
        for &res in resolutions {
            let c = r.count(dir.omega(), res).unwrap();
            assert_eq!(c.mode, CountMode::Compute, "θ {t} R {res}");
            let g = c.visible_area() / c.view.projected_area;
            let bound = proven_bound(s, &c.view, &exact, widen(&c.view));
            let err = (g - g_exact).abs();
            assert!(err <= bound, "θ {t} R {res}: |ΔG1| {err:.3e} > {bound:.3e}");
            errors.push(err);
        }
        // On thousands of facets that bound sums every facet's visible boundary and exceeds 1
        // (errors between two visible facets cancel in G1), so the finest image must also
        // meet `finest_within` (the 1e-4 on whole grids), which a left-out copy or
        // occluder would not.
        let finest = errors[errors.len() - 1];
        assert!(
            finest <= finest_within,
            "θ {t}: |ΔG1| {finest:.3e} at the finest R"
        );
        all.push(errors);
    }
    all
}

/// The bound on a finite patch: each corner snapped to 1/256 pixel widens the pixel by
/// √2/512 of itself (at 1/256 pixel; √2/2^(b+1) at 2^-b, `subpixel_bits`).
#[test]
fn the_compute_shader_converges_to_exact_within_the_proven_bound() {
    let s = load(
        Some("gaussian:n=128,alpha=0.5,corr=0.1,seed=2"),
        &LoadOptions::default(),
    )
    .unwrap();
    let dirs = [(0.0, 0.0), (45.0, 30.0), (75.0, -100.0), (85.0, 200.0)];
    let resolutions = [128, 256, 512, 1024, 2048];
    let snap = |v: &View| 2f64.sqrt() / f64::from(2u32 << bits_of(v));
    let all = errors_within_bound(&s, Boundary::None, &dirs, &resolutions, &snap, 1e-4);
    for ((t, _), errors) in dirs.iter().zip(all) {
        assert!(
            errors[4] < errors[0] || errors[0] < 1e-9,
            "θ {t}: errors {errors:?}"
        );
    }
}

/// The same bound with periodic copies in strips, against the periodic oracle: a copy (a, b)
/// has its corners within (1 + |a| + |b|)/512 pixel of their exact places along each axis,
/// and its last column and row within one period more (`StripsCopies`), so the pixel is
/// widened by √2·(3 + max |a| + |b|)/512.
#[test]
fn periodic_copies_in_strips_converge_to_exact_within_the_proven_bound() {
    let s = load(
        Some("gaussian:n=32,alpha=0.6,corr=0.1,seed=5"),
        &LoadOptions::default(),
    )
    .unwrap();
    // A period of 1: the copies' shifts are whole periods as they stand.
    let b = Boundary::Periodic { lx: 1.0, ly: 1.0 };
    let dirs = [(45.0, 30.0), (75.0, -100.0), (85.0, 200.0)];
    let resolutions = [64, 128, 256, 512];
    let copies = |view: &View| {
        let far = view
            .shifts
            .iter()
            .map(|d| d[0].abs().round() + d[1].abs().round());
        2f64.sqrt() * (3.0 + far.fold(0.0, f64::max)) / 512.0
    };
    // 512² is as fine as the copies are drawn in strips here (their cells stay under 64
    // pixels); at θ = 45° the error there is 1.2·10⁻⁴, halving with each doubling of R from
    // 1.4·10⁻³ at 64², so the finest must meet 1.5·10⁻⁴. A copy left out or drawn out of
    // order would be off by percent.
    let all = errors_within_bound(&s, b, &dirs, &resolutions, &copies, 1.5e-4);
    for ((t, _), errors) in dirs.iter().zip(all) {
        // Falling with R, if not at every step (a coarse image can be lucky).
        let (coarse, fine) = (errors[0] + errors[1], errors[2] + errors[3]);
        assert!(fine < coarse, "θ {t}: errors {errors:?}");
    }
}

/// Facets too large for 1/256 pixel (cells over 32 pixels a side) are snapped more coarsely
/// (`subpixel_bits`, down to 1/8 pixel) and drawn in strips as the mirror draws them; a facet
/// larger than that (1024 pixels on a side) sends the direction to the fixed-function
/// pipeline, counted as drawn, with the same counts that mode gives; so does a surface whose
/// vertices are not on its grid's axes.
#[test]
fn a_facet_too_large_for_the_compute_shader_falls_back_to_counting_as_drawn() {
    let s = load(Some("gaussian:n=8,seed=4"), &LoadOptions::default()).unwrap();
    let mut r = computing(&s, Boundary::None, None);
    let drawn_first = choosing(Some(CountMode::Drawn), None);
    let omega = Direction::new(40.0, 20.0).unwrap().omega();
    let mut by_rank = computing(&s, Boundary::None, Some(Kernel::Ranks));
    // Cells of about 250 pixels at 2048², of 15 at 128². By rank only down to 1/128 pixel
    // (cells under 128 pixels): larger cells could be one invocation's loop past llvmpipe's
    // 65535 turns, which the kernel by rank does not detect (asked for, it hands the
    // direction on, and the counts are those of counting as drawn).
    for (res, coarse) in [(2048, true), (128, false)] {
        let c = r.count(omega, res).unwrap();
        assert_eq!(c.mode, CountMode::Compute, "R {res}");
        assert_eq!(bits_of(&c.view) < 8, coarse, "R {res}");
        let want = mirror(&s, &c.view, omega);
        assert_eq!(c.counts, want, "R {res}");
        let ranks = by_rank.count(omega, res).unwrap();
        if coarse {
            assert_eq!(ranks.mode, CountMode::Drawn, "R {res}, by rank");
        } else {
            assert_eq!(ranks.mode, CountMode::Compute, "R {res}, by rank");
            assert_eq!(ranks.counts, want, "R {res}, by rank");
        }
    }
    // One cell of 400 pixels, snapped to 1/16 pixel, whose orientation's products would pass
    // i32 at 1/256 (its doubled area 2^33 subpixels²): every pixel drawn once. At 4096² the
    // cell is past what even 1/8 pixel holds: counted as drawn, with that mode's counts.
    let flat = load(Some("flat:n=2"), &LoadOptions::default()).unwrap();
    let mut r = computing(&flat, Boundary::None, None);
    let mut as_drawn = Rasterizer::with_options(gpu(), &flat, Boundary::None, drawn_first).unwrap();
    let above = Direction::new(0.0, 0.0).unwrap().omega();
    for (res, mode) in [(400u32, CountMode::Compute), (4096, CountMode::Drawn)] {
        let c = r.count(above, res).unwrap();
        assert_eq!(c.mode, mode, "R {res}");
        assert_eq!(c.counts.iter().sum::<u32>(), res * res, "R {res}");
        // The shader's rule where it draws, the fixed-function pipeline's where it does not
        // (the two sample different lattices).
        let want = match mode {
            CountMode::Compute => mirror(&flat, &c.view, above),
            _ => as_drawn.count(above, res).unwrap().counts,
        };
        assert_eq!(c.counts, want, "R {res}");
    }
    // A grid heightfield with one vertex off its column's x: the shader, which takes a
    // column's x for all its vertices, would draw another surface, so it is not used.
    let mut moved = s.clone();
    moved.positions[10][0] += 1e-3;
    let mut r = computing(&moved, Boundary::None, None);
    let c = r.count(omega, 256).unwrap();
    assert_eq!(c.mode, CountMode::Drawn);
    let mut as_drawn =
        Rasterizer::with_options(gpu(), &moved, Boundary::None, drawn_first).unwrap();
    assert_eq!(c.counts, as_drawn.count(omega, 256).unwrap().counts);
}

/// At 8192² (cells of 16 pixels) the keys by rank (4 bytes a pixel, 256 MB) exceed one storage binding and the
/// strips' bits (8 MB) do not: the strips draw it, and the kernel by rank, where asked for,
/// hands the direction to counting as drawn rather than binding what cannot be bound.
#[test]
fn a_kernel_whose_image_exceeds_one_binding_is_not_used() {
    let s = load(Some("gaussian:n=512,seed=3"), &LoadOptions::default()).unwrap();
    let mut r = computing(&s, Boundary::None, None);
    let omega = Direction::new(30.0, 10.0).unwrap().omega();
    let chosen = r.count(omega, 8192).unwrap();
    assert_eq!(chosen.mode, CountMode::Compute);
    let mut strips = computing(&s, Boundary::None, Some(Kernel::Strips));
    assert_eq!(strips.count(omega, 8192).unwrap().counts, chosen.counts);
    let ranks = computing(&s, Boundary::None, Some(Kernel::Ranks))
        .count(omega, 8192)
        .unwrap();
    assert_eq!(ranks.mode, CountMode::Drawn);
    let g = |c: &facetvis::raster::RasterCounts| c.visible_area() / c.view.projected_area;
    assert!((g(&ranks) - g(&chosen)).abs() < 1e-3);
}

/// By default the compute shader is used wherever its cells fit (at most 64 pixels a side),
/// on a finite patch or a periodic grid that wraps exactly (its period its extent), and
/// counting as drawn where they do not; with another period, copies are counted as drawn
/// where the period covers the grid, else from the ID image.
#[test]
fn the_compute_shader_is_chosen_wherever_its_cells_fit() {
    let s = load(Some("gaussian:n=64,seed=4"), &LoadOptions::default()).unwrap();
    let omega = Direction::new(60.0, 20.0).unwrap().omega();
    for b in [Boundary::None, Boundary::Periodic { lx: 1.0, ly: 1.0 }] {
        let mut r = Rasterizer::of_surface(gpu(), &s, b).unwrap();
        // 64 × 64 cells: facets up to 10 pixels a side at 256², 150 at 4096² (snapped more
        // coarsely where there are no copies; with them, over the 64 pixels of 1/256 pixel).
        let periodic = b != Boundary::None;
        for (res, mode) in [
            (256, CountMode::Compute),
            (
                4096,
                if periodic {
                    CountMode::Drawn
                } else {
                    CountMode::Compute
                },
            ),
        ] {
            let c = r.count(omega, res).unwrap();
            assert_eq!(c.mode, mode, "{b:?} R {res}");
            let fits = facetvis::raster::compute::subpixel_bits(&c.view).is_some();
            assert_eq!(fits, mode == CountMode::Compute, "{b:?} R {res}");
        }
    }
    for (l, mode) in [(1.25, CountMode::Drawn), (0.75, CountMode::Runs)] {
        let b = Boundary::Periodic { lx: l, ly: l };
        let o = choosing(Some(CountMode::Compute), None);
        let mut r = Rasterizer::with_options(gpu(), &s, b, o).unwrap();
        let c = r.count(omega, 256).unwrap();
        assert!(c.view.shifts.len() > 1, "period {l}: no copies");
        assert_eq!(c.mode, mode, "period {l}");
    }
}

/// Both kernels fetch their corners from a texture of the grid's vertices: a grid with more
/// vertices a side than a texture holds is drawn otherwise (counted as drawn, with that
/// mode's counts), and one with exactly as many is still drawn by the compute shader.
#[test]
fn a_grid_wider_than_a_texture_is_drawn_otherwise() {
    use facetvis::surface::height_grid::HeightGrid;
    let max = gpu().limits.max_texture_dimension_2d as usize;
    let omega = Direction::new(60.0, 30.0).unwrap().omega();
    for (nx, computed) in [(max, true), (max + 1, false)] {
        let z: Vec<f64> = (0..nx * 3).map(|k| 0.5 * (k as f64 * 0.37).sin()).collect();
        let s = HeightGrid::new("wide", nx, 3, 1.0, 1.0, z)
            .unwrap()
            .mesh("wide", Split::Anti)
            .unwrap();
        for kernel in [None, Some(Kernel::Strips), Some(Kernel::Ranks)] {
            let c = computing(&s, Boundary::None, kernel)
                .count(omega, 2048)
                .unwrap();
            let want = if computed {
                CountMode::Compute
            } else {
                CountMode::Drawn
            };
            assert_eq!(c.mode, want, "{nx} vertices a row, {kernel:?}");
            if !computed {
                let o = choosing(Some(CountMode::Drawn), kernel);
                let mut r = Rasterizer::with_options(gpu(), &s, Boundary::None, o).unwrap();
                let drawn = r.count(omega, 2048).unwrap();
                assert_eq!(c.counts, drawn.counts, "{nx} vertices a row, {kernel:?}");
            }
        }
    }
}

/// A sweep's batch of directions (`count_totals`): those drawn in strips go to the GPU in one
/// submission and their counts are summed there. Each direction's total must be the one
/// `count` gives for it alone, summed on the CPU from the per-facet counts, however the
/// direction is drawn: in strips (run short at first, then drawn again in smaller parts, all
/// in the batch), by rank, falling back to counting as drawn, or with a window.
#[test]
fn a_batch_of_directions_gives_each_direction_its_own_total() {
    let omegas: Vec<[f64; 3]> = [(70.0, 30.0), (0.0, 0.0), (85.0, 200.0), (45.0, -100.0)]
        .map(|(t, p)| Direction::new(t, p).unwrap().omega())
        .to_vec();
    let compare = |r: &mut Rasterizer, batch: &[RasterTotal], res, mode, what: &str| {
        assert_eq!(batch.len(), omegas.len());
        for (t, &o) in batch.iter().zip(&omegas) {
            let alone = r.count(o, res).unwrap();
            assert_eq!(alone.mode, mode, "{what} R {res}");
            assert_eq!(*t, alone.total(t.seconds), "{what} R {res} ω {o:?}");
            assert!(t.pixels > 0, "{what} R {res}");
        }
    };
    let check = |r: &mut Rasterizer, res: u32, mode: CountMode, what: &str| {
        let batch = r.count_totals(&omegas, res).unwrap();
        compare(r, &batch, res, mode, what);
    };
    let s = load(Some("gaussian:n=512,seed=2"), &LoadOptions::default()).unwrap();
    let o = RasterOptions {
        compute_lines: Some(512),
        ..choosing(None, None)
    };
    let mut r = Rasterizer::with_options(gpu(), &s, Boundary::None, o).unwrap();
    // Whole lines of cells a dispatch run short at 2048² (see above): drawn again, in the
    // batch, in smaller parts.
    let batch = r.count_totals(&omegas, 2048).unwrap();
    assert!(
        r.compute_lines().unwrap() < 512,
        "the batch never ran short"
    );
    compare(&mut r, &batch, 2048, CountMode::Compute, "strips run short");
    check(&mut r, 1024, CountMode::Compute, "strips");
    // Cells of a quarter pixel: by rank, one by one.
    let mut by_rank = computing(&s, Boundary::None, Some(Kernel::Ranks));
    check(&mut by_rank, 1024, CountMode::Compute, "by rank");
    // Periodic copies drawn in strips: the image holds the copies' pixels too, so one by one.
    let periodic = Boundary::Periodic { lx: 1.0, ly: 1.0 };
    let mut r = computing(&s, periodic, None);
    check(&mut r, 1024, CountMode::Compute, "periodic");
    // Facets too large for the shader: counted as drawn instead.
    // (One cell of 2048 pixels: past even the coarsest snapping.)
    let big = load(Some("flat:n=2"), &LoadOptions::default()).unwrap();
    let mut r = computing(&big, Boundary::None, Some(Kernel::Strips));
    check(&mut r, 2048, CountMode::Drawn, "too large");
    // A window: not every facet counts, so not summed on the GPU, but drawn in strips one by
    // one.
    let small = load(Some("gaussian:n=64,seed=4"), &LoadOptions::default()).unwrap();
    let window = Boundary::Window {
        x: [0.25, 0.75],
        y: [0.25, 0.75],
    };
    let mut r = Rasterizer::of_surface(gpu(), &small, window).unwrap();
    check(&mut r, 512, CountMode::Compute, "window");
}
