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
#[derive(Debug, Clone)]
pub struct MeshSlopes {
    /// (∂z/∂x, ∂z/∂y, weight) per up-facing counted facet, weights summing to 1.
    slopes: Vec<(f64, f64, f64)>,
    /// Slope covariance [σxx, σxy, σyy] of the same facets (`surface::stats`).
    pub covariance: [f64; 3],
}

impl MeshSlopes {
    /// The slopes of the up-facing facets that `counted` marks (the boundary's facets).
    pub fn new(s: &Surface, counted: &[bool]) -> MeshSlopes {
        // Sized once: grown by doubling, its last copy held 1.5× the slopes (24 bytes a
        // facet) at once, the sweep's peak.
        let mut v = Vec::with_capacity(counted.iter().filter(|&&c| c).count());
        let mut total = 0.0;
        for i in (0..s.facet_count()).filter(|&i| counted[i]) {
            if let Some(g) = crate::surface::stats::facet_slope(s.area_vector(i)) {
                total += g.2;
                v.push(g);
            }
        }
        for e in &mut v {
            e.2 /= total.max(f64::MIN_POSITIVE);
        }
        let st = crate::surface::stats::slope_stats_where(s, |i| counted[i]);
        MeshSlopes {
            slopes: v,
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
        let t = d.theta_deg.to_radians();
        if t.tan() <= 0.0 {
            return 0.0;
        }
        let mu = 1.0 / t.tan();
        let (s, c) = d.phi_deg.to_radians().sin_cos();
        let sum: f64 = self
            .slopes
            .iter()
            .map(|&(gx, gy, w)| w * (gx * c + gy * s - mu).max(0.0))
            .sum();
        sum / mu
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
        let alpha = m.alpha(d.phi_deg);
        SmithG1 {
            mesh: 1.0 / (1.0 + m.lambda(d)),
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
            let sl = MeshSlopes::new(&s, &vec![true; s.facet_count()]);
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
