//! A fitted roughness in each renderer's own parameters: what a user types into Mitsuba 3,
//! pbrt-v4, Blender, glTF or Filament to get the model facetvis fitted, and where a renderer
//! cannot express it, the nearest parameters it can (never a silent clamp).
//!
//! facetvis's roughness is α_u ≥ α_v with the u axis at ψ from +x, counter-clockwise seen from
//! above (`Roughness::canonical`). Each renderer's forward formula, from its source (cited in
//! `docs/reference.md`, "Renderer parameters"), and its inverse here:
//!
//! | renderer | forward (renderer → α) | inverse | limits |
//! | --- | --- | --- | --- |
//! | Mitsuba 3 | α_u = `alpha_u`, α_v = `alpha_v`, along the shading frame's s (∂p/∂u) | the same | none; Beckmann and GGX |
//! | pbrt-v4 | α_x = `uroughness`, α_y = `vroughness` with `remaproughness` false, along ∂p/∂u | the same | Trowbridge–Reitz (GGX) only |
//! | Blender (Principled) | α_x = r²/√(1 − 0.9a), α_y = r²·√(1 − 0.9a); tangent turned by `rotation` turns | r = (α_u α_v)^¼, a = (1 − α_v/α_u)/0.9 | a ≤ 1: α_v/α_u ≥ 0.1; r ≤ 1; GGX only |
//! | glTF `KHR_materials_anisotropy` | α_b = r², α_t = mix(r², 1, s²); tangent turned by `anisotropyRotation` rad | r = √α_v, s = √((α_u − α_v)/(1 − α_v)) | α_u ≤ 1; GGX only |
//! | Filament | α_t = r²(1 + A), α_b = r²(1 − A); `anisotropyDirection` in tangent space | r = √((α_u + α_v)/2), A = (α_u − α_v)/(α_u + α_v) | r ≤ 1; GGX only |
//!
//! Mitsuba and pbrt have no rotation parameter: the mesh's UVs are turned by ψ instead, so
//! that ∂p/∂u points at ψ from +x. Blender, glTF and Filament turn the tangent about the
//! normal counter-clockwise, as ψ turns; their tangent is ∂p/∂u with the u of the UVs along +x.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::study::model::{Distribution, Roughness};

/// The renderers facetvis gives parameters for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Renderer {
    Mitsuba,
    Pbrt,
    Blender,
    Gltf,
    Filament,
}

/// The G2 a renderer pairs its G1 with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum G2Form {
    /// G1(ωi)·G1(ωo).
    Separable,
    /// 1 / (1 + Λ(ωi) + Λ(ωo)).
    HeightCorrelated,
}

impl Renderer {
    pub const ALL: [Renderer; 5] = [
        Renderer::Mitsuba,
        Renderer::Pbrt,
        Renderer::Blender,
        Renderer::Gltf,
        Renderer::Filament,
    ];

    /// The name a command line and fit.json use.
    pub fn name(self) -> &'static str {
        match self {
            Renderer::Mitsuba => "mitsuba",
            Renderer::Pbrt => "pbrt",
            Renderer::Blender => "blender",
            Renderer::Gltf => "gltf",
            Renderer::Filament => "filament",
        }
    }

    /// The renderer as its users know it.
    pub fn label(self) -> &'static str {
        match self {
            Renderer::Mitsuba => "Mitsuba 3",
            Renderer::Pbrt => "pbrt-v4",
            Renderer::Blender => "Blender (Principled BSDF)",
            Renderer::Gltf => "glTF (KHR_materials_anisotropy)",
            Renderer::Filament => "Filament",
        }
    }

    /// The distributions it offers.
    pub fn models(self) -> &'static [Distribution] {
        match self {
            Renderer::Mitsuba => &[Distribution::Beckmann, Distribution::Ggx],
            _ => &[Distribution::Ggx],
        }
    }

    /// Its G2: Mitsuba's microfacet G is the product of the two G1; pbrt-v4, glTF and
    /// Filament use the height-correlated form, and so does Blender's Cycles.
    pub fn g2(self) -> G2Form {
        match self {
            Renderer::Mitsuba => G2Form::Separable,
            _ => G2Form::HeightCorrelated,
        }
    }

    /// Refused where `fitted` holds no distribution this renderer offers: the run could give
    /// it nothing.
    pub fn needs(self, fitted: &[Distribution]) -> crate::error::Result<()> {
        if fitted.iter().any(|m| self.models().contains(m)) {
            return Ok(());
        }
        let offered: Vec<&str> = self.models().iter().map(|m| m.name()).collect();
        Err(crate::error::Error::param(
            crate::error::Param::Renderer,
            self.name(),
            format!(
                "{} offers {} only, and the run fits none of it",
                self.label(),
                offered.join(" and ")
            ),
        ))
    }

    /// How its tangent frame meets facetvis's ψ.
    pub fn frame(self) -> &'static str {
        match self {
            Renderer::Mitsuba | Renderer::Pbrt => {
                "alpha_u along dp/du: turn the mesh's UVs so that dp/du points at psi from +x \
                 (counter-clockwise seen from above); no rotation parameter"
            }
            Renderer::Blender => {
                "tangent dp/du with the UVs' u along +x, turned about the normal by the \
                 rotation (turns, counter-clockwise)"
            }
            Renderer::Gltf => {
                "tangent dp/du with the UVs' u along +x, turned by anisotropyRotation (radians, \
                 counter-clockwise from the tangent towards the bitangent)"
            }
            Renderer::Filament => {
                "anisotropyDirection in tangent space, (cos psi, sin psi, 0) with the tangent \
                 dp/du along +x"
            }
        }
    }
}

