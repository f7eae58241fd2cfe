//! Fitting Beckmann and GGX to a surface's true masking: the roughness a renderer needs, with
//! its misfit and uncertainty.
//!
//! The target is G1 measured on a grid of directions (exact by default, or the raster with its
//! error model), the normal distribution D(ωm) binned as `normals` bins it, or both. Each model
//! starts from Beckmann's moment match of the slope covariance ([`Roughness::from_covariance`],
//! the α the sweep's columns use) and is refined by Levenberg–Marquardt (the
//! `levenberg-marquardt` crate) from several starts; the best end point is kept, so a fit is
//! never worse than its start.
//!
//! - *Parameters.* ln α (isotropic), or ln α_u, ln α_v and ψ in radians: α stays positive and ψ
//!   is free, wrapped into [0°, 180°) with u the rougher axis afterwards
//!   ([`Roughness::canonical`]).
//! - *Residuals.* G1: model − measured per direction. D: per bin, model − measured share of the
//!   horizontal area, ∫_bin D cos θm dωm ([`Distribution::bin_share`]), since raw D spans
//!   decades. Both: each block divided by the RMS of its measured values.
//! - *Jacobian.* Central differences (step 1e-6 in the parameters): the models are smooth, and
//!   a difference error of ~1e-12 moves the optimum far below the targets' errors.
//! - *Uncertainty.* cov = s²·(JᵀJ)⁻¹ at the optimum, s² the residual variance Σr²/(m − n); for
//!   the raster the square of its predicted error is added to s² (the measurement's own error,
//!   which residuals of a smooth model need not show). Standard errors map through the
//!   parametrisation: se(α) = α·se(ln α).

use std::collections::BTreeMap;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use serde::{Deserialize, Serialize};

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::study::error_model::ErrorModel;
use crate::study::model::{Distribution, Form, Roughness};
use crate::study::normals::NormalBins;
use crate::study::progress::Progress;
use crate::study::provenance::RunInfo;
use crate::study::renderer::{express, Expressed, G2Form, Renderer};
use crate::study::smith::MeshSlopes;
use crate::study::sweep::{SweepConfig, SweepRecord};
use crate::study::{Method, Methods};
use crate::surface::Surface;

/// What a model is fitted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    G1,
    Ndf,
    Both,
}

impl Target {
    pub fn from_name(s: &str) -> Option<Target> {
        match s {
            "g1" => Some(Target::G1),
            "ndf" => Some(Target::Ndf),
            "both" => Some(Target::Both),
            _ => None,
        }
    }

    fn g1(self) -> bool {
        self != Target::Ndf
    }

    fn ndf(self) -> bool {
        self != Target::G1
    }
}

/// A fit's default direction grid: θ 0:85:5 and φ 0:330:30 (216 directions).
pub const DEFAULT_THETAS: &str = "0:85:5";
pub const DEFAULT_PHIS: &str = "0:330:30";

/// What a fit is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct FitConfig {
    pub thetas: Vec<f64>,
    pub phis: Vec<f64>,
    /// Exact or raster (one of them) measures G1.
    pub method: Method,
    pub resolution: u32,
    pub target_error: Option<f64>,
    pub boundary: BoundaryMode,
    pub target: Target,
    pub models: Vec<Distribution>,
    pub forms: Vec<Form>,
    pub bins: NormalBins,
}

/// Misfit figures of one model against the target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Misfit {
    /// Root mean square of model − measured (G1, or the bins' shares for an NDF target).
    pub rmse: f64,
    pub max_abs_error: f64,
    /// Where the largest error is: the direction (G1) or the bin's centre (NDF), degrees.
    pub max_abs_error_at: Direction,
    /// ‖model − measured‖ / ‖measured‖.
    pub rel_l2: f64,
    /// With the `both` target: the RMS error of the bins' shares.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ndf_rmse: Option<f64>,
}

/// A model's roughness as reported: `alpha` for the isotropic form, `alpha_u`, `alpha_v` and
/// `angle_deg` for the anisotropic one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_u: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_v: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
}

impl Params {
    fn of(r: &Roughness, form: Form) -> Params {
        match form {
            Form::Isotropic => Params {
                alpha: Some(r.alpha_u),
                alpha_u: None,
                alpha_v: None,
                angle_deg: None,
            },
            Form::Anisotropic => Params {
                alpha: None,
                alpha_u: Some(r.alpha_u),
                alpha_v: Some(r.alpha_v),
                angle_deg: Some(r.angle_deg),
            },
        }
    }

