//! Issue 23's cells, where procedures failed part way at placements over
//! the whole reach with the whole cell in place, each run again and judged
//! against the simulator's truth; and the guard's keep-outs, which stand in
//! for the cell's parts that a real controller does not know.

mod support {
    pub mod scenarios;
}

use seampilot::backend::devices::{DeviceError, MotionKind, MoveRequest};
use seampilot::backend::focus::{FocusMethod, FocusParams};
use seampilot::backend::guard::SafetyError;
use seampilot::backend::procedure::RecordingContext;
use seampilot::backend::tcp::{TcpMethod, TcpParams};
use seampilot::backend::timing_cal::{TimingParams, calibrate_timing};
use seampilot::backend::{Cell, ToolKind};
use seampilot::geometry::Location;
use seampilot::sim::monte_carlo::{focus_on_sim, operator_to, tcp_on_sim};
use seampilot::sim::{Scenario, SimCell, TimeMode};

use support::scenarios::{NoisePreset, paper};

/// `[x, y, z, yaw, pitch, roll]` (mm, deg) as a location.
fn loc(v: [f64; 6]) -> Location {
    Location::trans(v[0], v[1], v[2], v[3], v[4], v[5])
}

/// The paper's cell without noise, the calibration plates at `plates`.
fn with_plates(plates: [f64; 6]) -> Scenario {
    let mut s = paper(NoisePreset::None);
    let w = s
        .workpieces
        .iter_mut()
        .find(|w| w.name == "calibration plates")
        .expect("the paper's cell has plates");
    w.frame = loc(plates);
    s
}

fn err_um(a: &Location, b: &Location) -> f64 {
    a.distance_mm(b) * 1e3
}

#[test]
fn focus_from_the_plates_to_an_analyzer_whose_direct_joint_move_leaves_the_workspace() {
    // Issue 23, cell 1: the operator's joint move from the plates to the
    // analyzer would take the TCP to z ≈ 1130 mm.
    let mut s = with_plates([0.0, -600.0, -200.0, -90.0, 0.0, 0.0]);
    s.seed = 5108;
    s.sensor_tool.truth = loc([-0.192, -0.075, 249.177, 0.0, 0.0, 0.0]);
    s.laser_tool.truth = loc([-0.763, 59.907, 300.255, 0.0, 0.0, 0.0]);
    s.analyzer.as_mut().expect("an analyzer").frame =
        loc([300.147, 539.225, -340.206, -70.612, -4.808, -1.468]);
    let p = FocusParams {
        method: FocusMethod::Best,
        ..FocusParams::default()
    };
    let r = focus_on_sim(s.clone(), 5108, &p).expect("the focus calibration completes");
    let truth = s.laser_tool.truth;
    let got = Location::from_array(r.calibration.calibrated_tool);
    let e = err_um(&got, &truth);
    assert!(e < 30.0, "laser focus {e:.1} µm from the truth");
}

#[test]
fn paper_tcp_near_the_edge_of_reach_does_not_fail_after_its_preflight() {
    // Issue 23, cell 2: "xA −12° is not reachable in the planned
    // configuration" after the pre-flight had passed with a reduced tilt.
    let mut s = with_plates([-123.188, 814.708, -446.174, 3.147, 1.072, -7.493]);
    s.sensor_tool.truth = loc([-0.537, 0.940, 250.040, 0.0, 0.0, 0.0]);
    let p = TcpParams {
        method: TcpMethod::Paper,
        verify: false,
        ..TcpParams::default()
    };
    match tcp_on_sim(s.clone(), 5000, &p) {
        Ok(r) => {
            let got = Location::from_array(r.calibration.calibrated_tool);
            let e = err_um(&got, &s.sensor_tool.truth);
            eprintln!("cell 2: calibrated, {e:.1} µm from the truth");
            assert!(e < 30.0, "sensor TCP {e:.1} µm from the truth");
        }
        Err(e) => {
            // Refused up front is honest; failing part way is not.
            let text = e.to_string();
            assert!(
                text.contains("not possible here"),
                "failed part way: {text}"
            );
        }
    }
}

