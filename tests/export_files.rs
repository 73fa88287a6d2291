//! Tool files: loading errors name the file and the field; and the
//! `seampilot export` / `seampilot import` commands end to end.

use std::path::{Path, PathBuf};
use std::process::Command;

use seampilot::files::FileError;
use seampilot::files::tool::ToolFile;

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

const GOOD: &str = r#"{
  "schema": "seampilot.tool",
  "version": 1,
  "name": "laser",
  "kind": "laser",
  "trans": [0, 0, 300, 0, 0, 0],
  "calibration": {
    "method": "laser-focus/best",
    "sigma_um": [20, 21, 35],
    "date": "2026-12-13T14:05:09Z",
    "assumed": [0, 0, 301, 0, 0, 0],
    "cell": "paper"
  }
}"#;

/// Write `text` to a file in `dir` and load it; the error text.
fn load_error(dir: &Path, text: &str) -> (String, FileError) {
    let path = dir.join("bad.tool.json");
    std::fs::write(&path, text).expect("writes");
    let e = ToolFile::load(&path).expect_err("must not load");
    (path.display().to_string(), e)
}

fn field_of(e: &FileError) -> Option<&str> {
    match e {
        FileError::Invalid { field, .. } => field.as_deref(),
        _ => None,
    }
}

#[test]
fn a_good_file_loads_and_saves_back_the_same() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("laser.tool.json");
    std::fs::write(&path, GOOD).expect("writes");
    let t = ToolFile::load(&path).expect("loads");
    let again = dir.path().join("again.tool.json");
    t.save(&again).expect("saves");
    assert_eq!(ToolFile::load(&again).expect("reloads"), t);
}

#[test]
fn loading_errors_name_the_file_and_the_field() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cases: &[(&str, &str, &str, &str)] = &[
        // (what is changed, replaced by, the field, a word of the message)
        (
            "\"seampilot.tool\"",
            "\"seampilot.path\"",
            "schema",
            "expected",
        ),
        ("\"version\": 1", "\"version\": 7", "version", "version 7"),
        (
            "\"name\": \"laser\"",
            "\"name\": \"  \"",
            "name",
            "non-empty",
        ),
        (
            "\"kind\": \"laser\"",
            "\"kind\": \"welder\"",
            "kind",
            "variant",
        ),
        (
            "[0, 0, 300, 0, 0, 0]",
            "[0, 0, 300, 0, 0]",
            "trans",
            "length 6",
        ),
        (
            "[0, 0, 300, 0, 0, 0]",
            "[0, 0, 300, 0, \"x\", 0]",
            "trans[4]",
            "invalid type",
        ),
        (
            "[20, 21, 35]",
            "[20, -21, 35]",
            "calibration.sigma_um",
            "negative",
        ),
        (
            "\"2026-12-13T14:05:09Z\"",
            "\"13.12.2026\"",
            "calibration.date",
            "RFC 3339",
        ),
        (
            "\"2026-12-13T14:05:09Z\"",
            "\"2026-02-30T14:05:09Z\"",
            "calibration.date",
            "day out of range",
        ),
        (
            "\"method\": \"laser-focus/best\"",
            "\"method\": \"\"",
            "calibration.method",
            "empty",
        ),
        (
            "\"cell\": \"paper\"",
            "\"cell\": \"\"",
            "calibration.cell",
            "name the cell",
        ),
        (
            "\"cell\": \"paper\"",
            "\"cell\": \"paper\", \"operator\": \"jo\"",
            "calibration.operator",
            "unknown field `operator`",
        ),
    ];
    for (from, to, field, word) in cases {
        assert!(GOOD.contains(from), "{from}");
        let (path, e) = load_error(dir.path(), &GOOD.replace(from, to));
        let message = e.to_string();
        assert_eq!(field_of(&e), Some(*field), "{from} → {to}: {message}");
        assert!(message.contains(&path), "{message} names the file");
        assert!(message.contains(&format!("field `{field}`")), "{message}");
        assert!(message.contains(word), "{message} says `{word}`");
    }
    // A missing field is named in the message (serde reports it at the top level).
    let (path, e) = load_error(
        dir.path(),
        &GOOD.replace("\"trans\": [0, 0, 300, 0, 0, 0],", ""),
    );
    let message = e.to_string();
    assert!(
        message.contains("missing field `trans`") && message.contains(&path),
        "{message}"
    );
    // Not JSON at all.
    let (_, e) = load_error(dir.path(), "schema = \"seampilot.tool\"");
    assert!(e.to_string().contains("not JSON"), "{e}");
    // A file that is not there names itself.
    let e = ToolFile::load(&dir.path().join("nowhere.tool.json")).expect_err("missing");
    assert!(e.to_string().contains("nowhere.tool.json"), "{e}");
}

