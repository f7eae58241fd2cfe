//! Smith masking predictions: analytic Beckmann and GGX with α from the mesh's realized slopes,
//! and the Smith prediction from the mesh's own slope distribution.

use serde::Serialize;

use crate::direction::Direction;
use crate::surface::Surface;

/// Beckmann Λ for a = 1/(α tan θ): (erf(a) − 1)/2 + exp(−a²)/(2a√π).
pub fn beckmann_lambda(alpha: f64, theta_deg: f64) -> f64 {
    let t = theta_deg.to_radians().tan();
    if t <= 0.0 {
        return 0.0;
    }
    let a = 1.0 / (alpha * t);
    (libm::erf(a) - 1.0) / 2.0 + (-a * a).exp() / (2.0 * a * std::f64::consts::PI.sqrt())
}

/// GGX Λ for a = 1/(α tan θ): (−1 + √(1 + 1/a²))/2.
pub fn ggx_lambda(alpha: f64, theta_deg: f64) -> f64 {
    let t = theta_deg.to_radians().tan();
    let x = alpha * t;
    (-1.0 + (1.0 + x * x).sqrt()) / 2.0
}

/// The mesh's own Smith Λ: (1/μ) Σᵢ wᵢ max(0, qᵢ − μ), μ = cot θ, qᵢ the facet's slope rising
/// toward the viewer's azimuth, wᵢ its share of horizontal area (up-facing counted facets).
///
/// The slopes are not stored (24 bytes a facet, a fifth of a sweep's peak at 2 M facets): they
/// are read from the facets' area vectors a, all of a sweep's directions in one pass
/// ([`MeshSlopes::lambdas`]), by `stats::facet_slope`'s definition (slopes −a_x/a_z, −a_y/a_z,
/// weight a_z, for a_z > 0), in which wᵢ max(0, qᵢ − μ) is
/// max(0, −(a_x cos φ + a_y sin φ) − μ a_z) / Σ a_z: no division per facet.
#[derive(Debug, Clone)]
pub struct MeshSlopes<'s> {
    surface: &'s Surface,
    /// The boundary's facets.
    counted: &'s [bool],
    /// Σ a_z over the up-facing counted facets: their horizontal area (`SlopeStats`').
    horizontal: f64,
    /// Slope covariance [σxx, σxy, σyy] of the same facets (`surface::stats`).
    pub covariance: [f64; 3],
}

/// Facets per parallel chunk of a sum over the facets; the chunks' sums are added in order,
/// so a sum is the same on any number of threads.
const CHUNK: usize = 1 << 14;

impl<'s> MeshSlopes<'s> {
    /// The slopes of the up-facing facets that `counted` marks (the boundary's facets).
    pub fn new(s: &'s Surface, counted: &'s [bool]) -> MeshSlopes<'s> {
        let st = crate::surface::stats::slope_stats_where(s, |i| counted[i]);
        MeshSlopes {
            surface: s,
            counted,
            horizontal: st.horizontal_area,
            covariance: st.covariance,
        }
    }

    /// The Beckmann α seen along azimuth φ, from the full slope covariance:
    /// α(φ)² = 2 (cos²φ σxx + 2 cos φ sin φ σxy + sin²φ σyy), twice the variance of the slope
    /// along φ (an isotropic Beckmann surface has per-axis slope variance α²/2).
    pub fn alpha(&self, phi_deg: f64) -> f64 {
        let (s, c) = phi_deg.to_radians().sin_cos();
        let [xx, xy, yy] = self.covariance;
        (2.0 * (c * c * xx + 2.0 * c * s * xy + s * s * yy))
            .max(0.0)
            .sqrt()
    }

    pub fn lambda(&self, d: Direction) -> f64 {
        self.lambdas(&[d])[0]
    }

    /// Λ of each direction, in one pass over the facets: a pass forms each facet's area vector
    /// again, which costs several directions' sums over stored slopes, so the directions share
    /// it (the slopes themselves are not stored: see [`MeshSlopes`]).
    pub fn lambdas(&self, dirs: &[Direction]) -> Vec<f64> {
        // (cos φ, sin φ, μ) per direction; none where θ = 0 (Λ = 0).
        let views: Vec<Option<[f64; 3]>> = dirs
            .iter()
            .map(|d| {
                let t = d.theta_deg.to_radians().tan();
                let (s, c) = d.phi_deg.to_radians().sin_cos();
                (t > 0.0).then(|| [c, s, 1.0 / t])
            })
            .collect();
        // Per chunk of facets, each direction's Σ over its up-facing counted facets.
        use rayon::prelude::*;
        let parts: Vec<Vec<f64>> = self
            .counted
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(k, counted)| {
                let mut out = vec![0.0; dirs.len()];
                for (i, _) in counted.iter().enumerate().filter(|(_, &c)| c) {
                    let a = self.surface.area_vector(k * CHUNK + i);
                    if a[2] <= 0.0 {
                        continue;
                    }
                    for (o, v) in out.iter_mut().zip(&views) {
                        if let Some([c, s, mu]) = *v {
                            *o += (-(a[0] * c + a[1] * s) - mu * a[2]).max(0.0);
                        }
                    }
                }
                out
            })
            .collect();
        let rising = parts
            .into_iter()
            .fold(vec![0.0; dirs.len()], |mut all, part| {
                all.iter_mut().zip(part).for_each(|(x, y)| *x += y);
                all
            });
        rising
            .into_iter()
            .zip(&views)
            .map(|(r, v)| match v {
                Some([_, _, mu]) if self.horizontal > 0.0 => r / self.horizontal / mu,
                _ => 0.0,
            })
            .collect()
    }
}

