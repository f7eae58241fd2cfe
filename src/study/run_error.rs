//! The largest raster error over a run's directions, predicted from the errors measured on its
//! calibration directions: what `--target-error` decides by (`error_model`).
//!
//! Each direction's error |ΔG1| is taken as normal with mean 0 and a spread σ that depends on
//! the resolution and on the direction's elevation. At one resolution the prediction is the E
//! that the largest of the run's other m directions stays below with probability
//! [`RUN_CONFIDENCE`], the spread being estimated from the calibration rows (so E answers for
//! that estimate's own uncertainty too):
//!
//! - **at each resolution alone** ([`largest_of`]): one σ for every direction, estimated by
//!   the rms s of the n calibration errors there (n·s²/σ² is χ² with n degrees of freedom);
//! - **pooled** ([`pooled`]): σ_d² = σ²·w(θ_d)·R^−2q, q = [`SAMPLING_ORDER`]. The elevation
//!   weights w come from all calibrated resolutions ([`elevation_weights`]), σ from all
//!   calibration rows (n·K degrees of freedom for K resolutions).
//!
//! The model takes the larger: the pooled one sees a resolution whose 12 errors fell low by
//! chance, and grazing rows that err more than the rest; the one at each resolution sees a
//! resolution that errs more on every direction. On both real scans, on two direction grids,
//! at each calibrated R from 512², each alone under-predicted the largest error over the run
//! once in 26 cases, the larger never (`docs/design.md`, "The raster's error over a run").

/// The probability with which the largest error over a run's directions outside the
/// calibration is predicted to lie below the prediction.
pub const RUN_CONFIDENCE: f64 = 0.99;

/// The order q of the raster's error in R where each pixel a boundary crosses errs
/// independently: the error's variance is that of a sum over the boundary's pixels (∝ R) of
/// pixel areas (∝ R⁻²) each, over the projected area, so σ ∝ R^−1.5. The run's rms fell so on
/// both real scans from 256² to 2896² (1.49–1.58, `docs/design.md`, "The raster's error over a
/// run"); a faster fall between calibrated resolutions is noise, and is not extrapolated.
pub const SAMPLING_ORDER: f64 = 1.5;

/// One calibration error: the direction's θ in degrees, the resolution and |ΔG1|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibrated {
    pub theta_deg: f64,
    pub resolution: u32,
    pub error: f64,
}

/// z such that the largest of `m` new errors stays at most z·s with probability
/// [`RUN_CONFIDENCE`], s the root mean square of `n` errors of the same normal spread: for
/// m = 1 Student's t with n degrees of freedom; as n → ∞ the half-normal quantile
/// 2Φ(z) − 1 = RUN_CONFIDENCE^(1/m). 0 for m = 0; 5.58 for 132 over 12, where a known spread
/// would give 3.96.
pub fn largest_of(m: usize, n: usize) -> f64 {
    largest_within(&[(1.0, m)], n)
}

