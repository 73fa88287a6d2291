//! Noise-free simulator: both methods recover known focus offsets — above
//! 1 mm, and a focus 12 mm off that only the coarse search finds — to within
//! 1 µm, and report where the focus lies in the sensor frame.

mod support {
    pub mod focus;
    pub mod scenarios;
}

use seampilot::backend::focus::{FocusMethod, FocusParams, FocusReport, calibrate_focus};
use seampilot::backend::procedure::RecordingContext;
use seampilot::geometry::Location;

use support::scenarios::NoisePreset;

fn exact(method: FocusMethod) -> FocusParams {
    FocusParams {
        method,
        robot_um: 0.0,
        diameter_pct: 0.0,
        centroid_um: 0.0,
        eps_stop_um: 0.2,
        noise_floor_sigmas: 0.0,
        max_iterations: 8,
        ..FocusParams::default()
    }
}

fn recover(truth: [f64; 6], method: FocusMethod) -> FocusReport {
    let (sim, mut cell) = support::focus::at_start(support::focus::paper(NoisePreset::None, truth));
    let tools = cell.tools;
    let start = cell.robot.state().expect("state").tcp;
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let r = calibrate_focus(&mut cell, &mut ctx, &exact(method))
        .unwrap_or_else(|e| panic!("{method:?} {truth:?}: {e}"));
    let e = support::focus::abs_error_um(&r);
    assert!(
        e.iter().all(|v| *v <= 1.0),
        "{method:?} {truth:?}: error {e:?} µm"
    );
    assert_eq!(cell.tools, tools, "the tool table changed");
    let state = cell.robot.state().expect("state");
    assert!(state.tool.approx_eq(&tools.laser, 1e-12, 1e-12));
    assert!(
        state.tcp.approx_eq(&start, 1e-6, 1e-9),
        "ended at {}",
        state.tcp
    );
    let w = sim.world();
    assert!(!w.laser.armed && w.laser.pulse.is_none(), "laser left on");
    r
}

#[test]
fn paper_method_recovers_known_offsets() {
    for truth in [
        support::focus::SHIPPED,
        [1.6, 58.8, 301.7, 0.0, 0.0, 0.0],
        [-1.2, 61.1, 297.6, 0.0, 0.0, 0.0],
    ] {
        recover(truth, FocusMethod::Paper);
    }
}

#[test]
fn best_method_recovers_known_offsets() {
    for truth in [
        support::focus::SHIPPED,
        [1.6, 58.8, 301.7, 0.0, 0.0, 0.0],
        [-1.2, 61.1, 297.6, 0.0, 0.0, 0.0],
    ] {
        recover(truth, FocusMethod::Best);
    }
}

#[test]
fn a_far_focus_is_found_by_the_coarse_search() {
    // 12 mm short: the first coarse scan (±8 mm) sees no waist and moves on.
    let r = recover([0.4, 60.3, 288.0, 0.0, 0.0, 0.0], FocusMethod::Best);
    // Two coarse scans of 9 planes (the second moved by 12 mm), then the fine one.
    let first = &r.caustics[0];
    assert!(
        first.planes_measured >= 2 * 9 + 17,
        "{} planes",
        first.planes_measured
    );
}

#[test]
fn sensor_to_laser_transform() {
    // With the true sensor tool in the table, the transform is the true one.
    let truth = [1.6, 58.8, 301.7, 0.0, 0.0, 0.0];
    let (_sim, mut cell) =
        support::focus::at_start(support::focus::paper(NoisePreset::None, truth));
    cell.tools.sensor = cell.truth.as_ref().expect("sim").true_sensor_tool();
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let r = calibrate_focus(&mut cell, &mut ctx, &exact(FocusMethod::Best)).expect("calibrates");
    let got = Location::from_array(r.sensor_to_laser);
    let want = Location::from_array(r.true_sensor_to_laser.expect("truth"));
    assert!(got.approx_eq(&want, 1e-3, 1e-9), "{got} vs {want}");
    // By hand: sensor [0.8, −0.5, 251.2], laser [1.6, 58.8, 301.7], no rotations.
    assert!(
        got.approx_eq(&Location::translation(0.8, 59.3, 50.5), 1e-3, 1e-9),
        "{got}"
    );
}
