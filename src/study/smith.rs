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
    (erf(a) - 1.0) / 2.0 + (-a * a).exp() / (2.0 * a * std::f64::consts::PI.sqrt())
}

/// GGX Λ for a = 1/(α tan θ): (−1 + √(1 + 1/a²))/2.
pub fn ggx_lambda(alpha: f64, theta_deg: f64) -> f64 {
    let t = theta_deg.to_radians().tan();
    let x = alpha * t;
    (-1.0 + (1.0 + x * x).sqrt()) / 2.0
}

/// The mesh's own Smith Λ: (1/μ) Σᵢ wᵢ max(0, qᵢ − μ), μ = cot θ, qᵢ the facet's slope rising
/// toward the viewer's azimuth, wᵢ its share of horizontal area (up-facing facets).
#[derive(Debug, Clone)]
pub struct MeshSlopes {
    /// (∂z/∂x, ∂z/∂y, weight) per up-facing facet, weights summing to 1.
    slopes: Vec<(f64, f64, f64)>,
    /// Per-axis α = √2 · RMS slope (the Beckmann convention).
    pub alpha_x: f64,
    pub alpha_y: f64,
}

impl MeshSlopes {
    pub fn new(s: &Surface) -> MeshSlopes {
        let mut v = Vec::new();
        let mut total = 0.0;
        for i in 0..s.facet_count() {
            let a = s.area_vector(i);
            if a[2] > 0.0 {
                v.push((-a[0] / a[2], -a[1] / a[2], a[2]));
                total += a[2];
            }
        }
        let (mut sx, mut sy) = (0.0, 0.0);
        for e in &mut v {
            e.2 /= total.max(f64::MIN_POSITIVE);
            sx += e.2 * e.0 * e.0;
            sy += e.2 * e.1 * e.1;
        }
        MeshSlopes {
            slopes: v,
            alpha_x: (2.0 * sx).sqrt(),
            alpha_y: (2.0 * sy).sqrt(),
        }
    }

    /// α seen along azimuth φ: √(cos²φ αx² + sin²φ αy²).
    pub fn alpha(&self, phi_deg: f64) -> f64 {
        let (s, c) = phi_deg.to_radians().sin_cos();
        (c * c * self.alpha_x * self.alpha_x + s * s * self.alpha_y * self.alpha_y).sqrt()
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

/// erf by Abramowitz–Stegun 7.1.26 refined with one Newton-free series switch: |error| < 1.2e-7.
fn erf(x: f64) -> f64 {
    // W. J. Cody's rational approximations would be tighter; 1e-7 is far below what G1 needs.
    let t = 1.0 / (1.0 + 0.5 * x.abs());
    let y = 1.0
        - t * (-x * x - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807
                                + t * (-1.13520398
                                    + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    if x >= 0.0 {
        y
    } else {
        -y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::generate::VGroove;

    #[test]
    fn analytic_models_behave() {
        assert_eq!(ggx_lambda(0.5, 0.0), 0.0);
        assert!(beckmann_lambda(0.5, 0.0).abs() < 1e-12);
        // Known value: Beckmann α = 1, θ = 45° (a = 1): Λ = (erf 1 − 1)/2 + e⁻¹/(2√π).
        let want =
            (0.8427007929497149 - 1.0) / 2.0 + (-1f64).exp() / (2.0 * std::f64::consts::PI.sqrt());
        assert!((beckmann_lambda(1.0, 45.0) - want).abs() < 1e-6);
        // GGX α = 1, θ = 45°: (−1 + √2)/2.
        assert!((ggx_lambda(1.0, 45.0) - (2f64.sqrt() - 1.0) / 2.0).abs() < 1e-12);
        assert!((erf(0.5) - 0.5204998778130465).abs() < 2e-7);
    }

    #[test]
    fn mesh_smith_equals_the_vgroove_closed_form() {
        // For a symmetric V-groove, the mesh's own Smith G1 is the V-cavity closed form.
        let s = VGroove {
            slope_deg: 30.0,
            periods: 4,
            angle_deg: 0.0,
        }
        .build("v")
        .unwrap();
        let m = MeshSlopes::new(&s);
        for t in [10.0, 40.0, 70.0, 85.0] {
            let d = Direction::new(t, 0.0).unwrap();
            let g = SmithG1::of(&m, d).mesh;
            let want = VGroove::closed_form_g1(30.0, t, 0.0);
            assert!((g - want).abs() < 1e-12, "θ={t}: {g} vs {want}");
        }
        assert!((m.alpha(0.0) - 2f64.sqrt() * 30f64.to_radians().tan()).abs() < 1e-12);
    }
}
