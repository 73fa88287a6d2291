//! `seampilot report` (issue 16, item 4): one self-contained HTML file, parsed
//! here as XML (it is written as well-formed XHTML): no network reference, the
//! plots inline SVG, print CSS for A4, and every section the issue names with
//! the record's own numbers.

use std::path::Path;
use std::process::Command;

use quick_xml::Reader;
use quick_xml::events::Event;

fn seampilot(data: &Path, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
        .env("SEAMPILOT_DATA", data)
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// What the parse found: element names in order, all text, attributes.
struct Parsed {
    elements: Vec<String>,
    text: String,
    attributes: Vec<(String, String)>,
}

fn parse(html: &str) -> Parsed {
    let mut r = Reader::from_str(html);
    r.config_mut().check_end_names = true;
    let mut p = Parsed {
        elements: Vec::new(),
        text: String::new(),
        attributes: Vec::new(),
    };
    loop {
        match r.read_event() {
            Ok(Event::Eof) => return p,
            Ok(Event::Start(e) | Event::Empty(e)) => {
                p.elements
                    .push(String::from_utf8_lossy(e.name().as_ref()).into_owned());
                for a in e.attributes() {
                    let a = a.expect("a well-formed attribute");
                    p.attributes.push((
                        String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                        String::from_utf8_lossy(&a.value).into_owned(),
                    ));
                }
            }
            Ok(Event::Text(t)) => {
                p.text.push_str(&String::from_utf8_lossy(&t));
                p.text.push(' ');
            }
            Ok(_) => {}
            Err(e) => panic!("not well-formed at {}: {e}", r.buffer_position()),
        }
    }
}

fn calibrate(data: &Path, dir: &Path, what: &str, seed: &str) -> std::path::PathBuf {
    let out = dir.join(format!("{what}{seed}.tool.json"));
    let mut args = vec![what, "--scenario", "paper", "--seed", seed, "--out"];
    args.push(out.to_str().expect("utf-8"));
    if what == "calibrate-focus" {
        args.push("--skip-sensor");
    }
    let (ok, _, err) = seampilot(data, &args);
    assert!(ok, "{err}");
    out
}

#[test]
fn a_sensor_report_has_every_section_and_no_network() {
    let data = tempfile::tempdir().expect("temp dir");
    let dir = tempfile::tempdir().expect("temp dir");
    calibrate(data.path(), dir.path(), "calibrate-tcp", "5");
    let tool = calibrate(data.path(), dir.path(), "calibrate-tcp", "6");
    let html_path = dir.path().join("report.html");
    let (ok, out, err) = seampilot(
        data.path(),
        &[
            "report",
            tool.to_str().expect("utf-8"),
            "-o",
            html_path.to_str().expect("utf-8"),
        ],
    );
    assert!(ok, "{err}");
    assert!(
        out.contains("report of the sensor-tcp/best calibration"),
        "{out}"
    );
    let html = std::fs::read_to_string(&html_path).expect("reads");
    assert!(html.starts_with("<!DOCTYPE html>"));
    let p = parse(&html);
    for section in [
        "Calibration report — sensor TCP",
        "The tool before and after",
        "Error table (eq. 7",
        "Verification (Fig. 4)",
        "History of this tool on paper",
        "Sign-off",
        "Signature",
    ] {
        assert!(p.text.contains(section), "no `{section}`");
    }
    // The record's numbers: the calibrated tool to 4 decimals.
    let t = seampilot::files::tool::ToolFile::load(&tool).expect("loads");
    assert!(
        p.text.contains(&format!("{:.4}", t.trans[2])),
        "the calibrated z"
    );
    // Inline SVG: 3 verification plots and 3 history plots.
    let svgs = p.elements.iter().filter(|e| *e == "svg").count();
    assert_eq!(svgs, 6, "{svgs} plots");
    // Self-contained: nothing fetched.
    for (k, v) in &p.attributes {
        assert!(
            !(matches!(k.as_str(), "src" | "href") || v.contains("http") && k != "xmlns"),
            "{k}={v}"
        );
    }
    assert!(
        !p.elements
            .iter()
            .any(|e| matches!(e.as_str(), "script" | "link" | "img"))
    );
    // Printable on A4.
    assert!(html.contains("@page { size: A4;"));
}

#[test]
fn a_focus_report_shows_its_caustics() {
    let data = tempfile::tempdir().expect("temp dir");
    let dir = tempfile::tempdir().expect("temp dir");
    let tool = calibrate(data.path(), dir.path(), "calibrate-focus", "5");
    let html_path = dir.path().join("focus.html");
    // From its history entry this time.
    let entry = std::fs::read_dir(data.path().join("history"))
        .expect("a history")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .next()
        .expect("one entry");
    let (ok, _, err) = seampilot(
        data.path(),
        &[
            "report",
            entry.to_str().expect("utf-8"),
            "-o",
            html_path.to_str().expect("utf-8"),
        ],
    );
    assert!(ok, "{err}");
    let p = parse(&std::fs::read_to_string(&html_path).expect("reads"));
    let t = seampilot::files::tool::ToolFile::load(&tool).expect("loads");
    let caustics = t.calibration.expect("record").caustics;
    assert!(p.text.contains("Caustics (ISO 11146"));
    let titles = p.text.matches("caustic ").count();
    assert!(titles >= caustics.len(), "a plot per caustic");
    assert!(p.text.contains(&format!("{:.1}", caustics[0].fit.d0_um)));
    assert!(p.text.contains("first calibration of this tool"));
}

#[test]
fn a_tool_file_without_a_record_is_refused() {
    let data = tempfile::tempdir().expect("temp dir");
    let dir = tempfile::tempdir().expect("temp dir");
    let f = dir.path().join("plain.tool.json");
    seampilot::files::tool::ToolFile::new(
        "plain",
        None,
        &seampilot::geometry::Location::identity(),
    )
    .save(&f)
    .expect("saves");
    let out = dir.path().join("r.html");
    let (ok, _, err) = seampilot(
        data.path(),
        &[
            "report",
            f.to_str().expect("utf-8"),
            "-o",
            out.to_str().expect("utf-8"),
        ],
    );
    assert!(!ok && err.contains("field `calibration`"), "{err}");
    assert!(!out.exists());
}

/// XML 1.0's `Char` production (what Chromium's XHTML parser checks; the
/// parse above does not).
fn xml_char(c: char) -> bool {
    matches!(c, '\t' | '\n' | '\r' | '\u{20}'..='\u{d7ff}' | '\u{e000}'..='\u{fffd}' | '\u{10000}'..)
}

/// Issue 26, case 3: a method or cell name holding U+0001, ESC, U+FFFE or
/// U+FFFF made a report no XML parser takes. Every field goes through one
/// escaping function that replaces what XML does not allow.
#[test]
fn a_report_stays_well_formed_with_control_characters_in_its_names() {
    let data = tempfile::tempdir().expect("temp dir");
    let dir = tempfile::tempdir().expect("temp dir");
    let tool = calibrate(data.path(), dir.path(), "calibrate-tcp", "5");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&tool).expect("reads")).expect("json");
    let hostile = "cell\u{1}\u{1b}[31m\u{fffe}\u{ffff}<b>&\"'";
    v["calibration"]["cell"] = hostile.into();
    v["name"] = "sensor <b>&\"'\u{ffff}".into();
    let edited = dir.path().join("hostile.tool.json");
    std::fs::write(&edited, serde_json::to_string_pretty(&v).expect("json")).expect("writes");
    let html_path = dir.path().join("hostile.html");
    // An empty history: the report then shows the tool file's own record.
    let fresh = tempfile::tempdir().expect("temp dir");
    let (ok, _, err) = seampilot(
        fresh.path(),
        &[
            "report",
            edited.to_str().expect("utf-8"),
            "-o",
            html_path.to_str().expect("utf-8"),
        ],
    );
    assert!(ok, "{err}");
    let html = std::fs::read_to_string(&html_path).expect("reads");
    let bad: Vec<char> = html.chars().filter(|c| !xml_char(*c)).collect();
    assert!(bad.is_empty(), "not XML characters: {bad:?}");
    let p = parse(&html);
    assert!(!p.elements.iter().any(|e| e == "b"), "markup injected");
    assert!(
        p.text.contains("cell\u{fffd}\u{fffd}[31m"),
        "the name is shown"
    );
}

