//! The raster's error model for one surface, measured on the fly: `--target-error E` picks the
//! resolution from it. Nothing is assumed: on calibration directions spread over the run's
//! elevations and azimuths, the raster is measured at small resolutions against the exact
//! method, and the largest error over the run predicted from them at each resolution decides:
//!
//! - where the prediction at every calibrated resolution from some R on meets E, the smallest
//!   such R is chosen (from measured errors, not extrapolated);
//! - else, where the errors of the last three calibrated resolutions still fall steadily
//!   (a log-log slope p > 0.25), the envelope C·R^−p of those three (C raised until it lies on
//!   or above each: raster errors oscillate about a fit) is extrapolated, but by one octave at
//!   most: the smallest R with C·R^−p ≤ E, if R is at most twice the largest calibrated one;
//! - otherwise (the errors stopped falling, or the target lies further out) the raster is
//!   calibrated at the next half-octave resolution, up to [`MOST_CALIBRATED`], and decided
//!   again. A power law is never extrapolated past the resolutions where the errors stopped
//!   falling.
//!
//! That prediction, at each calibrated R: the largest calibration error, or, where the run
//! has directions outside the calibration, z·s if larger, s the calibration errors' root mean
//! square and z the factor by which the largest of that many half-normal errors of that rms
//! stays below z·s with probability [`RUN_CONFIDENCE`] ([`largest_of`]). With the kernels'
//! samples off the pixel centres the raster's errors are the sampling's, spread over the
//! directions: the largest of 144 lay 3.3 rms out on both real scans, and the largest of 12
//! calibration directions fell short of it by up to 2× (`docs/design.md`, "The raster's error
//! over a run").
//!
//! The chosen R and its predicted (or measured) error go into every row. A direction of the
//! run outside the calibration is predicted, not measured: a sweep that also measures exactly
//! reports each raster row's own error beside it (`measured_error`).

use serde::{Deserialize, Serialize};

use crate::boundary::Resolved;
use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::raster::Rasterizer;
use crate::study::resolution::{
    check_target, direction_rows, line_fit, power_law, summarize, StudyRow,
};
use crate::surface::Surface;

/// The resolutions the model is first measured at (cheap next to the run it serves).
/// Half-octave steps, so that the largest error per resolution is fitted through five points.
pub const CALIBRATION_RESOLUTIONS: [u32; 5] = [256, 362, 512, 724, 1024];

/// The largest resolution calibrated at, when the errors at smaller ones do not decide.
pub const MOST_CALIBRATED: u32 = 4096;

/// The most calibration directions taken from a run.
pub const CALIBRATION_DIRECTIONS: usize = 12;

/// The probability with which the largest error over a run's directions outside the
/// calibration is predicted to lie below the prediction (see [`largest_of`]).
pub const RUN_CONFIDENCE: f64 = 0.99;

/// z such that the largest of `n` half-normal errors of rms σ is at most z·σ with probability
/// [`RUN_CONFIDENCE`]: 2Φ(z) − 1 = RUN_CONFIDENCE^(1/n). 0 for n = 0; 3.96 for 132.
pub fn largest_of(n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    // P(|X| > z) for one error, as erfc(z/√2), solved by bisection (erfc falls with z).
    let tail = -(RUN_CONFIDENCE.ln() / n as f64).exp_m1();
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if libm::erfc(mid / std::f64::consts::SQRT_2) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// A measured error model and the resolution it picks for a target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorModel {
    pub target_error: f64,
    /// The envelope |ΔG1| ≤ c·R^−p of the last three calibrated errors (absent when every
    /// calibration error was 0 or they do not fall).
    pub c: Option<f64>,
    pub p: Option<f64>,
    pub calibration: Vec<Direction>,
    /// Per calibration resolution, the largest |ΔG1| over the calibration directions.
    pub measured: Vec<(u32, f64)>,
    /// Per calibration resolution, the root mean square of the calibration directions' |ΔG1|.
    #[serde(default)]
    pub rms: Vec<(u32, f64)>,
    /// The run's directions outside the calibration, whose largest error is predicted from the
    /// rms by the factor [`largest_of`]`(predicted_directions)`.
    #[serde(default)]
    pub predicted_directions: usize,
    /// The resolution chosen, and the largest error over the run that the model predicts
    /// there: at a calibrated resolution the larger of its largest calibration error and
    /// z × its rms, else the envelope of those through the last three.
    pub resolution: u32,
    pub predicted_error: f64,
    /// The calibration's costs: the median exact seconds a direction, and per calibrated
    /// resolution the median raster seconds a direction (what `--method auto` predicts from).
    #[serde(default)]
    pub exact_seconds: f64,
    #[serde(default)]
    pub raster_seconds: Vec<(u32, f64)>,
}

