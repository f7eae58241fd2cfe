//! A fit as a ready snippet for one renderer (`fit --export`): a Mitsuba 3 BSDF (XML and a
//! Python dict), a pbrt-v4 `Material` line, Blender's Principled inputs in Python, a glTF
//! material with `KHR_materials_anisotropy`, Filament's material-instance parameters in C++.
//! Numbers are written in Rust's shortest round-trip form, so that they read back bit for bit.
//! Each snippet says which fit it is, how the tangent frame meets ψ, and, where the renderer
//! cannot express the fit, why and the misfit of what it gets instead.

use std::fmt::Write;

use crate::study::fit::{ModelFit, RendererFit};
use crate::study::renderer::Renderer;

/// The files of `r`'s snippet: (file name, contents), one or two.
pub fn snippet(f: &ModelFit, rf: &RendererFit) -> Vec<(String, String)> {
    let v = |k: &str| rf.parameters.get(k).copied().unwrap_or(f64::NAN);
    let about = header(f, rf);
    match rf.renderer {
        Renderer::Mitsuba => {
            let dist = rf.model.name();
            let (au, av) = (v("alpha_u"), v("alpha_v"));
            let xml = format!(
                "<!-- {about} -->\n<bsdf type=\"roughconductor\">\n    <string name=\"distribution\" value=\"{dist}\"/>\n    <float name=\"alpha_u\" value=\"{au:?}\"/>\n    <float name=\"alpha_v\" value=\"{av:?}\"/>\n</bsdf>\n"
            );
            let py = format!(
                "# {about}\nbsdf = {{\n    \"type\": \"roughconductor\",\n    \"distribution\": \"{dist}\",\n    \"alpha_u\": {au:?},\n    \"alpha_v\": {av:?},\n}}\n"
            );
            vec![
                ("fit.mitsuba.xml".into(), xml),
                ("fit.mitsuba.py".into(), py),
            ]
        }
        Renderer::Pbrt => {
            let line = format!(
                "# {about}\nMaterial \"conductor\" \"float uroughness\" [ {:?} ] \"float vroughness\" [ {:?} ] \"bool remaproughness\" false\n",
                v("uroughness"),
                v("vroughness")
            );
            vec![("fit.pbrt".into(), line)]
        }
        Renderer::Blender => {
            let py = format!(
                "# {about}\nimport bpy\nbsdf = bpy.context.object.active_material.node_tree.nodes[\"Principled BSDF\"]\nbsdf.distribution = \"GGX\"\nbsdf.inputs[\"Roughness\"].default_value = {:?}\nbsdf.inputs[\"Anisotropic\"].default_value = {:?}\nbsdf.inputs[\"Anisotropic Rotation\"].default_value = {:?}\n",
                v("roughness"),
                v("anisotropic"),
                v("rotation")
            );
            vec![("fit.blender.py".into(), py)]
        }
        Renderer::Gltf => {
            let material = serde_json::json!({
                "asset": {"version": "2.0", "generator": about},
                "extensionsUsed": ["KHR_materials_anisotropy"],
                "materials": [{
                    "name": f.label(),
                    "pbrMetallicRoughness": {"metallicFactor": 1.0, "roughnessFactor": v("roughness")},
                    "extensions": {"KHR_materials_anisotropy": {
                        "anisotropyStrength": v("anisotropyStrength"),
                        "anisotropyRotation": v("anisotropyRotation"),
                    }},
                }],
            });
            let text = serde_json::to_string_pretty(&material).expect("serializable") + "\n";
            vec![("fit.gltf.json".into(), text)]
        }
        Renderer::Filament => {
            let cpp = format!(
                "// {about}\nmi->setParameter(\"roughness\", {:?}f);\nmi->setParameter(\"anisotropy\", {:?}f);\nmi->setParameter(\"anisotropyDirection\", filament::math::float3{{{:?}f, {:?}f, 0.0f}});\n",
                v("roughness"),
                v("anisotropy"),
                v("anisotropyDirection_x"),
                v("anisotropyDirection_y")
            );
            vec![("fit.filament.cpp".into(), cpp)]
        }
    }
}

/// One comment line: the fit, its misfit, the frame, and what the renderer cannot express.
fn header(f: &ModelFit, rf: &RendererFit) -> String {
    let mut s = format!(
        "facetvis {} fit for {}: G1 RMSE {:.3e}; {}",
        f.label(),
        rf.label,
        f.misfit.rmse,
        rf.frame
    );
    if let Some(turn) = rf.parameters.get("uv_turn_deg") {
        let _ = write!(s, "; turn the UVs by {turn:?} degrees");
    }
    if let Some(n) = &rf.note {
        let _ = write!(s, "; NOT EXACT: {n}");
        if let Some(m) = &rf.misfit {
            let _ = write!(s, " (G1 RMSE {:.3e}, max {:.3e})", m.rmse, m.max_abs_error);
        }
    }
    s.replace("--", "- -")
}
