//! Imports are never silent (issue 16): every misread a hostile-input probe
//! found, as a test — V+ compounds evaluated whole, frames that are not tools
//! refused as what they are, variables resolved, comma decimals, duplicated
//! and missing components, non-finite and absurd numbers refused with their
//! line — and per importer a set of hostile files (long lines, unicode,
//! 100 000 nested brackets, truncation, `1e999`, `NaN`), each a clear error
//! and no panic. Also 100 000 definitions, picked with a selection.
//!
//! The expected values are worked out by hand in the comments, not by the
//! importers' own conversions.

use seampilot::files::export::{Format, export_tool};
use seampilot::files::import::{ImportError, choose, import_tool, import_tools};
use seampilot::files::tool::ToolFile;
use seampilot::geometry::Location;

fn only(text: &str, format: Format) -> Location {
    match import_tool(text, format, "t") {
        Ok(t) => t.location(),
        Err(e) => panic!("{format}: {e}\n{text}"),
    }
}

fn refused(text: &str, format: Format) -> ImportError {
    match import_tools(text, format) {
        Ok(found) => panic!("{format}: expected a refusal, imported {found:?}\n{text}"),
        Err(e) => e,
    }
}

fn assert_close(got: &Location, want: &Location, what: &str) {
    assert!(
        got.approx_eq(want, 1e-9, 1e-12),
        "{what}: got {got}, want {want}"
    );
}

/// The error's message contains every one of `parts`, and it points at `line`.
fn says(e: &ImportError, line: usize, parts: &[&str]) {
    let m = e.to_string();
    assert_eq!(e.line(), Some(line), "{m}");
    for p in parts {
        assert!(m.contains(p), "`{p}` not in: {m}");
    }
}

// ------------------------------------------------------------------ V+

#[test]
fn vplus_compound_is_evaluated_whole() {
    // Rz(roll)·Rz(15) = Rz(roll + 15): the compound adds 15° to the roll.
    let got = only("TOOL TRANS(1,2,3,10,20,30):RZ(15)\n", Format::Vplus);
    assert_close(
        &got,
        &Location::trans(1.0, 2.0, 3.0, 10.0, 20.0, 45.0),
        "RZ",
    );
    // A translation after a rotation: trans(0,0,100):rx(90):trans(0,0,50)
    // puts the TCP at y = −50 (Rx(90) maps z to −y), z = 100.
    let got = only("DO TOOL TRANS(0,0,100):RX(90):TRANS(0,0,50)", Format::Vplus);
    let want = Location::translation(0.0, 0.0, 100.0)
        * Location::rx(90.0)
        * Location::translation(0.0, 0.0, 50.0);
    assert_close(&got, &want, "chain");
    assert!((got.position() - nalgebra::Vector3::new(0.0, -50.0, 100.0)).norm() < 1e-9);
}

#[test]
fn vplus_tool_names_a_location_set_earlier() {
    let text = "SET gun = TRANS(0,0,200)\nSET other = TRANS(5)\nTOOL gun:RY(90)\n";
    let found = import_tools(text, Format::Vplus).expect("imports");
    assert_eq!(found.len(), 1, "the TOOL line is the tool: {found:?}");
    assert_eq!(found[0].line, 3);
    let want = Location::translation(0.0, 0.0, 200.0) * Location::ry(90.0);
    assert_close(&found[0].location, &want, "gun:ry(90)");
    let e = refused("TOOL gun.2\n", Format::Vplus);
    says(&e, 1, &["`gun.2` is not set in this file"]);
}

#[test]
fn vplus_base_is_not_a_tool() {
    let e = refused("; the fixture\nBASE 100, 0, 0, 90\n", Format::Vplus);
    assert!(matches!(e, ImportError::NotATool { .. }), "{e:?}");
    says(&e, 2, &["`BASE`", "base", "not a tool"]);
}

// ------------------------------------------------------------------ KRL

#[test]
fn krl_base_frames_are_not_tools() {
    let e = refused("$BASE={X 1000,Y 0,Z 0,A 0,B 0,C 0}\n", Format::Krl);
    assert!(matches!(e, ImportError::NotATool { .. }), "{e:?}");
    says(&e, 1, &["`$BASE`", "base frame", "not a tool"]);
    let e = refused(
        "DECL FRAME BASE_DATA[32]\nBASE_DATA[1]={X 900.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n",
        Format::Krl,
    );
    says(&e, 2, &["`BASE_DATA[1]`", "base frame"]);
    // Beside a tool, the base is simply not offered.
    let found = import_tools(
        "$BASE={X 1000,Y 0,Z 0,A 0,B 0,C 0}\n$TOOL={X 0,Y 0,Z 150,A 0,B 0,C 0}\n",
        Format::Krl,
    )
    .expect("the tool");
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].label, "$TOOL");
}

