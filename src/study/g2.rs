//! Shadowing with masking: the height-correlated masking–shadowing function G2(ωi, ωo) measured
//! on the mesh, against Smith's separable and height-correlated forms.
//!
//! Normalization (the one G1 has): G2(ωi, ωo) = Σ_f A_f^{visible ∩ lit} ⟨ωo, n_f⟩ / Σ_f A_f
//! ⟨ωo, n_f⟩⁺ over the counted facets, so G2(ω, ω) = G1(ω) and G2 ≤ G1(ωo); a facet facing away
//! from the light is unlit. The visible-and-lit fraction of each facet is symmetric in ωi and ωo,
//! so reciprocity holds per facet and per normal bin, G2(ωi, ωo, ωm) = G2(ωo, ωi, ωm), while the
//! whole-surface value is weighted toward the viewer.
//!
//! - exact: `facetvis_oracle::visible_and_lit`: the lit pieces carried onto the view's grid and
//!   intersected with the visible pieces by the oracle's exact predicates, with a certified
//!   bound (its method and proof are in the oracle's `shadowing` module);
//! - raster: the view's ID image samples the visible points at pixel centres; from each, a
//!   shadow ray towards the light is tested against every facet facing the light that its
//!   bins list (`shadow_rays.rs`), so thin occluders cast their shadows and the error is the
//!   view's sampling alone (why not the light's ID image: `docs/design.md`, "G2's raster
//!   test").
//!
//! Smith's Λ models masking only, not a facet facing away from the light, so every Smith form
//! is multiplied by F, the share of the viewer's projected area that faces the light:
//! separable F·G1(ωi)·G1(ωo), height-correlated F/(1 + Λ(ωi) + Λ(ωo)), and direction-and-
//! height-correlated F/(1 + max(Λi, Λo) + λ(φ)·min(Λi, Λo)) with λ(φ) = 4.41φ/(4.41φ + 1),
//! φ ∈ [0, π] the azimuths' difference (Ross, Dion and Potvin 2005, as Heitz 2014 gives it in
//! "Understanding the Masking-Shadowing Function", section 6), with the mesh's own Λ. At
//! ωi = ωo (F = 1, φ = 0) they are G1², 1/(1 + 2Λ) and G1. Each run reports each form's
//! misfit against the measured G2 ([`FormMisfit`]), and with fitted models, each renderer's:
//! its own form with the fitted GGX Λ.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::boundary::{counted_facets, BoundaryMode};
use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::raster::{RasterCounts, Rasterizer};
use crate::study::model::Distribution;
use crate::study::shadow_rays::ShadowRays;
use crate::study::smith::MeshSlopes;
use crate::study::{Method, Methods};
use crate::surface::Surface;
use crate::vector::dot;

/// One G2 measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct G2Row {
    pub method: Method,
    pub view_theta_deg: f64,
    pub view_phi_deg: f64,
    pub light_theta_deg: f64,
    pub light_phi_deg: f64,
    pub g2: Option<f64>,
    /// Exact method: certified bound on |g2 − its exact value for the input mesh|.
    #[serde(default)]
    pub error_bound: Option<f64>,
    /// Raster: the predicted error, the largest |G2 at R − G2 at R/2| over the four samplings
    /// at R/2 that the image holds (every second pixel of every second row, at each of the four
    /// offsets). The error of sampling at pixel centres falls with R, so the step from R/2 to
    /// R is no smaller than what is left at R unless the error has stopped falling
    /// (`docs/design.md`, "G2's raster test").
    #[serde(default)]
    pub predicted_error: Option<f64>,
    pub g1_view: Option<f64>,
    pub g1_light: Option<f64>,
    /// Σ visible-and-lit area projected toward ωo, and the G1 denominator it is divided by.
    pub visible_lit_area: f64,
    pub projected_area: f64,
    /// F: the share of the viewer's projected area that faces the light.
    pub light_facing: f64,
    pub smith_separable: f64,
    pub smith_correlated: f64,
    /// The direction-and-height-correlated form, with the mesh's own Λ.
    #[serde(default)]
    pub smith_direction_correlated: f64,
    /// With fitted models: their height-correlated F/(1 + Λ(ωi) + Λ(ωo)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_beckmann_correlated: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_ggx_correlated: Option<f64>,
    pub resolution: Option<u32>,
    /// What the row took. A run's raster rows share the view's ID image: the first row's time
    /// includes it, the others' are their light's alone.
    pub seconds: f64,
}

