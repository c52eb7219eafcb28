//! The layering of docs/ARCHITECTURE.md, checked on the source: a top-level module of `src/`
//! names (`crate::OTHER`, in a `use`, a path or a doc link) only modules below it in `LAYERS`,
//! outside `#[cfg(test)]` blocks. A new import that runs the other way fails here, with the
//! file that makes it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Lowest first; a module may use the ones before it. Same-layer modules may not use each other.
const LAYERS: &[&[&str]] = &[
    &["num", "output"],
    &["design"],
    &["geometry"],
    &["field", "chem", "control"],
    &["body"],
    &["sim"],
    &["fit", "mold"],
    &["report"],
    &["pipeline"],
    &["scorecard", "study"],
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The text without its `#[cfg(test)] … { … }` blocks (brace matching).
fn strip_tests(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(k) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..k]);
        let Some(open) = rest[k..].find('{') else {
            return out;
        };
        let mut depth = 0;
        let mut end = rest.len();
        for (i, c) in rest[k + open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + open + i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// The modules each file of `module` names: `crate::x` and `use crate::{x, …}`.
fn named(text: &str) -> Vec<String> {
    let mut names = Vec::new();
    let bytes = text.as_bytes();
    let mut at = 0;
    while let Some(k) = text[at..].find("crate::") {
        let start = at + k + "crate::".len();
        let before = text[..at + k].chars().next_back();
        at = start;
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        if bytes.get(start) == Some(&b'{') {
            let end = text[start..].find('}').map_or(text.len(), |e| start + e);
            for part in text[start + 1..end].split(',') {
                let name: String = part
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                names.push(name);
            }
        } else {
            let name: String = text[start..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            names.push(name);
        }
    }
    names
}

#[test]
fn imports_run_one_way() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let layer: BTreeMap<&str, usize> = LAYERS
        .iter()
        .enumerate()
        .flat_map(|(k, ms)| ms.iter().map(move |m| (*m, k)))
        .collect();
    let mut modules = Vec::new();
    for entry in std::fs::read_dir(&src).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if name == "lib" || name == "main" {
            continue;
        }
        modules.push((name, p));
    }
    let mut wrong = Vec::new();
    for (name, path) in &modules {
        let Some(&own) = layer.get(name.as_str()) else {
            wrong.push(format!("src/{name}: not in LAYERS (docs/ARCHITECTURE.md)"));
            continue;
        };
        let mut files = Vec::new();
        if path.is_dir() {
            rust_files(path, &mut files);
        } else {
            files.push(path.clone());
        }
        for f in files {
            let text = strip_tests(&std::fs::read_to_string(&f).unwrap());
            for other in named(&text) {
                if other == *name {
                    continue;
                }
                match layer.get(other.as_str()) {
                    Some(&k) if k < own => {}
                    Some(_) => wrong.push(format!(
                        "{} names crate::{other}, which is not below {name}",
                        f.strip_prefix(&src).unwrap().display()
                    )),
                    None => {}
                }
            }
        }
    }
    wrong.sort();
    wrong.dedup();
    assert!(
        wrong.is_empty(),
        "imports against the layering:\n{}",
        wrong.join("\n")
    );
}

/// The check itself: a made-up upward import is found, and test blocks are ignored.
#[test]
fn the_check_finds_an_upward_import() {
    let text = "use crate::sim::SimResult;\nuse crate::{design, field::X};\n\
                #[cfg(test)]\nmod tests { use crate::report; }\n";
    let names = named(&strip_tests(text));
    assert_eq!(names, ["sim", "design", "field"]);
}
