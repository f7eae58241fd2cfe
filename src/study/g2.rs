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
//! - raster: ID buffers from ωo and ωi; a pixel visible from ωo is lit when its surface point,
//!   re-projected into the light's ID buffer, finds the same facet there — among the 2 × 2
//!   light pixels whose centres surround the point, so that points near an edge shared with a
//!   neighbouring facet are not taken for shadowed and the error stays on shadow boundaries.
//!
//! Smith's Λ models masking only, not a facet facing away from the light, so both Smith forms
//! are multiplied by F, the share of the viewer's projected area that faces the light:
//! separable F·G1(ωi)·G1(ωo), height-correlated F/(1 + Λ(ωi) + Λ(ωo)), with the mesh's own Λ.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::boundary::{counted_facets, BoundaryMode};
use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::raster::Rasterizer;
use crate::study::smith::MeshSlopes;
use crate::study::{Method, Methods};
use crate::surface::Surface;
use crate::vector::{add, dot, scale, sub};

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
    pub g1_view: Option<f64>,
    pub g1_light: Option<f64>,
    /// Σ visible-and-lit area projected toward ωo, and the G1 denominator it is divided by.
    pub visible_lit_area: f64,
    pub projected_area: f64,
    /// F: the share of the viewer's projected area that faces the light.
    pub light_facing: f64,
    pub smith_separable: f64,
    pub smith_correlated: f64,
    pub resolution: Option<u32>,
    pub seconds: f64,
}

/// Per facet, the fraction of its area that is visible from ωo and lit from ωi (exact method).
pub type FacetFractions = Vec<f64>;

fn smith(s: &Surface, view: Direction, light: Direction, counted: &[bool]) -> (f64, f64, f64) {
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
    let (lo, li) = (m.lambda(view), m.lambda(light));
    (f, f / ((1.0 + lo) * (1.0 + li)), f / (1.0 + lo + li))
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
    let (light_facing, sep, cor) = smith(s, view, light, &counted_facets(s, &b));
    let row = G2Row {
        method: Method::Exact,
        view_theta_deg: view.theta_deg,
        view_phi_deg: view.phi_deg,
        light_theta_deg: light.theta_deg,
        light_phi_deg: light.phi_deg,
        g2: r.g2(),
        error_bound: r.g2_bound(),
        g1_view: vo.g1(),
        g1_light: vi.g1(),
        visible_lit_area: lit,
        projected_area: vo.projected_area,
        light_facing,
        smith_separable: sep,
        smith_correlated: cor,
        resolution: None,
        seconds,
    };
    Ok((row, fractions))
}

/// G2 by rasterization at resolution R (single-tile views: R up to the tile side).
pub fn raster(
    r: &mut Rasterizer,
    s: &Surface,
    view: Direction,
    light: Direction,
    boundary: &facetvis_oracle::Boundary,
    resolution: u32,
) -> Result<G2Row> {
    let t0 = std::time::Instant::now();
    let (co, ids_o) = r.count_with_ids(view.omega(), resolution)?;
    let (ci, ids_i) = r.count_with_ids(light.omega(), resolution)?;
    let (go, gi) = (&co.view.grid, &ci.view.grid);
    let (vo, vi) = (&co.view, &ci.view);
    let normals: Vec<[f64; 3]> = (0..s.facet_count()).map(|f| s.area_vector(f)).collect();
    let lit: u64 = (0..go.height as usize)
        .into_par_iter()
        .map(|row| {
            let mut n = 0u64;
            let v = go.v0 + (go.height as f64 - row as f64 - 0.5) * go.pixel;
            for x in 0..go.width as usize {
                let id = ids_o[row * go.width as usize + x];
                if id == 0 {
                    continue;
                }
                let f = (id - 1) as usize;
                let u = go.u0 + (x as f64 + 0.5) * go.pixel;
                // The pixel's ray meets the facet's plane at q + s·ω (centre-relative).
                let q = add(scale(vo.r, u), scale(vo.t, v));
                let nrm = normals[f];
                let a = sub(s.positions[s.triangles[f][0] as usize], vo.centre);
                let sd = dot(nrm, sub(a, q)) / dot(nrm, vo.w);
                let p = add(q, scale(vo.w, sd));
                let (ul, vl) = (dot(p, vi.r), dot(p, vi.t));
                // The light-buffer pixels whose centres surround the point (its 2 × 2 footprint):
                // lit if the facet is found among them, so that a point near an edge shared with
                // a neighbour is not taken for shadowed; the error stays on shadow boundaries.
                let xf = (ul - gi.u0) / gi.pixel - 0.5;
                let yf = (gi.v0 + gi.height as f64 * gi.pixel - vl) / gi.pixel - 0.5;
                let (x0, y0) = (xf.floor() as i64, yf.floor() as i64);
                let found = (y0..=y0 + 1).any(|yy| {
                    (x0..=x0 + 1).any(|xx| {
                        xx >= 0
                            && yy >= 0
                            && xx < gi.width as i64
                            && yy < gi.height as i64
                            && ids_i[yy as usize * gi.width as usize + xx as usize] == id
                    })
                });
                if found {
                    n += 1;
                }
            }
            n
        })
        .sum();
    let seconds = t0.elapsed().as_secs_f64();
    let (light_facing, sep, cor) = smith(s, view, light, &counted_facets(s, boundary));
    let num = lit as f64 * go.pixel_area();
    let (po, pi) = (vo.projected_area, vi.projected_area);
    Ok(G2Row {
        method: Method::Raster,
        view_theta_deg: view.theta_deg,
        view_phi_deg: view.phi_deg,
        light_theta_deg: light.theta_deg,
        light_phi_deg: light.phi_deg,
        g2: (po > 0.0).then(|| num / po),
        error_bound: None,
        g1_view: (po > 0.0).then(|| co.visible_area() / po),
        g1_light: (pi > 0.0).then(|| ci.visible_area() / pi),
        visible_lit_area: num,
        projected_area: po,
        light_facing,
        smith_separable: sep,
        smith_correlated: cor,
        resolution: Some(resolution),
        seconds,
    })
}

/// Every parameter and the rows of a `g2` run (one light or a sweep over lights).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct G2Record {
    pub info: crate::study::provenance::RunInfo,
    pub view: Direction,
    pub rows: Vec<G2Row>,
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
        Some(g) => Some(Rasterizer::new(g, &s.positions, &s.triangles, b)?),
        None => None,
    };
    progress.begin("g2", lights.len());
    let mut rows = vec![];
    for &l in lights.iter() {
        if methods.exact {
            rows.push(exact(s, name, view, l, mode)?.0);
        }
        if let Some(r) = r.as_mut() {
            rows.push(raster(r, s, view, l, &b, resolution)?);
        }
        progress.step();
    }
    progress.end();
    let info =
        crate::study::provenance::RunInfo::new("g2", name, s, mode, methods, &[resolution], gpu)
            .directions(
                lights.iter().map(|d| d.theta_deg).collect(),
                lights.iter().map(|d| d.phi_deg).collect(),
            );
    Ok(G2Record { info, view, rows })
}