    pub fn roughness(&self) -> Roughness {
        match self.alpha {
            Some(a) => Roughness::isotropic(a),
            None => Roughness {
                alpha_u: self.alpha_u.unwrap_or(0.0),
                alpha_v: self.alpha_v.unwrap_or(0.0),
                angle_deg: self.angle_deg.unwrap_or(0.0),
            },
        }
    }
}

/// The moment-matched start and its figures: what the fit gains over.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Start {
    #[serde(flatten)]
    pub params: Params,
    #[serde(flatten)]
    pub misfit: Misfit,
}

/// One model's fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFit {
    pub model: Distribution,
    pub form: Form,
    #[serde(flatten)]
    pub params: Params,
    /// Standard errors of the parameters, named as they are (`alpha_se`, …).
    pub alpha_se: Option<f64>,
    pub alpha_u_se: Option<f64>,
    pub alpha_v_se: Option<f64>,
    pub angle_deg_se: Option<f64>,
    #[serde(flatten)]
    pub misfit: Misfit,
    /// Whether Levenberg–Marquardt reported convergence from the start it ended best from.
    pub converged: bool,
    /// Its evaluations of the residuals from that start.
    pub iterations: usize,
    /// Why it stopped, one word ([`stop_word`]): `ftol`, `xtol`, `ftol+xtol`, `gtol`,
    /// `residuals-zero` (converged); `evaluations`, `no-improvement`, `numerical`,
    /// `degenerate` (not converged); `moment-match` where no start improved on it.
    pub stop: String,
    pub moment_matched: Start,
    /// This fit in each renderer's parameters ([`crate::study::renderer`]).
    #[serde(default)]
    pub renderers: Vec<RendererFit>,
}

/// A fit in one renderer's parameters: exact, or the nearest the renderer can express with
/// the misfit of what it gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RendererFit {
    pub renderer: Renderer,
    pub label: String,
    /// The G2 form the renderer pairs the G1 with.
    pub g2: G2Form,
    /// How the renderer's tangent frame meets ψ.
    pub frame: String,
    /// The model the parameters are of: the fit's, or GGX where the renderer lacks the fit's.
    pub model: Distribution,
    /// The renderer's parameters by their names in it; empty where it can express nothing
    /// this run fitted.
    pub parameters: BTreeMap<String, f64>,
    /// Whether the parameters give this fit exactly.
    pub exact: bool,
    /// Where they do not: why, in one line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Where they do not: the misfit of what they give, against the same target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misfit: Option<Misfit>,
}

impl ModelFit {
    pub fn roughness(&self) -> Roughness {
        self.params.roughness()
    }

    /// "GGX aniso", "Beckmann iso".
    pub fn label(&self) -> String {
        let f = match self.form {
            Form::Isotropic => "iso",
            Form::Anisotropic => "aniso",
        };
        format!("{} {f}", self.model.label())
    }
}

/// G1 measured in one direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitRow {
    pub theta_deg: f64,
    pub phi_deg: f64,
    pub g1: f64,
    /// Raster: the error its model predicts at the resolution used.
    pub predicted_error: Option<f64>,
    pub seconds: f64,
}

/// One normal bin's measured share of the horizontal area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NdfBin {
    pub theta_m: [f64; 2],
    pub phi_m: [f64; 2],
    pub share: f64,
}

/// Every parameter of a fit run, what it measured and the fits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitRecord {
    pub info: RunInfo,
    pub target: Target,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_model: Option<ErrorModel>,
    /// Seconds spent measuring G1 and fitting.
    pub measure_seconds: f64,
    pub fit_seconds: f64,
    pub directions: Vec<FitRow>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ndf: Vec<NdfBin>,
    pub fits: Vec<ModelFit>,
}

