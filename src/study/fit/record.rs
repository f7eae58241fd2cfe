//! What a fit run gives: per model its parameters, standard errors, misfit and the same in
//! each renderer's parameters; per direction the G1 it was fitted to.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::study::error_model::ErrorModel;
use crate::study::model::{Distribution, Form, Roughness};
use crate::study::provenance::RunInfo;
use crate::study::renderer::{G2Form, Renderer};

pub use crate::study::patches::G1Spread;
use crate::study::patches::{Patches, Spread};

use super::config::Target;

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
    pub(super) fn of(r: &Roughness, form: Form) -> Params {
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
        let f = self.form.word();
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
    /// With patches: each patch's fits and each parameter's spread across them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patches: Option<PatchFits>,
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

/// The fits of a surface's patches ([`crate::study::patches`]) and the spread of what they
/// give: how much the answer changes from one part of the surface to the next.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchFits {
    pub patches: Patches,
    /// Per patch, where it lies and its fits.
    pub rows: Vec<PatchRow>,
    /// Per fitted parameter, the whole surface's value and standard error beside its spread.
    pub parameters: Vec<ParameterSpread>,
    /// Per direction, the whole's G1 beside its spread across the patches.
    pub g1: Vec<G1Spread>,
    /// The largest |Σ patches' projected area − the whole's| / the whole's over the
    /// directions: the patches partition the counted facets (checked to
    /// [`crate::study::patches::PARTITION_TOLERANCE`]).
    pub partition_error: f64,
    /// What bounds a patch's G1: the exact method's certified bound, or nothing for the
    /// raster, whose predicted error is the whole surface's.
    pub bounded: bool,
    pub measure_seconds: f64,
    pub fit_seconds: f64,
}

/// One patch: its indices (i along x, j along y), rectangle, counted facets and fits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchRow {
    pub index: [usize; 2],
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub facets: usize,
    pub fits: Vec<PatchParams>,
}

/// One model's fit to one patch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchParams {
    pub model: Distribution,
    pub form: Form,
    #[serde(flatten)]
    pub params: Params,
    pub rmse: f64,
    pub converged: bool,
}

/// One fitted parameter across the patches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterSpread {
    pub model: Distribution,
    pub form: Form,
    /// `alpha`, `alpha_u`, `alpha_v` or `angle_deg`.
    pub parameter: String,
    /// The whole surface's fit and its standard error from the least-squares Jacobian.
    pub whole: f64,
    pub whole_se: Option<f64>,
    #[serde(flatten)]
    pub spread: Spread,
}

impl ModelFit {
    /// The fitted parameters by name, with their standard errors.
    pub fn named(&self) -> Vec<(&'static str, f64, Option<f64>)> {
        self.params.named(&[
            self.alpha_se,
            self.alpha_u_se,
            self.alpha_v_se,
            self.angle_deg_se,
        ])
    }
}

impl Params {
    /// The parameters present by name, each with the matching entry of `se` (ordered α, α_u,
    /// α_v, ψ).
    pub fn named(&self, se: &[Option<f64>; 4]) -> Vec<(&'static str, f64, Option<f64>)> {
        [
            ("alpha", self.alpha),
            ("alpha_u", self.alpha_u),
            ("alpha_v", self.alpha_v),
            ("angle_deg", self.angle_deg),
        ]
        .into_iter()
        .zip(se)
        .filter_map(|((n, v), se)| Some((n, v?, *se)))
        .collect()
    }
}