#[test]
fn krl_positions_are_not_tools() {
    let e = refused(
        "DECL E6POS XP1={X 600,Y 0,Z 400,A 0,B 90,C 0,S 2,T 35}\n",
        Format::Krl,
    );
    says(&e, 1, &["`XP1`", "position"]);
}

#[test]
fn krl_duplicate_and_missing_components_are_refused() {
    let e = refused("TOOL_DATA[1]={X 1,X 2,Y 3,Z 0,A 0,B 0,C 0}", Format::Krl);
    says(&e, 1, &["X is given twice"]);
    let e = refused("\nTOOL_DATA[1]={X 1,Y 2,Z 3}", Format::Krl);
    says(&e, 2, &["no A, B, C"]);
}

#[test]
fn krl_variables_are_resolved() {
    let text =
        "DEF prog( )\nDECL FRAME tcp_gun={X 1.5,Y 0,Z 210,A 0,B 90,C 0}\n$TOOL=tcp_gun\nEND\n";
    let found = import_tools(text, Format::Krl).expect("imports");
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!((found[0].label.as_str(), found[0].line), ("$TOOL", 3));
    // KRL A,B,C = (0, 90, 0) is Ry(90), V+ trans(.., 0, 90, 0).
    assert_close(
        &found[0].location,
        &Location::trans(1.5, 0.0, 210.0, 0.0, 90.0, 0.0),
        "$TOOL",
    );
    let found = import_tools("$TOOL=$NULLFRAME\n", Format::Krl).expect("null frame");
    assert_close(&found[0].location, &Location::identity(), "$NULLFRAME");
    let e = refused("DEF p( )\n$TOOL=TOOL_DATA[3]\nEND\n", Format::Krl);
    says(&e, 2, &["`TOOL_DATA[3]` is not defined in this file"]);
}

#[test]
fn krl_comma_decimal_is_refused() {
    let e = refused("TOOL_DATA[1]={X 0,808,Y 0,Z 200,A 0,B 0,C 0}", Format::Krl);
    says(&e, 1, &["comma as decimal point", "X 0,808"]);
}

// ------------------------------------------------------------------ RAPID

#[test]
fn rapid_wobjdata_is_not_a_tool() {
    let text = "MODULE W\n  PERS wobjdata wTable:=[FALSE,TRUE,\"\",[[1000,0,500],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];\nENDMODULE\n";
    let e = refused(text, Format::Rapid);
    assert!(matches!(e, ImportError::NotATool { .. }), "{e:?}");
    says(&e, 2, &["`wTable`", "work object", "not a tool"]);
}

#[test]
fn rapid_names_in_a_tooldata_are_resolved() {
    // orient [cos 45°, 0, 0, sin 45°] is 90° about z.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let text = format!(
        "MODULE T\n  CONST pos gun_at:=[10,0,250];\n  CONST orient gun_rot:=[{h},0,0,{h}];\n  \
         CONST pose gun:=[gun_at,gun_rot];\n  CONST loaddata gun_load:=[2,[0,0,100],[1,0,0,0],0,0,0];\n  \
         PERS tooldata tGun:=[TRUE,gun,gun_load];\nENDMODULE\n"
    );
    let found = import_tools(&text, Format::Rapid).expect("imports");
    assert_eq!((found[0].label.as_str(), found[0].line), ("tGun", 6));
    assert_close(
        &found[0].location,
        &Location::trans(10.0, 0.0, 250.0, 90.0, 0.0, 0.0),
        "tGun",
    );
    // A later assignment in a routine is a second definition: a choice.
    let text = "PERS tooldata tGun:=[TRUE,[[0,0,100],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n\
                PROC setup()\n  tGun := [TRUE,[[0,0,120],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\nENDPROC\n";
    let found = import_tools(text, Format::Rapid).expect("imports");
    let labels: Vec<&str> = found.iter().map(|f| f.label.as_str()).collect();
    assert_eq!(labels, ["tGun (line 1)", "tGun (line 3)"]);
    let e = refused(
        "PERS tooldata t:=[TRUE,[nowhere,[1,0,0,0]],load0];",
        Format::Rapid,
    );
    says(&e, 1, &["`nowhere` is not declared in this module"]);
}

