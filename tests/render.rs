//! `facetvis render`: PNGs of the requested width, fitted in height; a flat surface shows no masked pixel; a V-groove
//! seen at a grazing angle shows, in every pixel, the visible fraction of the V-cavity closed form.

mod common;

use common::facetvis;
use facetvis::report::render::{fraction_colour, BACKGROUND};

/// Renders and reads back the PNG.
fn render(args: &[&str]) -> image::RgbImage {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("v.png");
    let mut a: Vec<&str> = vec!["render"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let o = facetvis(&a);
    assert!(
        o.status.success(),
        "{a:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    image::open(&out).unwrap().to_rgb8()
}

/// The view's pixels (the legend column, 120 px on the right, left out), as visible fractions
/// decoded from the colour map; background pixels are skipped, other colours are `None`.
fn fractions(img: &image::RgbImage) -> Vec<Option<f64>> {
    let table: Vec<(f64, [u8; 3])> = (0..=1000)
        .map(|k| (k as f64 / 1000.0, fraction_colour(k as f64 / 1000.0)))
        .collect();
    let mut out = vec![];
    for (x, _, p) in img.enumerate_pixels() {
        if x >= img.width() - 120 || p.0 == BACKGROUND {
            continue;
        }
        // Neighbouring fractions may share a colour: ties go to the larger one (the last).
        let (f, d) = table
            .iter()
            .rev()
            .map(|(f, c)| {
                let d: i32 = (0..3).map(|k| (c[k] as i32 - p.0[k] as i32).abs()).sum();
                (*f, d)
            })
            .min_by_key(|x| x.1)
            .unwrap();
        out.push((d <= 3).then_some(f));
    }
    out
}

#[test]
fn pictures_have_the_requested_size() {
    for args in [
        vec!["flat:n=4", "--theta", "30", "--resolution", "300"],
        vec![
            "flat:n=4",
            "--theta",
            "30",
            "--resolution",
            "300",
            "--method",
            "raster",
        ],
        vec!["gaussian:n=32", "--relief", "--resolution", "300"],
    ] {
        // R wide, the longer side, and no taller than the view (or the legend) needs.
        let img = render(&args);
        let (w, h) = img.dimensions();
        assert!(w == 300 && (100..=300).contains(&h), "{args:?}: {w} × {h}");
    }
    let o = facetvis(&["render", "vgroove:slope=30,periods=2,angle=30", "--relief"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a rotated V-groove is no height grid"
    );
}

/// G1 as the picture shows it: each facet's pixels are its visible area and carry its fraction
/// f = visible/projected, so Σ_pixels 1/f counts its projected area: G1 = N / Σ 1/f.
fn g1_of(f: &[Option<f64>]) -> f64 {
    let inv: f64 = f
        .iter()
        .map(|x| 1.0 / x.expect("only colour-map pixels"))
        .sum();
    f.len() as f64 / inv
}

#[test]
fn a_flat_surface_shows_no_masked_pixel() {
    let img = render(&[
        "flat:n=8",
        "--theta",
        "65",
        "--phi",
        "20",
        "--resolution",
        "400",
    ]);
    let f = fractions(&img);
    assert!(f.len() > 10_000, "the surface covers the view");
    assert!(
        f.iter().all(|x| *x == Some(1.0)),
        "exact: a pixel that is not fully visible"
    );
    // The raster's per-facet fractions carry its pixel error (a facet of ~600 pixels gains or
    // loses a few along its edges); none is masked beyond that, and no pixel is left empty.
    let img = render(&[
        "flat:n=8",
        "--theta",
        "65",
        "--phi",
        "20",
        "--method",
        "raster",
        "--resolution",
        "400",
    ]);
    let r = fractions(&img);
    assert!((r.len() as f64 - f.len() as f64).abs() < 0.01 * f.len() as f64);
    assert!(
        r.iter().all(|x| x.is_some_and(|v| v >= 0.9)),
        "raster: a masked pixel"
    );
    assert!(g1_of(&r) > 0.99, "raster G1 of the picture {}", g1_of(&r));
}

#[test]
fn a_grazing_vgroove_shows_the_closed_form_masked_fraction() {
    // Slope 30°, seen at θ = 75° across the grooves: the faces toward the viewer are partly
    // masked by the ridges, f = 2 cos θm cos θo / (ωo·n) (the V-cavity), and the others face
    // away (culled, hidden under the visible ones). Each face is two triangles that the masked
    // band cuts unequally, so the picture's G1 (N / Σ 1/f over its pixels) is what must match.
    let (tm, to) = (30f64.to_radians(), 75f64.to_radians());
    let p_plus = tm.cos() * to.cos() + tm.sin() * to.sin();
    let want = 2.0 * tm.cos() * to.cos() / p_plus;
    assert!((want - 0.634).abs() < 1e-3);
    for (method, tol) in [("exact", 0.006), ("raster", 0.03)] {
        let img = render(&[
            "vgroove:slope=30,periods=4",
            "--theta",
            "75",
            "--method",
            method,
            "--periodic",
            "--resolution",
            "600",
        ]);
        let f = fractions(&img);
        assert!(f.len() > 10_000);
        let g = g1_of(&f);
        assert!(
            (g - want).abs() <= tol,
            "{method}: the picture shows G1 = {g:.4}, not {want:.4}"
        );
    }
}
