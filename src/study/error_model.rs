//! The raster's error model for one surface, measured on the fly: `--target-error E` picks the
//! resolution from it. Nothing is assumed: on a few calibration directions of the run the
//! raster is measured at a few small resolutions against the exact method, the largest error
//! per resolution is fitted by the resolution study's power law |ΔG1| ≈ C·R^−p
//! ([`summarize`]'s log-log least squares gives p), C is raised until C·R^−p lies on or above
//! every measured largest error (an envelope, not a mean: raster errors oscillate about the
//! fit), and the smallest R ≥ 256 (the smallest calibrated resolution: the model is not
//! extrapolated below it) with C·R^−p ≤ E is chosen. The chosen R and the predicted error
//! C·R^−p go into every row.
//!
//! The prediction is of the largest error over the calibration directions (the smallest θ,
//! the median and the largest θ of the run, where grazing views err most); a direction of the
//! run outside them is predicted, not measured, and its error can exceed E.

use serde::{Deserialize, Serialize};

use crate::boundary::Resolved;
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::raster::view::MAX_RESOLUTION;
use crate::raster::Rasterizer;
use crate::study::resolution::{check_target, direction_rows, summarize};
use crate::surface::Surface;

/// The resolutions the model is measured at (cheap next to the run it serves).
/// Half-octave steps, so that the largest error per resolution is fitted through five points.
pub const CALIBRATION_RESOLUTIONS: [u32; 5] = [256, 362, 512, 724, 1024];

/// A measured error model and the resolution it picks for a target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorModel {
    pub target_error: f64,
    /// The envelope |ΔG1| ≤ c·R^−p of the measured errors (absent when every calibration error
    /// was 0).
    pub c: Option<f64>,
    pub p: Option<f64>,
    pub calibration: Vec<Direction>,
    /// Per calibration resolution, the largest |ΔG1| over the calibration directions.
    pub measured: Vec<(u32, f64)>,
    /// The resolution chosen, and the error the model predicts there.
    pub resolution: u32,
    pub predicted_error: f64,
}

/// Up to three directions of a run to calibrate on: the smallest θ, the median θ and the
/// largest θ (first occurrence of each), in that order. A run of one direction calibrates on
/// it and on its neighbours 5° either side in θ (within [0°, 89°]).
pub fn calibration_directions(dirs: &[Direction]) -> Vec<Direction> {
    if let [d] = dirs {
        let mut out = vec![*d];
        for t in [d.theta_deg - 5.0, d.theta_deg + 5.0] {
            if (0.0..=89.0).contains(&t) {
                out.push(Direction::new(t, d.phi_deg).expect("within the hemisphere"));
            }
        }
        return out;
    }
    let mut by_theta = dirs.to_vec();
    by_theta.sort_by(|a, b| a.theta_deg.total_cmp(&b.theta_deg));
    let mut out: Vec<Direction> = Vec::new();
    if by_theta.is_empty() {
        return out;
    }
    for d in [
        by_theta[0],
        by_theta[by_theta.len() / 2],
        by_theta[by_theta.len() - 1],
    ] {
        if !out.contains(&d) {
            out.push(d);
        }
    }
    out
}

/// Measures the model on `dirs`' calibration directions and picks the resolution for
/// `target`. The exact measurements come from (and stay in) `exact`, so that a run that also
/// reports exact rows measures no direction twice.
pub fn fit(
    s: &Surface,
    name: &str,
    target: f64,
    dirs: &[Direction],
    b: &Resolved,
    r: &mut Rasterizer,
    exact: &mut crate::exact::Memo,
) -> Result<ErrorModel> {
    check_target(target)?;
    let calibration = calibration_directions(dirs);
    let mut rows = Vec::new();
    for d in &calibration {
        rows.extend(direction_rows(
            s,
            name,
            r,
            b,
            *d,
            &CALIBRATION_RESOLUTIONS,
            exact,
        )?);
    }
    let sm = summarize(&rows, &CALIBRATION_RESOLUTIONS, Some(target));
    let measured: Vec<(u32, f64)> = sm.per_resolution.iter().map(|x| (x.0, x.1)).collect();
    let c = sm.p.map(|p| envelope(p, &measured));
    let (resolution, predicted_error) = choose(name, target, c, sm.p, &measured)?;
    Ok(ErrorModel {
        target_error: target,
        c,
        p: sm.p,
        calibration,
        measured,
        resolution,
        predicted_error,
    })
}