impl FitRecord {
    /// The fit to give renderer `r`: among the fits of a model `r` offers, an exact one before
    /// one `r` can only approach, then the lowest RMSE; an error naming what to fit where this
    /// run fitted no model `r` offers.
    pub fn for_renderer(&self, r: Renderer) -> Result<(&ModelFit, &RendererFit)> {
        let models: Vec<Distribution> = self.fits.iter().map(|f| f.model).collect();
        r.needs(&models)?;
        let rmse =
            |f: &ModelFit, rf: &RendererFit| rf.misfit.as_ref().map_or(f.misfit.rmse, |m| m.rmse);
        self.fits
            .iter()
            .filter(|f| r.models().contains(&f.model))
            .filter_map(|f| Some((f, f.renderers.iter().find(|x| x.renderer == r)?)))
            .min_by(|(fa, a), (fb, b)| {
                (!a.exact, rmse(fa, a))
                    .partial_cmp(&(!b.exact, rmse(fb, b)))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .ok_or_else(|| {
                Error::param(
                    Param::Renderer,
                    r.name(),
                    "the fit record holds no parameters for it",
                )
            })
    }

    /// The best fit (lowest RMSE) of each distribution, as other commands draw them.
    pub fn best(&self, d: Distribution) -> Option<&ModelFit> {
        self.fits
            .iter()
            .filter(|f| f.model == d)
            .min_by(|a, b| a.misfit.rmse.total_cmp(&b.misfit.rmse))
    }
}

/// Measures the target on `s` and fits every requested model (`gpu` for the raster).
pub fn run(
    s: &Surface,
    name: &str,
    cfg: &FitConfig,
    gpu: Option<&crate::raster::Gpu>,
    progress: &dyn Progress,
) -> Result<FitRecord> {
    validate(cfg)?;
    let t0 = std::time::Instant::now();
    let methods = Methods::only(cfg.method);
    let dirs = crate::study::grid::directions(&cfg.thetas, &cfg.phis)?;
    let params = cfg.forms.iter().map(|f| n_params(*f)).max().unwrap_or(1);
    if cfg.target.g1() {
        enough_directions(&dirs, params, cfg.forms.contains(&Form::Anisotropic))?;
    }
    let boundary = cfg.boundary.resolve(s, name)?;
    let counted = crate::boundary::counted_facets(s, &boundary);
    let slopes = MeshSlopes::new(s, &counted);
    let (rows, error_model, info) = if cfg.target.g1() {
        let sweep = crate::study::sweep::run(
            s,
            name,
            &SweepConfig {
                thetas: cfg.thetas.clone(),
                phis: cfg.phis.clone(),
                methods,
                resolution: cfg.resolution,
                target_error: cfg.target_error,
                boundary: cfg.boundary,
                shard: crate::study::grid::Shard::WHOLE,
                models: None,
                auto: false,
                estimate: false,
            },
            gpu,
            progress,
        )?;
        let rows = measured_rows(&sweep, name)?;
        (rows, sweep.error_model, sweep.info)
    } else {
        let info = RunInfo::new(
            "fit",
            name,
            s,
            cfg.boundary,
            Methods {
                exact: false,
                raster: false,
            },
            &[],
            None,
        );
        (vec![], None, info)
    };
    let info = RunInfo {
        command: "fit".into(),
        ..info
    }
    .directions(cfg.thetas.clone(), cfg.phis.clone());
    let ndf = if cfg.target.ndf() {
        measured_shares(s, &counted, cfg.bins, name)?
    } else {
        vec![]
    };
    let measure_seconds = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let data = Data::new(&rows, &ndf, cfg.target);
    let mut fits = vec![];
    for &model in &cfg.models {
        for &form in &cfg.forms {
            let start = Roughness::from_covariance(slopes.covariance, form);
            fits.push(fit_model(&data, model, form, start));
        }
    }
    let renderers: Vec<Vec<RendererFit>> = fits
        .iter()
        .map(|f| {
            Renderer::ALL
                .map(|r| renderer_fit(&data, &fits, f, r))
                .to_vec()
        })
        .collect();
    for (f, r) in fits.iter_mut().zip(renderers) {
        f.renderers = r;
    }
    Ok(FitRecord {
        info,
        target: cfg.target,
        error_model,
        measure_seconds,
        fit_seconds: t1.elapsed().as_secs_f64(),
        directions: rows,
        ndf,
        fits,
    })
}

/// Fit `f` in renderer `r`'s parameters ([`express`]); where `r` lacks the fit's model, this
/// run's GGX fit of the same form, if there is one.
fn renderer_fit(data: &Data, fits: &[ModelFit], f: &ModelFit, r: Renderer) -> RendererFit {
    let misfit_of = |model: Distribution, e: &Expressed| {
        e.limit
            .as_ref()
            .map(|_| data.misfit(&data.residuals(model, &e.gives)))
    };
    let out = |model, parameters, note: Option<String>, misfit| RendererFit {
        renderer: r,
        label: r.label().into(),
        g2: r.g2(),
        frame: r.frame().into(),
        model,
        parameters,
        exact: note.is_none(),
        note,
        misfit,
    };
    if let Some(e) = express(r, f.model, &f.roughness()) {
        let misfit = misfit_of(f.model, &e);
        return out(f.model, e.parameters, e.limit, misfit);
    }
    let lacks = format!("{} has no {} distribution", r.label(), f.model.label());
    let ggx = fits
        .iter()
        .find(|g| g.model == Distribution::Ggx && g.form == f.form);
    match ggx.and_then(|g| Some((g, express(r, Distribution::Ggx, &g.roughness())?))) {
        Some((g, e)) => {
            let misfit = misfit_of(Distribution::Ggx, &e).unwrap_or_else(|| g.misfit.clone());
            let why = match &e.limit {
                Some(l) => format!("{lacks}: this run's {} fit; {l}", g.label()),
                None => format!("{lacks}: this run's {} fit", g.label()),
            };
            out(Distribution::Ggx, e.parameters, Some(why), Some(misfit))
        }
        None => out(
            f.model,
            BTreeMap::new(),
            Some(format!("{lacks}: fit GGX too for its nearest")),
            None,
        ),
    }
}

/// The forms fitted, by name: "iso", "aniso" or "both" (isotropic first); `None` for any other
/// name, which each driver refuses in its own words.
pub fn forms_from_name(s: &str) -> Option<Vec<Form>> {
    match s {
        "iso" => Some(vec![Form::Isotropic]),
        "aniso" => Some(vec![Form::Anisotropic]),
        "both" => Some(vec![Form::Isotropic, Form::Anisotropic]),
        _ => None,
    }
}

/// Models by name, comma-separated: "beckmann,ggx".
pub fn parse_models(s: &str) -> Result<Vec<Distribution>> {
    let mut out = vec![];
    for name in s.split(',') {
        let d = Distribution::from_name(name).ok_or_else(|| {
            Error::param(
                Param::Models,
                s,
                format!("unknown model '{}': expected beckmann or ggx", name.trim()),
            )
        })?;
        if !out.contains(&d) {
            out.push(d);
        }
    }
    Ok(out)
}

fn validate(cfg: &FitConfig) -> Result<()> {
    if cfg.models.is_empty() || cfg.forms.is_empty() {
        return Err(Error::param(
            Param::Models,
            "",
            "no model to fit: name at least one model and one form",
        ));
    }
    if cfg.target_error.is_some() && cfg.method != Method::Raster {
        return Err(Error::param(
            Param::TargetError,
            "",
            "picks the raster's resolution; the fit measures G1 exactly",
        ));
    }
    Ok(())
}

/// G1 determines n parameters and their uncertainty only from more than n directions with
/// θ > 0; an anisotropic model sees α(φ)² = a·cos²φ + b·sin²φ + c·sin 2φ, three numbers, so
/// it needs three azimuths distinct modulo 180° too.
fn enough_directions(dirs: &[Direction], params: usize, aniso: bool) -> Result<()> {
    let seen: Vec<&Direction> = dirs.iter().filter(|d| d.theta_deg > 0.0).collect();
    if seen.len() <= params {
        return Err(Error::param(
            Param::Thetas,
            "",
            format!(
                "{} directions with θ > 0 cannot fit {params} parameters and their \
                 uncertainty: give at least {}",
                seen.len(),
                params + 1
            ),
        ));
    }
    let mut azimuths: Vec<f64> = seen.iter().map(|d| d.phi_deg.rem_euclid(180.0)).collect();
    azimuths.sort_by(f64::total_cmp);
    azimuths.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    if aniso && azimuths.len() < 3 {
        return Err(Error::param(
            Param::Phis,
            "",
            format!(
                "the anisotropic form needs 3 azimuths distinct modulo 180° (α along φ and \
                 φ + 180° is the same), and these directions have {}",
                azimuths.len()
            ),
        ));
    }
    Ok(())
}

fn n_params(f: Form) -> usize {
    match f {
        Form::Isotropic => 1,
        Form::Anisotropic => 3,
    }
}

/// The sweep's G1 rows; a direction without front-facing area cannot be a target.
fn measured_rows(sweep: &SweepRecord, name: &str) -> Result<Vec<FitRow>> {
    sweep
        .rows
        .iter()
        .map(|r| {
            let g1 = r.g1.ok_or_else(|| {
                Error::new(
                    name,
                    format!(
                        "no front-facing area from θ = {}°, φ = {}°: G1 is undefined there, so \
                         it cannot be a fit target",
                        r.theta_deg, r.phi_deg
                    ),
                )
            })?;
            Ok(FitRow {
                theta_deg: r.theta_deg,
                phi_deg: r.phi_deg,
                g1,
                predicted_error: r.predicted_error,
                seconds: r.seconds,
            })
        })
        .collect()
}

/// Per normal bin, the counted up-facing facets' share of the horizontal area (Σ a_z).
pub fn measured_shares(
    s: &Surface,
    counted: &[bool],
    bins: NormalBins,
    name: &str,
) -> Result<Vec<NdfBin>> {
    if bins.n_theta == 0 || bins.n_phi == 0 || bins.n_theta * bins.n_phi > 1 << 16 {
        return Err(Error::param(
            Param::NormalBins,
            format!("{} × {}", bins.n_theta, bins.n_phi),
            "need at least one bin each, and at most 2^16 bins",
        ));
    }
    let mut az = vec![0.0; bins.n_theta * bins.n_phi];
    for f in (0..s.facet_count()).filter(|&f| counted[f]) {
        let a = s.area_vector(f);
        let len = crate::vector::norm(a);
        if len == 0.0 {
            continue;
        }
        if let Some((i, j)) = bins.bin([a[0] / len, a[1] / len, a[2] / len]) {
            az[i * bins.n_phi + j] += a[2];
        }
    }
    let total: f64 = az.iter().sum();
    if total <= 0.0 {
        return Err(Error::new(
            name,
            "no up-facing area to bin: the normal distribution is empty",
        ));
    }
    let mut out = Vec::with_capacity(az.len());
    for i in 0..bins.n_theta {
        for j in 0..bins.n_phi {
            let (t, p) = bins.ranges(i, j);
            out.push(NdfBin {
                theta_m: t,
                phi_m: p,
                share: az[i * bins.n_phi + j] / total,
            });
        }
    }
    Ok(out)
}

/// The fit's data: directions and G1, bins and shares, and the blocks' weights.
struct Data<'a> {
    rows: &'a [FitRow],
    dirs: Vec<Direction>,
    ndf: &'a [NdfBin],
    w_g1: f64,
    w_ndf: f64,
    /// The raster's largest predicted error (0 for exact), in G1 units.
    predicted: f64,
}

impl<'a> Data<'a> {
    fn new(rows: &'a [FitRow], ndf: &'a [NdfBin], target: Target) -> Data<'a> {
        let rms = |v: &mut dyn Iterator<Item = f64>| {
            let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
            if n == 0 || s == 0.0 {
                1.0
            } else {
                (s / n as f64).sqrt()
            }
        };
        let (w_g1, w_ndf) = match target {
            Target::Both => (
                1.0 / rms(&mut rows.iter().map(|r| r.g1)),
                1.0 / rms(&mut ndf.iter().map(|b| b.share)),
            ),
            _ => (1.0, 1.0),
        };
        Data {
            rows,
            dirs: rows
                .iter()
                .map(|r| Direction {
                    theta_deg: r.theta_deg,
                    phi_deg: r.phi_deg,
                })
                .collect(),
            ndf,
            w_g1,
            w_ndf,
            predicted: rows
                .iter()
                .filter_map(|r| r.predicted_error)
                .fold(0.0, f64::max),
        }
    }

