//! Scales: a fit repeated on the surface sampled s times more coarsely (every s-th point along
//! x and y, [`crate::surface::sampling::down_sampled`]), what a coarser objective sees.
//! Slopes depend on the scale they are measured at, and so do G1 and the α fitted to it; this
//! says how, and whether the scan's own sampling is fine enough.
//!
//! - *Trend.* With three scales or more, α ∝ s^β fitted by least squares on ln α against ln s
//!   (β with its standard error).
//! - *Converged.* The change of a parameter from s = 2 to s = 1 within the patches' standard
//!   error of the mean at s = 1 (`--patches`); without patches it is not known, and says so.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Param, Result};
use crate::study::fit::{FitConfig, FitRecord};
use crate::study::model::{Distribution, Form};
use crate::study::progress::Progress;
use crate::surface::Surface;

/// The factors to sample by, increasing, the first 1.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Scales(pub Vec<usize>);

impl fmt::Display for Scales {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let v: Vec<String> = self.0.iter().map(|s| s.to_string()).collect();
        write!(f, "{}", v.join(","))
    }
}

impl FromStr for Scales {
    type Err = Error;

    /// `1,2,4,8`: whole numbers ≥ 1, increasing, starting at 1, at least two.
    fn from_str(s: &str) -> Result<Scales> {
        let bad = |why: &str| Error::param(Param::Scales, s, why);
        let v = s
            .split(',')
            .map(|t| t.trim().parse::<usize>().ok().filter(|&v| v >= 1))
            .collect::<Option<Vec<usize>>>()
            .ok_or_else(|| bad("expected factors ≥ 1, comma-separated, as 1,2,4"))?;
        if v.first() != Some(&1) || v.len() < 2 || v.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad(
                "expected at least two increasing factors from 1 (the scan as it is), as 1,2,4",
            ));
        }
        Ok(Scales(v))
    }
}

/// One scale's fits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaleFit {
    pub scale: usize,
    /// The sampling interval along x and y at this scale, the surface's length unit.
    pub dx: f64,
    pub dy: f64,
    pub facets: usize,
    pub fits: Vec<ScaleParam>,
    /// G1 per direction, in the fit's direction order.
    pub g1: Vec<f64>,
}

/// One fitted parameter at one scale, with its standard error and, with patches, their
/// spread's interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaleParam {
    pub model: Distribution,
    pub form: Form,
    pub parameter: String,
    pub value: f64,
    pub se: Option<f64>,
    /// With patches: their standard error of the mean and bootstrap 95 % interval.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patches_sem: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patches_ci95: Option<[f64; 2]>,
}

/// A parameter's trend over the scales and whether the scan's sampling has converged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trend {
    pub model: Distribution,
    pub form: Form,
    pub parameter: String,
    /// β of value ∝ s^β (three scales or more; not for ψ).
    pub beta: Option<f64>,
    pub beta_se: Option<f64>,
    /// |value(s = 2) − value(s = 1)|, where the scales hold 2.
    pub change_2_to_1: Option<f64>,
    /// Whether that change is within the patches' standard error at s = 1; `None` without
    /// patches or without s = 2.
    pub converged: Option<bool>,
}

/// Every scale's fits and each parameter's trend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalesRecord {
    pub scales: Vec<ScaleFit>,
    pub trends: Vec<Trend>,
    /// The directions of each scale's `g1`.
    pub directions: Vec<[f64; 2]>,
    /// Whether the lengths are metres (a scan) rather than the surface's own units.
    pub metres: bool,
}

/// The surfaces of every scale after the first: refused, before anything is measured, where a
/// factor leaves too few points or breaks the period.
pub fn surfaces(s: &Surface, name: &str, scales: &Scales) -> Result<Vec<(usize, Surface)>> {
    scales.0[1..]
        .iter()
        .map(|&k| crate::surface::sampling::down_sampled(s, name, k).map(|d| (k, d)))
        .collect()
}

