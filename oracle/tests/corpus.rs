//! The hard-case corpus (`tests/corpus/` of the workspace): every stored value is re-derived by
//! the rational reference, and the oracle matches it within its bound.
//! `FACETVIS_PRINT_CORPUS=1` prints the reference values instead of asserting the stored ones.

mod common;

use common::dir;
use common::reference::{reference_projected, reference_visible};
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
}

/// A minimal OBJ reader for the corpus (v and f lines, 1-based, triangles): the oracle crate
/// knows nothing of the main crate's readers.
fn read(path: &std::path::Path) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut v, mut f) = (vec![], vec![]);
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => v.push([
                w[1].parse().unwrap(),
                w[2].parse().unwrap(),
                w[3].parse().unwrap(),
            ]),
            Some(&"f") => f.push([
                w[1].parse::<u32>().unwrap() - 1,
                w[2].parse::<u32>().unwrap() - 1,
                w[3].parse::<u32>().unwrap() - 1,
            ]),
            _ => {}
        }
    }
    (v, f)
}

#[test]
fn corpus_values_are_the_references_and_the_oracle_meets_them() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/corpus");
    let corpus: Corpus =
        toml::from_str(&std::fs::read_to_string(root.join("expected.toml")).unwrap()).unwrap();
    let print = std::env::var_os("FACETVIS_PRINT_CORPUS").is_some();
    assert!(corpus.case.len() >= 12);
    for c in &corpus.case {
        let (pos, tri) = read(&root.join(format!("{}.obj", c.name)));
        for &[t, p, want] in &c.g1 {
            let omega = dir(t, p);
            let r = reference_visible(&pos, &tri, omega, &Boundary::None, &[]);
            let v = visible_areas(&pos, &tri, omega, &Boundary::None).unwrap();
            // The reference's own denominator, not the oracle's.
            let g_ref =
                r.iter().sum::<f64>() / reference_projected(&pos, &tri, omega, &Boundary::None);
            if print {
                println!("{} [{t}, {p}, {g_ref:?}]", c.name);
                continue;
            }
            let g = v.g1().unwrap();
            assert!(
                (g_ref - want).abs() <= 1e-12,
                "{} θ={t} φ={p}: stored {want}, reference {g_ref}",
                c.name
            );
            assert!(
                (g - want).abs() <= 1e-12 + v.g1_bound().unwrap(),
                "{} θ={t} φ={p}: oracle {g}, stored {want}",
                c.name
            );
        }
    }
}
