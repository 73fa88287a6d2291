//! The crate's layering (docs/architecture.md), read from the source: every
//! `crate::<module>` a file names (outside comments) must be its own layer or
//! one below it. A new arrow upward fails here with the file and line.

use std::path::{Path, PathBuf};

/// The layers, bottom first. A module may name any module at its own rank or
/// below. `sim` sits over `serial` because `seampilot sim-device` emulates a
/// controller with the serial protocol codec; the serial cell never names
/// the simulator.
const LAYERS: [(&str, usize); 11] = [
    ("geometry", 0),
    ("model", 1),
    ("files", 2),
    ("backend", 3),
    ("serial", 4),
    ("sim", 5),
    ("runtime", 6),
    ("ui", 7),
    ("panels", 8),
    ("app", 9),
    ("cli", 10),
];

fn rank(module: &str) -> Option<usize> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|(_, r)| *r)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `crate::<module>` on a line, outside a `//` comment.
fn named_modules(line: &str) -> Vec<&str> {
    let code = line.split("//").next().unwrap_or_default();
    code.match_indices("crate::")
        .filter(|(i, _)| {
            // Not `seampilot_crate::` or `some_crate::`.
            !code[..*i]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_alphanumeric() || c == '_')
        })
        .map(|(i, m)| {
            let rest = &code[i + m.len()..];
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .collect()
}

#[test]
fn no_module_names_a_layer_above_its_own() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut upward = Vec::new();
    let mut checked = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).expect("under src");
        let top = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .unwrap_or_default()
            .trim_end_matches(".rs");
        let Some(own) = rank(top) else {
            // lib.rs and main.rs sit above everything.
            assert!(
                top == "lib" || top == "main",
                "{} is in no layer: add its module to LAYERS and to docs/architecture.md",
                rel.display()
            );
            continue;
        };
        let text = std::fs::read_to_string(file).expect("readable");
        for (n, line) in text.lines().enumerate() {
            for module in named_modules(line) {
                checked += 1;
                match rank(module) {
                    Some(r) if r > own => upward.push(format!(
                        "{}:{}: {top} (layer {own}) names crate::{module} (layer {r})",
                        rel.display(),
                        n + 1
                    )),
                    Some(_) => {}
                    None => upward.push(format!(
                        "{}:{}: crate::{module} is in no layer",
                        rel.display(),
                        n + 1
                    )),
                }
            }
        }
    }
    assert!(
        checked > 500,
        "only {checked} crate paths found: is src there?"
    );
    assert!(upward.is_empty(), "arrows upward:\n{}", upward.join("\n"));
}

#[test]
fn the_check_sees_an_upward_arrow() {
    // The parser the test above relies on, on lines it must read right.
    assert_eq!(
        named_modules("use crate::sim::{Scenario, SimCell};"),
        ["sim"]
    );
    assert_eq!(
        named_modules("    let x = crate::runtime::Backend::spawn(w); // crate::app"),
        ["runtime"]
    );
    assert!(named_modules("//! `crate::backend::motion` moves the robot by it.").is_empty());
    assert!(named_modules("use other_crate::thing;").is_empty());
    assert!(rank("backend") < rank("sim") && rank("ui") < rank("panels"));
}
