//! Microfacet-resolved quantities: binned G1 and distributions, and G2, for both methods.

mod common;

use common::{facetvis_ok as facetvis, gpu, json_lines};
use facetvis::boundary::counted_facets;
use facetvis::boundary::BoundaryMode;
use facetvis::direction::Direction;
use facetvis::raster::Rasterizer;
use facetvis::study::g2::{exact, raster};
use facetvis::study::normals::{bin_rows, projected_areas, NormalBins};
use facetvis::surface::spec::{load, LoadOptions};
use facetvis_oracle::visible_areas;

const GAUSS: &str = "gaussian:n=24,alpha=0.7,corr=0.12,seed=6";

fn d(t: f64, p: f64) -> Direction {
    Direction::new(t, p).unwrap()
}

/// G2(ω, ω) = G1(ω) within the two certified bounds, on 8 192 facets, up to 89°, in all three
/// boundary modes; and G2 ≤ G1(ωo) for other lights.
#[test]
fn g2_of_one_direction_is_g1_within_the_bounds_and_never_exceeds_g1_of_the_view() {
    let spec = "gaussian:n=64,alpha=0.6,corr=0.1,seed=5";
    let s = load(Some(spec), &LoadOptions::default()).unwrap();
    for mode in [
        BoundaryMode::None,
        BoundaryMode::Periodic,
        BoundaryMode::Window { fraction: 0.5 },
    ] {
        let b = mode.resolve(&s, spec).unwrap();
        for w in [
            d(0.0, 0.0),
            d(60.0, 45.0),
            d(80.0, 90.0),
            d(85.0, -120.0),
            d(89.0, 10.0),
        ] {
            let (r, _) = exact(&s, spec, w, w, mode).unwrap();
            let g1 = visible_areas(&s.positions, &s.triangles, w.omega(), &b).unwrap();
            let (g2, e2) = (r.g2.unwrap(), r.error_bound.unwrap());
            let (g, e1) = (g1.g1().unwrap(), g1.g1_bound().unwrap());
            assert!(
                (g2 - g).abs() <= e1 + e2,
                "{mode:?} {w:?}: G2(ω, ω) = {g2} vs G1 = {g} (bounds {e2:e}, {e1:e})"
            );
            assert!(e2 < 1e-8, "{mode:?} {w:?}: G2 bound {e2:e}");
        }
        for (v, l) in [
            (d(30.0, 0.0), d(60.0, 180.0)),
            (d(60.0, 0.0), d(40.0, 90.0)),
            (d(70.0, 45.0), d(70.0, 45.5)),
            (d(10.0, 0.0), d(80.0, 0.0)),
            (d(0.0, 0.0), d(89.0, 30.0)),
        ] {
            let (r, _) = exact(&s, spec, v, l, mode).unwrap();
            let (g2, e2) = (r.g2.unwrap(), r.error_bound.unwrap());
            let gv = r.g1_view.unwrap();
            assert!(g2 <= gv + e2, "{mode:?} {v:?} {l:?}: G2 {g2} > G1(ωo) {gv}");
            assert!(g2 >= -e2);
        }
    }
}

/// G2 is normalized by the viewer's projected area, so it may exceed G1(ωi): seen from above,
/// the lit mesa tops dominate, while seen from the grazing light the walls' masked feet do.
#[test]
fn g2_can_exceed_g1_of_the_light() {
    // Periodic square mesas of height 0.3 on a 16 × 16 grid of the unit cell.
    let n = 16;
    let h: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            if (4..12).contains(&i) && (4..12).contains(&j) {
                0.3
            } else {
                0.0
            }
        })
        .collect();
    let s = facetvis::surface::generate::grid::periodic_heightfield("mesas", n, n, 1.0, 1.0, &h)
        .unwrap();
    let (r, _) = exact(
        &s,
        "mesas",
        d(0.0, 0.0),
        d(80.0, 0.0),
        BoundaryMode::Periodic,
    )
    .unwrap();
    let (g2, gl, gv) = (r.g2.unwrap(), r.g1_light.unwrap(), r.g1_view.unwrap());
    let e = r.error_bound.unwrap();
    assert!(g2 > gl + 0.05, "G2 {g2} vs G1(ωi) {gl}");
    assert!(
        g2 <= gv + e && (gv - 1.0).abs() < 1e-9,
        "G2 {g2}, G1(ωo) {gv}"
    );
}