/// Issue 26, case 1: `report` had no output policy — `-o` over its own
/// record replaced the tool file by HTML, an existing report was replaced
/// without `--force`, and as root `-o /dev/null` made the device node a
/// regular file.
#[test]
fn report_obeys_the_output_policy() {
    let data = tempfile::tempdir().expect("temp dir");
    let dir = tempfile::tempdir().expect("temp dir");
    let tool = calibrate(data.path(), dir.path(), "calibrate-tcp", "5");
    let before = std::fs::read(&tool).expect("reads");
    let t = tool.to_str().expect("utf-8");
    for extra in [&[][..], &["--force"][..]] {
        let mut args = vec!["report", t, "-o", t];
        args.extend_from_slice(extra);
        let (ok, _, err) = seampilot(data.path(), &args);
        assert!(
            !ok && err.contains("refusing to write over the record"),
            "{err}"
        );
        assert_eq!(
            std::fs::read(&tool).expect("reads"),
            before,
            "the record kept"
        );
    }
    let old = dir.path().join("old.html");
    std::fs::write(&old, "kept").expect("writes");
    let o = old.to_str().expect("utf-8");
    let (ok, _, err) = seampilot(data.path(), &["report", t, "-o", o]);
    assert!(!ok && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&old).expect("reads"), "kept");
    let (ok, _, err) = seampilot(data.path(), &["report", t, "-o", o, "--force"]);
    assert!(ok, "{err}");
    assert!(
        std::fs::read_to_string(&old)
            .expect("reads")
            .starts_with("<!DOCTYPE html>")
    );
    let (ok, _, err) = seampilot(data.path(), &["report", t, "-o", "/dev/null"]);
    assert!(!ok && err.contains("not a regular file"), "{err}");
    let kind = std::fs::metadata("/dev/null").expect("exists").file_type();
    assert!(!kind.is_file(), "/dev/null is still a device");
}
