//! The house's rules, checked on the source tree: data flows one way (no module names one
//! listed after it in the README's layout), the oracle knows nothing of wgpu or the main
//! crate, `shaders/` holds WGSL only, and only the drivers speak in command-line flags.

use std::path::{Path, PathBuf};

/// The top-level modules in the order of the flow (the README's layout lists them so).
const FLOW: [&str; 15] = [
    "error",
    "vector",
    "direction",
    "method",
    "memory",
    "surface",
    "boundary",
    "measurement",
    "exact",
    "raster",
    "study",
    "report",
    "batch",
    "cli",
    "main",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// A file's code without its unit tests and comments.
fn code(p: &Path) -> String {
    let s = std::fs::read_to_string(p).unwrap();
    let s = s.split("#[cfg(test)]").next().unwrap();
    s.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level module a file of `src/` belongs to.
fn module_of(p: &Path) -> String {
    let rel = p.strip_prefix(root().join("src")).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_str()
        .unwrap();
    first.trim_end_matches(".rs").to_string()
}

/// The modules a piece of code names as `crate::m`.
fn named(code: &str, prefix: &str) -> Vec<String> {
    code.match_indices(prefix)
        .map(|(i, _)| {
            code[i + prefix.len()..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                .collect()
        })
        .collect()
}

#[test]
fn no_module_imports_one_downstream_of_it() {
    let mut files = vec![];
    rust_files(&root().join("src"), &mut files);
    let mut against = vec![];
    for f in &files {
        let m = module_of(f);
        if m == "lib" {
            continue;
        }
        let at = FLOW.iter().position(|x| *x == m).unwrap_or_else(|| {
            panic!("{f:?}: module {m} is not in the flow (add it to FLOW and the README)")
        });
        let prefix = if m == "main" { "facetvis::" } else { "crate::" };
        for n in named(&code(f), prefix) {
            if let Some(k) = FLOW.iter().position(|x| *x == n) {
                if k > at {
                    against.push(format!("{} → {n}", f.display()));
                }
            }
        }
    }
    assert!(against.is_empty(), "imports against the flow: {against:#?}");
}

#[test]
fn the_readme_layout_lists_the_modules_in_the_flow_order() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let layout = readme.split("## Layout").nth(1).expect("a Layout section");
    let layout = layout.split("oracle/").next().unwrap();
    let listed: Vec<String> = layout
        .lines()
        .filter_map(|l| l.strip_prefix("  "))
        .filter(|l| !l.starts_with(' '))
        .filter_map(|l| l.split_whitespace().next())
        .map(|w| w.trim_end_matches('/').trim_end_matches(".rs").to_string())
        .collect();
    assert_eq!(listed, FLOW, "the README's layout and the flow differ");
}

#[test]
fn the_oracle_knows_nothing_of_wgpu_or_the_main_crate() {
    let mut files = vec![];
    rust_files(&root().join("oracle/src"), &mut files);
    for f in files {
        let c = code(&f);
        assert!(
            !c.contains("wgpu") && !c.contains("facetvis::"),
            "{f:?} reaches outside the oracle"
        );
    }
    let manifest = std::fs::read_to_string(root().join("oracle/Cargo.toml")).unwrap();
    assert!(!manifest.contains("wgpu") && !manifest.contains("facetvis ="));
}

#[test]
fn shaders_holds_wgsl_only() {
    for e in std::fs::read_dir(root().join("shaders")).unwrap().flatten() {
        let p = e.path();
        assert_eq!(
            p.extension().and_then(|x| x.to_str()),
            Some("wgsl"),
            "{p:?}"
        );
    }
}

/// Library messages name parameters by `Param`; only the CLI says `--flag` (a Slurm flag in
/// the resubmission hint is Slurm's, not ours).
#[test]
fn only_the_drivers_speak_in_flags() {
    let mut files = vec![];
    rust_files(&root().join("src"), &mut files);
    for f in files {
        if matches!(module_of(&f).as_str(), "cli" | "main") {
            continue;
        }
        let c = code(&f);
        for lit in c.split('"').skip(1).step_by(2) {
            let flagged = lit
                .match_indices("--")
                .any(|(i, _)| lit[i + 2..].starts_with(|ch: char| ch.is_ascii_lowercase()));
            assert!(
                !flagged || lit.contains("sbatch --array"),
                "{f:?} names a flag in \"{lit}\""
            );
        }
    }
}
