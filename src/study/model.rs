//! The analytic microfacet models renderers use, Beckmann and GGX, isotropic or anisotropic:
//! their normal distribution D(ωm) and Smith's G1(ω) = 1/(1 + Λ(α(φ), θ)).
//!
//! Roughness follows the renderers: `alpha_u` and `alpha_v` are Mitsuba 3's names (pbrt-v4's
//! alpha_x and alpha_y), the roughness along the tangent frame's u and v axes. Here u lies at
//! `angle_deg` = ψ from +x toward +y in the surface plane, so a renderer whose tangent is +x
//! takes the surface rotated by ψ, or its tangent rotated by ψ about the normal. Seen along
//! azimuth φ, the anisotropic models mask as the isotropic one of the projected roughness
//! α(φ) = √(α_u² cos²(φ − ψ) + α_v² sin²(φ − ψ)) (Heitz 2014, "Understanding the
//! masking-shadowing function", §5.3). Λ comes from [`crate::study::smith`]'s closed forms,
//! which its tests check against quadrature of Smith's integral.

use serde::{Deserialize, Serialize};

use crate::direction::Direction;
use crate::study::smith::{beckmann_lambda, ggx_lambda};

/// A microfacet normal distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    Beckmann,
    Ggx,
}

impl Distribution {
    pub const ALL: [Distribution; 2] = [Distribution::Beckmann, Distribution::Ggx];

    pub fn name(self) -> &'static str {
        match self {
            Distribution::Beckmann => "beckmann",
            Distribution::Ggx => "ggx",
        }
    }

    /// By its name, as `name` gives it (any case).
    pub fn from_name(s: &str) -> Option<Distribution> {
        Distribution::ALL
            .into_iter()
            .find(|d| d.name().eq_ignore_ascii_case(s.trim()))
    }

    /// Display name: "Beckmann", "GGX".
    pub fn label(self) -> &'static str {
        match self {
            Distribution::Beckmann => "Beckmann",
            Distribution::Ggx => "GGX",
        }
    }

    /// Smith's Λ of the isotropic model of roughness `alpha` at θ.
    pub fn lambda(self, alpha: f64, theta_deg: f64) -> f64 {
        match self {
            Distribution::Beckmann => beckmann_lambda(alpha, theta_deg),
            Distribution::Ggx => ggx_lambda(alpha, theta_deg),
        }
    }

    /// Smith's G1 seen from `d`.
    pub fn g1(self, r: &Roughness, d: Direction) -> f64 {
        1.0 / (1.0 + self.lambda(r.alpha(d.phi_deg), d.theta_deg))
    }

    /// The share of the horizontal area whose normals lie in θm ∈ [θ0, θ1], φm ∈ [φ0, φ1]
    /// (degrees): ∫ D(ωm) cos θm dωm over the bin, which is 1 over the hemisphere.
    ///
    /// With t = tan θm and A(φ) = cos²(φ − ψ)/α_u² + sin²(φ − ψ)/α_v², D cos θm dωm is
    /// t·dt·dφ/(π α_u α_v) times exp(−A t²) (Beckmann) or 1/(1 + A t²)² (GGX), so the θ
    /// integral is closed: (F(t0) − F(t1)) / (2π α_u α_v A), with F = exp(−A t²) or
    /// 1/(1 + A t²). The φ integral is smooth, taken by a 64-point midpoint rule.
    pub fn bin_share(self, r: &Roughness, theta: [f64; 2], phi: [f64; 2]) -> f64 {
        let t = theta.map(|x| {
            if x >= 90.0 {
                f64::INFINITY
            } else {
                x.to_radians().tan()
            }
        });
        let f = |a: f64, t: f64| -> f64 {
            if t.is_infinite() {
                return 0.0;
            }
            match self {
                Distribution::Beckmann => (-a * t * t).exp(),
                Distribution::Ggx => 1.0 / (1.0 + a * t * t),
            }
        };
        let n = 64;
        let h = (phi[1] - phi[0]) / n as f64;
        let (au, av) = (r.alpha_u, r.alpha_v);
        let sum: f64 = (0..n)
            .map(|k| {
                let p = (phi[0] + (k as f64 + 0.5) * h - r.angle_deg).to_radians();
                let (s, c) = p.sin_cos();
                let a = c * c / (au * au) + s * s / (av * av);
                (f(a, t[0]) - f(a, t[1])) / a
            })
            .sum();
        sum * h.to_radians() / (std::f64::consts::TAU * au * av)
    }

    /// D(ωm) at normal polar angle θm and azimuth φm (degrees); ∫ D cos θm dωm = 1.
    pub fn ndf(self, r: &Roughness, theta_m: f64, phi_m: f64) -> f64 {
        if theta_m >= 90.0 {
            return 0.0;
        }
        let (t, (s, c)) = (
            theta_m.to_radians(),
            (phi_m - r.angle_deg).to_radians().sin_cos(),
        );
        let a = c * c / (r.alpha_u * r.alpha_u) + s * s / (r.alpha_v * r.alpha_v);
        let tan2 = t.tan().powi(2);
        let norm = std::f64::consts::PI * r.alpha_u * r.alpha_v * t.cos().powi(4);
        match self {
            Distribution::Beckmann => (-tan2 * a).exp() / norm,
            Distribution::Ggx => 1.0 / (norm * (1.0 + tan2 * a).powi(2)),
        }
    }

    /// The mean of D over a bin (what `normals` reports as a bin's D): ∫_bin D dω / Ω, by a
    /// 32 × 32 midpoint rule in (θm, φm).
    pub fn bin_mean(self, r: &Roughness, theta: [f64; 2], phi: [f64; 2]) -> f64 {
        let n = 32;
        let (ht, hp) = (
            (theta[1] - theta[0]) / n as f64,
            (phi[1] - phi[0]) / n as f64,
        );
        let (mut sum, mut omega) = (0.0, 0.0);
        for i in 0..n {
            let t = theta[0] + (i as f64 + 0.5) * ht;
            let w = t.to_radians().sin();
            for j in 0..n {
                let p = phi[0] + (j as f64 + 0.5) * hp;
                sum += self.ndf(r, t, p) * w;
                omega += w;
            }
        }
        if omega > 0.0 {
            sum / omega
        } else {
            0.0
        }
    }
}