/// The three Smith predictions of G1 for one direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct SmithG1 {
    pub mesh: f64,
    pub beckmann: f64,
    pub ggx: f64,
    /// α used by the analytic models (along the view azimuth).
    pub alpha: f64,
}

impl SmithG1 {
    pub fn of(m: &MeshSlopes, d: Direction) -> SmithG1 {
        SmithG1::with_lambda(m, d, m.lambda(d))
    }

    /// The predictions of each direction, the mesh's Λ of all of them in one pass.
    pub fn all(m: &MeshSlopes, dirs: &[Direction]) -> Vec<SmithG1> {
        let lambdas = m.lambdas(dirs);
        dirs.iter()
            .zip(lambdas)
            .map(|(&d, l)| SmithG1::with_lambda(m, d, l))
            .collect()
    }

    fn with_lambda(m: &MeshSlopes, d: Direction, lambda: f64) -> SmithG1 {
        let alpha = m.alpha(d.phi_deg);
        SmithG1 {
            mesh: 1.0 / (1.0 + lambda),
            beckmann: 1.0 / (1.0 + beckmann_lambda(alpha, d.theta_deg)),
            ggx: 1.0 / (1.0 + ggx_lambda(alpha, d.theta_deg)),
            alpha,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::generate::VGroove;

    /// Smith's Λ from its definition, by quadrature and not by the closed forms under test:
    /// Λ(μ) = (1/μ) ∫_μ^∞ (q − μ) P(q) dq with P the 1-D marginal of the slope distribution
    /// along the azimuth, μ = cot θ. The substitution q = μ + tan u maps the tail onto
    /// [0, π/2); a midpoint rule of 400 000 points is exact to far below 1e-9 here.
    fn lambda_by_quadrature(p: impl Fn(f64) -> f64, theta_deg: f64) -> f64 {
        let mu = 1.0 / theta_deg.to_radians().tan();
        let n = 400_000;
        let h = std::f64::consts::FRAC_PI_2 / n as f64;
        let sum: f64 = (0..n)
            .map(|k| {
                let u = (k as f64 + 0.5) * h;
                let (t, c) = (u.tan(), u.cos());
                t * p(mu + t) / (c * c)
            })
            .sum();
        sum * h / mu
    }

    #[test]
    fn analytic_lambdas_match_the_smith_integral_by_quadrature() {
        let pi = std::f64::consts::PI;
        for alpha in [0.2, 0.5, 1.0] {
            // Beckmann: P(q) = exp(−q²/α²)/(α√π); GGX: P(q) = α²/(2(α² + q²)^{3/2}).
            let beck = |q: f64| (-(q * q) / (alpha * alpha)).exp() / (alpha * pi.sqrt());
            let ggx = |q: f64| alpha * alpha / (2.0 * (alpha * alpha + q * q).powf(1.5));
            for theta in [20.0, 45.0, 70.0, 85.0, 89.0] {
                let (b, g) = (beckmann_lambda(alpha, theta), ggx_lambda(alpha, theta));
                let (bq, gq) = (
                    lambda_by_quadrature(beck, theta),
                    lambda_by_quadrature(ggx, theta),
                );
                assert!(
                    (b - bq).abs() <= 1e-9 * (1.0 + bq),
                    "Beckmann α={alpha} θ={theta}: {b} vs {bq}"
                );
                assert!(
                    (g - gq).abs() <= 1e-9 * (1.0 + gq),
                    "GGX α={alpha} θ={theta}: {g} vs {gq}"
                );
            }
        }
        assert_eq!(ggx_lambda(0.5, 0.0), 0.0);
        assert!(beckmann_lambda(0.5, 0.0).abs() < 1e-12);
    }

    #[test]
    fn rotated_vgrooves_have_the_closed_form_alpha_and_smith() {
        // Grooves of slope m whose slope direction is the x axis rotated by `angle`: the slope
        // along azimuth φ is ±m·cos(φ − angle), so α(φ) = √2·m·|cos(φ − angle)|, 0 along the
        // grooves, and the mesh's own Smith is the V-cavity closed form at φ − angle.
        let m = 30f64.to_radians().tan();
        for angle in [0.0, 30.0, 45.0, 60.0, 90.0, 135.0] {
            let s = VGroove {
                slope_deg: 30.0,
                periods: 8,
                angle_deg: angle,
            }
            .build("v")
            .unwrap();
            let all = vec![true; s.facet_count()];
            let sl = MeshSlopes::new(&s, &all);
            for phi in [0.0, 45.0, 90.0, 135.0, 200.0, angle + 90.0] {
                let want = 2f64.sqrt() * m * (phi - angle).to_radians().cos().abs();
                let got = sl.alpha(phi);
                assert!(
                    (got - want).abs() < 1e-9,
                    "angle {angle} φ={phi}: α {got} vs {want}"
                );
                for theta in [40.0, 75.0] {
                    let d = Direction::new(theta, phi).unwrap();
                    let g = SmithG1::of(&sl, d);
                    let cf = VGroove::closed_form_g1(30.0, theta, phi - angle);
                    assert!(
                        (g.mesh - cf).abs() < 1e-9,
                        "angle {angle} φ={phi} θ={theta}: {} vs {cf}",
                        g.mesh
                    );
                }
            }
            // Looking along the grooves nothing is masked, and the analytic models agree.
            let along = SmithG1::of(&sl, Direction::new(75.0, angle + 90.0).unwrap());
            assert!((along.beckmann - 1.0).abs() < 1e-9 && (along.ggx - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn mesh_lambdas_are_smith_s_sum_over_the_facets_slopes() {
        // Smith's Λ as defined, from each facet's slopes and weight (`facet_slope`), against
        // the division-free sum over area vectors, all directions in one pass; with some
        // facets left out, and facets facing down (a fold) among them.
        let mut s = crate::surface::generate::Gaussian {
            n: 48,
            alpha: 0.6,
            corr: 0.1,
            seed: 7,
            corr_v: None,
            angle_deg: 0.0,
        }
        .build("g")
        .unwrap();
        s.triangles[5].swap(1, 2);
        let counted: Vec<bool> = (0..s.facet_count()).map(|f| f % 7 != 3).collect();
        let dirs: Vec<Direction> = [(0.0, 0.0), (30.0, 10.0), (60.0, 135.0), (85.0, 290.0)]
            .iter()
            .map(|&(t, p)| Direction::new(t, p).unwrap())
            .collect();
        let got = MeshSlopes::new(&s, &counted).lambdas(&dirs);
        let slopes: Vec<(f64, f64, f64)> = (0..s.facet_count())
            .filter(|&f| counted[f])
            .filter_map(|f| crate::surface::stats::facet_slope(s.area_vector(f)))
            .collect();
        let total: f64 = slopes.iter().map(|g| g.2).sum();
        for (d, got) in dirs.iter().zip(got) {
            let want = if d.theta_deg == 0.0 {
                0.0
            } else {
                let mu = 1.0 / d.theta_deg.to_radians().tan();
                let (sn, c) = d.phi_deg.to_radians().sin_cos();
                slopes
                    .iter()
                    .map(|&(gx, gy, w)| w / total * (gx * c + gy * sn - mu).max(0.0))
                    .sum::<f64>()
                    / mu
            };
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1e-3),
                "θ={} φ={}: {got} vs {want}",
                d.theta_deg,
                d.phi_deg
            );
            if d.theta_deg >= 60.0 {
                assert!(want > 1e-3, "a direction that masks: {want}");
            }
        }
    }

    #[test]
    fn mesh_slopes_count_only_the_boundary_facets() {
        let s = VGroove {
            slope_deg: 30.0,
            periods: 4,
            angle_deg: 0.0,
        }
        .build("v")
        .unwrap();
        // Keep only the facets rising toward +x: Λ toward −x vanishes, α keeps its value.
        let rising: Vec<bool> = (0..s.facet_count())
            .map(|f| s.area_vector(f)[0] < 0.0)
            .collect();
        let sl = MeshSlopes::new(&s, &rising);
        assert_eq!(sl.lambda(Direction::new(70.0, 180.0).unwrap()), 0.0);
        assert!(sl.lambda(Direction::new(70.0, 0.0).unwrap()) > 0.0);
        // One slope only: zero variance about its mean.
        assert!(sl.alpha(0.0) < 1e-9, "{}", sl.alpha(0.0));
    }
}
