//! Masking resolved per microfacet normal: the binned G1(ωo, ωm), the normal distribution D(ωm),
//! the visible normal distribution D_ωo(ωm), and the test of Smith's normal–masking independence
//! G1(ωo, ωm) / G1(ωo), from per-facet visible areas of either method.

use serde::{Deserialize, Serialize};

use crate::study::model::Distribution;
use crate::study::{Method, Methods};
use crate::surface::Surface;

/// A hemisphere grid of normal bins: θm in [0°, 90°] in `n_theta` equal steps, φm in
/// [−180°, 180°) in `n_phi` equal steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct NormalBins {
    pub n_theta: usize,
    pub n_phi: usize,
}

impl NormalBins {
    /// The bin of a unit normal with n_z > 0, or None for n_z ≤ 0.
    pub fn bin(&self, n: [f64; 3]) -> Option<(usize, usize)> {
        if n[2] <= 0.0 {
            return None;
        }
        let t = n[0].hypot(n[1]).atan2(n[2]).to_degrees();
        let p = n[1].atan2(n[0]).to_degrees();
        let i = ((t / 90.0 * self.n_theta as f64) as usize).min(self.n_theta - 1);
        let j = (((p + 180.0) / 360.0 * self.n_phi as f64) as usize).min(self.n_phi - 1);
        Some((i, j))
    }

    /// θm and φm ranges of a bin, degrees.
    pub fn ranges(&self, i: usize, j: usize) -> ([f64; 2], [f64; 2]) {
        let dt = 90.0 / self.n_theta as f64;
        let dp = 360.0 / self.n_phi as f64;
        (
            [i as f64 * dt, (i + 1) as f64 * dt],
            [-180.0 + j as f64 * dp, -180.0 + (j + 1) as f64 * dp],
        )
    }

    /// Solid angle of a bin, steradians.
    pub fn solid_angle(&self, i: usize, j: usize) -> f64 {
        let ([t0, t1], [p0, p1]) = self.ranges(i, j);
        (t0.to_radians().cos() - t1.to_radians().cos()) * (p1 - p0).to_radians()
    }
}

/// One normal bin's quantities for one direction and method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinRow {
    pub method: Method,
    pub theta_m_lo: f64,
    pub theta_m_hi: f64,
    pub phi_m_lo: f64,
    pub phi_m_hi: f64,
    pub facets: usize,
    /// Σ facet area (3D) in the bin.
    pub area: f64,
    /// D(ωm): area per solid angle over the horizontal area, so that ∫ D cos θm dω = 1.
    pub ndf: f64,
    /// Σ projected (toward ωo) area of the bin's counted front-facing facets, and their visible part.
    pub projected: f64,
    pub visible: f64,
    /// G1(ωo, ωm) = visible / projected (None without front-facing area).
    pub g1: Option<f64>,
    /// G1(ωo, ωm) / G1(ωo): 1 for every front-facing bin under Smith's independence assumption.
    pub ratio: Option<f64>,
    /// Standard error of the ratio from the spread of the bin's facets' visible fractions and
    /// the bin's effective facet count.
    pub ratio_se: Option<f64>,
    /// D_ωo(ωm): visible projected area per solid angle over the total visible projected area
    /// (integrates to 1).
    pub vndf: f64,
    /// With fitted models: their D averaged over the bin, as `ndf` is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_beckmann_ndf: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_ggx_ndf: Option<f64>,
}