#[test]
fn rapid_deep_brackets_are_an_error_not_a_stack_overflow() {
    let open = "[".repeat(100_000);
    let e = refused(&format!("PERS tooldata t:={open}"), Format::Rapid);
    says(&e, 1, &["nested deeper than"]);
    let balanced = format!("PERS tooldata t:={open}{}];", "]".repeat(100_000));
    let e = refused(&balanced, Format::Rapid);
    says(&e, 1, &["nested deeper than"]);
}

// ------------------------------------------------------------------ URScript

#[test]
fn urscript_variable_then_set_tcp() {
    // 0.2 m along z, rotation vector (0, 0, π/2): 90° about z.
    let text = "def prog():\n  tcp = p[0.0, 0.0, 0.2, 0.0, 0.0, 1.5707963267948966]\n  set_tcp(tcp)\nend\n";
    let found = import_tools(text, Format::Urscript).expect("imports");
    assert_eq!(found[0].line, 3);
    assert_close(
        &found[0].location,
        &Location::trans(0.0, 0.0, 200.0, 90.0, 0.0, 0.0),
        "tcp",
    );
    let text = "global len = 0.15\nlocal gun = p[0, 0, len, 0, 0, 0]\nset_tcp(gun)\n";
    assert_close(
        &only(text, Format::Urscript),
        &Location::translation(0.0, 0.0, 150.0),
        "number variable",
    );
    let e = refused(
        "tcp = get_actual_tcp_pose()\nset_tcp(tcp)\n",
        Format::Urscript,
    );
    says(
        &e,
        2,
        &[
            "get_actual_tcp_pose()",
            "set on line 1",
            "cannot be evaluated",
        ],
    );
    let e = refused("set_tcp(gun)\n", Format::Urscript);
    says(&e, 1, &["`gun` is used before it is set"]);
}

// ------------------------------------------------------------------ FANUC, VAL3

/// A FANUC program of a tool at x = 12.5 mm, as seampilot writes it.
fn fanuc_text() -> String {
    let tool = ToolFile::new("t", None, &Location::trans(12.5, 0.0, 200.0, 0.0, 0.0, 0.0));
    export_tool(&tool, Format::Fanuc).expect("exports")
}

fn fanuc_pos_line(text: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().starts_with("P[1]{"))
        .expect("a P[1]")
        + 1
}

#[test]
fn fanuc_comma_decimal_and_duplicate_are_refused() {
    let text = fanuc_text();
    assert!(text.contains("12.500  mm"), "{text}");
    let line = fanuc_pos_line(&text);
    let e = refused(&text.replace("12.500  mm", "0,808  mm"), Format::Fanuc);
    says(&e, line, &["comma as decimal point", "X =    0,808"]);
    let e = refused(
        &text.replace("12.500  mm,", "12.500  mm,\tX = 1.0 mm,"),
        Format::Fanuc,
    );
    says(&e, line, &["X is given twice"]);
}

/// A VAL3 tool with `attrs` as its value's attributes.
fn val3_text(attrs: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<Database>\n  <Datas>\n    <Data name=\"tGun\" access=\"public\" xsi:type=\"array\" type=\"tool\" size=\"1\">\n      <Value key=\"0\" {attrs} fatherId=\"flange[0]\" />\n    </Data>\n  </Datas>\n</Database>\n"
    )
}

#[test]
fn val3_missing_component_and_broken_quote_are_refused() {
    let good = val3_text("x=\"1\" y=\"2\" z=\"3\" rx=\"0\" ry=\"0\" rz=\"90\"");
    assert_close(
        &only(&good, Format::Val3),
        &Location::trans(1.0, 2.0, 3.0, 90.0, 0.0, 0.0),
        "VAL3",
    );
    let e = refused(
        &val3_text("x=\"1\" y=\"2\" z=\"3\" rx=\"0\" ry=\"0\""),
        Format::Val3,
    );
    says(&e, 5, &["no `rz`"]);
    let e = refused(
        &val3_text("x=\"1\" y=\"1 z=\"3\" rx=\"0\" ry=\"0\" rz=\"0\""),
        Format::Val3,
    );
    says(&e, 5, &["broken quote"]);
    let e = refused(
        "<Data name=\"fTable\" access=\"public\" xsi:type=\"array\" type=\"frame\" size=\"1\">\n  <Value key=\"0\" x=\"1\" />\n</Data>\n",
        Format::Val3,
    );
    says(&e, 1, &["`fTable`", "frame", "not a tool"]);
}

