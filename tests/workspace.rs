//! The RX90's real workspace (SPEC §1's ranges in the V+ convention) and the
//! one motion planner: procedures at placements nobody chose.
//!
//! - The awkward shipped cell: the paper method fits its tilt about yA to the
//!   placement (a smaller symmetric angle, said in the report) and still
//!   calibrates to the truth.
//! - Seeded random placements across the table (`workspace-sweep --random`):
//!   every run ends ok or is refused before the procedure moves the robot —
//!   none fails part way — and every comfortable placement is ok.
//! - A seam whose tangent turns 350° (more than J6 can follow from where it
//!   starts) is taught to its end through re-configurations that the journal
//!   records, and replayed through the same.
//! - `--from-here` over the simulated controller on a pty, with no scenario:
//!   the operator jogs the sensor to the seam, the calibration starts there.

mod support {
    pub mod device;
    pub mod scenarios;
}

use std::process::Command;

use serde_json::Value;

use seampilot::backend::procedure::RecordingContext;
use seampilot::backend::tcp::{TcpMethod, TcpParams, calibrate_tcp};
use seampilot::backend::{Cell, ToolKind};
use seampilot::sim::monte_carlo::operator_to;
use seampilot::sim::{Scenario, SimCell, TimeMode};

use support::device::SimDevice;
use support::scenarios::{NoisePreset, shipped};

fn at_calibration_start(s: Scenario) -> (SimCell, Cell) {
    let sim = SimCell::new(s, TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = cell.layout.calibration_start;
    operator_to(&mut cell, ToolKind::Sensor, start, "calibration start").expect("start");
    (sim, cell)
}

fn seampilot(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args(args)
        .output()
        .expect("seampilot runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_awkward_cell_calibrates_with_a_fitted_tilt_that_the_report_names() {
    let (_sim, mut cell) = at_calibration_start(shipped("awkward.toml", NoisePreset::None));
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let p = TcpParams {
        method: TcpMethod::Paper,
        verify: false,
        ..TcpParams::default()
    };
    let r = calibrate_tcp(&mut cell, &mut ctx, &p).unwrap_or_else(|e| panic!("{e}"));
    let pre = r.preflight.as_ref().expect("a pre-flight check");
    assert!(
        pre.adaptations.iter().any(|a| a.contains("yA")),
        "{:?}",
        pre.adaptations
    );
    let used = r.params.theta_deg;
    assert!(used[1] < 28.0 && used[1] >= 14.0, "{used:?}");
    // The error table is the one of the angles used (eq. 7 at θ = used).
    let table = seampilot::backend::tcp::error_table::error_table(
        &seampilot::backend::tcp::error_table::ErrorTableParams {
            alpha_deg: 50.0,
            theta_deg: used,
            robot_um: p.robot_um,
            sensor_um: p.sensor_um,
            ..seampilot::backend::tcp::error_table::ErrorTableParams::default()
        },
    );
    assert_eq!(r.error_table, table);
    // Noise-free: the calibrated tool is the true one.
    let err = r.error_um.expect("truth");
    assert!(err.iter().all(|e| e.abs() < 5.0), "{err:?}");
}

#[test]
fn seeded_random_placements_end_ok_or_are_refused_up_front() {
    for procedure in ["tcp", "teach"] {
        let (ok, out, err) = seampilot(&[
            "workspace-sweep",
            "--procedure",
            procedure,
            "--random",
            "6",
            "--seed",
            "11",
            "--json",
        ]);
        assert!(ok, "{err}");
        let v: Value = serde_json::from_str(&out).expect("json");
        assert_eq!(v["placements"], 6);
        assert_eq!(v["failed"], 0, "{procedure}: {v:#}");
        assert_eq!(v["comfortable"], v["comfortable_ok"], "{procedure}: {v:#}");
        let total = v["ok"].as_u64().unwrap_or(0) + v["refused"].as_u64().unwrap_or(0);
        assert_eq!(total, 6);
    }
}

#[test]
fn a_wrist_out_of_turns_mid_seam_is_reconfigured_and_journalled() {
    use seampilot::backend::devices::MoveRequest;
    use seampilot::backend::teach::{TeachParams, journal, teach};
    // A loop seam (its tangent turns 350°) with the sensor put at its start
    // by hand in the wrist's last turn of J6: following the seam runs J6 into
    // its ±270° limit part way. Teaching must back off, turn the wrist in
    // joint space and go on — and say so in the journal.
    let text = r#"
name = "loop"
seed = 3
[noise]
preset = "none"
[sensor_tool]
assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]
true    = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]
[[workpiece]]
kind = "arc"
name = "loop"
frame = [600.0, 0.0, -200.0, 0.0, 0.0, 0.0]
radius = 60.0
angle_deg = 350.0
"#;
    let seam_mm = 60.0 * 350.0_f64.to_radians();
    let mut reconfigured = 0;
    for end in [1.0_f64, -1.0] {
        let sim = SimCell::new(
            Scenario::from_str_at(text, "loop.toml", None).expect("valid"),
            TimeMode::Virtual,
        );
        let mut cell = sim.cell();
        cell.use_tool(ToolKind::Sensor).expect("tool");
        let start = cell.layout.teach_start.expect("teach start");
        let state = cell.robot.state().expect("state");
        let model = cell.robot.model().clone();
        let flange = start * state.tool.inverse();
        // The solution with J6 furthest toward one end of its range.
        let q = model
            .inverse_all(&flange, &state.joints)
            .expect("reachable")
            .into_iter()
            .max_by(|a, b| (end * a[5]).total_cmp(&(end * b[5])))
            .expect("a solution");
        assert!(q[5].abs() > 90.0, "{q:?}");
        let mut req = MoveRequest::to_joints(start, q, 100.0);
        req.origin = seampilot::backend::devices::MoveOrigin::Operator;
        cell.robot.move_to(&req).expect("the operator's move");
        let dir = tempfile::tempdir().expect("tempdir");
        let journal_path = dir.path().join("loop.journal.jsonl");
        let p = TeachParams {
            journal: Some(journal_path.clone()),
            ..TeachParams::best(2.0)
        };
        let mut ctx = RecordingContext::quiet(cell.stop.clone());
        let r = teach(&mut cell, &mut ctx, &p).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            r.length_mm > seam_mm - 10.0,
            "J6 from {:.0}°: taught {:.1} of {seam_mm:.1} mm, ended {:?}: {}",
            q[5],
            r.length_mm,
            r.ended,
            r.end_message
        );
        let a = r.accuracy.expect("truth");
        assert!(a.max_um < 50.0, "{a:?}");
        let rec = journal::recover(&journal_path).expect("journal");
        assert_eq!(rec.points.len(), r.raw.len());
        for m in &rec.manoeuvres {
            assert!(m.before_location > 0 && m.before_location <= rec.points.len());
            assert!(model.within_limits(&m.joints));
        }
        reconfigured += rec.manoeuvres.len();
    }
    assert!(
        reconfigured > 0,
        "from one end of J6's range a 350° turn must run into the other"
    );
}

