//! `seampilot calibrate-focus` and `monte-carlo --procedure focus` print the
//! fields the issue names.

use serde_json::Value;

fn run(args: &[&str]) -> Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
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
fn calibrate_focus_json_has_the_named_fields() {
    for method in ["paper", "best"] {
        let v = run(&[
            "calibrate-focus",
            "--scenario",
            "paper",
            "--method",
            method,
            "--seed",
            "5",
            "--json",
        ]);
        assert_eq!(v["method"], method);
        assert_eq!(
            arr(&v["assumed_tool"], 6),
            vec![0.0, 60.0, 300.0, 0.0, 0.0, 0.0]
        );
        let calibrated = arr(&v["calibrated_tool"], 6);
        let truth = arr(&v["true_tool"], 6);
        assert_eq!(truth, vec![0.3, 60.4, 299.1, 0.0, 0.0, 0.0]);
        let sigma = arr(&v["predicted_sigma_um"], 3);
        for i in 0..3 {
            let e_um = (calibrated[i] - truth[i]) * 1e3;
            assert!(
                e_um.abs() < 4.0 * sigma[i],
                "{method}: error {e_um} µm, σ {}",
                sigma[i]
            );
        }
        let c = &v["caustic"];
        assert!(
            (c["d0_um"].as_f64().expect("d0") - 300.0).abs() < 10.0,
            "{c}"
        );
        assert!(
            (c["rayleigh_mm"].as_f64().expect("zR") - 2.658).abs() < 0.1,
            "{c}"
        );
        assert!((c["m2"].as_f64().expect("m2") - 25.0).abs() < 1.5, "{c}");
        assert!(v["moves"].as_u64().expect("moves") > 50);
        assert!(v["robot_time_s"].as_f64().expect("time") > 10.0);
        assert!(v["laser_on_s"].as_f64().expect("laser") > 1.0);
        // The focus in the sensor frame, from the two calibrated tools.
        let t = arr(&v["sensor_to_laser"], 6);
        let want = arr(&v["true_sensor_to_laser"], 6);
        for i in 0..3 {
            assert!((t[i] - want[i]).abs() < 0.3, "{t:?} vs {want:?}");
        }
    }
}

#[test]
fn monte_carlo_focus_json() {
    let v = run(&[
        "monte-carlo",
        "--scenario",
        "paper",
        "--procedure",
        "focus",
        "--method",
        "best",
        "--runs",
        "6",
        "--json",
    ]);
    assert_eq!(v["runs"], 6);
    arr(&v["sigma_um"], 3);
    arr(&v["predicted_sigma_um"], 3);
    arr(&v["mean_error_um"], 3);
}