#[test]
fn the_visible_and_lit_fraction_is_reciprocal_per_facet() {
    let s = load(Some(GAUSS), &LoadOptions::default()).unwrap();
    let (a, b) = (d(35.0, 10.0), d(65.0, 200.0));
    let (_, fa) = exact(&s, GAUSS, a, b, BoundaryMode::Periodic).unwrap();
    let (_, fb) = exact(&s, GAUSS, b, a, BoundaryMode::Periodic).unwrap();
    let worst = fa
        .iter()
        .zip(&fb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // Each fraction is exact up to its facet's certified bound (≈ 1e-12 of its area here).
    assert!(worst <= 1e-9, "per-facet fractions differ by {worst}");
    assert!(
        fa.iter().any(|&x| x > 0.0 && x < 1.0),
        "some facets are partly shadowed"
    );
}

#[test]
fn raster_g2_converges_to_exact() {
    let s = load(Some(GAUSS), &LoadOptions::default()).unwrap();
    let mode = BoundaryMode::Periodic;
    let b = mode.resolve(&s, GAUSS).unwrap();
    let mut r = Rasterizer::of_mesh(gpu(), &s, b).unwrap();
    for (v, l) in [
        (d(40.0, 0.0), d(60.0, 150.0)),
        (d(65.0, 30.0), d(20.0, 0.0)),
    ] {
        let (e, _) = exact(&s, GAUSS, v, l, mode).unwrap();
        // The light's side is exact per point, so the error is the view's sampling at pixel
        // centres: a few 1e-4 at 256² (the light's ID image gave 3.3e-3 on the first pair),
        // under 1e-4 from 1024². Each row's predicted error covers it.
        for res in [256, 512, 1024, 2048] {
            let row = raster(&mut r, &s, v, l, &b, res).unwrap();
            let err = (row.g2.unwrap() - e.g2.unwrap()).abs();
            let predicted = row.predicted_error.unwrap();
            let within = if res >= 1024 { 1e-4 } else { 5e-4 };
            assert!(err < within, "{v:?} {l:?} {res}²: |ΔG2| {err:e}");
            assert!(
                predicted >= err && predicted < 2e-3,
                "{v:?} {l:?} {res}²: predicted {predicted:e}, made {err:e}"
            );
        }
        // G2(ω, ω) by raster is its G1: the ray towards the light is the pixel's own.
        let same = raster(&mut r, &s, v, v, &b, 1024).unwrap();
        let gap = (same.g2.unwrap() - same.g1_view.unwrap()).abs();
        assert!(gap < 1e-5, "{v:?}: G2(ω, ω) − G1 = {gap:e}");
    }
}

/// Whether the barycentric point `q` lies inside one of a facet's visible pieces by more than
/// `m`: `Some(true)`; outside all of them by more than `m`: `Some(false)`; else `None`.
fn in_pieces(pieces: &[Vec<[f64; 2]>], q: [f64; 2], m: f64) -> Option<bool> {
    let mut near = false;
    for poly in pieces {
        // Signed distances to the (counter-clockwise) edges' lines: positive inside.
        let d = (0..poly.len()).map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            (ex * (q[1] - a[1]) - ey * (q[0] - a[0])) / ex.hypot(ey)
        });
        let (lo, _) = d.fold((f64::INFINITY, 0), |(lo, n), x| (lo.min(x), n + 1));
        if lo > m {
            return Some(true);
        }
        // A convex piece lies within each edge's half-plane: beyond one by m, beyond it.
        near |= lo >= -m;
    }
    (!near).then_some(false)
}