#[test]
fn calibrate_from_here_over_the_line_with_no_scenario() {
    let dev = SimDevice::start("paper");
    // Without a scenario the cell's layout has no start pose: refused, and
    // the message says how to start where the robot is.
    let (ok, _, err) = seampilot(&["calibrate-tcp", "--port", &dev.port, "--json"]);
    assert!(!ok && err.contains("--from-here"), "{err}");
    // The operator jogs the sensor over the seam (a little off, as by hand)…
    let (ok, _, err) = seampilot(&[
        "sense",
        "--port",
        &dev.port,
        "--at",
        "trans(600,0,-200,0,0,0):rx(180):trans(0.5,1,-2)",
    ]);
    assert!(ok, "{err}");
    // …and calibrates from there.
    let (ok, out, err) = seampilot(&[
        "calibrate-tcp",
        "--port",
        &dev.port,
        "--from-here",
        "--no-verify",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).expect("json");
    let tool: Vec<f64> = v["calibrated_tool"]
        .as_array()
        .expect("tool")
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    let sigma: Vec<f64> = v["predicted_sigma_um"]
        .as_array()
        .expect("sigma")
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    // The paper cell's true sensor tool (assets/scenarios/paper.toml).
    let truth = [0.8, -0.5, 251.2];
    for i in 0..3 {
        let err_um = (tool[i] - truth[i]).abs() * 1e3;
        assert!(
            err_um <= 4.0 * sigma[i] + 10.0,
            "component {i}: {err_um:.1} µm off, σ {:.1} µm",
            sigma[i]
        );
    }
}

#[test]
fn a_focus_calibration_keeps_its_configuration_where_the_way_into_a_better_one_is_refused() {
    // The analyzer 400 mm out and 350 mm to the side, 500 mm below the
    // shoulder: the posture with the most room reaches over the robot's
    // shoulder, and the joint-space transfer into it would take the TCP
    // above the workspace box. The guard refuses that before anything moves;
    // the calibration keeps the configuration the arm is in and finishes.
    let mut sc = shipped("paper.toml", NoisePreset::None);
    sc.workpieces.clear();
    sc.start = seampilot::sim::scenario::StartPoses::default();
    sc.analyzer.as_mut().expect("an analyzer").frame =
        seampilot::geometry::Location::trans(400.0, 350.0, -500.0, 90.0, 0.0, 0.0);
    let p = seampilot::backend::focus::FocusParams::default();
    let r = seampilot::sim::monte_carlo::focus_on_sim(sc, 1, &p).unwrap_or_else(|e| panic!("{e}"));
    let err = r.error_um.expect("truth");
    assert!(err.iter().all(|e| e.abs() < 20.0), "{err:?}");
}