/// Whether a model's roughness has one parameter or three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Form {
    Isotropic,
    Anisotropic,
}

impl Form {
    /// "iso" or "aniso": how labels, columns and tables name the form.
    pub fn word(self) -> &'static str {
        match self {
            Form::Isotropic => "iso",
            Form::Anisotropic => "aniso",
        }
    }
}

/// Roughness α_u along the u axis at ψ = `angle_deg` from +x, α_v across it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Roughness {
    pub alpha_u: f64,
    pub alpha_v: f64,
    pub angle_deg: f64,
}

impl Roughness {
    pub fn isotropic(alpha: f64) -> Roughness {
        Roughness {
            alpha_u: alpha,
            alpha_v: alpha,
            angle_deg: 0.0,
        }
    }

    /// The projected roughness along azimuth φ: √(α_u² cos²(φ − ψ) + α_v² sin²(φ − ψ)).
    pub fn alpha(&self, phi_deg: f64) -> f64 {
        let (s, c) = (phi_deg - self.angle_deg).to_radians().sin_cos();
        (self.alpha_u * self.alpha_u * c * c + self.alpha_v * self.alpha_v * s * s).sqrt()
    }

    /// The same roughness with u the rougher axis (α_u ≥ α_v) and ψ in [0°, 180°): the model
    /// does not change when u and v swap with ψ turned by 90°, or when ψ turns by 180°.
    pub fn canonical(self) -> Roughness {
        let (mut au, mut av, mut psi) = (self.alpha_u.abs(), self.alpha_v.abs(), self.angle_deg);
        if av > au {
            std::mem::swap(&mut au, &mut av);
            psi += 90.0;
        }
        psi = psi.rem_euclid(180.0);
        if psi >= 180.0 {
            psi = 0.0;
        }
        Roughness {
            alpha_u: au,
            alpha_v: av,
            angle_deg: psi,
        }
    }

    /// Beckmann's moment match of a slope covariance [σxx, σxy, σyy]: the covariance's
    /// principal axes, α² = 2 × the slope variance along each (an isotropic Beckmann surface
    /// has per-axis slope variance α²/2), the rougher axis as u. The isotropic match is the
    /// mean, α² = σxx + σyy.
    pub fn from_covariance(cov: [f64; 3], form: Form) -> Roughness {
        let [xx, xy, yy] = cov;
        if form == Form::Isotropic {
            return Roughness::isotropic((xx + yy).max(0.0).sqrt());
        }
        let mean = 0.5 * (xx + yy);
        let half = (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt();
        let (l1, l2) = (mean + half, (mean - half).max(0.0));
        let psi = 0.5 * (2.0 * xy).atan2(xx - yy);
        Roughness {
            alpha_u: (2.0 * l1).sqrt(),
            alpha_v: (2.0 * l2).sqrt(),
            angle_deg: psi.to_degrees(),
        }
        .canonical()
    }
}

/// Fitted models that other commands draw instead of the moment-matched ones
/// (`--models FIT.json`): per distribution, the roughness of its best fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSet {
    /// Where the models come from (the fit record's path).
    pub source: String,
    pub beckmann: Option<Roughness>,
    pub ggx: Option<Roughness>,
}