/// The raster G2's shadow rays against the oracle: a point of a facet is lit exactly when it
/// lies in the facet's visible region from the light (`visible_regions`, exact), at points
/// away from the regions' edges, finite and periodic, from steep to grazing lights.
#[test]
fn shadow_rays_light_what_the_exact_lit_regions_hold() {
    use facetvis::raster::view::{PixelFit, View};
    use facetvis::study::shadow_rays::ShadowRays;
    use facetvis_oracle::{bounds_centre, visible_regions};
    let s = load(Some(GAUSS), &LoadOptions::default()).unwrap();
    let mut seed = 12345u64;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for mode in [BoundaryMode::None, BoundaryMode::Periodic] {
        let b = mode.resolve(&s, GAUSS).unwrap();
        let counted = counted_facets(&s, &b);
        for light in [
            d(30.0, 10.0),
            d(60.0, 150.0),
            d(80.0, 20.0),
            d(87.0, -100.0),
        ] {
            let w = light.omega();
            let centre = bounds_centre(&s.positions);
            let view = View::new(
                &s.positions,
                &s.triangles,
                &counted,
                centre,
                w,
                &b,
                64,
                PixelFit::Square,
            )
            .unwrap();
            let rays = ShadowRays::new(&s, &view).unwrap();
            let (_, regions) = visible_regions(&s.positions, &s.triangles, w, &b).unwrap();
            let (mut lit, mut dark) = (0, 0);
            for f in 0..s.facet_count() {
                let a = s.area_vector(f);
                let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if (a[0] * w[0] + a[1] * w[1] + a[2] * w[2]).abs() < 1e-9 * n {
                    continue;
                }
                let c = s.corners(f);
                for _ in 0..6 {
                    let (l1, l2) = (uniform(), uniform());
                    let (l1, l2) = if l1 + l2 > 1.0 {
                        (1.0 - l1, 1.0 - l2)
                    } else {
                        (l1, l2)
                    };
                    let Some(want) = in_pieces(&regions[f], [l1, l2], 1e-7) else {
                        continue;
                    };
                    let l0 = 1.0 - l1 - l2;
                    let p = [0, 1, 2].map(|k| l0 * c[0][k] + l1 * c[1][k] + l2 * c[2][k]);
                    assert_eq!(
                        rays.lit(f, p),
                        want,
                        "{mode:?} light {light:?}: facet {f} at ({l1}, {l2})"
                    );
                    if want {
                        lit += 1;
                    } else {
                        dark += 1;
                    }
                }
            }
            // Both answers are tried, thousands of times where the light is low.
            let low = light.theta_deg >= 60.0;
            assert!(
                lit > 1000 && (!low || dark > 300),
                "{mode:?} {light:?}: {lit} lit, {dark} dark"
            );
        }
    }
}

/// A real scan whose near-vertical walls are thinner than a light pixel (`sample-land.x3p`,
/// view 60°/45°, light 70°/200°): the raster G2 at 1024² is within 1e-3 of exact (the light's
/// ID image, which such walls slip through, erred by +1.9e-2 here), and its predicted error
/// is no smaller than the error it makes.
#[test]
fn raster_g2_on_a_scan_casts_the_thin_walls_shadows() {
    let path = common::scan("sample-land.x3p");
    let name = path.to_str().unwrap();
    let s = load(Some(name), &LoadOptions::default()).unwrap();
    let (v, l) = (d(60.0, 45.0), d(70.0, 200.0));
    let (e, _) = exact(&s, name, v, l, BoundaryMode::None).unwrap();
    let b = BoundaryMode::None.resolve(&s, name).unwrap();
    let mut r = Rasterizer::of_surface(gpu(), &s, b).unwrap();
    for res in [1024, 2048] {
        let row = raster(&mut r, &s, v, l, &b, res).unwrap();
        let err = (row.g2.unwrap() - e.g2.unwrap()).abs();
        let predicted = row.predicted_error.unwrap();
        assert!(err < 1e-3, "{res}²: |ΔG2| = {err:e}");
        assert!(
            predicted >= err,
            "{res}²: predicted {predicted:e}, made {err:e}"
        );
        assert!(predicted < 2e-3, "{res}²: predicted {predicted:e}");
    }
}