/// Fits `s` again at each scale after the first (`whole` is the fit at scale 1), with the
/// same configuration (patches included), sharing the GPU.
pub fn run(
    s: &Surface,
    name: &str,
    cfg: &FitConfig,
    scales: &Scales,
    whole: &FitRecord,
    gpu: Option<&crate::raster::Gpu>,
    progress: &dyn Progress,
) -> Result<ScalesRecord> {
    let surfaces = surfaces(s, name, scales)?;
    let mut out = vec![scale_fit(s, 1, whole)];
    for (k, d) in &surfaces {
        let label = format!("{name} (every {k}th point)");
        let rec = crate::study::fit::run(d, &label, cfg, gpu, progress)?;
        out.push(scale_fit(d, *k, &rec));
    }
    let trends = trends(&out);
    Ok(ScalesRecord {
        scales: out,
        trends,
        directions: whole
            .directions
            .iter()
            .map(|r| [r.theta_deg, r.phi_deg])
            .collect(),
        metres: s.grid.as_ref().is_some_and(|g| g.scan.is_some()),
    })
}

fn scale_fit(s: &Surface, scale: usize, rec: &FitRecord) -> ScaleFit {
    let g = s.grid.as_ref().map(|g| &g.grid);
    let fits = rec
        .fits
        .iter()
        .flat_map(|f| {
            let spread = rec.patches.as_ref();
            f.named().into_iter().map(move |(p, value, se)| {
                let q = spread.and_then(|b| {
                    b.parameters
                        .iter()
                        .find(|q| q.model == f.model && q.form == f.form && q.parameter == p)
                });
                ScaleParam {
                    model: f.model,
                    form: f.form,
                    parameter: p.into(),
                    value,
                    se,
                    patches_sem: q.map(|q| q.spread.sem),
                    patches_ci95: q.map(|q| q.spread.ci95),
                }
            })
        })
        .collect();
    ScaleFit {
        scale,
        dx: g.map_or(f64::NAN, |g| g.dx),
        dy: g.map_or(f64::NAN, |g| g.dy),
        facets: s.facet_count(),
        fits,
        g1: rec.directions.iter().map(|r| r.g1).collect(),
    }
}

/// Per parameter of the first scale, its trend and convergence over the scales.
fn trends(scales: &[ScaleFit]) -> Vec<Trend> {
    let first = &scales[0];
    first
        .fits
        .iter()
        .enumerate()
        .map(|(n, p)| {
            let series: Vec<(f64, f64)> = scales
                .iter()
                .map(|s| (s.scale as f64, s.fits[n].value))
                .collect();
            let (beta, beta_se) = match power_law(&series) {
                Some((b, e)) if p.parameter != "angle_deg" => (Some(b), e),
                _ => (None, None),
            };
            let two = scales.iter().find(|s| s.scale == 2);
            // ψ modulo 180°: 178.9° and 1.5° are 2.6° apart.
            let change = two.map(|t| match p.parameter.as_str() {
                "angle_deg" => ((t.fits[n].value - p.value + 90.0).rem_euclid(180.0) - 90.0).abs(),
                _ => (t.fits[n].value - p.value).abs(),
            });
            Trend {
                model: p.model,
                form: p.form,
                parameter: p.parameter.clone(),
                beta,
                beta_se,
                change_2_to_1: change,
                converged: change.zip(p.patches_sem).map(|(c, e)| c <= e),
            }
        })
        .collect()
}

/// β and its standard error of y ∝ x^β through (x, y), least squares on the logarithms; at
/// least three positive points.
fn power_law(xy: &[(f64, f64)]) -> Option<(f64, Option<f64>)> {
    let pts: Vec<(f64, f64)> = xy
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n as f64,
        pts.iter().map(|p| p.1).sum::<f64>() / n as f64,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let beta = sxy / sxx;
    let res: f64 = pts
        .iter()
        .map(|p| (p.1 - my - beta * (p.0 - mx)).powi(2))
        .sum();
    let se = (n > 2).then(|| (res / (n - 2) as f64 / sxx).sqrt());
    Some((beta, se))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_print() {
        assert_eq!("1,2,4".parse::<Scales>().unwrap(), Scales(vec![1, 2, 4]));
        assert_eq!(Scales(vec![1, 3]).to_string(), "1,3");
        for bad in ["2,4", "1", "1,1", "1,4,2", "1,x", "0,1"] {
            assert!(bad.parse::<Scales>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_power_law_is_recovered() {
        let xy: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&x: &f64| (x, 0.3 * x.powf(-0.25)))
            .collect();
        let (b, se) = power_law(&xy).unwrap();
        assert!((b + 0.25).abs() < 1e-12 && se.unwrap() < 1e-12);
        assert!(power_law(&xy[..2]).is_none());
    }
}