impl ErrorModel {
    /// The raster's predicted seconds a direction at `r`: t = a + b·R² fitted by least
    /// squares to the calibration's medians (a, b ≥ 0: a direction's fixed cost and its
    /// per-pixel cost).
    pub fn raster_seconds_at(&self, r: u32) -> f64 {
        let pts: Vec<(f64, f64)> = self
            .raster_seconds
            .iter()
            .map(|&(r, t)| ((r as f64).powi(2), t))
            .collect();
        if pts.is_empty() {
            return f64::INFINITY;
        }
        let mean = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
        let (b, a) = match line_fit(&pts) {
            // A falling fit is no per-pixel cost: then the mean is the fixed one.
            Some((b, a)) if b >= 0.0 => (b, a.max(0.0)),
            _ => (0.0, mean),
        };
        a + b * (r as f64).powi(2)
    }
}

/// What `--method auto` chose, and the seconds a direction it predicted for each method (the
/// exact method counting as error 0, the raster at the target's resolution).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MethodChoice {
    pub chosen: crate::method::Method,
    pub exact_seconds: f64,
    pub raster_seconds: f64,
}

impl MethodChoice {
    /// The faster method by the error model's calibration costs (exact on a tie).
    pub fn of(m: &ErrorModel) -> MethodChoice {
        let (exact_seconds, raster_seconds) = (m.exact_seconds, m.raster_seconds_at(m.resolution));
        MethodChoice {
            chosen: if raster_seconds < exact_seconds {
                crate::method::Method::Raster
            } else {
                crate::method::Method::Exact
            },
            exact_seconds,
            raster_seconds,
        }
    }
}

/// The refusal of `--method auto` without a target error to choose by.
pub fn auto_needs_target() -> Error {
    Error::param(
        Param::Method,
        "auto",
        "chooses the faster method for a target error: give one",
    )
}

/// Up to [`CALIBRATION_DIRECTIONS`] directions of a run, spread over it: the largest θ first
/// (grazing views err most), then again and again the direction farthest (in angle between
/// the view vectors) from those taken, so that every azimuth and elevation band of the run
/// has a calibration direction near it. A run of one direction calibrates on it and on its
/// neighbours 5° either side in θ (within [0°, 89°]).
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
    let mut distinct: Vec<Direction> = Vec::new();
    for d in dirs {
        if !distinct.contains(d) {
            distinct.push(*d);
        }
    }
    let Some(first) =
        distinct
            .iter()
            .copied()
            .reduce(|a, b| if b.theta_deg > a.theta_deg { b } else { a })
    else {
        return vec![];
    };
    let cos = |a: &Direction, b: &Direction| {
        let (u, v) = (a.omega(), b.omega());
        u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    };
    let mut out = vec![first];
    while out.len() < CALIBRATION_DIRECTIONS.min(distinct.len()) {
        // The farthest: the least largest cosine to the taken ones (the first on ties).
        let next = distinct
            .iter()
            .filter(|d| !out.contains(d))
            .map(|d| (d, out.iter().map(|o| cos(d, o)).fold(f64::MIN, f64::max)))
            .reduce(|a, b| if b.1 < a.1 { b } else { a })
            .expect("a direction left");
        out.push(*next.0);
    }
    out
}

