//! The two calibration wizards driven through their widgets (`egui_kittest`,
//! no rendering) over the seeded simulator on the paper's cell with its
//! noise: the sensor TCP wizard run to its result and its accepted tool
//! checked against the simulator's true tool, the laser-focus wizard run to
//! its result through the deliberate arming step, and STOP pressed while a
//! calibration moves the robot. No file dialog is ever opened (no test
//! clicks "Save tool file…").

mod support {
    pub mod gui;
}

use std::time::Duration;

use egui::accesskit::Role;
use egui_kittest::kittest::{NodeT, Queryable};
use seampilot::app::{AppOptions, SeamPilotApp};
use seampilot::backend::cell::ToolKind;
use seampilot::backend::focus::FocusParams;
use seampilot::backend::procedure::{ConfirmKind, ProcedureError};
use seampilot::backend::tcp::TcpMethod;
use seampilot::files::tool::ToolFile;
use seampilot::geometry::Location;
use seampilot::panels::focus_wizard::{self, ARM_LABEL, CHECKS};
use seampilot::panels::tcp_wizard;
use seampilot::panels::wizard::step_label;
use seampilot::runtime::{ProcedureKind, ProcedureOutcome};
use seampilot::sim::TimeMode;
use seampilot::ui::live::TimeSource;

use support::gui::{App, click, run_until, settle};

/// The application on the default (paper) scenario, deterministic: virtual
/// or real time, fixed clock, no sensor stream, no port listing.
fn app(time: TimeMode) -> App {
    let options = AppOptions {
        time,
        clock: TimeSource::Fixed {
            start_unix_s: 1_797_238_800.0,
        },
        connect_on_start: true,
        sensor_stream: false,
        list_ports: false,
    };
    support::gui::app(options)
}

fn connected(time: TimeMode) -> App {
    let mut h = app(time);
    support::gui::connected(&mut h);
    h
}

fn record_assumed(f: &ToolFile) -> [f64; 6] {
    f.calibration
        .as_ref()
        .expect("a calibration record")
        .assumed
}

fn tcp_shown(h: &App) -> usize {
    h.state().panels().tcp_wizard.shown()
}

fn focus_shown(h: &App) -> usize {
    h.state().panels().focus_wizard.shown()
}

fn awaiting(a: &SeamPilotApp, kind: ConfirmKind) -> bool {
    a.live()
        .procedure
        .as_ref()
        .and_then(|p| p.awaiting.as_ref())
        .is_some_and(|r| r.kind == kind)
}

fn finished(a: &SeamPilotApp, kind: ProcedureKind) -> bool {
    a.live()
        .procedure
        .as_ref()
        .is_some_and(|p| p.kind == kind && !p.running)
}

fn tool(a: &SeamPilotApp, kind: ToolKind) -> Location {
    let t = &a.live().snapshot.as_ref().expect("snapshot").tools;
    match kind {
        ToolKind::Sensor => t.sensor,
        ToolKind::Laser => t.laser,
    }
}

/// Go to the calibration seam, center on it, measure with the default
/// (best) method, confirm the position, and stop at the result step.
fn run_tcp_wizard_to_its_result(h: &mut App) {
    click(h, "Sensor TCP");
    assert_eq!(tcp_shown(h), 0, "the wizard opens at step 1");
    h.get_by_label("Position the sensor over the calibration seam");
    click(h, "Go to the calibration seam");
    settle(h);
    h.get_by_label("At the calibration seam, sensor tool active");
    click(h, "Next: center on seam");
    assert_eq!(tcp_shown(h), 1);
    click(h, "Center on seam");
    run_until(h, Duration::from_secs(20), "centred", |a| {
        finished(a, ProcedureKind::CenterOnSeam)
    });
    h.step();
    assert!(
        h.query_by_label_contains("Centred in").is_some(),
        "the centring result is shown"
    );
    click(h, "Next: measure");
    assert_eq!(tcp_shown(h), 2);
    // The method choice with its one-line explanations.
    h.get_by_label(tcp_wizard::METHODS[1].1);
    h.get_by_label(tcp_wizard::METHODS[0].2);
    click(h, "Start calibration");
    run_until(h, Duration::from_secs(20), "the position question", |a| {
        awaiting(a, ConfirmKind::Positioned)
    });
    h.step();
    click(h, "Yes, the sensor is over the seam");
    run_until(h, Duration::from_secs(30), "the calibration", |a| {
        finished(a, tcp_wizard::PROCEDURE)
    });
    h.step();
    h.step();
}