/// A run's lights share the view's ID image: each raster row is what that light alone gives.
#[test]
fn a_light_sweep_shares_the_view_image() {
    use facetvis::method::Methods;
    use facetvis::study::g2::{run, G2Config};
    use facetvis::study::progress::Silent;
    let s = load(Some(GAUSS), &LoadOptions::default()).unwrap();
    let mode = BoundaryMode::Periodic;
    let b = mode.resolve(&s, GAUSS).unwrap();
    let v = d(50.0, 10.0);
    let lights = vec![d(30.0, 200.0), d(70.0, 180.0), d(85.0, 90.0)];
    let cfg = G2Config {
        view: v,
        lights: lights.clone(),
        methods: Methods::RASTER,
        boundary: mode,
        resolution: 512,
        models: None,
    };
    let rec = run(&s, GAUSS, &cfg, Some(gpu()), &Silent).unwrap();
    assert_eq!(rec.rows.len(), 3);
    let mut r = Rasterizer::of_surface(gpu(), &s, b).unwrap();
    for (row, &l) in rec.rows.iter().zip(&lights) {
        let alone = raster(&mut r, &s, v, l, &b, 512).unwrap();
        assert_eq!(row.g2, alone.g2, "{l:?}");
        assert_eq!(row.predicted_error, alone.predicted_error, "{l:?}");
    }
    assert!(
        rec.rows[0].g2 > rec.rows[2].g2,
        "the grazing light shadows more"
    );
}

#[test]
fn binned_g1_sums_back_to_the_whole_and_raster_bins_converge() {
    let s = load(Some(GAUSS), &LoadOptions::default()).unwrap();
    let mode = BoundaryMode::Periodic;
    let b = mode.resolve(&s, GAUSS).unwrap();
    let bins = NormalBins {
        n_theta: 6,
        n_phi: 8,
    };
    let w = d(60.0, 20.0);
    let v = visible_areas(&s.positions, &s.triangles, w.omega(), &b).unwrap();
    let rows = bin_rows(
        &s,
        bins,
        facetvis::method::Method::Exact,
        &v.visible,
        &v.projected,
    );
    let (num, den): (f64, f64) = rows
        .iter()
        .filter(|r| r.projected > 0.0)
        .map(|r| (r.g1.unwrap() * r.projected, r.projected))
        .fold((0.0, 0.0), |a, x| (a.0 + x.0, a.1 + x.1));
    assert!(
        (num / den - v.g1().unwrap()).abs() < 1e-12,
        "binned G1 weighted back: {} vs {}",
        num / den,
        v.g1().unwrap()
    );
    // ∫ D cos θm dω = 1 and ∫ D_ωo dω = 1 (bin-centre cosines: a coarse quadrature).
    let ndf: f64 = rows
        .iter()
        .enumerate()
        .map(|(k, r)| {
            r.ndf
                * bins.solid_angle(k / 8, k % 8)
                * ((r.theta_m_lo + r.theta_m_hi) / 2.0).to_radians().cos()
        })
        .sum();
    assert!((ndf - 1.0).abs() < 0.03, "∫ D cos θm dω = {ndf}");
    let vndf: f64 = rows
        .iter()
        .enumerate()
        .map(|(k, r)| r.vndf * bins.solid_angle(k / 8, k % 8))
        .sum();
    assert!((vndf - 1.0).abs() < 1e-12);
    // Raster bins from per-facet pixel counts converge to the exact ones.
    let mut r = Rasterizer::of_mesh(gpu(), &s, b).unwrap();
    let counted = counted_facets(&s, &b);
    let proj = projected_areas(&s, w.omega(), &counted);
    let mut worst = vec![];
    for res in [256, 2048] {
        let c = r.count(w.omega(), res).unwrap();
        let vis: Vec<f64> = c
            .counts
            .iter()
            .map(|&k| k as f64 * c.view.grid.pixel_area())
            .collect();
        let rr = bin_rows(&s, bins, facetvis::method::Method::Raster, &vis, &proj);
        worst.push(
            rows.iter()
                .zip(&rr)
                .filter(|(a, _)| a.projected > 1e-3)
                .map(|(a, b)| (a.g1.unwrap() - b.g1.unwrap()).abs())
                .fold(0.0, f64::max),
        );
    }
    assert!(worst[1] < worst[0] && worst[1] < 0.01, "{worst:?}");
}

