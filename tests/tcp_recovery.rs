//! Noise-free simulator: both methods recover known tool errors — several,
//! above 1 mm, and with the plates placed off-axis and slightly tilted — to
//! within 1 µm, and verify them (Fig. 4).

mod support {
    pub mod scenarios;
    pub mod tcp;
}

use seampilot::backend::procedure::RecordingContext;
use seampilot::backend::tcp::{TcpMethod, TcpParams, calibrate_tcp};

use support::scenarios::NoisePreset;

fn exact_params(method: TcpMethod) -> TcpParams {
    TcpParams {
        method,
        // A noise-free cell: the predictions are zero, the stop rule is the paper's.
        robot_um: 0.0,
        sensor_um: 0.0,
        eps_stop_um: 0.2,
        noise_floor_sigmas: 0.0,
        max_iterations: 12,
        verify_band_um: Some(1.0),
        ..TcpParams::default()
    }
}

fn recover(truth: [f64; 6], plates: [f64; 6], method: TcpMethod) {
    let assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0];
    let (sim, mut cell) = support::tcp::at_start(support::tcp::custom(
        NoisePreset::None,
        assumed,
        truth,
        plates,
    ));
    let tools_before = cell.tools;
    let mut ctx = RecordingContext::new(cell.stop.clone());
    let r = calibrate_tcp(&mut cell, &mut ctx, &exact_params(method))
        .unwrap_or_else(|e| panic!("{method:?} {truth:?} {plates:?}: {e}"));
    let e = support::tcp::abs_error_um(&r);
    assert!(
        e.iter().all(|v| *v <= 1.0),
        "{method:?} {truth:?} {plates:?}: error {e:?} µm"
    );
    let v = r.verification.as_ref().expect("verified");
    assert!(v.pass, "{method:?}: verification {:?}", v.max_abs_um);
    // The procedure leaves the tool table alone and the robot where it started.
    assert_eq!(cell.tools, tools_before);
    let state = cell.robot.state().expect("state");
    assert!(state.tool.approx_eq(&tools_before.sensor, 1e-12, 1e-12));
    let start = cell.layout.calibration_start.expect("start");
    assert!(
        state.tcp.approx_eq(&start, 1e-6, 1e-9),
        "ended at {}",
        state.tcp
    );
    drop(sim);
}

#[test]
fn paper_method_recovers_known_errors() {
    let flat = [600.0, 0.0, -200.0, 0.0, 0.0, 0.0];
    for truth in [
        [0.8, -0.5, 251.2, 0.0, 0.0, 0.0],
        [1.5, -2.0, 251.8, 0.0, 0.0, 0.0],
        [-1.2, 0.7, 247.5, 0.0, 0.0, 0.0],
    ] {
        recover(truth, flat, TcpMethod::Paper);
    }
}

#[test]
fn best_method_recovers_known_errors() {
    let flat = [600.0, 0.0, -200.0, 0.0, 0.0, 0.0];
    for truth in [
        [0.8, -0.5, 251.2, 0.0, 0.0, 0.0],
        [1.5, -2.0, 251.8, 0.0, 0.0, 0.0],
        [-1.2, 0.7, 247.5, 0.0, 0.0, 0.0],
    ] {
        recover(truth, flat, TcpMethod::Best);
    }
}

#[test]
fn off_axis_tilted_plates() {
    // Seam turned 15° about world z, the plates pitched 3° and rolled 2°.
    let plates = [620.0, 40.0, -190.0, 15.0, 3.0, 2.0];
    let truth = [1.4, -1.1, 251.6, 0.0, 0.0, 0.0];
    recover(truth, plates, TcpMethod::Best);
    recover(truth, plates, TcpMethod::Paper);
}
