//! The command line as the issue specifies it: `teach --json`,
//! `replay --json`, `monte-carlo --procedure teach --json`, `recover --json`,
//! and clear errors for bad input.

use std::process::Command;

use serde_json::Value;

fn seampilot(args: &[&str]) -> (bool, Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
        .output()
        .expect("seampilot runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let v = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (out.status.success(), v, stderr)
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

#[test]
fn teach_then_replay_with_json_out() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("helix.path.json");
    let out_s = out.to_str().expect("utf-8");
    let (ok, v, err) = seampilot(&[
        "teach",
        "--scenario",
        "helix",
        "--sensor-tool",
        "true",
        "--method",
        "best",
        "--step-mm",
        "1",
        "--out",
        out_s,
        "--json",
    ]);
    assert!(ok, "{err}");
    assert_eq!(v["method"], "best");
    let locations = v["locations"].as_array().expect("locations");
    assert!(locations.len() > 30);
    for l in locations {
        assert_eq!(l.as_array().expect("six numbers").len(), 6);
    }
    assert!(num(&v, "moves") > 30.0 && num(&v, "length_mm") > 30.0);
    assert!(num(&v, "robot_time_s") > 5.0);
    assert_eq!(v["ended"], "seam_lost");
    assert!(num(&v["accuracy"], "rms_um") < 40.0, "{v}");
    // The default journal was folded into the saved path and removed.
    assert!(out.exists());
    assert!(!dir.path().join("helix.path.json.journal.jsonl").exists());

    let (ok, r, err) = seampilot(&[
        "replay",
        "--scenario",
        "helix",
        "--sensor-tool",
        "true",
        "--path",
        out_s,
        "--json",
    ]);
    assert!(ok, "{err}");
    let readings = r["readings"].as_array().expect("readings");
    assert_eq!(readings.len(), locations.len());
    for x in readings {
        assert_eq!(x["valid"], true);
        for k in ["ys_um", "zs_um", "rho_deg"] {
            assert!(x[k].is_number(), "{k} in {x}");
        }
    }
    assert!(num(&r, "max_abs_ys_um") > 0.0 && num(&r, "max_abs_zs_um") > 0.0);
    assert_eq!(r["pass"], true, "{r}");
    let (ok, bad, _) = seampilot(&[
        "replay",
        "--scenario",
        "helix",
        "--sensor-tool",
        "true",
        "--path",
        out_s,
        "--offset-mm",
        "0,0.2,0",
        "--json",
    ]);
    // A failing verdict fails the process (exit 3, README), the report still printed.
    assert!(!ok);
    assert_eq!(bad["pass"], false, "{bad}");
    let (ok, laser, err) = seampilot(&[
        "replay",
        "--scenario",
        "helix",
        "--sensor-tool",
        "true",
        "--laser-tool",
        "true",
        "--path",
        out_s,
        "--tool",
        "laser",
        "--json",
    ]);
    assert!(ok, "{err}");
    assert!(num(&laser["focus"], "rms_um") < 120.0, "{laser}");
    assert_eq!(
        laser["focus"]["distance_um"].as_array().map(Vec::len),
        Some(locations.len())
    );
}

#[test]
fn monte_carlo_of_teach() {
    let (ok, v, err) = seampilot(&[
        "monte-carlo",
        "--procedure",
        "teach",
        "--scenario",
        "helix",
        "--method",
        "paper",
        "--step-mm",
        "2",
        "--runs",
        "3",
        "--json",
    ]);
    assert!(ok, "{err}");
    assert_eq!(v["runs"], 3);
    // The paper's method: one stop's noise per location.
    assert!(num(&v, "rms_um") > 60.0 && num(&v, "rms_um") < 120.0, "{v}");
    assert!(num(&v, "max_um") >= num(&v, "rms_um"));
    assert!(num(&v, "moves") > 30.0);
}

#[test]
fn recover_and_bad_input() {
    let dir = tempfile::tempdir().expect("tempdir");
    let j = dir.path().join("a.journal.jsonl");
    let j_s = j.to_str().expect("utf-8");
    let (ok, _, err) = seampilot(&[
        "teach",
        "--scenario",
        "gap",
        "--sensor-tool",
        "true",
        "--journal",
        j_s,
        "--json",
    ]);
    assert!(ok, "{err}");
    let (ok, v, err) = seampilot(&["recover", "--journal", j_s, "--json"]);
    assert!(ok, "{err}");
    assert_eq!(v["complete"], true);
    assert_eq!(v["ended"], "seam_lost");
    assert!(v["warnings"].as_array().expect("list").is_empty());
    // The same journal again: refused, it may hold an unrecovered teach.
    let (ok, _, err) = seampilot(&["teach", "--scenario", "gap", "--journal", j_s]);
    assert!(!ok && err.contains("already exists"), "{err}");
    // A journal cut mid-line: recovered, with a warning on stderr.
    let text = std::fs::read_to_string(&j).expect("journal");
    let cut = dir.path().join("cut.journal.jsonl");
    std::fs::write(&cut, &text[..text.len() - 40]).expect("write");
    let (ok, v, err) = seampilot(&[
        "recover",
        "--journal",
        cut.to_str().expect("utf-8"),
        "--json",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("warning") && err.contains("skipped"), "{err}");
    assert_eq!(v["complete"], false);
    // Bad input names what is wrong.
    let (ok, _, err) = seampilot(&["teach", "--scenario", "nowhere.toml"]);
    assert!(!ok && err.contains("nowhere.toml"), "{err}");
    let (ok, _, err) = seampilot(&["teach", "--scenario", "sine", "--step-mm=0"]);
    assert!(!ok && err.contains("step"), "{err}");
    let (ok, _, err) = seampilot(&["replay", "--scenario", "sine", "--path", j_s]);
    assert!(
        !ok && err.contains("path file") && err.contains(j_s),
        "{err}"
    );
}