impl fmt::Display for Renderer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A renderer's name not among them: the error lists the choices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownRenderer(pub String);

impl fmt::Display for UnknownRenderer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = Renderer::ALL.iter().map(|r| r.name()).collect();
        write!(
            f,
            "unknown renderer '{}': choose {}",
            self.0,
            names.join(", ")
        )
    }
}

impl FromStr for Renderer {
    type Err = UnknownRenderer;

    /// A renderer by name, case-insensitive.
    fn from_str(s: &str) -> Result<Renderer, UnknownRenderer> {
        Renderer::ALL
            .into_iter()
            .find(|r| r.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| UnknownRenderer(s.to_string()))
    }
}

/// A roughness in one renderer's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Expressed {
    /// The renderer's parameters by their names in it (`alpha_u`, `roughness`, …), and the
    /// UV turn (`uv_turn_deg`) where the renderer has no rotation.
    pub parameters: BTreeMap<String, f64>,
    /// `None` where the parameters give the roughness asked for; else why not, in one line.
    pub limit: Option<String>,
    /// The roughness the parameters give (the one asked for, where `limit` is `None`).
    pub gives: Roughness,
}

/// Roughness `r` of a GGX or Beckmann model in `renderer`'s parameters; `None` where the
/// renderer has no such distribution (Beckmann outside Mitsuba).
pub fn express(renderer: Renderer, model: Distribution, r: &Roughness) -> Option<Expressed> {
    if !renderer.models().contains(&model) {
        return None;
    }
    let r = r.canonical();
    let (au, av, psi) = (r.alpha_u, r.alpha_v, r.angle_deg);
    let p = |v: &[(&str, f64)]| -> BTreeMap<String, f64> {
        v.iter().map(|(k, x)| (k.to_string(), *x)).collect()
    };
    let exact = |parameters| Expressed {
        parameters,
        limit: None,
        gives: r,
    };
    Some(match renderer {
        Renderer::Mitsuba => exact(p(&[("alpha_u", au), ("alpha_v", av), ("uv_turn_deg", psi)])),
        Renderer::Pbrt => exact(p(&[
            ("uroughness", au),
            ("vroughness", av),
            ("uv_turn_deg", psi),
        ])),
        Renderer::Blender => blender(au, av, psi),
        Renderer::Gltf => gltf(au, av, psi),
        Renderer::Filament => filament(au, av, psi),
    })
}