impl ModelSet {
    pub fn get(&self, d: Distribution) -> Option<&Roughness> {
        match d {
            Distribution::Beckmann => self.beckmann.as_ref(),
            Distribution::Ggx => self.ggx.as_ref(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bin_shares_cover_the_hemisphere_and_match_the_distribution() {
        let r = Roughness {
            alpha_u: 0.4,
            alpha_v: 0.15,
            angle_deg: 30.0,
        };
        for d in Distribution::ALL {
            // The whole hemisphere, in bins: 1.
            let mut total = 0.0;
            for i in 0..9 {
                for j in 0..12 {
                    let th = [10.0 * i as f64, 10.0 * (i + 1) as f64];
                    let ph = [-180.0 + 30.0 * j as f64, -150.0 + 30.0 * j as f64];
                    total += d.bin_share(&r, th, ph);
                }
            }
            assert!((total - 1.0).abs() < 1e-9, "{d:?}: {total}");
            // A small bin: D cos θ times its solid angle, D by its textbook formula.
            let (t, p) = (25f64.to_radians(), 70f64.to_radians());
            let (s, c) = (p - r.angle_deg.to_radians()).sin_cos();
            let a = c * c / (r.alpha_u * r.alpha_u) + s * s / (r.alpha_v * r.alpha_v);
            let tan2 = t.tan() * t.tan();
            let norm = std::f64::consts::PI * r.alpha_u * r.alpha_v * t.cos().powi(4);
            let dm = match d {
                Distribution::Beckmann => (-tan2 * a).exp() / norm,
                Distribution::Ggx => 1.0 / (norm * (1.0 + tan2 * a).powi(2)),
            };
            let h = 0.01f64;
            let got = d.bin_share(
                &r,
                [25.0 - h / 2.0, 25.0 + h / 2.0],
                [70.0 - h / 2.0, 70.0 + h / 2.0],
            );
            let want = dm * t.cos() * t.sin() * h.to_radians() * h.to_radians();
            assert!((got / want - 1.0).abs() < 1e-6, "{d:?}: {got} vs {want}");
        }
    }

    #[test]
    fn moment_match_finds_the_principal_axes() {
        // Slope variances α²/2 of 0.3 and 0.1 along axes at 30°.
        let (au, av, psi) = (0.3f64, 0.1f64, 30f64.to_radians());
        let (s, c) = psi.sin_cos();
        let (vu, vv) = (au * au / 2.0, av * av / 2.0);
        let cov = [
            vu * c * c + vv * s * s,
            (vu - vv) * c * s,
            vu * s * s + vv * c * c,
        ];
        let r = Roughness::from_covariance(cov, Form::Anisotropic);
        assert!((r.alpha_u - au).abs() < 1e-12 && (r.alpha_v - av).abs() < 1e-12);
        assert!((r.angle_deg - 30.0).abs() < 1e-9, "{}", r.angle_deg);
        // α(φ) is twice the slope variance along φ, as the sweep's α is.
        for phi in [0.0, 45.0, 100.0] {
            let (s, c) = f64::to_radians(phi).sin_cos();
            let var = c * c * cov[0] + 2.0 * c * s * cov[1] + s * s * cov[2];
            assert!((r.alpha(phi) - (2.0 * var).sqrt()).abs() < 1e-12);
        }
        let iso = Roughness::from_covariance(cov, Form::Isotropic);
        assert!((iso.alpha_u - ((au * au + av * av) / 2.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn canonical_roughness_is_the_same_model() {
        let r = Roughness {
            alpha_u: 0.1,
            alpha_v: 0.5,
            angle_deg: -200.0,
        };
        let c = r.canonical();
        assert!(c.alpha_u >= c.alpha_v && (0.0..180.0).contains(&c.angle_deg));
        for phi in [0.0, 33.0, 91.0, 250.0] {
            assert!((r.alpha(phi) - c.alpha(phi)).abs() < 1e-12);
        }
    }
}