#[test]
fn vgroove_bins_match_the_v_cavity_closed_form() {
    let spec = "vgroove:slope=40,periods=4";
    let s = load(Some(spec), &LoadOptions::default()).unwrap();
    let b = BoundaryMode::Periodic.resolve(&s, spec).unwrap();
    let bins = NormalBins {
        n_theta: 9,
        n_phi: 4,
    };
    let tm = 40f64.to_radians();
    for theta in [30.0, 55.0, 70.0, 85.0] {
        let w = d(theta, 0.0);
        let v = visible_areas(&s.positions, &s.triangles, w.omega(), &b).unwrap();
        let rows = bin_rows(
            &s,
            bins,
            facetvis::method::Method::Exact,
            &v.visible,
            &v.projected,
        );
        let o = w.omega();
        for r in rows.iter().filter(|r| r.facets > 0) {
            // The bin's normal: tilted by 40° toward +x (φm = 0) or −x (φm = 180°).
            let sx = ((r.phi_m_lo + r.phi_m_hi) / 2.0)
                .to_radians()
                .cos()
                .signum();
            let m = [sx * tm.sin(), 0.0, tm.cos()];
            let om = o[0] * m[0] + o[2] * m[2];
            match r.g1 {
                None => assert!(om <= 1e-12, "θ={theta}: a facing bin has no projected area"),
                Some(g) => {
                    let want = (2.0 * tm.cos() * o[2] / om).min(1.0);
                    assert!(
                        (g - want).abs() < 1e-12,
                        "θ={theta} φm∈[{}, {}): G1 {g} vs V-cavity {want}",
                        r.phi_m_lo,
                        r.phi_m_hi
                    );
                }
            }
        }
    }
}

#[test]
fn g2_and_normals_commands_write_their_outputs() {
    // One light: JSON rows carry method and g2.
    let o = facetvis(&[
        "g2",
        "gaussian:n=12,seed=3",
        "--view",
        "45,0",
        "--light",
        "60,180",
        "--method",
        "both",
        "--resolution",
        "512",
        "--periodic",
        "--json",
    ]);
    let rows = json_lines(&o);
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (rows[0]["method"].as_str(), rows[1]["method"].as_str()),
        (Some("exact"), Some("raster"))
    );
    // G2 ≤ G1(ωo), each method against its own G1 (a raster G1 may exceed 1 by its pixel error:
    // here it is 1.0002, with G2 just below it).
    for r in &rows {
        let g = r["g2"].as_f64().unwrap();
        assert!(
            g > 0.0 && g <= r["g1_view"].as_f64().unwrap() + 1e-12,
            "{r}"
        );
    }
    assert!(rows[0]["g2"].as_f64().unwrap() <= 1.0);
    // A sweep over lights, and the per-normal quantities.
    let d = tempfile::tempdir().unwrap();
    let g2 = d.path().join("g2");
    facetvis(&[
        "g2",
        "gaussian:n=12,seed=3",
        "--view",
        "45,0",
        "--light-theta",
        "0:80:20",
        "--light-phi",
        "0,180",
        "--method",
        "exact",
        "--periodic",
        "--out",
        g2.to_str().unwrap(),
    ]);
    let rec: facetvis::study::g2::G2Record =
        serde_json::from_slice(&std::fs::read(g2.join("g2.json")).unwrap()).unwrap();
    assert_eq!(rec.rows.len(), 10);
    assert_eq!(
        image::open(g2.join("g2.png")).unwrap().width(),
        facetvis::report::plot::SIZE.0
    );
    let nm = d.path().join("nm");
    facetvis(&[
        "normals",
        "vgroove:slope=30,periods=4",
        "--theta",
        "70",
        "--method",
        "both",
        "--resolution",
        "512",
        "--periodic",
        "--bins-phi",
        "4",
        "--out",
        nm.to_str().unwrap(),
    ]);
    let rec: facetvis::study::normals::NormalsRecord =
        serde_json::from_slice(&std::fs::read(nm.join("normals.json")).unwrap()).unwrap();
    assert_eq!(rec.rows.len(), 2 * 9 * 4);
    let mut rd = csv::Reader::from_path(nm.join("normals.csv")).unwrap();
    assert_eq!(
        rd.deserialize::<facetvis::study::normals::BinRow>().count(),
        rec.rows.len()
    );
    for f in [
        "ndf.png",
        "vndf_exact.png",
        "ratio_exact.png",
        "vndf_raster.png",
        "ratio_raster.png",
    ] {
        let img = image::open(nm.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!((img.width(), img.height()), facetvis::report::plot::SIZE);
    }
}

