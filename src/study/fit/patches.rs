//! A fit's patches ([`crate::study::patches`]): each patch's target measured (one measurement
//! per direction serves them all) and fitted as the whole is, from its own moment match; then
//! each parameter's and each direction's G1 spread across the patches.
//!
//! ψ is compared modulo 180° about the whole's ψ, so that a patch whose rougher axis is at
//! 179° and one at 1° spread by 2°, not 178°.

use crate::direction::Direction;
use crate::error::{Error, Result};
use crate::raster::Gpu;
use crate::study::model::{Form, Roughness};
use crate::study::patches::{Layout, PatchDirection, Spread};
use crate::study::progress::Progress;
use crate::study::smith::MeshSlopes;
use crate::surface::Surface;

use super::config::FitConfig;
use super::least_squares::{fit_model, Data};
use super::record::{
    FitRow, G1Spread, ModelFit, ParameterSpread, PatchFits, PatchParams, PatchRow,
};

/// What the whole surface's fit gave, that the patches are compared with.
pub(super) struct Whole<'a> {
    pub rows: &'a [FitRow],
    pub fits: &'a [ModelFit],
}

/// The patches' G1, direction by direction, and the seconds it took.
#[derive(Default)]
pub(super) struct Measured {
    rows: Vec<PatchDirection>,
    seconds: f64,
}

/// Measures every patch of `layout` from `dirs`: exactly, or with the raster at the resolution
/// given.
pub(super) fn measure(
    s: &Surface,
    name: &str,
    cfg: &FitConfig,
    layout: &Layout,
    dirs: &[Direction],
    raster: Option<(&Gpu, u32)>,
    progress: &dyn Progress,
) -> Result<Measured> {
    let t0 = std::time::Instant::now();
    let b = cfg.boundary.resolved(s, name)?;
    let rows =
        crate::study::patches::measure(s, name, dirs, &b, layout, cfg.method, raster, progress)?;
    Ok(Measured {
        rows,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The whole surface's G1 rows from the exact patches' measurement: the oracle's totals.
pub(super) fn whole_rows(m: &Measured) -> Vec<FitRow> {
    m.rows
        .iter()
        .map(|r| FitRow {
            theta_deg: r.theta_deg,
            phi_deg: r.phi_deg,
            g1: r.whole_g1,
            predicted_error: None,
            seconds: r.seconds,
        })
        .collect()
}

/// Fits every patch of `layout` to what was measured of it and reports the spread of their
/// parameters and G1 beside the whole's.
pub(super) fn fit(
    s: &Surface,
    name: &str,
    cfg: &FitConfig,
    layout: &Layout,
    measured: Measured,
    whole: Whole,
) -> Result<PatchFits> {
    let patches = layout.patches;
    let Measured {
        rows: measured,
        seconds: measure_seconds,
    } = measured;
    let t1 = std::time::Instant::now();
    let mut rows = Vec::with_capacity(patches.count());
    for k in 0..patches.count() {
        let counted = layout.counted(k);
        let (index, x, y) = layout.rect(k);
        let g1_rows = measured
            .iter()
            .map(|m| {
                let g1 = m.g1()[k].ok_or_else(|| {
                    Error::new(
                        name,
                        format!(
                            "patch ({}, {}) has no front-facing area from θ = {}°, φ = {}°: \
                             give fewer patches or other directions",
                            index[0], index[1], m.theta_deg, m.phi_deg
                        ),
                    )
                })?;
                Ok(FitRow {
                    theta_deg: m.theta_deg,
                    phi_deg: m.phi_deg,
                    g1,
                    predicted_error: None,
                    seconds: m.seconds,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let ndf = if cfg.target.ndf() {
            super::measured_shares(s, &counted, cfg.bins, name)?
        } else {
            vec![]
        };
        let data = Data::new(&g1_rows, &ndf, cfg.target);
        let slopes = MeshSlopes::new(s, &counted);
        let fits = whole
            .fits
            .iter()
            .map(|w| {
                let start = Roughness::from_covariance(slopes.covariance, w.form);
                let f = fit_model(&data, w.model, w.form, start);
                PatchParams {
                    model: f.model,
                    form: f.form,
                    params: f.params,
                    rmse: f.misfit.rmse,
                    converged: f.converged,
                }
            })
            .collect();
        rows.push(PatchRow {
            index,
            x,
            y,
            facets: layout.facets[k],
            fits,
        });
    }
    let parameters = parameter_spreads(whole.fits, &rows);
    // The whole's G1 as the fit measured it (the sweep's, or the same oracle totals).
    let g1 = crate::study::patches::g1_spreads(&measured)
        .into_iter()
        .zip(whole.rows)
        .map(|(g, w)| G1Spread { whole: w.g1, ..g })
        .collect();
    Ok(PatchFits {
        patches,
        rows,
        parameters,
        g1,
        partition_error: measured
            .iter()
            .map(|m| m.partition_error())
            .fold(0.0, f64::max),
        bounded: cfg.method == crate::method::Method::Exact,
        measure_seconds,
        fit_seconds: t1.elapsed().as_secs_f64(),
    })
}

/// Per whole fit and parameter, the patches' values' spread.
fn parameter_spreads(whole: &[ModelFit], rows: &[PatchRow]) -> Vec<ParameterSpread> {
    let mut out = vec![];
    for (n, w) in whole.iter().enumerate() {
        for (p, value, se) in w.named() {
            let values: Vec<f64> = rows
                .iter()
                .filter_map(|r| {
                    let v = r.fits[n].params.named(&[None; 4]);
                    let (_, v, _) = v.into_iter().find(|(q, _, _)| *q == p)?;
                    Some(match (p, w.form) {
                        ("angle_deg", Form::Anisotropic) => near(v, value),
                        _ => v,
                    })
                })
                .collect();
            out.push(ParameterSpread {
                model: w.model,
                form: w.form,
                parameter: p.into(),
                whole: value,
                whole_se: se,
                spread: Spread::of(&values),
            });
        }
    }
    out
}

/// Angle `v` (degrees, modulo 180°) taken within 90° of `about`.
fn near(v: f64, about: f64) -> f64 {
    about + (v - about + 90.0).rem_euclid(180.0) - 90.0
}

#[cfg(test)]
mod tests {
    #[test]
    fn angles_are_compared_modulo_180() {
        assert!((super::near(179.0, 1.0) - -1.0).abs() < 1e-12);
        assert!((super::near(1.0, 179.0) - 181.0).abs() < 1e-12);
        assert!((super::near(45.0, 40.0) - 45.0).abs() < 1e-12);
    }
}