// ------------------------------------------------------------------ every format

/// A tool definition in each importable format with `{V}` for its x (mm;
/// `URScript` in metres) — the one line it is on.
fn templates() -> Vec<(Format, String, usize)> {
    let fanuc = fanuc_text().replace("12.500", "{V}");
    let fanuc_line = fanuc_pos_line(&fanuc);
    vec![
        (Format::Vplus, "TOOL TRANS({V},0,100,0,0,0)\n".into(), 1),
        (
            Format::Krl,
            "TOOL_DATA[1]={X {V},Y 0,Z 100,A 0,B 0,C 0}\n".into(),
            1,
        ),
        (
            Format::Rapid,
            "PERS tooldata t:=[TRUE,[[{V},0,100],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n".into(),
            1,
        ),
        (Format::Urscript, "set_tcp(p[{V},0,0.1,0,0,0])\n".into(), 1),
        (
            Format::Val3,
            val3_text("x=\"{V}\" y=\"0\" z=\"100\" rx=\"0\" ry=\"0\" rz=\"0\""),
            5,
        ),
        (Format::Fanuc, fanuc, fanuc_line),
    ]
}

#[test]
fn non_finite_and_absurd_numbers_are_refused_with_their_line() {
    for (format, template, line) in templates() {
        assert!(
            import_tools(&template.replace("{V}", "1.5"), format).is_ok(),
            "{format}: the template itself imports"
        );
        for bad in ["1e308", "1e999", "NaN", "inf", "-1e6", "12000"] {
            let e = refused(&template.replace("{V}", bad), format);
            assert_eq!(e.line(), Some(line), "{format} {bad}: {e}");
            assert!(
                matches!(e, ImportError::Value { .. } | ImportError::Syntax { .. }),
                "{format} {bad}: {e:?}"
            );
        }
    }
}