#[test]
fn the_sensor_tcp_wizard_finds_the_simulators_true_tool() {
    let mut h = connected(TimeMode::Virtual);
    let assumed = tool(h.state(), ToolKind::Sensor);
    run_tcp_wizard_to_its_result(&mut h);
    assert_eq!(tcp_shown(&h), 3, "the wizard moves on to the result");
    let report = {
        let run = h.state().live().procedure.as_ref().expect("run");
        match run.result.as_ref().expect("finished") {
            Ok(o) => match &**o {
                ProcedureOutcome::Tcp(r) => r.clone(),
                other => panic!("unexpected outcome {other:?}"),
            },
            Err(e) => panic!("the calibration failed: {e}"),
        }
    };
    h.get_by_label("Error table (eq. 7)");
    h.get_by_label("V per iteration");
    // Nothing changes in the cell before the operator accepts.
    assert!(tool(h.state(), ToolKind::Sensor).distance_mm(&assumed) < 1e-9);
    click(&mut h, "Accept this tool");
    settle(&mut h);
    let accepted = tool(h.state(), ToolKind::Sensor).to_array();
    let truth = report.true_tool.expect("the simulator's truth");
    for i in 0..3 {
        assert!(
            (accepted[i] - report.calibrated_tool[i]).abs() < 1e-9,
            "the cell got the calibrated tool"
        );
        // Independent truth: within 4 predicted σ (and a floor of 20 µm for
        // an unluckily small σ), and far better than the assumed tool.
        let err_um = (accepted[i] - truth[i]).abs() * 1e3;
        let bound_um = (4.0 * report.predicted_sigma_um[i]).max(20.0);
        assert!(
            err_um < bound_um,
            "axis {i}: {err_um:.1} µm off the truth (bound {bound_um:.1} µm)"
        );
    }
    let before_um = (assumed.position() - Location::from_array(truth).position()).norm() * 1e3;
    let after_um =
        (Location::from_array(accepted).position() - Location::from_array(truth).position()).norm()
            * 1e3;
    assert!(
        after_um < before_um / 10.0,
        "{after_um:.0} µm after vs {before_um:.0} µm before"
    );
    h.get_by_label("Accepted: the cell's sensor tool");
    // The getting-started strip ticks the step off.
    h.get_by_label("Calibrate sensor TCP: done");
    assert!(h.query_by_label("Calibrate laser focus: done").is_none());
    // The verification like Fig. 4, then the save step.
    let verification = report.verification.as_ref().expect("verification run");
    click(&mut h, "Next: verification");
    assert_eq!(tcp_shown(&h), 4);
    h.get_by_label(if verification.pass { "PASS" } else { "FAIL" });
    assert!(
        verification.pass,
        "the calibrated TCP passes its verification"
    );
    click(&mut h, "Next: accept and save");
    assert_eq!(tcp_shown(&h), 5);
    h.get_by_role_and_label(Role::Button, "Save tool file…");
    // The operator's choice in the save dialog, answered without opening it.
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("sensor-calibrated.tool.json");
    h.state_mut()
        .dialogs_mut()
        .answer(tcp_wizard::SAVE_DIALOG, path.clone());
    h.step();
    h.step();
    let saved = ToolFile::load(&path).expect("the tool file was written");
    assert_eq!(saved.kind, Some(ToolKind::Sensor));
    for i in 0..6 {
        // Through JSON: within a rounding of the last digit.
        assert!((saved.trans[i] - report.calibrated_tool[i]).abs() < 1e-9);
        assert!((record_assumed(&saved)[i] - assumed.to_array()[i]).abs() < 1e-9);
    }
    let record = saved.calibration.expect("its calibration record");
    assert_eq!(record.method, "sensor-tcp/best");
    assert!(record.date.starts_with("2026-12-14T09:"), "{}", record.date);
    h.get_by_label(&format!("Saved {}", path.display()));
    // The stepper takes the operator back to any done step.
    click(&mut h, &step_label(4, tcp_wizard::STEPS[3]));
    assert_eq!(tcp_shown(&h), 3);
}