/// What the calibration so far decides.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Decision {
    /// This resolution, with its predicted (or measured) error, and the envelope used.
    Chosen(u32, f64, Option<(f64, f64)>),
    /// Calibrate at this resolution too, then decide again.
    MeasureAt(u32),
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
    // The run's distinct directions that the calibration does not measure.
    let mut others: Vec<[f64; 2]> = dirs
        .iter()
        .filter(|d| !calibration.contains(d))
        .map(|d| [d.theta_deg, d.phi_deg])
        .collect();
    others.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    others.dedup();
    let predicted_directions = others.len();
    let z = largest_of(predicted_directions);
    // Every exact measurement first, before the device has work: its seconds are then what an
    // exact run costs (`--method auto` compares them), not slowed by the driver's threads.
    for d in &calibration {
        exact.measure(s, name, *d, b)?;
    }
    let mut resolutions = CALIBRATION_RESOLUTIONS.to_vec();
    let mut rows: Vec<StudyRow> = Vec::new();
    let mut done = 0;
    loop {
        for d in &calibration {
            rows.extend(direction_rows(
                s,
                name,
                r,
                b,
                *d,
                &resolutions[done..],
                exact,
            )?);
        }
        done = resolutions.len();
        let sm = summarize(&rows, &resolutions, Some(target));
        let measured: Vec<(u32, f64)> = sm.per_resolution.iter().map(|x| (x.0, x.1)).collect();
        let rms: Vec<(u32, f64)> = measured
            .iter()
            .map(|&(r, _)| (r, rms_at(&rows, r)))
            .collect();
        // The largest error predicted over the whole run, per calibrated resolution.
        let over_run: Vec<(u32, f64)> = measured
            .iter()
            .zip(&rms)
            .map(|(&(r, worst), &(_, rms))| (r, worst.max(z * rms)))
            .collect();
        match decide(target, &over_run) {
            Decision::Chosen(resolution, predicted_error, fit) => {
                return Ok(ErrorModel {
                    target_error: target,
                    c: fit.map(|f| f.0),
                    p: fit.map(|f| f.1),
                    calibration,
                    measured,
                    rms,
                    predicted_directions,
                    resolution,
                    predicted_error,
                    exact_seconds: sm.median_exact_seconds,
                    raster_seconds: sm.per_resolution.iter().map(|x| (x.0, x.2)).collect(),
                })
            }
            Decision::MeasureAt(next) if next <= MOST_CALIBRATED => resolutions.push(next),
            Decision::MeasureAt(_) => {
                let listing = measured
                    .iter()
                    .map(|(r, e)| format!("R {r}: {e:.2e}"))
                    .collect::<Vec<_>>()
                    .join(", ");
                return Err(Error::param(
                    Param::TargetError,
                    target,
                    format!(
                        "the raster's error on {name} does not fall to it by R = {MOST_CALIBRATED} ({listing}); give a resolution instead, or a larger target"
                    ),
                ));
            }
        }
    }
}

