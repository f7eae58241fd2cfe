//! The hard-case corpus (`tests/corpus/*.obj`, values in `expected.toml`) against both methods:
//! read by the OBJ reader, exact to 1e-12, raster within its C/R bound at R = 1024; and the
//! coarse grids at their `resolutions` (4096², 8192²), counted as a user's run counts them (a
//! grid's front-to-back strategies), within the bound widened by the corners' snapping.

mod common;

use common::bound::{proven_bound, snapping};
use facetvis::surface::obj::{read_obj, Up};
use facetvis_oracle::{visible_areas, Boundary};
use serde::Deserialize;

#[derive(Deserialize)]
struct Corpus {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    g1: Vec<[f64; 3]>,
    #[serde(default)]
    resolutions: Vec<u32>,
}

#[test]
fn every_corpus_case_holds_for_both_methods() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let corpus: Corpus =
        toml::from_str(&std::fs::read_to_string(root.join("expected.toml")).unwrap()).unwrap();
    let gpu = facetvis::raster::Gpu::acquire(None)
        .expect("a Vulkan adapter (install mesa-vulkan-drivers)");
    let mut objs: Vec<String> = std::fs::read_dir(&root)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".obj"))
        .collect();
    objs.sort();
    let mut named: Vec<String> = corpus
        .case
        .iter()
        .map(|c| format!("{}.obj", c.name))
        .collect();
    named.sort();
    assert_eq!(
        objs, named,
        "every corpus OBJ has expected values and vice versa"
    );
    for c in &corpus.case {
        let s = read_obj(&root.join(format!("{}.obj", c.name)), Up::Z).unwrap();
        let mut r = facetvis::raster::Rasterizer::of_mesh(&gpu, &s, Boundary::None).unwrap();
        let mut users = (!c.resolutions.is_empty())
            .then(|| facetvis::raster::Rasterizer::of_surface(&gpu, &s, Boundary::None).unwrap());
        for &[t, p, want] in &c.g1 {
            let omega = facetvis::direction::Direction::new(t, p).unwrap().omega();
            let v = visible_areas(&s.positions, &s.triangles, omega, &Boundary::None).unwrap();
            let g = v.g1().unwrap();
            assert!(
                (g - want).abs() <= 1e-12,
                "{} θ={t} φ={p}: exact {g} vs {want}",
                c.name
            );
            let counts = r.count(omega, 1024).unwrap();
            let gr = counts.visible_area() / counts.view.projected_area;
            let bound = proven_bound(&s, &counts.view, &v, 1e-5);
            assert!(
                (gr - want).abs() <= bound,
                "{} θ={t} φ={p}: raster {gr} vs {want} (bound {bound:.2e})",
                c.name
            );
            for &res in &c.resolutions {
                let users = users.as_mut().expect("made where resolutions are given");
                let counts = users.count(omega, res).unwrap();
                let gr = counts.visible_area() / counts.view.projected_area;
                let widen = snapping(counts.mode, &counts.view) + 1e-5;
                let bound = proven_bound(&s, &counts.view, &v, widen);
                assert!(
                    (gr - want).abs() <= bound,
                    "{} θ={t} φ={p} at {res}² by {:?}: raster {gr} vs {want} (bound {bound:.2e})",
                    c.name,
                    counts.mode
                );
            }
        }
    }
}