#[test]
fn the_paper_method_is_chosen_in_the_wizard_and_iterates() {
    let mut h = connected(TimeMode::Virtual);
    click(&mut h, "Sensor TCP");
    click(&mut h, "Go to the calibration seam");
    settle(&mut h);
    click(&mut h, "Skip to measure");
    click(&mut h, tcp_wizard::METHODS[1].1);
    click(&mut h, "Start calibration");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the position question",
        |a| awaiting(a, ConfirmKind::Positioned),
    );
    h.step();
    click(&mut h, "Yes, the sensor is over the seam");
    run_until(&mut h, Duration::from_secs(30), "the calibration", |a| {
        finished(a, tcp_wizard::PROCEDURE)
    });
    h.step();
    h.step();
    let report = {
        let run = h.state().live().procedure.as_ref().expect("run");
        match run.result.as_ref().expect("finished") {
            Ok(o) => match &**o {
                ProcedureOutcome::Tcp(r) => r.clone(),
                other => panic!("unexpected outcome {other:?}"),
            },
            Err(e) => panic!("the calibration failed: {e}"),
        }
    };
    assert_eq!(
        report.method,
        TcpMethod::Paper,
        "the wizard's choice reached the procedure"
    );
    assert!(report.paper.is_some() && report.best.is_none());
    assert_eq!(tcp_shown(&h), 3);
    // One row per iteration in the "V per iteration" table.
    assert!(!report.iterations.is_empty());
    for it in &report.iterations {
        let vx = format!("{:.1}", it.v_um[0]);
        assert!(
            h.query_all_by_label(&vx).next().is_some(),
            "iteration {}: Vx {vx} is shown",
            it.index
        );
    }
    let truth = report.true_tool.expect("the simulator's truth");
    for i in 0..3 {
        let err_um = (report.calibrated_tool[i] - truth[i]).abs() * 1e3;
        let bound_um = (4.0 * report.predicted_sigma_um[i]).max(20.0);
        assert!(
            err_um < bound_um,
            "axis {i}: {err_um:.1} µm off the truth (bound {bound_um:.1} µm)"
        );
    }
}

#[test]
fn the_focus_wizard_calibrates_through_a_deliberate_arming_step() {
    let mut h = connected(TimeMode::Virtual);
    click(&mut h, "Laser focus");
    assert_eq!(focus_shown(&h), 0);
    click(&mut h, "Go to the beam analyzer");
    settle(&mut h);
    h.get_by_label("At the beam analyzer, laser tool active");
    h.get_by_label(focus_wizard::METHODS[0].2);
    click(&mut h, "Start focus calibration");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the position question",
        |a| awaiting(a, ConfirmKind::Positioned),
    );
    h.step();
    click(&mut h, "Yes, the focus is over the analyzer");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the arming question",
        |a| awaiting(a, ConfirmKind::ArmLaser),
    );
    h.step();
    h.step();
    assert_eq!(focus_shown(&h), 1, "the wizard shows the arming step");
    let power_w = FocusParams::default().power_w;
    let arm = format!("{ARM_LABEL} at {power_w:.0} W");
    // Not armable before both checks are ticked: the click does nothing.
    assert!(
        h.get_by_role_and_label(Role::Button, &arm)
            .accesskit_node()
            .is_disabled(),
        "arming needs both checks"
    );
    h.get_by_role_and_label(Role::Button, &arm).click();
    h.step();
    h.step();
    assert!(awaiting(h.state(), ConfirmKind::ArmLaser), "still asking");
    {
        let sim = h.state().live().connection().and_then(|c| c.sim.clone());
        let sim = sim.expect("simulated");
        assert_eq!(sim.world().laser.pulses, 0, "not one pulse before arming");
    }
    for c in CHECKS {
        h.get_by_label(c).click();
        h.step();
    }
    h.step();
    click(&mut h, &arm);
    run_until(&mut h, Duration::from_mins(1), "the calibration", |a| {
        finished(a, focus_wizard::PROCEDURE)
    });
    h.step();
    h.step();
    let report = {
        let run = h.state().live().procedure.as_ref().expect("run");
        match run.result.as_ref().expect("finished") {
            Ok(o) => match &**o {
                ProcedureOutcome::Focus(r) => r.clone(),
                other => panic!("unexpected outcome {other:?}"),
            },
            Err(e) => panic!("the calibration failed: {e}"),
        }
    };
    assert_eq!(focus_shown(&h), 3, "the wizard moves on to the result");
    h.get_by_label("Sensor-to-laser transform (the focus in the sensor frame)");
    let sim = h
        .state()
        .live()
        .connection()
        .and_then(|c| c.sim.clone())
        .expect("simulated");
    assert!(!sim.world().laser.armed, "the laser is off after the run");
    assert_eq!(sim.world().laser.pulses, report.pulses);
    assert!(report.pulses > 0);
    click(&mut h, "Accept this tool");
    settle(&mut h);
    let accepted = tool(h.state(), ToolKind::Laser).to_array();
    let truth = report.true_tool.expect("the simulator's truth");
    for i in 0..3 {
        assert!(
            (accepted[i] - report.calibrated_tool[i]).abs() < 1e-9,
            "the cell got {accepted:?}, not {:?}; the log: {:#?}",
            report.calibrated_tool,
            h.state()
                .live()
                .log
                .iter()
                .map(|e| &e.message)
                .collect::<Vec<_>>()
        );
        let err_um = (accepted[i] - truth[i]).abs() * 1e3;
        let bound_um = (4.0 * report.predicted_sigma_um[i]).max(20.0);
        assert!(
            err_um < bound_um,
            "axis {i}: {err_um:.1} µm off the truth (bound {bound_um:.1} µm)"
        );
    }
    // The caustic of every orientation, selectable.
    click(&mut h, "Next: caustic per orientation");
    assert_eq!(focus_shown(&h), 4);
    assert!(
        report.caustics.len() >= 3,
        "{} caustics",
        report.caustics.len()
    );
    let second = report.caustics[1].orientation.clone();
    h.get_all_by_role(Role::Button)
        .find(|n| n.accesskit_node().label().as_deref() == Some(second.as_str()))
        .expect("an orientation button")
        .click();
    h.step();
    h.step();
    assert!(
        h.query_by_label_contains(&format!("{second}: ")).is_some(),
        "the selected orientation's summary is shown"
    );
}

