//! One model fitted by Levenberg–Marquardt (the `levenberg-marquardt` crate) from several
//! starts, with its standard errors: the parametrisation, residuals, Jacobian and uncertainty
//! of the folder's header (`super`).

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use crate::direction::Direction;
use crate::study::model::{Distribution, Form, Roughness};

use super::config::Target;
use super::record::{FitRow, Misfit, ModelFit, NdfBin, Params, Start};

/// The fit's data: directions and G1, bins and shares, and the blocks' weights.
pub(super) struct Data<'a> {
    rows: &'a [FitRow],
    dirs: Vec<Direction>,
    ndf: &'a [NdfBin],
    w_g1: f64,
    w_ndf: f64,
    /// The raster's largest predicted error (0 for exact), in G1 units.
    predicted: f64,
}

impl<'a> Data<'a> {
    pub(super) fn new(rows: &'a [FitRow], ndf: &'a [NdfBin], target: Target) -> Data<'a> {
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
    pub(super) fn residuals(&self, d: Distribution, r: &Roughness) -> Vec<f64> {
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
    pub(super) fn misfit(&self, res: &[f64]) -> Misfit {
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

pub(super) fn fit_model(
    data: &Data,
    model: Distribution,
    form: Form,
    start: Roughness,
) -> ModelFit {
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
    use crate::study::normals::NormalBins;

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