/// Blender's Principled BSDF: roughness r, anisotropic a ∈ [0, 1], rotation in turns.
fn blender(au: f64, av: f64, psi: f64) -> Expressed {
    let forward = |r: f64, a: f64| {
        let aspect = (1.0 - 0.9 * a).sqrt();
        (r * r / aspect, r * r * aspect)
    };
    let (mut r, mut a) = ((au * av).sqrt().sqrt(), (1.0 - av / au) / 0.9);
    let mut limit = vec![];
    if a > 1.0 {
        limit.push(format!(
            "alpha_v/alpha_u = {:.4} is below Blender's 0.1 (anisotropic 1)",
            av / au
        ));
        a = 1.0;
    }
    if r > 1.0 {
        limit.push(format!("roughness {r:.4} is above Blender's 1"));
        r = 1.0;
    }
    let (x, y) = forward(r, a);
    let rotation = psi / 360.0;
    finish(
        [("roughness", r), ("anisotropic", a), ("rotation", rotation)],
        limit,
        Roughness {
            alpha_u: x,
            alpha_v: y,
            angle_deg: psi,
        },
        (au, av, psi),
    )
}

/// glTF: roughness r (α_b = r²), anisotropyStrength s ∈ [0, 1], anisotropyRotation in radians.
fn gltf(au: f64, av: f64, psi: f64) -> Expressed {
    let mut limit = vec![];
    let (mut tb, mut bb) = (au, av);
    if bb > 1.0 {
        limit.push(format!("alpha_v {bb:.4} is above glTF's 1"));
        bb = 1.0;
    }
    if tb > 1.0 {
        limit.push(format!("alpha_u {tb:.4} is above glTF's 1"));
        tb = 1.0;
    }
    let r = bb.sqrt();
    let s = if bb < 1.0 {
        ((tb - bb) / (1.0 - bb)).sqrt()
    } else {
        0.0
    };
    let gives = Roughness {
        alpha_u: r * r + (1.0 - r * r) * s * s,
        alpha_v: r * r,
        angle_deg: psi,
    };
    finish(
        [
            ("roughness", r),
            ("anisotropyStrength", s),
            ("anisotropyRotation", psi.to_radians()),
        ],
        limit,
        gives,
        (au, av, psi),
    )
}

/// Filament: roughness r (α = r²), anisotropy A ∈ [0, 1), the direction (cos ψ, sin ψ).
fn filament(au: f64, av: f64, psi: f64) -> Expressed {
    let mut limit = vec![];
    let mut r = (0.5 * (au + av)).sqrt();
    let a = (au - av) / (au + av);
    if r > 1.0 {
        limit.push(format!("roughness {r:.4} is above Filament's 1"));
        r = 1.0;
    }
    let (s, c) = psi.to_radians().sin_cos();
    finish(
        [
            ("roughness", r),
            ("anisotropy", a),
            ("anisotropyDirection_x", c),
            ("anisotropyDirection_y", s),
        ],
        limit,
        Roughness {
            alpha_u: r * r * (1.0 + a),
            alpha_v: r * r * (1.0 - a),
            angle_deg: psi,
        },
        (au, av, psi),
    )
}

/// The parameters, with the limits hit joined into one line; where none was hit the roughness
/// asked for (`asked`) is what they give.
fn finish<const N: usize>(
    parameters: [(&str, f64); N],
    limit: Vec<String>,
    gives: Roughness,
    (au, av, psi): (f64, f64, f64),
) -> Expressed {
    let parameters = parameters
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
    if limit.is_empty() {
        Expressed {
            parameters,
            limit: None,
            gives: Roughness {
                alpha_u: au,
                alpha_v: av,
                angle_deg: psi,
            },
        }
    } else {
        Expressed {
            parameters,
            limit: Some(format!(
                "{}: the nearest it can express gives alpha_u {:.6}, alpha_v {:.6}",
                limit.join("; "),
                gives.alpha_u,
                gives.alpha_v
            )),
            gives,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_unknown_ones_list_the_choices() {
        for r in Renderer::ALL {
            assert_eq!(r.name().parse::<Renderer>().unwrap(), r);
            assert_eq!(r.to_string().to_uppercase().parse::<Renderer>().unwrap(), r);
        }
        let e = "cycles".parse::<Renderer>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown renderer 'cycles': choose mitsuba, pbrt, blender, gltf, filament"
        );
    }

    #[test]
    fn beckmann_is_mitsubas_alone() {
        let r = Roughness::isotropic(0.3);
        assert!(express(Renderer::Mitsuba, Distribution::Beckmann, &r).is_some());
        for x in &Renderer::ALL[1..] {
            assert!(express(*x, Distribution::Beckmann, &r).is_none(), "{x}");
        }
    }
}
