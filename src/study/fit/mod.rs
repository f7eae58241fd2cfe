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
//!
//! The folder: [`config`] (what is asked), [`record`] (what a run gives), [`least_squares`]
//! (one model's fit), [`patches`] (the fits of a surface's patches and their spread), and here
//! the run that measures the target and fits each model.

pub mod config;
pub mod least_squares;
pub mod patches;
pub mod record;

use std::collections::BTreeMap;

use crate::error::{Error, Param, Result};
use crate::study::model::{Distribution, Form, Roughness};
use crate::study::normals::NormalBins;
use crate::study::progress::Progress;
use crate::study::provenance::RunInfo;
use crate::study::renderer::{express, Expressed, Renderer};
use crate::study::smith::MeshSlopes;
use crate::study::sweep::{SweepConfig, SweepRecord};
use crate::study::Methods;
use crate::surface::Surface;

pub use config::{forms_from_name, parse_models, FitConfig, Target, DEFAULT_PHIS, DEFAULT_THETAS};
pub use least_squares::stop_word;
pub use record::{
    FitRecord, FitRow, G1Spread, Misfit, ModelFit, NdfBin, ParameterSpread, Params, PatchFits,
    PatchParams, PatchRow, RendererFit, Start,
};

use config::{enough_directions, n_params, validate};
use least_squares::{fit_model, Data};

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
    // Refused before anything is measured.
    let layout = match cfg.patches {
        Some(p) => Some(crate::study::patches::Layout::new(s, name, &boundary, p)?),
        None => None,
    };
    let counted = crate::boundary::counted_facets(s, &boundary);
    let slopes = MeshSlopes::new(s, &counted);
    // The exact method's patches are measured first: the oracle's per-facet areas give the
    // whole's G1 too, so each direction is measured once.
    let early = match &layout {
        Some(l) if cfg.target.g1() && cfg.method == crate::method::Method::Exact => {
            Some(patches::measure(s, name, cfg, l, &dirs, None, progress)?)
        }
        _ => None,
    };
    let (rows, error_model, info) = if let Some(m) = &early {
        let info = RunInfo::new(
            "fit",
            name,
            s,
            cfg.boundary,
            methods,
            &[cfg.resolution],
            None,
        );
        (patches::whole_rows(m), None, info)
    } else if cfg.target.g1() {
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
    let fit_seconds = t1.elapsed().as_secs_f64();
    let patches = match layout {
        Some(layout) => {
            let measured = match early {
                Some(m) => m,
                None if cfg.target.g1() => {
                    let res = error_model
                        .as_ref()
                        .map_or(cfg.resolution, |m| m.resolution);
                    let raster = gpu
                        .filter(|_| cfg.method == crate::method::Method::Raster)
                        .map(|g| (g, res));
                    patches::measure(s, name, cfg, &layout, &dirs, raster, progress)?
                }
                None => patches::Measured::default(),
            };
            let whole = patches::Whole {
                rows: &rows,
                fits: &fits,
            };
            Some(patches::fit(s, name, cfg, &layout, measured, whole)?)
        }
        None => None,
    };
    Ok(FitRecord {
        info,
        target: cfg.target,
        error_model,
        measure_seconds,
        fit_seconds,
        directions: rows,
        ndf,
        fits,
        patches,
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