#[test]
fn stop_halts_a_calibration_mid_motion() {
    // Real time, so that the calibration's moves take time.
    let mut h = connected(TimeMode::Real { speed: 1.0 });
    click(&mut h, "Sensor TCP");
    click(&mut h, "Go to the calibration seam");
    run_until(&mut h, Duration::from_secs(30), "at the seam", |a| {
        a.live()
            .snapshot
            .as_ref()
            .is_some_and(|s| !s.robot.status.moving)
            && a.backend().pending_commands() == 0
    });
    settle(&mut h);
    click(&mut h, "Skip to measure");
    click(&mut h, "Start calibration");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the position question",
        |a| awaiting(a, ConfirmKind::Positioned),
    );
    h.step();
    click(&mut h, "Yes, the sensor is over the seam");
    let sim = h
        .state()
        .live()
        .connection()
        .and_then(|c| c.sim.clone())
        .expect("simulated");
    // The backend sends no snapshot while a procedure holds the cell: the
    // simulator itself says when the robot moves.
    run_until(&mut h, Duration::from_secs(20), "a calibration move", |a| {
        a.live()
            .procedure
            .as_ref()
            .is_some_and(|p| p.running && p.step.as_ref().is_some_and(|s| s.0 >= 2))
            && sim.world().status.moving
    });
    click(&mut h, "STOP");
    run_until(&mut h, Duration::from_secs(10), "the run to end", |a| {
        finished(a, tcp_wizard::PROCEDURE)
    });
    let result = h
        .state()
        .live()
        .procedure
        .as_ref()
        .and_then(|p| p.result.as_ref())
        .map(|r| r.as_ref().map(|_| ()).map_err(Clone::clone));
    assert!(
        matches!(result, Some(Err(ProcedureError::Stopped))),
        "{result:?}"
    );
    run_until(&mut h, Duration::from_secs(5), "the robot to halt", |a| {
        a.live()
            .snapshot
            .as_ref()
            .is_some_and(|s| !s.robot.status.moving)
    });
    assert!(sim.world().stops >= 1, "the robot got a STOP");
    let halted_q = sim.world().joints;
    // It stays where it stopped, and the wizard says why.
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        sim.world().joints.map(f64::to_bits),
        halted_q.map(f64::to_bits)
    );
    assert_eq!(tcp_shown(&h), 2, "the failure shows at the measure step");
    h.get_by_label("Stopped by the operator (STOP)");
    h.get_by_role_and_label(Role::Button, "Try again");
}