    /// Weighted residuals of a model with roughness `r`: G1 block, then NDF block.
    fn residuals(&self, d: Distribution, r: &Roughness) -> Vec<f64> {
        let g1 = self
            .rows
            .iter()
            .zip(&self.dirs)
            .map(|(row, dir)| (d.g1(r, *dir) - row.g1) * self.w_g1);
        let ndf = self
            .ndf
            .iter()
            .map(|b| (d.bin_share(r, b.theta_m, b.phi_m) - b.share) * self.w_ndf);
        g1.chain(ndf).collect()
    }

    /// The misfit figures of residuals `res` (as [`Data::residuals`] weights them).
    fn misfit(&self, res: &[f64]) -> Misfit {
        let (n_g1, n_ndf) = (self.rows.len(), self.ndf.len());
        let rmse = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let (errors, measured, at): (Vec<f64>, Vec<f64>, Vec<Direction>) = if n_g1 > 0 {
            (
                res[..n_g1].iter().map(|x| x / self.w_g1).collect(),
                self.rows.iter().map(|r| r.g1).collect(),
                self.dirs.clone(),
            )
        } else {
            (
                res.iter().map(|x| x / self.w_ndf).collect(),
                self.ndf.iter().map(|b| b.share).collect(),
                self.ndf
                    .iter()
                    .map(|b| Direction {
                        theta_deg: 0.5 * (b.theta_m[0] + b.theta_m[1]),
                        phi_deg: 0.5 * (b.phi_m[0] + b.phi_m[1]),
                    })
                    .collect(),
            )
        };
        let (k, max) = errors
            .iter()
            .enumerate()
            .map(|(k, e)| (k, e.abs()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let ndf_rmse = (n_g1 > 0 && n_ndf > 0).then(|| {
            let e: Vec<f64> = res[n_g1..].iter().map(|x| x / self.w_ndf).collect();
            rmse(&e)
        });
        Misfit {
            rmse: rmse(&errors),
            max_abs_error: max,
            max_abs_error_at: at[k],
            rel_l2: norm(&errors) / norm(&measured).max(f64::MIN_POSITIVE),
            ndf_rmse,
        }
    }
}

/// The LM problem of one model: parameters p, roughness from p.
struct Problem<'a> {
    data: &'a Data<'a>,
    model: Distribution,
    form: Form,
    p: DVector<f64>,
}

/// Roughness from the fit's parameters: [ln α] or [ln α_u, ln α_v, ψ (radians)].
fn roughness(form: Form, p: &[f64]) -> Roughness {
    match form {
        Form::Isotropic => Roughness::isotropic(p[0].exp()),
        Form::Anisotropic => Roughness {
            alpha_u: p[0].exp(),
            alpha_v: p[1].exp(),
            angle_deg: p[2].to_degrees(),
        },
    }
}

fn parameters(form: Form, r: &Roughness) -> Vec<f64> {
    // A zero moment (a flat axis) starts just above it.
    let ln = |a: f64| a.max(1e-4).ln();
    match form {
        Form::Isotropic => vec![ln(r.alpha_u)],
        Form::Anisotropic => vec![ln(r.alpha_u), ln(r.alpha_v), r.angle_deg.to_radians()],
    }
}

impl Problem<'_> {
    fn residuals_at(&self, p: &[f64]) -> Vec<f64> {
        self.data.residuals(self.model, &roughness(self.form, p))
    }

