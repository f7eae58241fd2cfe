//! Renderer parameters (`fit.json`'s `renderers`, `fit --export`): each renderer's forward
//! formula, coded here from its source as `docs/reference.md` ("Renderer parameters") cites
//! it, takes the exported parameters back to the fit's α_u, α_v and ψ; where a renderer cannot
//! express a fit, the parameters are its nearest, said so, with their misfit; the snippets
//! carry the numbers bit for bit.

mod common;

use facetvis::study::model::{Distribution, Roughness};
use facetvis::study::renderer::{express, Renderer};
use serde_json::Value;

/// (α_u, α_v, ψ°) that renderer `r`'s parameters `p` give, by the renderer's own formula.
fn forward(r: &str, p: &Value) -> (f64, f64, f64) {
    let v = |k: &str| {
        p[k].as_f64()
            .unwrap_or_else(|| panic!("{r}: no {k} in {p}"))
    };
    match r {
        // Mitsuba 3 (roughconductor): alpha_u, alpha_v along dp/du; the UVs turned by ψ.
        "mitsuba" => (v("alpha_u"), v("alpha_v"), v("uv_turn_deg")),
        // pbrt-v4 with "remaproughness" false: alpha_x = uroughness, alpha_y = vroughness.
        "pbrt" => (v("uroughness"), v("vroughness"), v("uv_turn_deg")),
        // Cycles' Principled BSDF: aspect = sqrt(1 - 0.9 a), alpha_x = r^2 / aspect,
        // alpha_y = r^2 aspect; the tangent turned by rotation * 2 pi.
        "blender" => {
            let (r2, a) = (v("roughness").powi(2), v("anisotropic"));
            let aspect = (1.0 - a * 0.9).sqrt();
            (r2 / aspect, r2 * aspect, v("rotation") * 360.0)
        }
        // KHR_materials_anisotropy: alpha_b = r^2, alpha_t = mix(alpha_b, 1, s^2); the
        // rotation in radians.
        "gltf" => {
            let (ab, s) = (v("roughness").powi(2), v("anisotropyStrength"));
            let mix = |a: f64, b: f64, t: f64| a * (1.0 - t) + b * t;
            (
                mix(ab, 1.0, s * s),
                ab,
                v("anisotropyRotation").to_degrees(),
            )
        }
        // Filament: a = r^2, at = a (1 + A), ab = a (1 - A); the direction in tangent space.
        "filament" => {
            let (a, k) = (v("roughness").powi(2), v("anisotropy"));
            let psi = v("anisotropyDirection_y")
                .atan2(v("anisotropyDirection_x"))
                .to_degrees();
            (a * (1.0 + k), a * (1.0 - k), psi.rem_euclid(180.0))
        }
        _ => unreachable!(),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

/// Every fit of a real run, in every renderer that can express it: the renderer's formula
/// gives the fit back to 1e-12; the ones it cannot (Beckmann outside Mitsuba) say so and
/// carry this run's GGX fit with its misfit.
#[test]
fn every_exported_fit_comes_back_through_the_renderers_formula() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().to_str().unwrap();
    common::facetvis_ok(&["fit", "gaussian:n=32,seed=5", "--out", out]);
    let rec: Value =
        serde_json::from_slice(&std::fs::read(d.path().join("fit.json")).unwrap()).unwrap();
    let fits = rec["fits"].as_array().unwrap();
    assert_eq!(fits.len(), 4);
    let mut checked = 0;
    for f in fits {
        let (au, av, psi) = match f["alpha"].as_f64() {
            Some(a) => (a, a, 0.0),
            None => (
                f["alpha_u"].as_f64().unwrap(),
                f["alpha_v"].as_f64().unwrap(),
                f["angle_deg"].as_f64().unwrap(),
            ),
        };
        let renderers = f["renderers"].as_array().unwrap();
        assert_eq!(renderers.len(), 5);
        for r in renderers {
            let name = r["renderer"].as_str().unwrap();
            if r["exact"].as_bool().unwrap() {
                let (u, v, p) = forward(name, &r["parameters"]);
                assert!(
                    close(u, au) && close(v, av) && close(p, psi),
                    "{name} {}: ({u}, {v}, {p}) for ({au}, {av}, {psi})",
                    f["model"]
                );
                checked += 1;
            } else {
                assert_eq!(f["model"], "beckmann", "{name}: {r}");
                assert_eq!(r["model"], "ggx");
                let note = r["note"].as_str().unwrap();
                assert!(note.contains("has no Beckmann distribution"), "{note}");
                assert!(r["misfit"]["rmse"].as_f64().unwrap() > 0.0);
            }
        }
    }
    // Mitsuba takes all four fits, the other four renderers the two GGX fits.
    assert_eq!(checked, 4 + 4 * 2);
}

/// Where a renderer's range ends: Blender's anisotropy below α_v/α_u = 0.1 and glTF's α above
/// 1 are not clamped silently: the parameters are the nearest, the limit is named, and what
/// they give is reported; inside the range the same formulas are exact.
#[test]
fn a_fit_beyond_a_renderers_range_gets_its_nearest_and_says_so() {
    let narrow = Roughness {
        alpha_u: 0.4,
        alpha_v: 0.03,
        angle_deg: 30.0,
    };
    let b = express(Renderer::Blender, Distribution::Ggx, &narrow).unwrap();
    let limit = b.limit.unwrap();
    assert!(limit.contains("below Blender's 0.1"), "{limit}");
    assert_eq!(b.parameters["anisotropic"], 1.0);
    let p = serde_json::to_value(&b.parameters).unwrap();
    let (u, v, psi) = forward("blender", &p);
    assert!(close(u, b.gives.alpha_u) && close(v, b.gives.alpha_v) && close(psi, 30.0));
    assert!(close(v / u, 0.1), "{}", v / u);
    let rough = Roughness {
        alpha_u: 1.3,
        alpha_v: 0.5,
        angle_deg: 100.0,
    };
    let g = express(Renderer::Gltf, Distribution::Ggx, &rough).unwrap();
    assert!(g
        .limit
        .unwrap()
        .contains("alpha_u 1.3000 is above glTF's 1"));
    let (u, v, _) = forward("gltf", &serde_json::to_value(&g.parameters).unwrap());
    assert!(close(u, 1.0) && close(v, 0.5));
    // Inside the ranges: exact.
    let inside = Roughness {
        alpha_u: 0.4,
        alpha_v: 0.05,
        angle_deg: 170.0,
    };
    for r in [Renderer::Blender, Renderer::Gltf, Renderer::Filament] {
        let e = express(r, Distribution::Ggx, &inside).unwrap();
        assert!(e.limit.is_none(), "{r}");
        let (u, v, psi) = forward(r.name(), &serde_json::to_value(&e.parameters).unwrap());
        assert!(
            close(u, 0.4) && close(v, 0.05) && close(psi, 170.0),
            "{r}: {u} {v} {psi}"
        );
    }
}

/// `fit --export` of every renderer at once: each snippet file holds its parameters bit for bit; an unknown
/// renderer, or one that offers no model the run fits, is refused in one line before the run.
#[test]
fn the_snippets_carry_the_parameters_and_bad_choices_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().to_str().unwrap();
    let files = [
        ("mitsuba", "fit.mitsuba.xml", vec!["alpha_u", "alpha_v"]),
        ("pbrt", "fit.pbrt", vec!["uroughness", "vroughness"]),
        (
            "blender",
            "fit.blender.py",
            vec!["roughness", "anisotropic", "rotation"],
        ),
        (
            "gltf",
            "fit.gltf.json",
            vec!["roughness", "anisotropyStrength", "anisotropyRotation"],
        ),
        (
            "filament",
            "fit.filament.cpp",
            vec!["roughness", "anisotropy"],
        ),
    ];
    let o = common::facetvis_ok(&[
        "fit",
        "gaussian:n=32,seed=5",
        "--aniso",
        "--models",
        "ggx",
        "--out",
        out,
        "--export",
        "mitsuba,pbrt,blender,gltf,filament",
    ]);
    let printed = String::from_utf8_lossy(&o.stdout);
    let rec: Value =
        serde_json::from_slice(&std::fs::read(d.path().join("fit.json")).unwrap()).unwrap();
    for (r, file, keys) in files {
        let text = std::fs::read_to_string(d.path().join(file)).unwrap();
        assert!(
            printed.contains(text.trim()),
            "{r}: the snippet is not printed"
        );
        let p = rec["fits"][0]["renderers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["renderer"] == r)
            .unwrap()["parameters"]
            .clone();
        for k in keys {
            let v = p[k].as_f64().unwrap();
            assert!(
                text.contains(&format!("{v:?}")),
                "{r}: {k} = {v:?} not in {text}"
            );
        }
    }
    let refused = |args: &[&str], problem: &str| {
        let o = common::facetvis(args);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(problem) && err.trim().lines().count() == 1,
            "{err}"
        );
    };
    refused(
        &["fit", "gaussian:n=8", "--out", out, "--export", "cycles"],
        "--export cycles: unknown renderer 'cycles': choose mitsuba, pbrt, blender, gltf, filament",
    );
    refused(
        &["fit", "gaussian:n=8", "--models", "beckmann", "--out", out, "--export", "gltf"],
        "--export gltf: glTF (KHR_materials_anisotropy) offers ggx only, and the run fits none of it",
    );
}
