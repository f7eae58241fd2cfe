//! What a fit is asked to do: the target, the directions, the models and forms, and the
//! checks that they can determine what is asked of them.

use serde::{Deserialize, Serialize};

use crate::boundary::BoundaryMode;
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::study::model::{Distribution, Form};
use crate::study::normals::NormalBins;
use crate::study::patches::Patches;
use crate::study::Method;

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

    pub(crate) fn g1(self) -> bool {
        self != Target::Ndf
    }

    pub(crate) fn ndf(self) -> bool {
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
    /// Fit each of K × L patches too, and report each parameter's spread across them.
    pub patches: Option<Patches>,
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

pub(super) fn validate(cfg: &FitConfig) -> Result<()> {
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
pub(super) fn enough_directions(dirs: &[Direction], params: usize, aniso: bool) -> Result<()> {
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

pub(super) fn n_params(f: Form) -> usize {
    match f {
        Form::Isotropic => 1,
        Form::Anisotropic => 3,
    }
}