/// Per-facet inputs: visible and projected areas toward ωo (0 for culled or uncounted facets).
pub fn bin_rows(
    s: &Surface,
    bins: NormalBins,
    method: Method,
    visible: &[f64],
    projected: &[f64],
) -> Vec<BinRow> {
    let nb = bins.n_theta * bins.n_phi;
    let mut facets = vec![0usize; nb];
    let mut area = vec![0.0; nb];
    let mut proj = vec![0.0; nb];
    let mut vis = vec![0.0; nb];
    // Weighted spread of visible fractions: Σ p, Σ p², Σ p x, Σ p x².
    let mut m = vec![[0.0f64; 4]; nb];
    let mut horizontal = 0.0;
    for f in 0..s.facet_count() {
        let a = s.area_vector(f);
        let len = crate::vector::norm(a);
        if len == 0.0 {
            continue;
        }
        horizontal += a[2].max(0.0);
        let Some((i, j)) = bins.bin([a[0] / len, a[1] / len, a[2] / len]) else {
            continue;
        };
        let k = i * bins.n_phi + j;
        facets[k] += 1;
        area[k] += len;
        proj[k] += projected[f];
        vis[k] += visible[f];
        if projected[f] > 0.0 {
            let (p, x) = (projected[f], visible[f] / projected[f]);
            m[k][0] += p;
            m[k][1] += p * p;
            m[k][2] += p * x;
            m[k][3] += p * x * x;
        }
    }
    let total_proj: f64 = proj.iter().sum();
    let total_vis: f64 = vis.iter().sum();
    let g1 = (total_proj > 0.0).then(|| total_vis / total_proj);
    let mut rows = Vec::with_capacity(nb);
    for i in 0..bins.n_theta {
        for j in 0..bins.n_phi {
            let k = i * bins.n_phi + j;
            let ([t0, t1], [p0, p1]) = bins.ranges(i, j);
            let omega = bins.solid_angle(i, j);
            let g1b = (proj[k] > 0.0).then(|| vis[k] / proj[k]);
            let [sp, sp2, spx, spx2] = m[k];
            let se = (sp > 0.0).then(|| {
                let mean = spx / sp;
                let var = (spx2 / sp - mean * mean).max(0.0);
                let n_eff = sp * sp / sp2;
                (var / n_eff).sqrt()
            });
            rows.push(BinRow {
                method,
                theta_m_lo: t0,
                theta_m_hi: t1,
                phi_m_lo: p0,
                phi_m_hi: p1,
                facets: facets[k],
                area: area[k],
                ndf: if horizontal > 0.0 {
                    area[k] / (horizontal * omega)
                } else {
                    0.0
                },
                projected: proj[k],
                visible: vis[k],
                g1: g1b,
                ratio: g1b.zip(g1).map(|(b, g)| b / g),
                ratio_se: se.zip(g1).map(|(e, g)| e / g),
                vndf: if total_vis > 0.0 {
                    vis[k] / (total_vis * omega)
                } else {
                    0.0
                },
                fit_beckmann_ndf: None,
                fit_ggx_ndf: None,
            });
        }
    }
    rows
}