#[test]
fn timing_calibration_at_azimuth_minus_45_keeps_the_tool_pointing_down() {
    // Issue 23, cell 4: the simulated continuous motion turned the TCP
    // upside down ("target … 0 0 0 needs joint 2 at 68.3°").
    for azimuth in [-45.0_f64, 135.0, 150.0] {
        let r_mm = 600.0;
        let (x, y) = (
            r_mm * azimuth.to_radians().cos(),
            r_mm * azimuth.to_radians().sin(),
        );
        let mut s = with_plates([x, y, -200.0, azimuth, 0.0, 0.0]);
        s.sensor_tool.truth = loc([-1.160, -0.176, 250.318, 0.0, 0.0, 0.0]);
        let sim = SimCell::new(s, TimeMode::Virtual);
        let mut cell = sim.cell();
        let start = cell.layout.calibration_start;
        operator_to(&mut cell, ToolKind::Sensor, start, "calibration start").expect("start");
        let mut ctx = RecordingContext::quiet(cell.stop.clone());
        let r = calibrate_timing(&mut cell, &mut ctx, &TimingParams::default())
            .unwrap_or_else(|e| panic!("azimuth {azimuth}: {e}"));
        let truth_ms = sim
            .world()
            .timing
            .sensor_clock()
            .at_epoch(r.clock.epoch_s)
            .offset_ms;
        assert!(
            (r.clock.offset_ms - truth_ms).abs() < 0.5,
            "azimuth {azimuth}: offset {:.3} ms, truth {truth_ms:.3} ms",
            r.clock.offset_ms
        );
    }
}

/// The arm over the plates with the laser nozzle 20 mm above them and a
/// straight move that would take it 10 mm into them.
fn nozzle_over_plates() -> (SimCell, Cell, Location) {
    let s = paper(NoisePreset::None);
    let sim = SimCell::new(s, TimeMode::Virtual);
    let mut cell = sim.cell();
    let plates = sim
        .scenario()
        .workpieces
        .iter()
        .find(|w| w.name == "calibration plates")
        .expect("plates")
        .frame;
    // The laser focus pointing down 60 mm under the plates' surface: the
    // nozzle ends its 80 mm stand-off before it, 20 mm above the surface.
    let above = plates * Location::trans(20.0, 60.0, -60.0, 0.0, 180.0, 0.0);
    operator_to(&mut cell, ToolKind::Laser, Some(above), "above the plates").expect("there");
    let into = above.shift(0.0, 0.0, -30.0);
    (sim, cell, into)
}

#[test]
fn the_guard_refuses_a_move_that_takes_a_tool_body_into_a_part_before_the_controller_sees_it() {
    let (sim, mut cell, into) = nozzle_over_plates();
    let moves_before = sim.world().moves;
    let e = cell
        .robot
        .move_to(&MoveRequest::operator(into, 20.0, MotionKind::Linear))
        .expect_err("into the plates");
    match &e {
        DeviceError::Refused(SafetyError::Collision {
            body,
            part,
            depth_mm,
            at_percent,
        }) => {
            assert_eq!(
                (body.as_str(), part.as_str()),
                ("laser nozzle", "calibration plates")
            );
            // Refused at the first sample (every 5 mm) inside the 2 mm
            // clearance: 18 mm of the 30 mm, the sample at 20 mm.
            assert!((at_percent - 66.7).abs() < 0.5, "{e}");
            assert!((depth_mm - 2.0).abs() < 1e-6, "{e}");
        }
        other => panic!("expected the guard's collision refusal, got {other}"),
    }
    assert_eq!(sim.world().moves, moves_before, "nothing moved");
    // Half as far stays clear (10 mm above the plates): the guard takes it.
    let clear = into.shift(0.0, 0.0, 20.0);
    cell.robot
        .move_to(&MoveRequest::operator(clear, 20.0, MotionKind::Linear))
        .expect("clear of the plates");
}

