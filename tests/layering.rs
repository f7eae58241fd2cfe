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

/// The Python package is a driver on top, as the CLI is: it reaches the library only, never the
/// oracle or the device API directly, and its dependencies are the library's and the binding's
/// own (pyo3, numpy, serialization, decoding the rendered PNG): no second implementation.
#[test]
fn the_python_package_only_drives_the_library() {
    let manifest = std::fs::read_to_string(root().join("python/Cargo.toml")).unwrap();
    let deps = manifest.split("[dependencies]").nth(1).unwrap();
    let deps = deps.split("\n[").next().unwrap();
    let allowed = [
        "facetvis",
        "pyo3",
        "numpy",
        "serde",
        "serde_json",
        "image",
        "csv",
    ];
    for line in deps
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
    {
        let name = line.split(['=', '.']).next().unwrap().trim();
        assert!(
            allowed.contains(&name),
            "python/Cargo.toml depends on {name}"
        );
    }
    let mut files = vec![];
    rust_files(&root().join("python/src"), &mut files);
    for f in files {
        let c = code(&f);
        assert!(
            !c.contains("facetvis_oracle") && !c.contains("wgpu"),
            "{f:?} reaches past the library"
        );
    }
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

/// A heading's anchor as GitHub makes it: lower case, spaces to hyphens, other punctuation
/// dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            '-' | '_' => Some(c),
            c if c.is_alphanumeric() => Some(c),
            _ => None,
        })
        .collect()
}

#[test]
fn every_link_between_the_documents_finds_its_file_and_section() {
    let docs = [
        "README.md",
        "CHANGELOG.md",
        "docs/design.md",
        "docs/performance.md",
        "docs/reference.md",
    ];
    for doc in docs {
        let path = root().join(doc);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("{doc} is missing"));
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let target = &rest[..rest.find(')').unwrap()];
            if target.starts_with("http") || !(target.contains(".md") || target.starts_with('#')) {
                continue;
            }
            let (file, section) = target.split_once('#').unwrap_or((target, ""));
            let linked = if file.is_empty() {
                path.clone()
            } else {
                path.parent().unwrap().join(file)
            };
            let body = std::fs::read_to_string(&linked)
                .unwrap_or_else(|_| panic!("{doc}: the link {target} names no file"));
            if !section.is_empty() {
                let found = body
                    .lines()
                    .filter(|l| l.starts_with('#'))
                    .any(|l| anchor(l.trim_start_matches('#')) == section);
                assert!(found, "{doc}: the link {target} names no section");
            }
        }
    }
}

#[test]
fn the_documents_keep_figures_out_of_the_readme_and_diaries_out_of_all() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(
        readme.lines().count() <= 430,
        "README.md has {} lines",
        readme.lines().count()
    );
    for doc in [
        "README.md",
        "CHANGELOG.md",
        "docs/design.md",
        "docs/performance.md",
        "docs/reference.md",
    ] {
        let text = std::fs::read_to_string(root().join(doc)).unwrap();
        for (n, line) in text.lines().enumerate() {
            let l = line.to_lowercase();
            // A work session's number ("stop" and a number), a time of day in UTC.
            let session = l.match_indices("stop").any(|(i, _)| {
                let rest = l[i + 4..].trim_start_matches([' ', '-']);
                rest.starts_with(|c: char| c.is_ascii_digit()) && !rest.contains(" ms")
            });
            let diary = session || l.contains(" utc");
            let date = line.as_bytes().windows(10).any(|w| {
                w[..4].iter().all(u8::is_ascii_digit)
                    && w[4] == b'-'
                    && w[5..7].iter().all(u8::is_ascii_digit)
                    && w[7] == b'-'
                    && w[8..].iter().all(u8::is_ascii_digit)
            });
            assert!(!diary && !date, "{doc}:{}: a diary mark: {line}", n + 1);
        }
    }
}

/// The sibling modules a folder's files name (`crate::<folder>::m`, `super::m` in a file that
/// is not the folder's `mod.rs`): the edges of the folder's import graph. `mod.rs` is left out:
/// it declares the folder, and its items are the folder's common ground.
fn folder_graph(dir: &Path, crate_path: &str) -> Vec<(String, Vec<String>)> {
    let mut out = vec![];
    let entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    let name_of = |p: &Path| {
        p.file_stem()
            .unwrap()
            .to_str()
            .unwrap()
            .trim_end_matches(".rs")
            .to_string()
    };
    let siblings: Vec<String> = entries
        .iter()
        .filter(|p| p.is_dir() || p.extension().is_some_and(|x| x == "rs"))
        .map(|p| name_of(p))
        .filter(|n| n != "mod" && n != "lib" && n != "main")
        .collect();
    for p in &entries {
        let n = name_of(p);
        if !siblings.contains(&n) {
            continue;
        }
        let mut files = vec![];
        if p.is_dir() {
            rust_files(p, &mut files);
        } else {
            files.push(p.clone());
        }
        let mut named_here = vec![];
        for f in files {
            let c = code(&f);
            let mut refs = named(&c, &format!("{crate_path}::"));
            if !p.is_dir() {
                refs.extend(named(&c, "super::"));
            }
            named_here.extend(refs.into_iter().filter(|r| r != &n && siblings.contains(r)));
        }
        named_here.sort();
        named_here.dedup();
        out.push((n, named_here));
    }
    out
}