#[test]
fn stop_during_the_caustics_switches_the_laser_off_and_halts_the_robot() {
    // Real time (4× fast), so that the wizard draws the caustics step while
    // the scan runs, before the first pulse and after.
    let mut h = connected(TimeMode::Real { speed: 4.0 });
    click(&mut h, "Laser focus");
    click(&mut h, "Go to the beam analyzer");
    run_until(&mut h, Duration::from_secs(30), "at the analyzer", |a| {
        a.backend().pending_commands() == 0 && !a.live().busy()
    });
    settle(&mut h);
    click(&mut h, "Start focus calibration");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the position question",
        |a| awaiting(a, ConfirmKind::Positioned),
    );
    h.step();
    click(&mut h, "Yes, the focus is over the analyzer");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the arming question",
        |a| awaiting(a, ConfirmKind::ArmLaser),
    );
    h.step();
    for c in CHECKS {
        h.get_by_label(c).click();
        h.step();
    }
    h.step();
    click(
        &mut h,
        &format!("{ARM_LABEL} at {:.0} W", FocusParams::default().power_w),
    );
    let sim = h
        .state()
        .live()
        .connection()
        .and_then(|c| c.sim.clone())
        .expect("simulated");
    run_until(&mut h, Duration::from_secs(30), "a few pulses", |_| {
        sim.world().laser.pulses >= 3
    });
    h.step();
    assert_eq!(focus_shown(&h), 2, "the wizard follows the scan");
    h.get_by_label("LASER ARMED");
    click(&mut h, "STOP");
    run_until(&mut h, Duration::from_secs(10), "the run to end", |a| {
        finished(a, focus_wizard::PROCEDURE)
    });
    let result = h
        .state()
        .live()
        .procedure
        .as_ref()
        .and_then(|p| p.result.as_ref())
        .map(|r| r.as_ref().map(|_| ()).map_err(Clone::clone));
    assert!(
        matches!(result, Some(Err(ProcedureError::Stopped))),
        "{result:?}"
    );
    let pulses = {
        let w = sim.world();
        assert!(!w.laser.armed, "the laser is disarmed");
        assert!(w.stops >= 1, "the robot got a STOP");
        assert!(!w.status.moving, "the robot is halted");
        w.laser.pulses
    };
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(sim.world().laser.pulses, pulses, "no pulse after STOP");
    h.get_by_label("Stopped by the operator (STOP)");
    assert!(h.query_by_label("LASER ARMED").is_none());
}

#[test]
fn declining_to_arm_ends_the_focus_calibration_without_a_pulse() {
    let mut h = connected(TimeMode::Virtual);
    click(&mut h, "Laser focus");
    click(&mut h, "Go to the beam analyzer");
    settle(&mut h);
    click(&mut h, "Start focus calibration");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the position question",
        |a| awaiting(a, ConfirmKind::Positioned),
    );
    h.step();
    click(&mut h, "Yes, the focus is over the analyzer");
    run_until(
        &mut h,
        Duration::from_secs(20),
        "the arming question",
        |a| awaiting(a, ConfirmKind::ArmLaser),
    );
    h.step();
    click(&mut h, focus_wizard::DECLINE_LABEL);
    run_until(&mut h, Duration::from_secs(20), "the run to end", |a| {
        finished(a, focus_wizard::PROCEDURE)
    });
    h.step();
    h.step();
    let declined = h
        .state()
        .live()
        .procedure
        .as_ref()
        .and_then(|p| p.result.as_ref())
        .is_some_and(|r| matches!(r, Err(ProcedureError::Declined(_))));
    assert!(declined, "the run ends as declined");
    let sim = h
        .state()
        .live()
        .connection()
        .and_then(|c| c.sim.clone())
        .expect("simulated");
    assert_eq!(sim.world().laser.pulses, 0, "the laser never fired");
    assert!(!sim.world().laser.armed);
    assert_eq!(focus_shown(&h), 1, "the wizard stays at the arming step");
    h.get_by_label("Arming was declined: the laser never fired. Start again from step 1.");
    // The laser tool is unchanged.
    let assumed = h
        .state()
        .live()
        .assumed_tools
        .as_ref()
        .expect("tools")
        .laser;
    assert!(tool(h.state(), ToolKind::Laser).distance_mm(&assumed) < 1e-12);
}