fn seampilot(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn export_tells_a_tool_from_a_path_and_import_reads_it_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let tool = golden("input.tool.json");
    let path = golden("input.path.json");
    let tool_s = tool.to_str().expect("utf-8");
    let path_s = path.to_str().expect("utf-8");

    // A path file to KRL: the DEF is named after the output file.
    let src = dir.path().join("weld_a.src");
    let (ok, out, err) = seampilot(&[
        "export",
        "--format",
        "krl",
        path_s,
        "-o",
        src.to_str().expect("utf-8"),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("path of 3 locations"), "{out}");
    let text = std::fs::read_to_string(&src).expect("written");
    assert!(
        text.contains("DEF weld_a( )") && text.matches("LIN {").count() == 2,
        "{text}"
    );

    // A tool file to stdout, with a load for RAPID.
    let (ok, out, err) = seampilot(&[
        "export",
        "--format",
        "rapid",
        tool_s,
        "--mass-kg",
        "4.2",
        "--cog-mm",
        "0,-10,80",
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains(",[4.200,[0.000,-10.000,80.000],[1,0,0,0],0,0,0]];"),
        "{out}"
    );
    assert!(!out.contains("LOAD NOT KNOWN"));

    // Back in through import, with its kind.
    let mod_file = dir.path().join("tool.mod");
    std::fs::write(&mod_file, &out).expect("writes");
    let back = dir.path().join("back.tool.json");
    let (ok, out, err) = seampilot(&[
        "import",
        "--format",
        "rapid",
        mod_file.to_str().expect("utf-8"),
        "-o",
        back.to_str().expect("utf-8"),
        "--kind",
        "sensor",
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("imported tSensor_calibrated_2026_12_13 (line"),
        "{out}"
    );
    let t = ToolFile::load(&back).expect("the imported tool loads");
    let original = ToolFile::load(&tool).expect("loads");
    assert_eq!(t.name, "tSensor_calibrated_2026_12_13 from tool.mod");
    assert_eq!(t.kind, Some(seampilot::backend::cell::ToolKind::Sensor));
    assert!(t.location().approx_eq(&original.location(), 0.0006, 1e-5));
}

#[test]
fn cli_errors_name_the_file_and_what_is_wrong() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = dir.path().join("cell.json");
    std::fs::write(
        &scenario,
        r#"{"schema": "seampilot.scenario", "version": 1}"#,
    )
    .expect("writes");
    let s = scenario.to_str().expect("utf-8");
    let (ok, _, err) = seampilot(&["export", "--format", "vplus", s]);
    assert!(!ok);
    assert!(err.contains("field `schema`") && err.contains(s), "{err}");

    let (ok, _, err) = seampilot(&["export", "--format", "gcode", s]);
    assert!(!ok && err.contains("unknown format `gcode`"), "{err}");

    let dat = dir.path().join("config.dat");
    std::fs::write(
        &dat,
        "TOOL_DATA[1]={X 0,Y 0,Z 100,A 0,B 0,C 0}\nTOOL_DATA[2]={X 0,Y 0,Z 200,A 0,B 0,C 0}\n",
    )
    .expect("writes");
    let out = dir.path().join("t.tool.json");
    let (d, o) = (dat.to_str().expect("utf-8"), out.to_str().expect("utf-8"));
    let (ok, _, err) = seampilot(&["import", "--format", "krl", d, "-o", o]);
    assert!(
        !ok && err.contains("--select") && err.contains("TOOL_DATA[2]"),
        "{err}"
    );
    let (ok, _, err) = seampilot(&[
        "import",
        "--format",
        "krl",
        d,
        "-o",
        o,
        "--select",
        "TOOL_DATA[2]",
    ]);
    assert!(ok, "{err}");
    let t = ToolFile::load(&out).expect("loads");
    assert!((t.trans[2] - 200.0).abs() < 1e-12);
}