#[test]
fn the_guard_refuses_the_collision_over_the_serial_description_too() {
    // What the PC is told of a cell it did not simulate carries the parts:
    // the serial cell's guard has them though the controller knows none.
    let d = paper(NoisePreset::None).description();
    assert!(
        d.safety
            .keep_out
            .iter()
            .any(|k| k.name == "calibration plates"),
        "{:?}",
        d.safety.keep_out
    );
    let names: Vec<&str> = d
        .safety
        .tool_bodies
        .iter()
        .map(|b| b.name.as_str())
        .collect();
    assert_eq!(names, ["sensor housing", "laser nozzle"]);
    // The description round-trips through its file form.
    let text = toml::to_string(&d.safety).expect("serialize");
    let back: seampilot::model::SafetyLimits = toml::from_str(&text).expect("read back");
    assert_eq!(toml::to_string(&back).expect("serialize"), text);
    assert!(back.validate().is_ok());
}

#[test]
fn from_here_with_the_sensor_yawed_up_to_30_degrees_the_best_method_calibrates() {
    // Issue 23: `--from-here` failed part way ("seam lost at pose k/27")
    // when the operator jogged with a yaw of 15° or more about zs. With the
    // seam's direction measured first (what `--from-here` asks for), the
    // paper's noise and every yaw up to 30° either way give the truth.
    for yaw_deg in [15.0, -20.0, 30.0] {
        let sim = SimCell::new(paper(NoisePreset::Paper), TimeMode::Virtual);
        let mut cell = sim.cell();
        let start = cell.layout.calibration_start.expect("plates") * Location::rz(yaw_deg);
        operator_to(&mut cell, ToolKind::Sensor, Some(start), "jogged start").expect("there");
        let mut ctx = RecordingContext::quiet(cell.stop.clone());
        let p = TcpParams {
            method: TcpMethod::Best,
            verify: false,
            align_to_seam: true,
            ..TcpParams::default()
        };
        let r = seampilot::backend::tcp::calibrate_tcp(&mut cell, &mut ctx, &p)
            .unwrap_or_else(|e| panic!("yaw {yaw_deg}°: {e}"));
        let e = r.calibration.error_um.expect("simulated");
        assert!(
            e.iter().all(|v| v.abs() < 40.0),
            "yaw {yaw_deg}°: error {e:?} µm"
        );
    }
}

#[test]
fn seeded_placements_over_the_whole_reach_fail_nowhere_part_way() {
    // The whole cell at seeded placements over the whole reach (radius
    // 350–850 mm, any azimuth, z −700…−100, tilts ±8°), the paper's noise:
    // the calibrations, both teaches and the replay of the stop-and-go one
    // end ok, refused before their first motion, or (teaching) at the edge
    // of reach — never part way. Replay on the move still fails part way at
    // some placements (docs/workspace.md) and is not asserted here.
    use seampilot::cli::sweep::{Job, NoiseChoice, Placements, SweepConfig, sweep};
    let mut jobs = Vec::new();
    for (procedure, method) in [
        ("tcp", "paper"),
        ("tcp", "best"),
        ("focus", "paper"),
        ("focus", "best"),
        ("timing", "best"),
        ("teach", "best"),
        ("teach", "move"),
        ("replay", "best"),
    ] {
        jobs.extend(Job::parse(procedure, method).expect("job"));
    }
    let cfg = SweepConfig {
        placements: Placements::Full(8),
        jobs,
        noise: NoiseChoice::Paper,
        seed: 23,
        only: None,
        keep: None,
        progress: false,
    };
    let r = sweep(&paper(NoisePreset::Paper), &cfg).expect("swept");
    for s in &r.sweeps {
        let failed: Vec<String> = s
            .results
            .iter()
            .filter(|p| p.outcome == "failed")
            .map(|p| format!("run {}: {}", p.run, p.cause.as_deref().unwrap_or("")))
            .collect();
        assert!(
            failed.is_empty(),
            "{} {}: {failed:#?}",
            s.procedure,
            s.method
        );
        assert_eq!(
            s.ok + s.refused + s.edge_of_reach + s.no_path,
            s.placements,
            "{s:?}"
        );
        if s.procedure != "focus" {
            // Focus's comfort is judged on the posture alone; a part beside
            // the analyzer may still refuse a comfortable placement up front.
            assert_eq!(
                s.comfortable_ok, s.comfortable,
                "{} {}",
                s.procedure, s.method
            );
        }
    }
}