/// A cycle in a graph, if there is one.
fn cycle(graph: &[(String, Vec<String>)]) -> Option<Vec<String>> {
    fn visit(
        g: &[(String, Vec<String>)],
        n: &str,
        path: &mut Vec<String>,
        done: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|x| x == n) {
            let mut c = path[k..].to_vec();
            c.push(n.to_string());
            return Some(c);
        }
        if done.iter().any(|x| x == n) {
            return None;
        }
        path.push(n.to_string());
        let next = g
            .iter()
            .find(|(m, _)| m == n)
            .map_or(&[][..], |(_, e)| &e[..]);
        for m in next {
            if let Some(c) = visit(g, m, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.push(n.to_string());
        None
    }
    let mut done = vec![];
    graph
        .iter()
        .find_map(|(n, _)| visit(graph, n, &mut vec![], &mut done))
}

#[test]
fn no_folder_has_an_import_circle() {
    fn folders(dir: &Path, path: &str, out: &mut Vec<(PathBuf, String)>) {
        out.push((dir.to_path_buf(), path.to_string()));
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                let n = p.file_name().unwrap().to_str().unwrap().to_string();
                folders(&p, &format!("{path}::{n}"), out);
            }
        }
    }
    let mut all = vec![];
    folders(&root().join("src"), "crate", &mut all);
    folders(&root().join("oracle/src"), "crate", &mut all);
    for (dir, path) in all {
        let g = folder_graph(&dir, &path);
        assert!(
            cycle(&g).is_none(),
            "{}: an import circle {:?}",
            dir.display(),
            cycle(&g)
        );
    }
}

/// Every section of `docs/design.md` that a comment cites (`docs/design.md`, "Section", or
/// `docs/design.md` ("Section")) is a heading there, or a paragraph's bold title, or a bullet's.
#[test]
fn every_cited_design_section_exists() {
    let design = std::fs::read_to_string(root().join("docs/design.md")).unwrap();
    let titles: Vec<String> = design
        .lines()
        .filter_map(|l| {
            let l = l.trim_start_matches("- ");
            if l.starts_with('#') {
                Some(l.trim_start_matches('#').trim().to_string())
            } else if let Some(rest) = l.strip_prefix("**") {
                rest.split("**")
                    .next()
                    .map(|t| t.trim_end_matches('.').to_string())
            } else {
                None
            }
        })
        .collect();
    let mut files = vec![];
    for dir in ["src", "oracle/src", "benches", "tests", "shaders"] {
        rust_files(&root().join(dir), &mut files);
    }
    for e in std::fs::read_dir(root().join("shaders")).unwrap().flatten() {
        files.push(e.path());
    }
    let mut cited = 0;
    // This file's own examples aside.
    for f in files
        .into_iter()
        .filter(|f| !f.ends_with("tests/layering.rs"))
    {
        // The comments as one text, their markers taken out, so that a citation may wrap.
        let text: String = std::fs::read_to_string(&f)
            .unwrap()
            .lines()
            .map(|l| {
                let t = l.trim_start();
                t.trim_start_matches("//!")
                    .trim_start_matches("///")
                    .trim_start_matches("//")
                    .trim()
                    .to_string()
            })
            .collect::<Vec<_>>()
            .join(" ");
        for (i, _) in text.match_indices("docs/design.md`") {
            let rest = text[i + "docs/design.md`".len()..].trim_start_matches([',', ' ', '(']);
            let Some(rest) = rest.strip_prefix('"') else {
                continue;
            };
            let title = &rest[..rest.find('"').unwrap()];
            assert!(
                titles
                    .iter()
                    .any(|t| t == title || t.starts_with(&format!("{title} ("))),
                "{}: cites docs/design.md \"{title}\", which has no such section",
                f.display()
            );
            cited += 1;
        }
    }
    assert!(
        cited >= 5,
        "{cited} citations found: the search itself is broken"
    );
}

/// Every source file of `src/` is named in the README's layout: a folder's `mod.rs` by the
/// folder, any other file by its name with `.rs`, as a whole word.
#[test]
fn every_source_file_is_in_the_readme_layout() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let layout = readme.split("## Layout").nth(1).expect("a Layout section");
    let layout = layout.split("\n## ").next().unwrap();
    let word = |w: &str| {
        layout.match_indices(w).any(|(at, _)| {
            let before = layout[..at].chars().next_back();
            let after = layout[at + w.len()..].chars().next();
            let part = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
            !part(before) && !part(after)
        })
    };
    let mut files = vec![];
    rust_files(&root().join("src"), &mut files);
    let missing: Vec<String> = files
        .iter()
        .filter(|f| {
            let stem = f.file_stem().unwrap().to_str().unwrap();
            if stem == "mod" {
                let dir = f.parent().unwrap().file_name().unwrap().to_str().unwrap();
                !layout.contains(&format!("{dir}/"))
            } else {
                !word(&format!("{stem}.rs"))
            }
        })
        .map(|f| f.strip_prefix(root()).unwrap().display().to_string())
        .collect();
    assert!(
        missing.is_empty(),
        "not in the README's layout: {missing:?}"
    );
}

/// `--help` names every format read, by its usual extension.
#[test]
fn the_help_names_every_format() {
    use facetvis::surface::format::Format;
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_facetvis"))
        .args(["masking", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    let missing: Vec<&str> = Format::ALL
        .iter()
        .map(|f| f.extensions()[0])
        .filter(|e| !help.contains(&format!(".{e}")))
        .collect();
    assert!(missing.is_empty(), "--help names no .{missing:?} files");
}