/// Per facet, the fraction of its area that is visible from ωo and lit from ωi (exact method).
pub type FacetFractions = Vec<f64>;

/// λ(φ) of the direction-and-height-correlated form: 4.41φ/(4.41φ + 1), φ ∈ [0, π] the
/// difference of the two directions' azimuths.
pub fn azimuth_correlation(view: Direction, light: Direction) -> f64 {
    let d = (view.phi_deg - light.phi_deg).rem_euclid(360.0);
    let phi = d.min(360.0 - d).to_radians();
    4.41 * phi / (4.41 * phi + 1.0)
}

/// The three Smith forms of G2 (separable, height-correlated, direction-and-height-correlated)
/// from the light-facing share `f`, Λ(ωo), Λ(ωi) and λ(φ).
pub fn forms(f: f64, lo: f64, li: f64, lambda: f64) -> [f64; 3] {
    [
        f / ((1.0 + lo) * (1.0 + li)),
        f / (1.0 + lo + li),
        f / (1.0 + lo.max(li) + lambda * lo.min(li)),
    ]
}

fn smith(s: &Surface, view: Direction, light: Direction, counted: &[bool]) -> (f64, [f64; 3]) {
    let (wo, wi) = (view.omega(), light.omega());
    let (mut all, mut both) = (0.0, 0.0);
    for f in 0..s.facet_count() {
        if !counted[f] {
            continue;
        }
        let a = s.area_vector(f);
        let (po, pi) = (dot(a, wo), dot(a, wi));
        if po > 0.0 {
            all += po;
            if pi > 0.0 {
                both += po;
            }
        }
    }
    let f = if all > 0.0 { both / all } else { 0.0 };
    let m = MeshSlopes::new(s, counted);
    let l = m.lambdas(&[view, light]);
    (f, forms(f, l[0], l[1], azimuth_correlation(view, light)))
}

