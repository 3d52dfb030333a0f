//! The layering of ARCHITECTURE.md, checked on the source: a module of `src/` may use only
//! modules at or below its own level. A `use crate::X` (or a `crate::X::…` path anywhere in the
//! code) that points upward fails this test with the file and line.

use std::path::{Path, PathBuf};

/// The library's top-level modules, lowest first (ARCHITECTURE.md, "Layers").
const LAYERS: [&str; 17] = [
    "cpu",
    "error",
    "image",
    "io",
    "environment",
    "sh",
    "geometry",
    "material",
    "light",
    "lighting",
    "scene",
    "basis",
    "render",
    "relight",
    "trade",
    "demo",
    "view",
];

fn level(module: &str) -> Option<usize> {
    LAYERS.iter().position(|m| *m == module)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level module a file of `src/` belongs to (`None` for lib.rs, main.rs, commands/).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let relative = file.strip_prefix(src).unwrap();
    let first = relative.components().next()?.as_os_str().to_str()?;
    let name = first.strip_suffix(".rs").unwrap_or(first);
    level(name).map(|_| name.to_string())
}

/// Every module named right after `crate::` on a line.
fn crate_paths(line: &str) -> Vec<&str> {
    line.match_indices("crate::")
        .filter(|(i, _)| {
            // `relight::crate::` cannot occur; skip `$crate::` in macros.
            !line[..*i].ends_with('$')
        })
        .map(|(i, m)| {
            let rest = &line[i + m.len()..];
            let end = rest
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .collect()
}

/// The crate root's re-exports (`pub use module::{A, B};` in lib.rs): item name → its module.
fn root_reexports() -> Vec<(String, String)> {
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/lib.rs")).unwrap();
    let mut out = Vec::new();
    for line in lib.lines() {
        let Some(rest) = line.strip_prefix("pub use ") else {
            continue;
        };
        let (module, items) = rest.split_once("::").unwrap();
        let items = items
            .trim_end_matches(';')
            .trim_matches(|c| c == '{' || c == '}');
        for item in items.split(',') {
            let name = item.trim().rsplit("::").next().unwrap().to_string();
            out.push((name, module.to_string()));
        }
    }
    out
}

#[test]
fn no_module_uses_a_module_above_it() {
    let src = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/src"));
    let reexports = root_reexports();
    assert!(
        reexports.iter().any(|(n, m)| n == "Rig" && m == "lighting"),
        "{reexports:?}"
    );
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut upward = Vec::new();
    let mut checked = 0;
    for file in &files {
        let Some(module) = module_of(&src, file) else {
            continue;
        };
        let own = level(&module).unwrap();
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            for used in crate_paths(line) {
                checked += 1;
                let used = reexports
                    .iter()
                    .find(|(name, _)| name == used)
                    .map_or(used, |(_, module)| module.as_str());
                match level(used) {
                    Some(l) if l > own => upward.push(format!(
                        "{}:{}: `{module}` uses `{used}`, a layer above it",
                        file.strip_prefix(&src).unwrap().display(),
                        n + 1
                    )),
                    Some(_) => {}
                    None => upward.push(format!(
                        "{}:{}: `crate::{used}` is not in the list of layers",
                        file.display(),
                        n + 1
                    )),
                }
            }
        }
    }
    assert!(
        checked > 100,
        "only {checked} crate paths found: is the scan broken?"
    );
    assert!(upward.is_empty(), "{}", upward.join("\n"));
}

#[test]
fn every_top_level_module_has_a_layer() {
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/lib.rs")).unwrap();
    let modules: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    assert_eq!(modules.len(), LAYERS.len(), "{modules:?}");
    for m in modules {
        assert!(level(m).is_some(), "`{m}` has no layer in LAYERS");
    }
}