/// The root mean square of the rows' errors at resolution `r`.
fn rms_at(rows: &[StudyRow], r: u32) -> f64 {
    let e: Vec<f64> = rows
        .iter()
        .filter(|x| x.resolution == r)
        .map(|x| x.abs_error)
        .collect();
    (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt()
}

/// The smallest C with C·R^−p ≥ every measured error e at R.
fn envelope(p: f64, measured: &[(u32, f64)]) -> f64 {
    measured
        .iter()
        .map(|&(r, e)| e * (r as f64).powf(p))
        .fold(0.0, f64::max)
}

/// The log-log slope −p of the errors (all positive), by least squares.
fn slope(measured: &[(u32, f64)]) -> Option<f64> {
    if measured.iter().any(|m| m.1 <= 0.0) {
        return None;
    }
    let pts: Vec<(f64, f64)> = measured
        .iter()
        .map(|&(r, e)| ((r as f64).ln(), e.ln()))
        .collect();
    power_law(&pts).map(|(p, _)| p)
}

/// What the calibrated errors (ascending resolutions) decide for `target` (see the module
/// docs).
fn decide(target: f64, measured: &[(u32, f64)]) -> Decision {
    if measured.iter().all(|m| m.1 == 0.0) {
        // No error at any calibration resolution (e.g. a flat patch): the smallest one.
        return Decision::Chosen(measured[0].0, 0.0, None);
    }
    if let Some(k) = (0..measured.len()).find(|&k| measured[k..].iter().all(|m| m.1 <= target)) {
        let worst = measured[k..].iter().map(|m| m.1).fold(0.0, f64::max);
        return Decision::Chosen(measured[k].0, worst, None);
    }
    let last = measured[measured.len() - 1].0;
    let tail = &measured[measured.len().saturating_sub(3)..];
    if let Some(p) = slope(tail).filter(|&p| p > 0.25) {
        let c = envelope(p, tail);
        let r = (c / target).powf(1.0 / p).ceil();
        if r <= 2.0 * last as f64 {
            let r = (r as u32).max(last);
            return Decision::Chosen(r, c * (r as f64).powf(-p), Some((c, p)));
        }
    }
    Decision::MeasureAt((last as f64 * std::f64::consts::SQRT_2).round() as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Auto picks the method its calibration costs predict faster, the exact one on a tie; the
    /// raster's cost at the chosen resolution comes from the fitted t = a + b·R².
    #[test]
    fn auto_picks_the_predicted_faster_method() {
        let model = |exact_seconds: f64, raster_seconds: Vec<(u32, f64)>| ErrorModel {
            target_error: 1e-3,
            c: None,
            p: None,
            calibration: vec![],
            measured: vec![],
            rms: vec![],
            predicted_directions: 0,
            resolution: 1024,
            predicted_error: 1e-3,
            exact_seconds,
            raster_seconds,
        };
        // Raster: 1 ms + 1 ms per 512²-pixel block, so 5 ms at 1024².
        let costs = vec![(256, 0.00125), (512, 0.002)];
        let c = MethodChoice::of(&model(0.004, costs.clone()));
        assert_eq!(c.chosen, crate::method::Method::Exact);
        assert!((c.raster_seconds - 0.005).abs() < 1e-12, "{c:?}");
        let c = MethodChoice::of(&model(0.006, costs.clone()));
        assert_eq!(c.chosen, crate::method::Method::Raster);
        let tie = MethodChoice::of(&model(0.005, vec![(512, 0.005), (1024, 0.005)]));
        assert_eq!(tie.chosen, crate::method::Method::Exact);
        // Without raster costs the raster is never predicted faster.
        assert_eq!(
            MethodChoice::of(&model(10.0, vec![])).chosen,
            crate::method::Method::Exact
        );
    }

    #[test]
    fn calibration_spreads_over_elevations_and_azimuths() {
        let d = |t, p| Direction::new(t, p).unwrap();
        let mut run = vec![];
        for p in [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0] {
            for t in [0.0, 20.0, 40.0, 60.0, 80.0] {
                run.push(d(t, p));
            }
        }
        let c = calibration_directions(&run);
        assert_eq!(c.len(), CALIBRATION_DIRECTIONS);
        assert_eq!(c[0], d(80.0, 0.0));
        // Every run direction has a calibration direction within 45° of it.
        for r in &run {
            let near = c.iter().any(|k| {
                let (u, v) = (r.omega(), k.omega());
                u[0] * v[0] + u[1] * v[1] + u[2] * v[2] >= std::f64::consts::FRAC_1_SQRT_2
            });
            assert!(near, "{r:?} far from {c:?}");
        }
        // Opposite azimuths at the largest θ are both taken.
        assert!(c.contains(&d(80.0, 180.0)));
        assert_eq!(
            calibration_directions(&[d(30.0, 0.0)]),
            vec![d(30.0, 0.0), d(25.0, 0.0), d(35.0, 0.0)]
        );
        assert_eq!(
            calibration_directions(&[d(87.0, 0.0)]),
            vec![d(87.0, 0.0), d(82.0, 0.0)]
        );
        let three = [d(10.0, 0.0), d(20.0, 0.0), d(10.0, 0.0)];
        assert_eq!(calibration_directions(&three).len(), 2);
    }

    /// The largest of n half-normal errors: z from 2Φ(z) − 1 = 0.99^(1/n), against the normal
    /// quantiles (Φ⁻¹(0.995) = 2.575829, Φ⁻¹(0.99996193) = 3.956248, from Python's
    /// `statistics.NormalDist`).
    #[test]
    fn the_largest_of_n_errors_lies_at_the_half_normal_quantile() {
        assert_eq!(RUN_CONFIDENCE, 0.99);
        assert_eq!(largest_of(0), 0.0);
        assert!((largest_of(1) - 2.575829).abs() < 1e-5, "{}", largest_of(1));
        // 0.99^(1/132) = 0.99992386, so Φ(z) = 0.99996193.
        assert!(
            (largest_of(132) - 3.956248).abs() < 1e-5,
            "{}",
            largest_of(132)
        );
        assert!(largest_of(1000) > largest_of(132));
    }

    #[test]
    fn a_measured_resolution_meeting_the_target_is_chosen_first() {
        let m = [
            (256, 3e-3),
            (362, 9e-4),
            (512, 8e-4),
            (724, 9e-4),
            (1024, 5e-4),
        ];
        assert_eq!(decide(1e-3, &m), Decision::Chosen(362, 9e-4, None));
        assert_eq!(
            decide(1e-3, &[(256, 0.0), (362, 0.0)]),
            Decision::Chosen(256, 0.0, None)
        );
    }

    #[test]
    fn a_steady_fall_is_extrapolated_by_one_octave_at_most() {
        // |ΔG1| = 2·R^-1 on the tail: 2/1e-3 = 2000 ≤ 2·1024.
        let m: Vec<(u32, f64)> = CALIBRATION_RESOLUTIONS
            .iter()
            .map(|&r| (r, 2.0 / r as f64))
            .collect();
        let Decision::Chosen(r, e, Some((c, p))) = decide(1e-3, &m) else {
            panic!("{:?}", decide(1e-3, &m));
        };
        assert!((p - 1.0).abs() < 1e-9 && (c - 2.0).abs() < 1e-9);
        assert!((1999..=2001).contains(&r) && e <= 1e-3 * (1.0 + 1e-9));
        // Further out than one octave: calibrate at the next half octave instead.
        assert_eq!(decide(1e-4, &m), Decision::MeasureAt(1448));
        // The envelope lies on or above every measured point, touching the worst.
        let noisy = [(256, 1e-2), (512, 6e-3), (1024, 2e-3)];
        let c = envelope(1.0, &noisy);
        assert_eq!(c, 512.0 * 6e-3);
        assert!(noisy.iter().all(|&(r, e)| c / r as f64 >= e));
    }

    #[test]
    fn errors_that_stopped_falling_are_never_extrapolated() {
        // The sample-land calibration: falling to 512, then flat.
        let m = [
            (256, 2.0e-3),
            (362, 7.9e-4),
            (512, 3.8e-4),
            (724, 4.0e-4),
            (1024, 3.1e-4),
        ];
        assert_eq!(decide(1e-4, &m), Decision::MeasureAt(1448));
        assert!(check_target(0.0).is_err() && check_target(f64::NAN).is_err());
    }
}