/// Hostile files per importer: each an error with a message, or (harmless
/// unicode) a correct import — never a panic or a hang.
#[test]
fn hostile_files_give_clear_errors() {
    let long = "9".repeat(1_000_000);
    let cases: Vec<(Format, String)> = vec![
        (Format::Vplus, format!("TOOL TRANS({long})")),
        (
            Format::Vplus,
            format!("TOOL {}1{}", "(".repeat(100_000), ")".repeat(100_000)),
        ),
        (
            Format::Vplus,
            format!("TOOL TRANS(1{})", "-".repeat(100_000)),
        ),
        (Format::Vplus, "TOOL TRANS(1,2,3,4,5,6,7)".into()),
        (Format::Vplus, "TOOL TRANS(1,2".into()),
        (Format::Vplus, "TOOL TRANS(NaN)".into()),
        (
            Format::Vplus,
            "TOOL TRANS(1,2,3):JOINTS(0,0,0,0,0,0)".into(),
        ),
        (Format::Vplus, "TOOL TRANS(1,2,3)→RZ(5)".into()),
        (
            Format::Krl,
            format!("TOOL_DATA[1]={{X {long},Y 0,Z 0,A 0,B 0,C 0}}"),
        ),
        (Format::Krl, "{".repeat(100_000)),
        (
            Format::Krl,
            format!("$TOOL={}{}", "{".repeat(100_000), "}".repeat(100_000)),
        ),
        (Format::Krl, "TOOL_DATA[1]={X 1,Y 2,Z 3,A 0,B 0,C".into()),
        (
            Format::Krl,
            "TOOL_DATA[1]={X 1,,Y 2,Z 3,A 0,B 0,C 0}".into(),
        ),
        (Format::Krl, "TOOL_DATA[1]={X ü,Y 2,Z 3,A 0,B 0,C 0}".into()),
        (
            Format::Rapid,
            format!("PERS tooldata t:=[TRUE,[[{long},0,0],[1,0,0,0]],[]];"),
        ),
        (
            Format::Rapid,
            "PERS tooldata t:=[TRUE,[[1,0,0],[1,0,0".into(),
        ),
        (
            Format::Rapid,
            "PERS tooldata t:=[TRUE,[[1,0],[1,0,0,0]],[]];".into(),
        ),
        (
            Format::Rapid,
            "PERS tooldata t:=[TRUE,[[1,0,0],[NaN,0,0,0]],[]];".into(),
        ),
        (
            Format::Rapid,
            "PERS tooldata t:=[TRUE,[[1,0,0],[0,0,0,0]],[]];".into(),
        ),
        (
            Format::Rapid,
            "PERS tooldata ü:=[TRUE,[[1,0,0],[1,0,0,0]],[]];".into(),
        ),
        (
            Format::Rapid,
            "PERS tooldata t:=[TRUE,[[1,0,0],[1,0,0,0]]x,[]];".into(),
        ),
        (Format::Urscript, format!("set_tcp(p[{long},0,0,0,0,0])")),
        (
            Format::Urscript,
            format!("set_tcp({}", "p[".repeat(100_000)),
        ),
        (Format::Urscript, "set_tcp(p[0,0,0.1,0,0])".into()),
        (Format::Urscript, "set_tcp(p[0,0,0.1,0,0,nan])".into()),
        (Format::Urscript, "set_tcp(p[0,0,0.1,0,0,7])".into()),
        (Format::Urscript, "set_tcp(p[0,0,0.1,0,0,0é])".into()),
        (
            Format::Val3,
            format!("<Data name=\"t\" type=\"tool\">\n<Value x=\"{long}\" />"),
        ),
        (Format::Val3, "<Data name=\"t\" type=\"tool\"".into()),
        (
            Format::Val3,
            val3_text("x=\"1\" y=\"2\" z=\"3\" rx=\"0\" ry=\"0\" rz=\"NaN\""),
        ),
        (
            Format::Val3,
            val3_text("x=\"1\" y=\"2\" z=\"3\" rx=\"0\" ry=\"0\" rz=\"1e999\""),
        ),
        (
            Format::Val3,
            val3_text("x=\"1\" y=\"2\" z=\"3\" rx=\"0\" ry=\"0\" rz=\"0\" rz=\"1\""),
        ),
        (
            Format::Val3,
            val3_text("x=\"1\" y=\"2\" z=\"3\" rx=\"0\" ry=\"0\" rz=\"ü\""),
        ),
        (
            Format::Fanuc,
            fanuc_text().replace("UTOOL[1]=PR[100]", "UTOOL[1]=PR[7]"),
        ),
        (Format::Fanuc, fanuc_text().replace("P[1]{", "P[2]{")),
        (Format::Fanuc, fanuc_text().replace("R =", "Q =")),
        (Format::Fanuc, fanuc_text().replace("};", "")),
        (Format::Fanuc, fanuc_text().replace("12.500", "NaN")),
        (Format::Fanuc, fanuc_text().replace("12.500", "ü")),
    ];
    for (format, text) in &cases {
        let e = refused(text, *format);
        let m = e.to_string();
        assert!(
            e.line().is_some() && m.len() < 400,
            "{format}: a short message with a line: {m}"
        );
    }
    // Unicode where it is harmless: comments and names are no obstacle.
    let t = only(
        "; Werkzeug für die Naht — 溶接 ✓\nTOOL TRANS(1,2,3) ; ✓\n",
        Format::Vplus,
    );
    assert_close(&t, &Location::translation(1.0, 2.0, 3.0), "V+ unicode");
    let t = only(
        "! Schweißbrenner ✓\nPERS tooldata tBrenner:=[TRUE,[[1,2,3],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]]; ! ✓\n",
        Format::Rapid,
    );
    assert_close(&t, &Location::translation(1.0, 2.0, 3.0), "RAPID unicode");
}

// ------------------------------------------------------------------ size

/// `n` tool definitions in `format`, the `i`-th at x = i / 1000 mm (VAL3 and
/// FANUC files hold one; their readers are linear in the same way).
fn many(format: Format, n: u32) -> String {
    let mut s = String::new();
    for i in 0..n {
        let x = f64::from(i) / 1000.0;
        let line = match format {
            Format::Vplus => format!("SET t{i} = TRANS({x},0,100,0,0,0)\n"),
            Format::Krl => format!("TOOL_DATA[{i}]={{X {x},Y 0,Z 100,A 0,B 0,C 0}}\n"),
            Format::Rapid => format!(
                "PERS tooldata t{i}:=[TRUE,[[{x},0,100],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
            ),
            _ => format!("set_tcp(p[{},0,0.1,0,0,0])\n", x / 1000.0),
        };
        s.push_str(&line);
    }
    s
}

