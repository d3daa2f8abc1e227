//! The library's modules import only what the README's table of allowed imports says.
//!
//! Every `crate::module` path in a module's files (in `use` lines and inline paths alike) is
//! an edge; an edge missing from [`ALLOWED`] fails the test, as does a module missing from
//! the table. The table is the README's, row for row.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// Each library module and the modules it may import (besides itself). Keep in step with
/// the README's "Allowed imports" table.
const ALLOWED: &[(&str, &[&str])] = &[
    ("geometry", &[]),
    ("limits", &[]),
    ("sys", &[]),
    ("settings", &["geometry", "sampling"]),
    ("sampling", &["geometry"]),
    ("image", &["limits"]),
    ("accel", &["geometry"]),
    ("camera", &["geometry", "limits", "sampling"]),
    (
        "materials",
        &["geometry", "image", "sampling", "scene", "settings"],
    ),
    (
        "lights",
        &[
            "geometry",
            "image",
            "limits",
            "materials",
            "sampling",
            "scene",
            "settings",
        ],
    ),
    (
        "scene",
        &[
            "accel",
            "camera",
            "film",
            "geometry",
            "image",
            "lights",
            "limits",
            "materials",
            "mitsuba",
            "sampling",
            "settings",
        ],
    ),
    (
        "mitsuba",
        &[
            "lights",
            "materials",
            "output",
            "sampling",
            "scene",
            "settings",
        ],
    ),
    (
        "integrator",
        &[
            "geometry",
            "lights",
            "materials",
            "sampling",
            "scene",
            "settings",
        ],
    ),
    ("film", &["geometry", "integrator", "limits"]),
    ("output", &["film", "geometry", "limits", "sampling"]),
    (
        "render",
        &[
            "film",
            "geometry",
            "integrator",
            "sampling",
            "scene",
            "settings",
        ],
    ),
    ("sky", &["output"]),
];

/// Modules above the render loop (stiff checks, tools, the CLI): they may import any module.
const TOP: &[&str] = &["check", "tools", "cli"];

/// These edges the README forbids by name; they stay out of the table.
const FORBIDDEN: &[(&str, &str)] = &[
    ("scene", "integrator"),
    ("lights", "accel"),
    ("render", "accel"),
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The library's modules: the `mod` lines of lib.rs. Other files under `src/` belong to the
/// binary, which sits above everything.
fn library_modules(src: &Path) -> BTreeSet<String> {
    let lib = fs::read_to_string(src.join("lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| {
            l.trim()
                .strip_prefix("pub mod ")
                .or(l.trim().strip_prefix("mod "))
        })
        .map(|rest| rest.trim_end_matches(';').trim().to_string())
        .collect()
}

/// The library module a file under `src/` belongs to (`None` for the binary's files).
fn module_of(src: &Path, file: &Path, modules: &BTreeSet<String>) -> Option<String> {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    modules.contains(&name).then_some(name)
}

/// Every `crate::name` in `text`, outside `//` comments.
fn imports(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        for (at, _) in code.match_indices("crate::") {
            let before = code[..at].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let name: String = code[at + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.insert(name);
            }
        }
    }
    out
}

fn edges() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules = library_modules(&src);
    assert!(
        modules.contains("scene"),
        "lib.rs lists no modules: {modules:?}"
    );
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let Some(module) = module_of(&src, &f, &modules) else {
            continue;
        };
        let used = imports(&fs::read_to_string(&f).unwrap());
        let entry = map.entry(module.clone()).or_default();
        entry.extend(used.into_iter().filter(|u| *u != module));
    }
    map
}

#[test]
fn every_import_is_allowed_by_the_table() {
    let allowed: BTreeMap<_, _> = ALLOWED.iter().copied().collect();
    let mut bad = Vec::new();
    for (module, used) in edges() {
        if TOP.contains(&module.as_str()) {
            continue;
        }
        let Some(ok) = allowed.get(module.as_str()) else {
            bad.push(format!("module `{module}` is not in the table"));
            continue;
        };
        for u in used {
            if !ok.contains(&u.as_str()) {
                bad.push(format!("{module} → {u}"));
            }
        }
    }
    assert!(bad.is_empty(), "imports outside the table: {bad:?}");
}

#[test]
fn the_table_keeps_the_forbidden_edges_out() {
    for (from, to) in FORBIDDEN {
        let row = ALLOWED.iter().find(|(m, _)| m == from).unwrap();
        assert!(!row.1.contains(to), "{from} → {to} is forbidden");
    }
}

#[test]
fn the_readme_table_is_this_table() {
    let readme = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"));
    let readme = readme.unwrap();
    for (module, ok) in ALLOWED {
        let want = if ok.is_empty() {
            "—".to_string()
        } else {
            ok.join(", ")
        };
        let row = format!("| `{module}` | {want} |");
        assert!(readme.contains(&row), "README lacks the row {row}");
    }
}

#[test]
fn the_scanner_sees_inline_and_use_paths() {
    let text = "use crate::a::X;\nlet y = crate::b::f(); // crate::c\nfoo_crate::d";
    let got: Vec<_> = imports(text).into_iter().collect();
    assert_eq!(got, ["a", "b"]);
}
