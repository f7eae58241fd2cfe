//! The raster's error model for one surface, measured on the fly: `--target-error E` picks the
//! resolution from it. Nothing is assumed: on calibration directions spread over the run's
//! elevations and azimuths, the raster is measured at small resolutions against the exact
//! method, and the largest error over the run predicted from them at each resolution decides:
//!
//! - where the prediction at every calibrated resolution from some R on meets E, the smallest
//!   such R is chosen (from measured errors, not extrapolated);
//! - else, where the errors of the last three calibrated resolutions still fall steadily
//!   (a log-log slope p > 0.25), the envelope C·R^−p of those three (C raised until it lies on
//!   or above each: raster errors oscillate about a fit; p at most the sampling's order 1.5,
//!   [`SAMPLING_ORDER`]) is extrapolated, but by one octave at most: the smallest R with
//!   C·R^−p ≤ E, if R is at most twice the largest calibrated one;
//! - otherwise (the errors stopped falling, or the target lies further out) the raster is
//!   calibrated at the next half-octave resolution, up to [`MOST_CALIBRATED`], and decided
//!   again. A power law is never extrapolated past the resolutions where the errors stopped
//!   falling.
//!
//! That prediction, at each calibrated R: the largest calibration error, and, where the run
//! has directions outside the calibration, two predictions of the largest of their errors at
//! 99 % ([`RUN_CONFIDENCE`](crate::study::run_error::RUN_CONFIDENCE)), whichever of the three
//! is largest (`run_error`): z·s, s the calibration errors' root mean square there and z
//! answering for s being an estimate from few directions ([`largest_of`]: 5.58 for 132
//! others over 12, where a known spread would give 3.96); and the pooled one, from every calibrated resolution's errors scaled as
//! R^−1.5, each direction weighted by how its elevation errs. With the kernels' samples off
//! the pixel centres the raster's errors are the sampling's, spread over the directions: the
//! largest of 144 lay 3.3 rms out on both real scans, the largest of 12 calibration
//! directions fell short of it by up to 2×, the 12 directions' rms fell short of the 144's by
//! up to 1.6×, and the rms of the grazing rows was up to 3.5× the run's (`docs/design.md`,
//! "The raster's error over a run").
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
use crate::study::run_error::{elevation_weights, largest_of, pooled, Calibrated, SAMPLING_ORDER};
use crate::surface::Surface;

/// The resolutions the model is first measured at (cheap next to the run it serves).
/// Half-octave steps, so that the largest error per resolution is fitted through five points.
pub const CALIBRATION_RESOLUTIONS: [u32; 5] = [256, 362, 512, 724, 1024];

/// The largest resolution calibrated at, when the errors at smaller ones do not decide.
pub const MOST_CALIBRATED: u32 = 4096;

/// The most calibration directions taken from a run.
pub const CALIBRATION_DIRECTIONS: usize = 12;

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
    /// rms by the factor [`largest_of`]`(predicted_directions, calibration.len())`, and from
    /// the pooled model ([`crate::study::run_error::pooled`]).
    #[serde(default)]
    pub predicted_directions: usize,
    /// Per calibration elevation (θ in degrees), its errors' mean square relative to the
    /// calibration's at each resolution, over every calibrated resolution (the pooled
    /// model's weights).
    #[serde(default)]
    pub elevation_weights: Vec<(f64, f64)>,
    /// Per calibrated resolution, the largest error over the run predicted there: the
    /// largest of the largest calibration error, z × rms, and the pooled model's.
    #[serde(default)]
    pub predicted: Vec<(u32, f64)>,
    /// The resolution chosen, and the largest error over the run that the model predicts
    /// there: at a calibrated resolution its value in `predicted`, else the envelope of the
    /// last three of those.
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
/// exact method counting as error 0, the raster at the target's resolution, as many counts a
/// direction as the run makes: two in a sweep, whose raster rows carry their a-posteriori
/// estimates).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MethodChoice {
    pub chosen: crate::method::Method,
    pub exact_seconds: f64,
    pub raster_seconds: f64,
}

impl MethodChoice {
    /// The faster method by the error model's calibration costs (exact on a tie), the raster
    /// counting each direction `counts` times.
    pub fn of(m: &ErrorModel, counts: u32) -> MethodChoice {
        let exact_seconds = m.exact_seconds;
        let raster_seconds = f64::from(counts) * m.raster_seconds_at(m.resolution);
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
    let others_deg: Vec<f64> = others.iter().map(|d| d[0]).collect();
    let z = largest_of(predicted_directions, calibration.len());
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
        let errors: Vec<Calibrated> = rows
            .iter()
            .map(|x| Calibrated {
                theta_deg: x.theta_deg,
                resolution: x.resolution,
                error: x.abs_error,
            })
            .collect();
        let elevation_weights = elevation_weights(&errors);
        let pooled = pooled(&errors, &elevation_weights, &others_deg);
        let predicted: Vec<(u32, f64)> = measured
            .iter()
            .zip(&rms)
            .map(|(&(r, worst), &(_, rms))| (r, worst.max(z * rms).max(pooled.at(r))))
            .collect();
        match decide(target, &predicted) {
            Decision::Chosen(resolution, predicted_error, fit) => {
                return Ok(ErrorModel {
                    target_error: target,
                    c: fit.map(|f| f.0),
                    p: fit.map(|f| f.1),
                    calibration,
                    measured,
                    rms,
                    predicted_directions,
                    elevation_weights,
                    predicted,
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
    // A fall faster than the sampling's order is noise between neighbouring resolutions.
    if let Some(p) = slope(tail)
        .filter(|&p| p > 0.25)
        .map(|p| p.min(SAMPLING_ORDER))
    {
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
            elevation_weights: vec![],
            predicted: vec![],
            resolution: 1024,
            predicted_error: 1e-3,
            exact_seconds,
            raster_seconds,
        };
        // Raster: 1 ms + 1 ms per 512²-pixel block, so 5 ms at 1024².
        let costs = vec![(256, 0.00125), (512, 0.002)];
        let c = MethodChoice::of(&model(0.004, costs.clone()), 1);
        assert_eq!(c.chosen, crate::method::Method::Exact);
        assert!((c.raster_seconds - 0.005).abs() < 1e-12, "{c:?}");
        let c = MethodChoice::of(&model(0.006, costs.clone()), 1);
        assert_eq!(c.chosen, crate::method::Method::Raster);
        // Counted twice (a sweep's estimates), the raster costs 10 ms.
        let c = MethodChoice::of(&model(0.006, costs.clone()), 2);
        assert_eq!(c.chosen, crate::method::Method::Exact);
        assert!((c.raster_seconds - 0.010).abs() < 1e-12, "{c:?}");
        let tie = MethodChoice::of(&model(0.005, vec![(512, 0.005), (1024, 0.005)]), 1);
        assert_eq!(tie.chosen, crate::method::Method::Exact);
        // Without raster costs the raster is never predicted faster.
        assert_eq!(
            MethodChoice::of(&model(10.0, vec![]), 1).chosen,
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
        // A fall as R^-2.27 between 512² and 1024² (noise, as on x3p-2.x3p) is extrapolated
        // as R^-1.5: the envelope through 512²'s 2.9e-4 meets 5e-5 at 1653², where R^-2.27
        // would have promised it at 1208².
        let steep = [(512, 2.9e-4), (724, 1.6e-4), (1024, 6e-5)];
        let Decision::Chosen(r, _, Some((_, p))) = decide(5e-5, &steep) else {
            panic!("{:?}", decide(5e-5, &steep));
        };
        assert_eq!((r, p), (1653, SAMPLING_ORDER));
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