/// Projected area of every facet toward ω (0 for back-facing or uncounted facets), f64.
pub fn projected_areas(s: &Surface, omega: [f64; 3], counted: &[bool]) -> Vec<f64> {
    (0..s.facet_count())
        .map(|f| {
            let a = s.area_vector(f);
            let p = crate::vector::dot(a, omega);
            if counted[f] && p > 0.0 {
                p
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_cover_the_hemisphere() {
        let b = NormalBins {
            n_theta: 9,
            n_phi: 12,
        };
        let total: f64 = (0..9)
            .flat_map(|i| (0..12).map(move |j| (i, j)))
            .map(|(i, j)| b.solid_angle(i, j))
            .sum();
        assert!((total - std::f64::consts::TAU).abs() < 1e-12);
        assert_eq!(b.bin([0.0, 0.0, 1.0]), Some((0, 6)));
        assert_eq!(b.bin([0.0, 0.0, -1.0]), None);
        assert_eq!(b.bin([-1.0, -1e-9, 1e-9]).map(|x| x.1), Some(0));
    }
}

/// Every parameter and the bins of a `normals` run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NormalsRecord {
    pub info: crate::study::provenance::RunInfo,
    pub bins: NormalBins,
    /// The fitted models binned beside the measurement (`--models`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<crate::study::model::ModelSet>,
    pub rows: Vec<BinRow>,
}

impl NormalsRecord {
    /// Per method: how many bins hold front-facing facets with a ratio, and the largest
    /// |G1(ωo, ωm)/G1(ωo) − 1| over the bins of at least `min_facets` facets.
    pub fn worst_ratios(&self, min_facets: usize) -> Vec<(Method, usize, f64)> {
        self.info
            .methods
            .iter()
            .map(|m| {
                let rows: Vec<_> = self
                    .rows
                    .iter()
                    .filter(|r| r.method == *m && r.ratio.is_some() && r.facets >= min_facets)
                    .collect();
                let worst = rows
                    .iter()
                    .filter_map(|r| r.ratio)
                    .map(|x| (x - 1.0).abs())
                    .fold(0.0, f64::max);
                (*m, rows.len(), worst)
            })
            .collect()
    }
}

/// What a `normals` run measures.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalsConfig {
    pub direction: crate::direction::Direction,
    pub methods: Methods,
    pub bins: NormalBins,
    pub boundary: crate::boundary::BoundaryMode,
    /// Raster: the ID buffer's side.
    pub resolution: u32,
    /// Fitted models whose D is binned beside the measured one.
    pub models: Option<crate::study::model::ModelSet>,
}

/// Bins one direction with the chosen methods (`gpu` for the raster).
pub fn run(
    s: &Surface,
    name: &str,
    cfg: &NormalsConfig,
    gpu: Option<&crate::raster::Gpu>,
) -> crate::error::Result<NormalsRecord> {
    let NormalsConfig {
        direction: dir,
        methods,
        bins,
        boundary: mode,
        resolution,
        ..
    } = *cfg;
    if bins.n_theta == 0 || bins.n_phi == 0 || bins.n_theta * bins.n_phi > 1 << 20 {
        return Err(crate::error::Error::param(
            crate::error::Param::NormalBins,
            format!("{} × {}", bins.n_theta, bins.n_phi),
            "need at least one bin each, and at most 2^20 bins",
        ));
    }
    let resolved = mode.resolved(s, name)?;
    let b = resolved.boundary;
    let mut rows = vec![];
    if methods.exact {
        let (_, v) = crate::exact::measure(s, name, dir, &resolved)?;
        rows.extend(bin_rows(s, bins, Method::Exact, &v.visible, &v.projected));
    }
    if let Some(gpu) = crate::study::raster_gpu(methods.raster, gpu)? {
        let mut r = crate::raster::Rasterizer::of_surface(gpu, s, b)?;
        let c = r.count(dir.omega(), resolution)?;
        let vis: Vec<f64> = c
            .counts
            .iter()
            .map(|&k| k as f64 * c.view.grid.pixel_area())
            .collect();
        let counted = crate::boundary::counted_facets(s, &b);
        rows.extend(bin_rows(
            s,
            bins,
            Method::Raster,
            &vis,
            &projected_areas(s, dir.omega(), &counted),
        ));
    }
    let info = crate::study::provenance::RunInfo::new(
        "normals",
        name,
        s,
        mode,
        methods,
        &[resolution],
        gpu,
    )
    .directions(vec![dir.theta_deg], vec![dir.phi_deg]);
    if let Some(m) = &cfg.models {
        for r in &mut rows {
            let (t, p) = ([r.theta_m_lo, r.theta_m_hi], [r.phi_m_lo, r.phi_m_hi]);
            r.fit_beckmann_ndf = m
                .beckmann
                .map(|x| Distribution::Beckmann.bin_mean(&x, t, p));
            r.fit_ggx_ndf = m.ggx.map(|x| Distribution::Ggx.bin_mean(&x, t, p));
        }
    }
    Ok(NormalsRecord {
        info,
        bins,
        models: cfg.models.clone(),
        rows,
    })
}