    fn jacobian_at(&self, p: &[f64]) -> DMatrix<f64> {
        let m = self.data.rows.len() + self.data.ndf.len();
        let mut j = DMatrix::zeros(m, p.len());
        let h = 1e-6;
        for k in 0..p.len() {
            let (mut lo, mut hi) = (p.to_vec(), p.to_vec());
            lo[k] -= h;
            hi[k] += h;
            let (a, b) = (self.residuals_at(&lo), self.residuals_at(&hi));
            for i in 0..m {
                j[(i, k)] = (b[i] - a[i]) / (2.0 * h);
            }
        }
        j
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.p.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.p.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residuals_at(self.p.as_slice());
        r.iter()
            .all(|x| x.is_finite())
            .then(|| DVector::from_vec(r))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let j = self.jacobian_at(self.p.as_slice());
        j.iter().all(|x| x.is_finite()).then_some(j)
    }
}

/// The starts tried: the moment match, and turned or rescaled versions of it.
fn starts(form: Form, start: &Roughness) -> Vec<Vec<f64>> {
    let p = parameters(form, start);
    match form {
        Form::Isotropic => vec![p.clone(), vec![p[0] - 0.7], vec![p[0] + 0.7]],
        Form::Anisotropic => {
            let mean = 0.5 * (p[0] + p[1]);
            let q = std::f64::consts::FRAC_PI_4;
            vec![
                p.clone(),
                vec![mean + 0.2, mean - 0.2, p[2] + q],
                vec![mean + 0.2, mean - 0.2, p[2] - q],
                vec![p[0], p[1], p[2] + 2.0 * q],
            ]
        }
    }
}