/// The smallest C with C·R^−p ≥ every measured error e at R.
fn envelope(p: f64, measured: &[(u32, f64)]) -> f64 {
    measured
        .iter()
        .map(|&(r, e)| e * (r as f64).powf(p))
        .fold(0.0, f64::max)
}

/// The smallest resolution the model predicts to meet the target.
fn choose(
    name: &str,
    target: f64,
    c: Option<f64>,
    p: Option<f64>,
    measured: &[(u32, f64)],
) -> Result<(u32, f64)> {
    if measured.iter().all(|m| m.1 == 0.0) {
        // No error at any calibration resolution (e.g. a flat patch): the smallest one.
        return Ok((CALIBRATION_RESOLUTIONS[0], 0.0));
    }
    let listing = || {
        measured
            .iter()
            .map(|(r, e)| format!("R {r}: {e:.2e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (c, p) = match (c, p) {
        (Some(c), Some(p)) if p > 0.25 => (c, p),
        _ => {
            // No steady fall to extrapolate: what was measured decides, if it can. The
            // smallest R from which every calibrated resolution met the target.
            let from = (0..measured.len()).find(|&k| measured[k..].iter().all(|m| m.1 <= target));
            return match from {
                Some(k) => Ok((
                    measured[k].0,
                    measured[k..].iter().map(|m| m.1).fold(0.0, f64::max),
                )),
                None => Err(Error::param(
                    Param::TargetError,
                    target,
                    format!(
                        "the raster's error on {name} does not fall with resolution steadily enough to predict ({}); give a resolution instead",
                        listing()
                    ),
                )),
            };
        }
    };
    let r = (c / target).powf(1.0 / p).ceil();
    if r.is_nan() || r > MAX_RESOLUTION as f64 {
        return Err(Error::param(
            Param::TargetError,
            target,
            format!(
                "needs R ≈ {r:.0} by the measured model |ΔG1| ≈ {c:.2e}·R^-{p:.2} ({}), beyond {MAX_RESOLUTION}",
                listing()
            ),
        ));
    }
    let r = (r as u32).max(CALIBRATION_RESOLUTIONS[0]);
    Ok((r, c * (r as f64).powf(-p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_takes_the_extremes_and_the_median_of_theta() {
        let d = |t| Direction::new(t, 0.0).unwrap();
        let dirs: Vec<Direction> = [40.0, 0.0, 80.0, 20.0, 60.0].map(d).to_vec();
        assert_eq!(
            calibration_directions(&dirs),
            vec![d(0.0), d(40.0), d(80.0)]
        );
        assert_eq!(
            calibration_directions(&[d(30.0)]),
            vec![d(30.0), d(25.0), d(35.0)]
        );
        assert_eq!(calibration_directions(&[d(87.0)]), vec![d(87.0), d(82.0)]);
    }

    #[test]
    fn the_chosen_resolution_is_the_smallest_the_fit_says_meets_the_target() {
        // |ΔG1| = 2·R^-1: 2/1e-3 = 2000.
        let m = [(256, 2.0 / 256.0), (512, 2.0 / 512.0), (1024, 2.0 / 1024.0)];
        let (r, e) = choose("s", 1e-3, Some(2.0), Some(1.0), &m).unwrap();
        assert_eq!(r, 2000);
        assert!(e <= 1e-3 && 2.0 / 1999.0 > 1e-3);
        assert_eq!(choose("s", 1.0, Some(2.0), Some(1.0), &m).unwrap().0, 256);
        // The envelope lies on or above every measured point, touching the worst.
        let noisy = [(256, 1e-2), (512, 6e-3), (1024, 2e-3)];
        let c = envelope(1.0, &noisy);
        assert_eq!(c, 512.0 * 6e-3);
        assert!(noisy.iter().all(|&(r, e)| c / r as f64 >= e));
        assert!(choose("s", 1e-9, Some(2.0), Some(1.0), &m).is_err());
        assert!(choose("s", 1e-3, Some(2.0), Some(0.1), &m).is_err());
        // No steady fall, but measured to meet the target from 512 on.
        let flat = [(256, 3e-3), (512, 8e-4), (1024, 9e-4)];
        assert_eq!(
            choose("s", 1e-3, Some(1.0), Some(0.1), &flat).unwrap(),
            (512, 9e-4)
        );
        assert_eq!(
            choose("s", 1e-3, None, None, &[(256, 0.0)]).unwrap(),
            (256, 0.0)
        );
        assert!(check_target(0.0).is_err() && check_target(f64::NAN).is_err());
    }
}
