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
//! - raster: ID buffers from ωo and ωi; a pixel visible from ωo is lit unless one of the facets
//!   the light sees in the 3 × 3 pixels around its surface point, re-projected into the light's
//!   ID buffer, covers the point's light ray nearer the light (an exact ray–triangle test, not a
//!   comparison of ids or depths at pixel centres), so the error stays in pixel-wide bands on
//!   shadow boundaries (why not a same-facet test on the light's pixels: `docs/design.md`,
//!   "Studies").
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
use crate::study::model::Distribution;
use crate::study::smith::MeshSlopes;
use crate::study::{Method, Methods};
use crate::surface::Surface;
use crate::vector::{add, dot, norm, scale, sub};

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
    /// With fitted models: their height-correlated F/(1 + Λ(ωi) + Λ(ωo)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_beckmann_correlated: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_ggx_correlated: Option<f64>,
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
    let l = m.lambdas(&[view, light]);
    let (lo, li) = (l[0], l[1]);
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
        fit_beckmann_correlated: None,
        fit_ggx_correlated: None,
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
    let go = &co.view.grid;
    let (vo, vi) = (&co.view, &ci.view);
    let normals: Vec<[f64; 3]> = (0..s.facet_count()).map(|f| s.area_vector(f)).collect();
    let shadow = Light {
        s,
        view: vi,
        ids: &ids_i,
        normals: &normals,
    };
    let lit: u64 = (0..go.height as usize)
        .into_par_iter()
        .map(|row| {
            let v = go.v0 + (go.height as f64 - row as f64 - 0.5) * go.pixel[1];
            (0..go.width as usize)
                .filter(|&x| {
                    let id = ids_o[row * go.width as usize + x];
                    if id == 0 {
                        return false;
                    }
                    let f = (id - 1) as usize;
                    let u = go.u0 + (x as f64 + 0.5) * go.pixel[0];
                    // The pixel's ray meets the facet's plane at q + s·ω (centre-relative).
                    let q = add(scale(vo.r, u), scale(vo.t, v));
                    let nrm = normals[f];
                    let a = sub(s.positions[s.triangles[f][0] as usize], vo.centre);
                    let sd = dot(nrm, sub(a, q)) / dot(nrm, vo.w);
                    shadow.lights(id, add(add(q, scale(vo.w, sd)), vo.centre))
                })
                .count() as u64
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
        fit_beckmann_correlated: None,
        fit_ggx_correlated: None,
        resolution: Some(resolution),
        seconds,
    })
}

/// The light's side of the raster shadow test: its view, ID buffer and the facets' normals.
struct Light<'a> {
    s: &'a Surface,
    view: &'a crate::raster::view::View,
    ids: &'a [u32],
    normals: &'a [[f64; 3]],
}

impl Light<'_> {
    /// The id (facet + 1, 0 for nothing or a periodic copy) of the light's pixel (x, y).
    fn id(&self, x: i64, y: i64) -> u32 {
        let g = &self.view.grid;
        if x >= 0 && y >= 0 && x < g.width as i64 && y < g.height as i64 {
            self.ids[y as usize * g.width as usize + x as usize]
        } else {
            0
        }
    }

    /// Whether the point `p` (world coordinates) of the facet with this id, visible from the
    /// view, is lit. A facet facing away from the light is unlit. Otherwise the facets the
    /// light sees in the 3 × 3 pixels around the point are tested exactly: the point is in
    /// shadow when one of them covers its light ray (the point's projection inside the facet's)
    /// nearer the light. The nearest surface along that ray shows at a pixel centre that close
    /// unless it is thinner than a pixel there, so the error lies in bands a pixel wide along
    /// shadow boundaries and falls as 1/R. Where the light sees the facet itself at the point
    /// it is lit; where it sees nothing or a periodic copy (id 0, no facet to test) the point
    /// is lit when the facet shows among the 2 × 2 pixels whose centres surround it.
    fn lights(&self, id: u32, p: [f64; 3]) -> bool {
        let v = self.view;
        let g = &v.grid;
        if dot(self.normals[(id - 1) as usize], v.w) <= 0.0 {
            return false;
        }
        let pl = sub(p, v.centre);
        let q = [dot(pl, v.r), dot(pl, v.t)];
        let xf = (q[0] - g.u0) / g.pixel[0];
        let yf = (g.v0 + g.height as f64 * g.pixel[1] - q[1]) / g.pixel[1];
        let (cx, cy) = (xf.floor() as i64, yf.floor() as i64);
        match self.id(cx, cy) {
            h if h == id => true,
            0 => {
                let (x0, y0) = ((xf - 0.5).floor() as i64, (yf - 0.5).floor() as i64);
                (y0..=y0 + 1).any(|y| (x0..=x0 + 1).any(|x| self.id(x, y) == id))
            }
            _ => {
                let mut seen = [0u32; 9];
                let mut k = 0;
                for y in cy - 1..=cy + 1 {
                    for x in cx - 1..=cx + 1 {
                        let h = self.id(x, y);
                        if h == 0 || h == id || seen[..k].contains(&h) {
                            continue;
                        }
                        seen[k] = h;
                        k += 1;
                        if self.occludes((h - 1) as usize, pl, q) {
                            return false;
                        }
                    }
                }
                true
            }
        }
    }

    /// Whether facet h covers the light ray through `pl` (centre-relative; `q` its light-screen
    /// position) and lies nearer the light there.
    fn occludes(&self, h: usize, pl: [f64; 3], q: [f64; 2]) -> bool {
        let v = self.view;
        let corners = self.s.triangles[h].map(|k| sub(self.s.positions[k as usize], v.centre));
        let c = corners.map(|x| [dot(x, v.r), dot(x, v.t)]);
        // Counter-clockwise on the light's screen, as every facet facing it is.
        let inside = (0..3).all(|j| {
            let (a, b) = (c[j], c[(j + 1) % 3]);
            (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) > 0.0
        });
        if !inside {
            return false;
        }
        let (n, a) = (self.normals[h], corners[0]);
        // How far along the light's ray from the point the facet's plane lies; ties (the point
        // on the facet's own plane, up to rounding) are not occlusion.
        let ahead = dot(n, sub(a, pl)) / dot(n, v.w);
        ahead > 1e-9 * (norm(a) + norm(pl))
    }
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
    Ok(G2Record {
        info,
        view,
        models: cfg.models.clone(),
        rows,
    })
}