/// At ωi = ωo (the light-facing share is 1, the azimuths' difference 0) the three Smith forms
/// with the mesh's own Λ are G1², 1/(1 + 2Λ) and G1, where on a periodic heightfield the mesh's
/// own Smith G1 = 1/(1 + Λ) is the measured G1: checked to 1e-12 from normal incidence to 85°.
#[test]
fn the_g2_forms_at_one_direction_are_g1_squared_correlated_and_g1() {
    use facetvis::study::g2::{azimuth_correlation, forms};
    let s = load(Some(GAUSS), &LoadOptions::default()).unwrap();
    for w in [d(0.0, 0.0), d(30.0, 20.0), d(60.0, 135.0), d(85.0, -60.0)] {
        let (r, _) = exact(&s, GAUSS, w, w, BoundaryMode::Periodic).unwrap();
        let g1 = r.g1_view.unwrap();
        let lambda = 1.0 / g1 - 1.0;
        assert_eq!(r.light_facing, 1.0, "{w:?}");
        assert!((r.smith_separable - g1 * g1).abs() < 1e-12, "{w:?}: {r:?}");
        assert!(
            (r.smith_correlated - 1.0 / (1.0 + 2.0 * lambda)).abs() < 1e-12,
            "{w:?}"
        );
        assert!((r.smith_direction_correlated - g1).abs() < 1e-12, "{w:?}");
    }
    // λ(φ): 0 for the same azimuth, 4.41π/(4.41π + 1) for opposite ones, symmetric, and the
    // direction-correlated form between the fully correlated and the height-correlated.
    assert_eq!(azimuth_correlation(d(40.0, 10.0), d(70.0, 10.0)), 0.0);
    let pi = std::f64::consts::PI;
    let opposite = azimuth_correlation(d(40.0, 10.0), d(70.0, 190.0));
    assert!((opposite - 4.41 * pi / (4.41 * pi + 1.0)).abs() < 1e-15);
    assert_eq!(
        azimuth_correlation(d(40.0, 350.0), d(70.0, 80.0)),
        azimuth_correlation(d(40.0, 80.0), d(70.0, -10.0))
    );
    let [sep, cor, dir] = forms(0.8, 0.3, 0.5, opposite);
    assert!(sep < cor && cor < dir && dir < 0.8 / 1.5);
}

/// On the default periodic Gaussian, seen from 75° with lights over θ 0–85° on the same side,
/// across and opposite: the height-correlated form beats the separable one and the
/// direction-and-height-correlated beats both (as Heitz 2014 finds for Gaussian surfaces), and
/// a fitted GGX gives each renderer its own line.
#[test]
fn correlated_forms_beat_the_separable_one_on_a_gaussian() {
    use facetvis::method::Methods;
    use facetvis::study::g2::{run, G2Config};
    use facetvis::study::model::{ModelSet, Roughness};
    use facetvis::study::progress::Silent;
    let s = load(None, &LoadOptions::default()).unwrap();
    let lights: Vec<Direction> = (0..=17)
        .flat_map(|t| [45.0, 135.0, 225.0].map(|p| d(5.0 * t as f64, p)))
        .collect();
    let cfg = G2Config {
        view: d(75.0, 45.0),
        lights,
        methods: Methods::EXACT,
        boundary: BoundaryMode::Periodic,
        resolution: 512,
        models: Some(ModelSet {
            source: "test".into(),
            beckmann: None,
            ggx: Some(Roughness::isotropic(0.24)),
        }),
    };
    let rec = run(&s, "default", &cfg, None, &Silent).unwrap();
    let rmse = |form: &str| {
        rec.forms
            .iter()
            .find(|f| f.form == form && f.lambda == "mesh")
            .unwrap()
            .rmse
    };
    let (sep, cor, dir) = (
        rmse("separable"),
        rmse("height-correlated"),
        rmse("direction-height-correlated"),
    );
    println!("RMSE over 54 pairs: separable {sep:.4e}, height-correlated {cor:.4e}, direction-and-height-correlated {dir:.4e}");
    assert!(cor < sep && dir < cor, "{sep} {cor} {dir}");
    let lines: Vec<&str> = rec
        .forms
        .iter()
        .filter_map(|f| f.renderer.as_deref())
        .collect();
    assert_eq!(lines.len(), 5, "{lines:?}");
    let mitsuba = rec
        .forms
        .iter()
        .find(|f| f.renderer.as_deref() == Some("Mitsuba 3"))
        .unwrap();
    assert_eq!((mitsuba.form.as_str(), mitsuba.pairs), ("separable", 54));
}
