//! `seampilot calibrate-tcp` and `monte-carlo --procedure tcp` print the
//! fields the issue names, with the simulator's truth.

use serde_json::Value;

fn run(args: &[&str]) -> Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
        // A saved calibration is archived in the data folder's history: not the user's.
        .env("SEAMPILOT_DATA", env!("CARGO_TARGET_TMPDIR"))
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("json")
}

fn arr(v: &Value, n: usize) -> Vec<f64> {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    assert_eq!(a.len(), n, "{v}");
    a.iter().map(|x| x.as_f64().expect("number")).collect()
}

#[test]
fn calibrate_tcp_json_has_the_named_fields() {
    for method in ["paper", "best"] {
        let v = run(&[
            "calibrate-tcp",
            "--scenario",
            "paper",
            "--method",
            method,
            "--seed",
            "3",
            "--json",
        ]);
        assert_eq!(v["method"], method);
        let assumed = arr(&v["assumed_tool"], 6);
        let calibrated = arr(&v["calibrated_tool"], 6);
        let truth = arr(&v["true_tool"], 6);
        assert_eq!(assumed, vec![0.0, 0.0, 250.0, 0.0, 0.0, 0.0]);
        assert_eq!(truth, vec![0.8, -0.5, 251.2, 0.0, 0.0, 0.0]);
        let sigma = arr(&v["predicted_sigma_um"], 3);
        // Within 4σ of the truth on every component.
        for i in 0..3 {
            let e_um = (calibrated[i] - truth[i]) * 1e3;
            assert!(
                e_um.abs() < 4.0 * sigma[i],
                "{method}: error {e_um} µm, σ {}",
                sigma[i]
            );
        }
        let its = v["iterations"].as_array().expect("iterations");
        assert!(!its.is_empty());
        arr(&its[0]["V_um"], 3);
        assert!(v["moves"].as_u64().expect("moves") > 10);
        assert!(v["robot_time_s"].as_f64().expect("time") > 1.0);
        assert!(v["verification"]["pass"].is_boolean());
        arr(&v["verification"]["max_abs_um"], 3);
    }
}

#[test]
fn monte_carlo_json_has_the_named_fields() {
    let v = run(&[
        "monte-carlo",
        "--scenario",
        "paper",
        "--procedure",
        "tcp",
        "--method",
        "paper",
        "--runs",
        "12",
        "--json",
    ]);
    assert_eq!(v["runs"], 12);
    arr(&v["sigma_um"], 3);
    arr(&v["predicted_sigma_um"], 3);
    arr(&v["mean_error_um"], 3);
}

#[test]
fn calibrate_tcp_text_report_and_bad_input() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(["calibrate-tcp", "--scenario", "paper", "--method", "paper"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for want in [
        "Sensor TCP calibration — paper method",
        "calibrated",
        "predicted 1σ",
        "verification",
    ] {
        assert!(text.contains(want), "{want}: {text}");
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args([
            "calibrate-tcp",
            "--scenario",
            "paper",
            "--method",
            "fastest",
        ])
        .output()
        .expect("runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("fastest"));
}

#[test]
fn calibrate_tcp_saves_the_tool_with_its_record_and_export_reads_it() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("sensor.tool.json");
    let out_s = out.to_str().expect("utf-8");
    let v = run(&[
        "calibrate-tcp",
        "--scenario",
        "paper",
        "--method",
        "paper",
        "--no-verify",
        "--seed",
        "5",
        "--out",
        out_s,
        "--json",
    ]);
    let f = seampilot::files::tool::ToolFile::load(&out).expect("a valid tool file");
    assert_eq!(f.kind, Some(seampilot::backend::ToolKind::Sensor));
    let calibrated = arr(&v["calibrated_tool"], 6);
    for i in 0..6 {
        assert!((f.trans[i] - calibrated[i]).abs() < 1e-9, "{:?}", f.trans);
    }
    let rec = f.calibration.expect("calibration record");
    assert_eq!(rec.method, "sensor-tcp/paper");
    assert_eq!(rec.cell, "paper");
    assert_eq!(rec.assumed.to_vec(), vec![0.0, 0.0, 250.0, 0.0, 0.0, 0.0]);
    let sigma = arr(&v["predicted_sigma_um"], 3);
    assert_eq!(rec.sigma_um.to_vec(), sigma);
    // The saved file is what `export` takes.
    let exported = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(["export", "--format", "vplus", out_s])
        .output()
        .expect("runs");
    assert!(
        exported.status.success(),
        "{}",
        String::from_utf8_lossy(&exported.stderr)
    );
}