fn fit_model(data: &Data, model: Distribution, form: Form, start: Roughness) -> ModelFit {
    let start_res = data.residuals(model, &start);
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let mut best: Option<(f64, Vec<f64>, bool, usize, String)> = None;
    for p0 in starts(form, &start) {
        let problem = Problem {
            data,
            model,
            form,
            p: DVector::from_vec(p0),
        };
        let (done, report) = LevenbergMarquardt::new()
            .with_ftol(1e-15)
            .with_xtol(1e-15)
            .with_gtol(1e-15)
            .with_patience(200)
            .minimize(problem);
        let p = done.p.as_slice().to_vec();
        let c = cost(&done.residuals_at(&p));
        if c.is_finite() && best.as_ref().is_none_or(|b| c < b.0) {
            best = Some((
                c,
                p,
                report.termination.was_successful(),
                report.number_of_evaluations,
                stop_word(&report.termination).to_string(),
            ));
        }
    }
    // The moment match itself is a candidate: the fit is never worse than its start.
    let start_cost = cost(&start_res);
    let (p, converged, iterations, stop) = match best {
        Some((c, p, conv, it, stop)) if c <= start_cost => (p, conv, it, stop),
        _ => (parameters(form, &start), false, 0, "moment-match".into()),
    };
    let r = roughness(form, &p);
    let res = data.residuals(model, &r);
    let se = standard_errors(data, model, form, &p, &res);
    // The canonical form swaps u and v where v came out rougher; their errors go with them.
    let canon = r.canonical();
    let swapped = (canon.alpha_u - r.alpha_u).abs() > (canon.alpha_u - r.alpha_v).abs();
    let (alpha_se, alpha_u_se, alpha_v_se, angle_deg_se) = match (form, se) {
        (Form::Isotropic, Some(s)) => (Some(r.alpha_u * s[0]), None, None, None),
        (Form::Anisotropic, Some(s)) => {
            let (su, sv) = (r.alpha_u * s[0], r.alpha_v * s[1]);
            let (su, sv) = if swapped { (sv, su) } else { (su, sv) };
            (None, Some(su), Some(sv), Some(s[2].to_degrees()))
        }
        _ => (None, None, None, None),
    };
    ModelFit {
        model,
        form,
        params: Params::of(&canon, form),
        alpha_se,
        alpha_u_se,
        alpha_v_se,
        angle_deg_se,
        misfit: data.misfit(&res),
        converged,
        iterations,
        stop,
        moment_matched: Start {
            params: Params::of(&start, form),
            misfit: data.misfit(&start_res),
        },
        renderers: vec![],
    }
}