#[test]
fn a_hundred_thousand_definitions_import_and_one_is_selected() {
    const N: u32 = 100_000;
    for (format, label) in [
        (Format::Vplus, "t54321"),
        (Format::Krl, "TOOL_DATA[54321]"),
        (Format::Rapid, "t54321"),
        (Format::Urscript, "set_tcp (line 54322)"),
    ] {
        let text = many(format, N);
        let found = import_tools(&text, format).expect("imports");
        assert_eq!(found.len(), N as usize, "{format}");
        let t = choose(&found, Some(label)).expect("selects");
        assert_eq!(t.line, 54_322, "{format}");
        assert!(
            (t.location.position().x - 54.321).abs() < 1e-9,
            "{format}: {}",
            t.location
        );
        let e = choose(&found, None).expect_err("a choice");
        assert!(e.to_string().contains("more"), "{format}: short list: {e}");
        assert!(e.to_string().len() < 400);
    }
}

// ------------------------------------------------------------------ CLI

fn seampilot(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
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
fn cli_imports_the_compound_and_refuses_with_line_and_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let v2 = dir.path().join("gun.v2");
    std::fs::write(&v2, "TOOL TRANS(1,2,3,10,20,30):RZ(15)\n").expect("writes");
    let out = dir.path().join("gun.tool.json");
    let (v, o) = (v2.to_str().expect("utf-8"), out.to_str().expect("utf-8"));
    let (ok, _, err) = seampilot(&["import", "--format", "vplus", v, "-o", o]);
    assert!(ok, "{err}");
    let t = ToolFile::load(&out).expect("loads");
    assert_close(
        &t.location(),
        &Location::trans(1.0, 2.0, 3.0, 10.0, 20.0, 45.0),
        "CLI",
    );

    let src = dir.path().join("base.src");
    std::fs::write(&src, ";\n$BASE={X 1000,Y 0,Z 0,A 0,B 0,C 0}\n").expect("writes");
    let bad_out = dir.path().join("base.tool.json");
    let s = src.to_str().expect("utf-8");
    let (ok, _, err) = seampilot(&[
        "import",
        "--format",
        "krl",
        s,
        "-o",
        bad_out.to_str().expect("utf-8"),
    ]);
    assert!(!ok);
    assert!(
        err.contains("line 2: `$BASE`") && err.trim_end().ends_with(s),
        "{err}"
    );
    assert!(!bad_out.exists(), "nothing written on a refusal");
}

/// Issue 26, case 5: non-ASCII text — a BOM on the first line, a zero-width
/// space, `é` or `日` next to a name — inserted at every character boundary
/// of each format's template. Each import is the template's value or a
/// refusal naming a line; never a panic (the KRL importer sliced a name by
/// a byte index and panicked on 23 such files).
#[test]
fn unicode_anywhere_in_a_file_is_imported_or_refused_never_a_panic() {
    let inserts = ["\u{feff}", "\u{200b}", "é", "日", "\u{ffff}"];
    let mut files = 0;
    for (format, template, _) in templates() {
        let text = template.replace("{V}", "1.5");
        let want = import_tools(&text, format).expect("the template imports")[0].location;
        let bounds: Vec<usize> = text
            .char_indices()
            .map(|(i, _)| i)
            .chain([text.len()])
            .collect();
        for at in bounds {
            for ins in inserts {
                let mutated = format!("{}{ins}{}", &text[..at], &text[at..]);
                files += 1;
                let got = std::panic::catch_unwind(|| import_tools(&mutated, format))
                    .unwrap_or_else(|_| panic!("{format}: panic on {mutated:?}"));
                match got {
                    Ok(found) => {
                        // Imported: then it must be the template's tool
                        // (the insert was where no value is).
                        let loc = found[0].location;
                        assert!(
                            loc.approx_eq(&want, 1e-9, 1e-12),
                            "{format}: {mutated:?} imported as {loc}, the template is {want}"
                        );
                    }
                    Err(e) => assert!(
                        e.line().is_some() || !e.to_string().is_empty(),
                        "{format}: {mutated:?}: {e:?}"
                    ),
                }
            }
        }
    }
    assert!(files > 1000, "{files} files");
}

/// The KRL cases of the probe: a BOM before the definition and an accented
/// name are read as the controller reads them.
#[test]
fn krl_reads_a_tool_after_a_bom_and_beside_an_accented_name() {
    let want = Location::trans(1.5, 0.0, 100.0, 0.0, 0.0, 0.0);
    let got = only(
        "\u{feff}TOOL_DATA[1]={X 1.5,Y 0,Z 100,A 0,B 0,C 0}\n",
        Format::Krl,
    );
    assert_close(&got, &want, "BOM");
    let _ = import_tools(
        "; outil de soudage é\nTOOL_DATA[1]={X 1.5,Y 0,Z 100,A 0,B 0,C 0}\n",
        Format::Krl,
    )
    .expect("an accented comment");
}
