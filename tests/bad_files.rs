//! Bad tool and path files get a message naming the field (issue 16, item 5):
//! numbers JSON cannot hold (`NaN`, `Infinity`, `1e999`, as other programs
//! write them), a path of 0 or 1 location, a file another command wrote — and
//! a refused input leaves the output untouched. The files are written inline.

use std::path::Path;

use seampilot::files::FileError;
use seampilot::files::path::PathFile;
use seampilot::files::tool::ToolFile;

const TOOL: &str = r#"{
  "schema": "seampilot.tool",
  "version": 1,
  "name": "gun",
  "kind": "laser",
  "trans": [1.0, 2.0, 250.0, 0.0, 0.0, 0.0],
  "calibration": {
    "method": "laser-focus/best",
    "sigma_um": [20.0, 21.0, 30.0],
    "date": "2026-12-13T14:05:09Z",
    "assumed": [0.0, 0.0, 250.0, 0.0, 0.0, 0.0],
    "cell": "paper"
  }
}"#;

fn point(x: f64, arc: f64) -> String {
    format!(r#"{{ "location": [{x}, 0.0, 300.0, 0.0, 180.0, 0.0], "arc_mm": {arc} }}"#)
}

fn path_text(points: &[String]) -> String {
    format!(
        r#"{{ "schema": "seampilot.path", "version": 1,
  "tool": {{ "name": "sensor", "trans": [0.0, 0.0, 200.0, 0.0, 0.0, 0.0] }},
  "points": [{}],
  "meta": {{ "cell": "paper", "date": "2026-12-13T15:20:00Z", "method": "paper", "step_mm": 1.0 }} }}"#,
        points.join(",")
    )
}

fn invalid(e: FileError) -> (Option<String>, String, String) {
    let shown = e.to_string();
    match e {
        FileError::Invalid { field, message, .. } => (field, message, shown),
        other => panic!("expected an invalid-file error, got {other}"),
    }
}

fn tool_error(text: &str) -> (Option<String>, String, String) {
    invalid(ToolFile::parse(text, "t.tool.json").expect_err("refused"))
}

fn path_error(dir: &Path, text: &str) -> (Option<String>, String, String) {
    let f = dir.join("p.path.json");
    std::fs::write(&f, text).expect("writes");
    invalid(PathFile::load(&f).expect_err("refused"))
}

#[test]
fn the_inline_files_themselves_load() {
    assert!(ToolFile::parse(TOOL, "t").is_ok());
    let dir = tempfile::tempdir().expect("temp dir");
    let f = dir.path().join("p.path.json");
    std::fs::write(&f, path_text(&[point(600.0, 0.0), point(601.0, 1.0)])).expect("writes");
    assert!(PathFile::load(&f).is_ok());
}

#[test]
fn non_finite_numbers_name_their_field() {
    for (from, to, field) in [
        ("[1.0, 2.0, 250.0", "[1.0, NaN, 250.0", "trans[1]"),
        (
            "250.0, 0.0, 0.0, 0.0]",
            "250.0, 0.0, Infinity, 0.0]",
            "trans[4]",
        ),
        (
            "[20.0, 21.0, 30.0]",
            "[20.0, -Infinity, 30.0]",
            "calibration.sigma_um[1]",
        ),
        (
            "[0.0, 0.0, 250.0",
            "[1e999, 0.0, 250.0",
            "calibration.assumed[0]",
        ),
    ] {
        let text = TOOL.replacen(from, to, 1);
        assert_ne!(text, TOOL, "{to}");
        let (f, message, shown) = tool_error(&text);
        assert_eq!(f.as_deref(), Some(field), "{shown}");
        assert!(message.contains("is not a finite number"), "{shown}");
        assert!(shown.ends_with(": t.tool.json"), "{shown}");
    }
    // A NaN in a string field is still refused, not read as text.
    let (f, _, shown) = tool_error(&TOOL.replacen("\"gun\"", "NaN", 1));
    assert_eq!(f.as_deref(), Some("name"), "{shown}");
    let dir = tempfile::tempdir().expect("temp dir");
    let text = path_text(&[point(600.0, 0.0), point(601.0, 1.0)]).replacen("601", "nan", 1);
    let (f, _, shown) = path_error(dir.path(), &text);
    assert_eq!(f.as_deref(), Some("points[1].location[0]"), "{shown}");
}

#[test]
fn a_path_of_zero_or_one_location_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    for points in [vec![], vec![point(600.0, 0.0)]] {
        let n = points.len();
        let (f, message, shown) = path_error(dir.path(), &path_text(&points));
        assert_eq!(f.as_deref(), Some("points"), "{shown}");
        assert!(
            message.contains(&format!("at least 2 locations, found {n}")),
            "{shown}"
        );
    }
}

#[test]
fn a_file_from_another_command_says_what_it_is() {
    let dir = tempfile::tempdir().expect("temp dir");
    // A path given where a tool is wanted, and the other way round.
    let path = path_text(&[point(600.0, 0.0), point(601.0, 1.0)]);
    let (f, message, shown) = tool_error(&path);
    assert_eq!(f.as_deref(), Some("schema"));
    assert!(message.starts_with("this is a taught path file"), "{shown}");
    let (f, message, shown) = path_error(dir.path(), TOOL);
    assert_eq!(f.as_deref(), Some("schema"));
    assert!(message.starts_with("this is a tool file"), "{shown}");
    // A teach journal (JSON lines) where a path is wanted.
    let journal = "{\"schema\":\"seampilot.journal\",\"version\":1}\n{\"index\":0}\n";
    let (f, message, shown) = path_error(dir.path(), journal);
    assert_eq!(f.as_deref(), Some("schema"));
    assert!(
        message.contains("teach journal") && message.contains("recover"),
        "{shown}"
    );
    // A report printed by `--json`.
    let (f, message, shown) = tool_error(r#"{"procedure": "teach", "rms_um": 12.0}"#);
    assert_eq!(f.as_deref(), Some("schema"));
    assert!(message.contains("a report a command printed"), "{shown}");
}

#[test]
fn a_refused_import_or_export_leaves_the_output_as_it_was() {
    let dir = tempfile::tempdir().expect("temp dir");
    let input = dir.path().join("bad.tool.json");
    std::fs::write(
        &input,
        TOOL.replacen("250.0, 0.0, 0.0, 0.0]", "250.0, NaN, 0.0, 0.0]", 1),
    )
    .expect("writes");
    let out = dir.path().join("out.src");
    std::fs::write(&out, "previous\n").expect("writes");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(["export", "--format", "krl"])
        .arg(&input)
        .arg("-o")
        .arg(&out)
        // Replacing is allowed: the bad input itself must leave it as it was.
        .arg("--force")
        .output()
        .expect("runs");
    assert!(!status.status.success());
    let err = String::from_utf8_lossy(&status.stderr);
    assert!(err.contains("field `trans[3]`"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).expect("reads"), "previous\n");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("lists")
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp~"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