/// Standard errors of the parameters p (in the fit's parametrisation), from s²·(JᵀJ)⁻¹.
fn standard_errors(
    data: &Data,
    model: Distribution,
    form: Form,
    p: &[f64],
    res: &[f64],
) -> Option<Vec<f64>> {
    let n = p.len();
    let m = res.len();
    if m <= n {
        return None;
    }
    let problem = Problem {
        data,
        model,
        form,
        p: DVector::from_vec(p.to_vec()),
    };
    let j = problem.jacobian_at(p);
    let cov = (j.transpose() * &j).try_inverse()?;
    let s2 = res.iter().map(|x| x * x).sum::<f64>() / (m - n) as f64
        + (data.predicted * data.w_g1).powi(2);
    let se: Vec<f64> = (0..n).map(|k| (s2 * cov[(k, k)]).sqrt()).collect();
    se.iter().all(|x| x.is_finite()).then_some(se)
}

/// Levenberg–Marquardt's reason to stop, as the word a fit record gives ([`ModelFit::stop`]).
pub fn stop_word(t: &levenberg_marquardt::TerminationReason) -> &'static str {
    use levenberg_marquardt::TerminationReason as T;
    match t {
        T::Converged {
            ftol: true,
            xtol: true,
        } => "ftol+xtol",
        T::Converged { ftol: true, .. } => "ftol",
        T::Converged { .. } => "xtol",
        T::Orthogonal => "gtol",
        T::ResidualsZero => "residuals-zero",
        T::LostPatience => "evaluations",
        T::NoImprovementPossible(_) => "no-improvement",
        T::User(_) | T::Numerical(_) => "numerical",
        T::NoParameters | T::NoResiduals | T::WrongDimensions(_) => "degenerate",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// G1 that a model itself generates on the default grid.
    fn rows_of(d: Distribution, r: &Roughness) -> Vec<FitRow> {
        let dirs = crate::study::grid::directions(
            &(0..=17).map(|k| 5.0 * k as f64).collect::<Vec<_>>(),
            &(0..12).map(|k| 30.0 * k as f64).collect::<Vec<_>>(),
        )
        .unwrap();
        dirs.iter()
            .map(|dir| FitRow {
                theta_deg: dir.theta_deg,
                phi_deg: dir.phi_deg,
                g1: d.g1(r, *dir),
                predicted_error: None,
                seconds: 0.0,
            })
            .collect()
    }

    #[test]
    fn the_optimiser_recovers_what_a_model_generates() {
        let cases = [
            (Roughness::isotropic(0.05), Form::Isotropic),
            (Roughness::isotropic(0.3), Form::Isotropic),
            (Roughness::isotropic(1.0), Form::Isotropic),
            (
                Roughness {
                    alpha_u: 0.4,
                    alpha_v: 0.1,
                    angle_deg: 30.0,
                },
                Form::Anisotropic,
            ),
        ];
        for d in Distribution::ALL {
            for (truth, form) in cases {
                let rows = rows_of(d, &truth);
                let data = Data::new(&rows, &[], Target::G1);
                // A start off by a third, turned by 20°.
                let start = Roughness {
                    alpha_u: truth.alpha_u * 1.3,
                    alpha_v: truth.alpha_v * 0.75,
                    angle_deg: truth.angle_deg + 20.0,
                };
                let f = fit_model(&data, d, form, start);
                let got = f.roughness();
                let rel = |a: f64, b: f64| (a - b).abs() / b;
                assert!(
                    rel(got.alpha_u, truth.alpha_u) < 1e-6
                        && rel(got.alpha_v, truth.alpha_v) < 1e-6,
                    "{d:?} {form:?}: {got:?} vs {truth:?} ({})",
                    f.stop
                );
                if form == Form::Anisotropic {
                    assert!((got.angle_deg - truth.angle_deg).abs() < 1e-6, "{got:?}");
                }
                assert!(f.converged, "{d:?} {form:?}: {}", f.stop);
                assert!(f.misfit.rmse < 1e-9);
                assert!(f.misfit.rmse <= f.moment_matched.misfit.rmse);
            }
        }
    }

    #[test]
    fn the_ndf_target_recovers_a_model_s_own_distribution() {
        let truth = Roughness {
            alpha_u: 0.5,
            alpha_v: 0.2,
            angle_deg: 120.0,
        };
        let bins = NormalBins {
            n_theta: 18,
            n_phi: 24,
        };
        for d in Distribution::ALL {
            let ndf: Vec<NdfBin> = (0..bins.n_theta)
                .flat_map(|i| (0..bins.n_phi).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let (t, p) = bins.ranges(i, j);
                    NdfBin {
                        theta_m: t,
                        phi_m: p,
                        share: d.bin_share(&truth, t, p),
                    }
                })
                .collect();
            let data = Data::new(&[], &ndf, Target::Ndf);
            let f = fit_model(&data, d, Form::Anisotropic, Roughness::isotropic(0.3));
            let got = f.roughness();
            assert!(
                (got.alpha_u / truth.alpha_u - 1.0).abs() < 1e-6,
                "{d:?} {got:?}"
            );
            assert!(
                (got.alpha_v / truth.alpha_v - 1.0).abs() < 1e-6,
                "{d:?} {got:?}"
            );
            assert!(
                (got.angle_deg - truth.angle_deg).abs() < 1e-5,
                "{d:?} {got:?}"
            );
        }
    }

    #[test]
    fn a_noisy_target_gives_standard_errors_that_cover_the_truth() {
        // Beckmann α = 0.3 with a deterministic ±1e-3 wobble: the error of α is of the order
        // of its standard error, not orders beyond it.
        let truth = Roughness::isotropic(0.3);
        let mut rows = rows_of(Distribution::Beckmann, &truth);
        for (k, r) in rows.iter_mut().enumerate() {
            if r.theta_deg > 0.0 {
                r.g1 += 1e-3 * ((k as f64) * 2.39996).sin();
            }
        }
        let data = Data::new(&rows, &[], Target::G1);
        let f = fit_model(&data, Distribution::Beckmann, Form::Isotropic, truth);
        let se = f.alpha_se.unwrap();
        assert!(se > 0.0 && se < 1e-2, "{se}");
        assert!((f.params.alpha.unwrap() - 0.3).abs() < 4.0 * se, "{f:?}");
    }
}