/// The E with P(every one of the errors ≤ E) = [`RUN_CONFIDENCE`], for `groups` of (spread
/// σ_g as estimated, count), every spread estimated through one common scale of `dof`
/// degrees of freedom: with v = √dof·(estimate/truth), chi-distributed,
///
///   P(E) = ∫ Π_g (2Φ(E·v/(σ_g·√dof)) − 1)^count_g · χ_dof(v) dv.
///
/// 0 where there is no error to answer for; infinite without degrees of freedom.
pub fn largest_within(groups: &[(f64, usize)], dof: usize) -> f64 {
    let groups: Vec<(f64, i32)> = groups
        .iter()
        .filter(|g| g.1 > 0)
        .map(|&(s, k)| (s, k as i32))
        .collect();
    if groups.is_empty() {
        return 0.0;
    }
    let widest = groups.iter().map(|g| g.0).fold(0.0, f64::max);
    if widest <= 0.0 {
        return 0.0;
    }
    if dof == 0 {
        return f64::INFINITY;
    }
    let n = dof as f64;
    // The chi density on √n ± 12 (its sd is under 1), by 2000 midpoints.
    let log_norm = (1.0 - n / 2.0) * std::f64::consts::LN_2 - libm::lgamma(n / 2.0);
    let (bottom, top) = ((n.sqrt() - 12.0).max(0.0), n.sqrt() + 12.0);
    let steps = 2000;
    let dv = (top - bottom) / steps as f64;
    let nodes: Vec<(f64, f64)> = (0..steps)
        .map(|k| {
            let v = bottom + (k as f64 + 0.5) * dv;
            (v, (log_norm + (n - 1.0) * v.ln() - 0.5 * v * v).exp() * dv)
        })
        .collect();
    let p = |e: f64| -> f64 {
        nodes
            .iter()
            .map(|&(v, w)| {
                let within: f64 = groups
                    .iter()
                    .map(|&(s, k)| {
                        if s <= 0.0 {
                            return 1.0;
                        }
                        (1.0 - libm::erfc(e * v / (s * (2.0 * n).sqrt()))).powi(k)
                    })
                    .product();
                within * w
            })
            .sum()
    };
    // P rises with E: bisection, on a scale of the widest spread.
    let (mut lo, mut hi) = (0.0f64, 1e3 * widest);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if p(mid) < RUN_CONFIDENCE {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// Per calibration elevation (ascending θ), the mean of e²/ms_R over its errors, ms_R the
/// mean square of all calibration errors at the same resolution (resolutions with no error
/// left out): how much more (> 1) or less its directions err than the calibration's mean.
pub fn elevation_weights(errors: &[Calibrated]) -> Vec<(f64, f64)> {
    let mut thetas: Vec<f64> = errors.iter().map(|e| e.theta_deg).collect();
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    let mut sums = vec![(0.0f64, 0usize); thetas.len()];
    let mut resolutions: Vec<u32> = errors.iter().map(|e| e.resolution).collect();
    resolutions.sort_unstable();
    resolutions.dedup();
    for r in resolutions {
        let at: Vec<&Calibrated> = errors.iter().filter(|e| e.resolution == r).collect();
        let ms = at.iter().map(|e| e.error * e.error).sum::<f64>() / at.len() as f64;
        if ms <= 0.0 {
            continue;
        }
        for e in at {
            let k = thetas
                .iter()
                .position(|&t| t == e.theta_deg)
                .expect("listed");
            sums[k].0 += e.error * e.error / ms;
            sums[k].1 += 1;
        }
    }
    thetas
        .into_iter()
        .zip(sums)
        .map(|(t, (s, k))| (t, if k > 0 { s / k as f64 } else { 1.0 }))
        .collect()
}

/// The weight of a direction at `theta_deg`: the larger of the calibration elevations' on
/// either side of it (its own where it is one; beyond the calibrated ones, the nearest's).
/// 1 without weights. Not the nearest's alone: a grid seen from θ = 0 errs by nothing but its
/// outline (weight 10⁻¹⁷ on `gaussian:n=N`), and lent its weight to θ = 5°–20°, the
/// prediction missed rows there by up to 1.44× (`docs/design.md`, "Coarse cells: the counts
/// that wrapped").
pub fn weight_at(theta_deg: f64, weights: &[(f64, f64)]) -> f64 {
    if weights.is_empty() {
        return 1.0;
    }
    let below = weights
        .iter()
        .filter(|w| w.0 <= theta_deg)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let above = weights
        .iter()
        .filter(|w| w.0 >= theta_deg)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match (below, above) {
        (Some(a), Some(b)) => a.1.max(b.1),
        (Some(w), None) | (None, Some(w)) => w.1,
        (None, None) => 1.0,
    }
}

/// The pooled prediction of the largest error over the run's other directions: C·R^−q at
/// resolution R. Every spread scales as R^−q, and the largest error with them, so the chi
/// integral is solved once, not once a resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pooled {
    c: f64,
}

impl Pooled {
    /// The prediction at resolution `r`.
    pub fn at(&self, r: u32) -> f64 {
        self.c * f64::from(r).powf(-SAMPLING_ORDER)
    }
}

/// The pooled prediction for the run's other directions (their elevations `others_deg`):
/// σ² R^−2q with σ² the mean over every calibration error of e²·R_e^(2q)/w(θ_e), each other
/// direction of spread σ·√w(θ_d)·R^−q, through [`largest_within`] with one degree of freedom a
/// calibration error.
pub fn pooled(errors: &[Calibrated], weights: &[(f64, f64)], others_deg: &[f64]) -> Pooled {
    if errors.is_empty() || others_deg.is_empty() {
        return Pooled { c: 0.0 };
    }
    let ms = errors
        .iter()
        .map(|e| {
            let scale = f64::from(e.resolution).powf(2.0 * SAMPLING_ORDER);
            e.error * e.error * scale / weight_at(e.theta_deg, weights).max(f64::MIN_POSITIVE)
        })
        .sum::<f64>()
        / errors.len() as f64;
    // Directions of equal weight answer together.
    let mut groups: Vec<(f64, usize)> = Vec::new();
    for &t in others_deg {
        let s = (ms * weight_at(t, weights)).sqrt();
        match groups.iter_mut().find(|g| g.0 == s) {
            Some(g) => g.1 += 1,
            None => groups.push((s, 1)),
        }
    }
    Pooled {
        c: largest_within(&groups, errors.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest of m errors over the rms of n: for one error Student's t with n degrees of
    /// freedom (t₀.₉₉₅,₁₂ = 3.0545, from the tables); for a known σ (n → ∞) the half-normal
    /// quantile (0.99^(1/132) = 0.99992386, Φ⁻¹(0.99996193) = 3.956248, from Python's
    /// `statistics.NormalDist`); 5.582 for 132 over 12 by Python's midpoint sum over
    /// u = n·s²/σ² with the χ² density, not the chi density used here.
    #[test]
    fn the_largest_of_m_errors_answers_for_the_rms_estimate() {
        assert_eq!(RUN_CONFIDENCE, 0.99);
        assert_eq!(largest_of(0, 12), 0.0);
        assert_eq!(largest_of(5, 0), f64::INFINITY);
        let near = |m, n, want: f64, tol: f64| {
            let z = largest_of(m, n);
            assert!(
                (z - want).abs() < tol,
                "largest_of({m}, {n}) = {z}, want {want}"
            );
        };
        near(1, 12, 3.0545, 5e-4);
        near(132, 1_000_000, 3.956248, 5e-3);
        near(132, 12, 5.582, 2e-3);
        // Fewer calibration errors, or more directions to answer for: a larger factor.
        assert!(largest_of(132, 6) > largest_of(132, 12));
        assert!(largest_of(1000, 12) > largest_of(132, 12));
    }

    /// Groups of spreads: one group is the homogeneous factor times its spread; a second,
    /// wider group raises E, and for a nearly known scale E tends to the product of the
    /// groups' own half-normal probabilities: two groups of one error of spreads 1 and 2 meet
    /// P(|X| ≤ E)·P(|2X| ≤ E) = 0.99 at E = 5.1517 (bisection on `statistics.NormalDist`).
    #[test]
    fn groups_of_different_spreads_answer_together() {
        let one = largest_within(&[(2.0, 132)], 12);
        assert!((one - 2.0 * largest_of(132, 12)).abs() < 1e-9 * one);
        assert!(largest_within(&[(2.0, 132), (4.0, 10)], 12) > one);
        let e = largest_within(&[(1.0, 1), (2.0, 1)], 1_000_000);
        assert!((e - 5.1517).abs() < 5e-3, "{e}");
        assert_eq!(largest_within(&[(0.0, 10)], 12), 0.0);
        assert_eq!(largest_within(&[], 12), 0.0);
    }

    fn at(theta_deg: f64, resolution: u32, error: f64) -> Calibrated {
        Calibrated {
            theta_deg,
            resolution,
            error,
        }
    }

    /// Weights: grazing errors twice the others' at both resolutions, whatever the
    /// resolution's own scale, give the grazing elevation 1.6 and the other 0.4 (the mean
    /// square is (4 + 1)/2 = 2.5 in units of the small error²); a direction between two
    /// elevations takes the larger.
    #[test]
    fn elevation_weights_compare_errors_at_one_resolution() {
        let errors = [
            at(0.0, 256, 1e-3),
            at(80.0, 256, 2e-3),
            at(0.0, 512, 1e-5),
            at(80.0, 512, 2e-5),
            at(40.0, 1024, 0.0),
            at(0.0, 1024, 0.0),
        ];
        let w = elevation_weights(&errors);
        assert_eq!(w.len(), 3);
        assert_eq!(w[0].0, 0.0);
        assert!(
            (w[0].1 - 0.4).abs() < 1e-12 && (w[2].1 - 1.6).abs() < 1e-12,
            "{w:?}"
        );
        // 40° was measured only where nothing erred: no evidence, weight 1.
        assert_eq!(w[1], (40.0, 1.0));
        // Its own at a calibration elevation; between two, the larger; beyond, the nearest's.
        assert_eq!(weight_at(0.0, &w), 0.4);
        assert_eq!(weight_at(10.0, &w), 1.0);
        assert_eq!(weight_at(40.0, &w), 1.0);
        assert_eq!(weight_at(60.0, &w), 1.6);
        assert_eq!(weight_at(85.0, &w), 1.6);
        assert_eq!(weight_at(30.0, &[]), 1.0);
    }

    /// Pooled: errors that fall as R^−1.5 exactly give one scale at every resolution, so the
    /// prediction at R is the homogeneous factor over all rows times the spread at R.
    #[test]
    fn pooled_scales_every_resolution_to_the_one_asked() {
        let mut errors = vec![];
        for r in [256u32, 512, 1024] {
            for t in [0.0, 30.0, 60.0] {
                errors.push(at(t, r, 1e-3 * (256.0 / r as f64).powf(SAMPLING_ORDER)));
            }
        }
        let w = elevation_weights(&errors);
        assert!(w.iter().all(|x| (x.1 - 1.0).abs() < 1e-12), "{w:?}");
        let others = [10.0; 20];
        let e = pooled(&errors, &w, &others).at(2048);
        let sigma = 1e-3 * (256.0f64 / 2048.0).powf(SAMPLING_ORDER);
        assert!((e - sigma * largest_of(20, 9)).abs() < 1e-9 * e, "{e}");
        assert_eq!(pooled(&errors, &w, &[]).at(2048), 0.0);
    }
}