/// G2 by the exact method, with each facet's visible-and-lit fraction.
pub fn exact(
    s: &Surface,
    name: &str,
    view: Direction,
    light: Direction,
    mode: BoundaryMode,
) -> Result<(G2Row, FacetFractions)> {
    let b = mode.resolve(s, name)?;
    let t0 = std::time::Instant::now();
    let r = facetvis_oracle::visible_and_lit(
        &s.positions,
        &s.triangles,
        view.omega(),
        light.omega(),
        &b,
    )
    .map_err(|e| Error::new(name, e.to_string()))?;
    let (vo, vi) = (&r.view, &r.light);
    let fractions: Vec<f64> = (0..s.facet_count())
        .map(|f| {
            if vo.projected[f] > 0.0 {
                (r.visible_lit[f] / vo.projected[f]).clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect();
    let lit = r.visible_lit_area;
    let seconds = t0.elapsed().as_secs_f64();
    let (light_facing, [sep, cor, dir]) = smith(s, view, light, &counted_facets(s, &b));
    let row = G2Row {
        method: Method::Exact,
        view_theta_deg: view.theta_deg,
        view_phi_deg: view.phi_deg,
        light_theta_deg: light.theta_deg,
        light_phi_deg: light.phi_deg,
        g2: r.g2(),
        error_bound: r.g2_bound(),
        predicted_error: None,
        g1_view: vo.g1(),
        g1_light: vi.g1(),
        visible_lit_area: lit,
        projected_area: vo.projected_area,
        light_facing,
        smith_separable: sep,
        smith_correlated: cor,
        smith_direction_correlated: dir,
        fit_beckmann_correlated: None,
        fit_ggx_correlated: None,
        resolution: None,
        seconds,
    };
    Ok((row, fractions))
}

/// The view's side of the raster G2, which every light of a run shares: its counts and its ID
/// image at R (one tile, so R up to the adapter's texture side), and what they took.
pub struct ViewImage {
    view: Direction,
    counts: RasterCounts,
    ids: Vec<u32>,
    resolution: u32,
    seconds: f64,
}

impl ViewImage {
    pub fn new(r: &mut Rasterizer, view: Direction, resolution: u32) -> Result<ViewImage> {
        let t0 = std::time::Instant::now();
        let (counts, ids) = r.count_with_ids(view.omega(), resolution)?;
        Ok(ViewImage {
            view,
            counts,
            ids,
            resolution,
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}

/// G2 by rasterization at resolution R: the view's ID image samples the visible points at
/// pixel centres, and a shadow ray from each towards the light decides whether it is lit
/// ([`ShadowRays`]). The predicted error is the largest step from the image's samplings at R/2
/// (see [`G2Row::predicted_error`]). The row's time includes the view's image.
pub fn raster(
    r: &mut Rasterizer,
    s: &Surface,
    view: Direction,
    light: Direction,
    boundary: &facetvis_oracle::Boundary,
    resolution: u32,
) -> Result<G2Row> {
    let image = ViewImage::new(r, view, resolution)?;
    let mut row = raster_with(r, s, &image, light, boundary)?;
    row.seconds += image.seconds;
    Ok(row)
}

/// As [`raster`], with the view's image made already; the row's time is the light's alone.
pub fn raster_with(
    r: &mut Rasterizer,
    s: &Surface,
    image: &ViewImage,
    light: Direction,
    boundary: &facetvis_oracle::Boundary,
) -> Result<G2Row> {
    let t0 = std::time::Instant::now();
    let view = image.view;
    let (co, ids_o) = (&image.counts, &image.ids);
    let resolution = image.resolution;
    let ci = r.count(light.omega(), resolution)?;
    let rays = ShadowRays::new(s, &ci.view)?;
    let go = &co.view.grid;
    let vo = &co.view;
    let (width, height) = (go.width as usize, go.height as usize);
    // Per row, the lit pixels of each of the four samplings at R/2: the pixels whose column
    // and row have a given parity, each standing for a 2 × 2 cell of a lattice twice as
    // coarse. Together they are the image's lit pixels.
    let phases: [u64; 4] = (0..height)
        .into_par_iter()
        .map(|row| {
            let v = go.v0 + (go.height as f64 - row as f64 - 0.5) * go.pixel[1];
            let mut n = [0u64; 4];
            for x in 0..width {
                let id = ids_o[row * width + x];
                if id == 0 {
                    continue;
                }
                let f = (id - 1) as usize;
                let u = go.u0 + (x as f64 + 0.5) * go.pixel[0];
                if rays.lit(f, on_facet(s, vo, f, [u, v])) {
                    n[2 * (row % 2) + x % 2] += 1;
                }
            }
            n
        })
        .reduce(|| [0; 4], |a, b| [0, 1, 2, 3].map(|k| a[k] + b[k]));
    let lit: u64 = phases.iter().sum();
    let seconds = t0.elapsed().as_secs_f64();
    let (light_facing, [sep, cor, dir]) = smith(s, view, light, &counted_facets(s, boundary));
    let num = lit as f64 * go.pixel_area();
    let (po, pi) = (vo.projected_area, ci.view.projected_area);
    let g2 = (po > 0.0).then(|| num / po);
    // The largest step from a sampling at R/2 to the whole image's.
    let step = |g: f64| {
        phases
            .iter()
            .map(|&n| (4.0 * n as f64 * go.pixel_area() / po - g).abs())
            .fold(0.0, f64::max)
    };
    Ok(G2Row {
        method: Method::Raster,
        view_theta_deg: view.theta_deg,
        view_phi_deg: view.phi_deg,
        light_theta_deg: light.theta_deg,
        light_phi_deg: light.phi_deg,
        g2,
        error_bound: None,
        predicted_error: g2.map(step),
        g1_view: (po > 0.0).then(|| co.visible_area() / po),
        g1_light: (pi > 0.0).then(|| ci.visible_area() / pi),
        visible_lit_area: num,
        projected_area: po,
        light_facing,
        smith_separable: sep,
        smith_correlated: cor,
        smith_direction_correlated: dir,
        fit_beckmann_correlated: None,
        fit_ggx_correlated: None,
        resolution: Some(resolution),
        seconds,
    })
}

/// The point of facet f that the view's pixel centre (u, v) samples: where the pixel's ray meets
/// the facet, by barycentric coordinates on the view's screen, clamped into the facet. A centre
/// that the ID image gave to f may lie just outside f's triangle (the image snaps corners to
/// its subpixels); there the facet's plane runs on under its neighbour, which would shadow it.
/// Clamped, the point lies on f, on its side of every edge it shares.
fn on_facet(s: &Surface, view: &crate::raster::view::View, f: usize, q: [f64; 2]) -> [f64; 3] {
    let p = s.corners(f);
    let c = p.map(|x| view.screen(x));
    let edge =
        |a: [f64; 3], b: [f64; 3]| (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
    // Each edge's function is the weight of the corner opposite it; the facet faces the view,
    // so its corners run counter-clockwise and the weights inside are positive.
    let l = [edge(c[1], c[2]), edge(c[2], c[0]), edge(c[0], c[1])].map(|x| x.max(0.0));
    let sum = l[0] + l[1] + l[2];
    if sum.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return p[0];
    }
    let at = |k: usize| (l[0] * p[0][k] + l[1] * p[1][k] + l[2] * p[2][k]) / sum;
    [at(0), at(1), at(2)]
}

/// Every parameter and the rows of a `g2` run (one light or a sweep over lights).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct G2Record {
    pub info: crate::study::provenance::RunInfo,
    pub view: Direction,
    /// The fitted models beside Smith's (`--models`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<crate::study::model::ModelSet>,
    pub rows: Vec<G2Row>,
    /// Each Smith form's misfit against the measured G2, per method; with fitted models, each
    /// renderer's form with the fitted GGX Λ.
    #[serde(default)]
    pub forms: Vec<FormMisfit>,
}

/// How far one form of G2 is from the measured one over a run's (view, light) pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FormMisfit {
    /// `separable`, `height-correlated` or `direction-height-correlated`.
    pub form: String,
    /// Whose Λ: `mesh` (the surface's own slopes) or the fitted model's (`ggx fit`).
    pub lambda: String,
    /// The renderer that pairs this form with the fitted model, if it is a renderer's line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub renderer: Option<String>,
    /// The method whose G2 it is measured against.
    pub method: Method,
    pub pairs: usize,
    pub rmse: f64,
    pub max_abs_error: f64,
    pub max_at_view: Direction,
    pub max_at_light: Direction,
}

/// The names of the three forms, in [`forms`]'s order.
pub const FORMS: [&str; 3] = [
    "separable",
    "height-correlated",
    "direction-height-correlated",
];

/// Each form's misfit over `rows` with a G2, per method, with the mesh's Λ; with `models`'
/// GGX fit, each renderer's own form with its Λ.
fn misfits(
    rows: &[G2Row],
    models: Option<&crate::study::model::ModelSet>,
) -> Result<Vec<FormMisfit>> {
    use crate::study::renderer::{G2Form, Renderer};
    let mut out = vec![];
    for method in [Method::Exact, Method::Raster] {
        let mine: Vec<&G2Row> = rows
            .iter()
            .filter(|r| r.method == method && r.g2.is_some())
            .collect();
        if mine.is_empty() {
            continue;
        }
        let dirs = |r: &G2Row| -> Result<(Direction, Direction)> {
            Ok((
                Direction::new(r.view_theta_deg, r.view_phi_deg)?,
                Direction::new(r.light_theta_deg, r.light_phi_deg)?,
            ))
        };
        let mut values: Vec<(String, String, Option<String>, Vec<f64>)> = FORMS
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let v = mine
                    .iter()
                    .map(|r| {
                        [
                            r.smith_separable,
                            r.smith_correlated,
                            r.smith_direction_correlated,
                        ][k]
                    })
                    .collect();
                (name.to_string(), "mesh".to_string(), None, v)
            })
            .collect();
        if let Some(ggx) = models.and_then(|m| m.ggx) {
            let d = Distribution::Ggx;
            let mut fitted = [vec![], vec![], vec![]];
            for r in &mine {
                let (v, l) = dirs(r)?;
                let lam = |x: Direction| d.lambda(ggx.alpha(x.phi_deg), x.theta_deg);
                let f = forms(r.light_facing, lam(v), lam(l), azimuth_correlation(v, l));
                for k in 0..3 {
                    fitted[k].push(f[k]);
                }
            }
            for rd in Renderer::ALL {
                let k = match rd.g2() {
                    G2Form::Separable => 0,
                    G2Form::HeightCorrelated => 1,
                };
                values.push((
                    FORMS[k].to_string(),
                    "ggx fit".to_string(),
                    Some(rd.label().to_string()),
                    fitted[k].clone(),
                ));
            }
        }
        for (form, lambda, renderer, v) in values {
            let errors: Vec<f64> = mine
                .iter()
                .zip(&v)
                .map(|(r, m)| m - r.g2.expect("rows with a G2"))
                .collect();
            let (k, max) = errors.iter().enumerate().fold((0, 0.0), |a, (k, e)| {
                if e.abs() > a.1 {
                    (k, e.abs())
                } else {
                    a
                }
            });
            let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
            let (at_view, at_light) = dirs(mine[k])?;
            out.push(FormMisfit {
                form,
                lambda,
                renderer,
                method,
                pairs: mine.len(),
                rmse,
                max_abs_error: max,
                max_at_view: at_view,
                max_at_light: at_light,
            });
        }
    }
    Ok(out)
}

/// What a `g2` run measures: one view, one or more lights.
#[derive(Debug, Clone, PartialEq)]
pub struct G2Config {
    pub view: Direction,
    pub lights: Vec<Direction>,
    pub methods: Methods,
    pub boundary: BoundaryMode,
    /// Raster: the side of each ID buffer.
    pub resolution: u32,
    /// Fitted models whose height-correlated G2 goes beside Smith's.
    pub models: Option<crate::study::model::ModelSet>,
}

/// G2 for a fixed view and each light, with the chosen methods (`gpu` for the raster).
pub fn run(
    s: &Surface,
    name: &str,
    cfg: &G2Config,
    gpu: Option<&crate::raster::Gpu>,
    progress: &dyn crate::study::progress::Progress,
) -> Result<G2Record> {
    let (view, lights, methods, mode, resolution) = (
        cfg.view,
        &cfg.lights,
        cfg.methods,
        cfg.boundary,
        cfg.resolution,
    );
    let b = mode.resolve(s, name)?;
    let gpu = crate::study::raster_gpu(methods.raster, gpu)?;
    let mut r = match gpu {
        Some(g) => Some(Rasterizer::of_surface(g, s, b)?),
        None => None,
    };
    progress.begin("g2", lights.len());
    let mut rows = vec![];
    // The view's image once for all lights: the first raster row's time includes it.
    let image = match r.as_mut() {
        Some(r) => Some(ViewImage::new(r, view, resolution)?),
        None => None,
    };
    for (k, &l) in lights.iter().enumerate() {
        if methods.exact {
            rows.push(exact(s, name, view, l, mode)?.0);
        }
        if let (Some(r), Some(im)) = (r.as_mut(), image.as_ref()) {
            let mut row = raster_with(r, s, im, l, &b)?;
            if k == 0 {
                row.seconds += im.seconds;
            }
            rows.push(row);
        }
        progress.step();
    }
    progress.end();
    if let Some(m) = &cfg.models {
        for row in &mut rows {
            let (v, l) = (
                Direction::new(row.view_theta_deg, row.view_phi_deg)?,
                Direction::new(row.light_theta_deg, row.light_phi_deg)?,
            );
            let correlated = |d: Distribution, r: &crate::study::model::Roughness| {
                let lam = |x: Direction| d.lambda(r.alpha(x.phi_deg), x.theta_deg);
                row.light_facing / (1.0 + lam(v) + lam(l))
            };
            row.fit_beckmann_correlated =
                m.beckmann.map(|r| correlated(Distribution::Beckmann, &r));
            row.fit_ggx_correlated = m.ggx.map(|r| correlated(Distribution::Ggx, &r));
        }
    }
    let info =
        crate::study::provenance::RunInfo::new("g2", name, s, mode, methods, &[resolution], gpu)
            .directions(
                lights.iter().map(|d| d.theta_deg).collect(),
                lights.iter().map(|d| d.phi_deg).collect(),
            );
    let forms = misfits(&rows, cfg.models.as_ref())?;
    Ok(G2Record {
        info,
        view,
        models: cfg.models.clone(),
        rows,
        forms,
    })
}
