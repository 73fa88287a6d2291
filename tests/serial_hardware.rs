//! Tests on the real cell. They are ignored in the default run; run them
//! with the controller's port in `SEAMPILOT_PORT` (and, for the analyzer,
//! `SEAMPILOT_ANALYZER_PORT`):
//!
//! ```text
//! SEAMPILOT_PORT=/dev/ttyUSB0 cargo test --test serial_hardware -- --ignored --test-threads 1
//! ```
//!
//! They move the arm by a few millimetres from where it stands, at 10 mm/s,
//! in world z (up first). Clear the space above the tool before running
//! them, keep a hand on the E-stop, and run them one at a time.

use std::time::{Duration, Instant};

use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::backend::{Cell, DeviceError, StopSignal};
use seampilot::serial::{SerialConfig, open_serial_cell};

fn port(var: &str) -> String {
    std::env::var(var).unwrap_or_else(|_| panic!("set {var} to run the hardware tests"))
}

fn cell() -> Cell {
    let mut cfg = SerialConfig::new(&port("SEAMPILOT_PORT"));
    cfg.analyzer_port = std::env::var("SEAMPILOT_ANALYZER_PORT").ok();
    open_serial_cell(&cfg, StopSignal::new()).expect("the controller answers the handshake")
}

#[test]
#[ignore = "needs the real cell: SEAMPILOT_PORT"]
fn handshake_status_and_where() {
    let mut c = cell();
    let s = c.robot.state().expect("WHERE");
    assert!(s.tcp.is_finite());
    // The controller's location and its joints agree through our model to
    // the 0.01 mm of SPEC §1's test vector.
    let fk = c.robot.model().forward(&s.joints) * s.tool;
    assert!(fk.approx_eq(&s.tcp, 0.01, 1e-4), "{fk} vs {}", s.tcp);
}

#[test]
#[ignore = "needs the real cell: SEAMPILOT_PORT"]
fn a_small_move_up_and_back() {
    let mut c = cell();
    let from = c.robot.state().expect("WHERE").tcp;
    let up = from.shift(0.0, 0.0, 2.0);
    for to in [up, from] {
        c.robot
            .move_to(&MoveRequest::operator(to, 10.0, MotionKind::Linear))
            .expect("moves");
        let at = c.robot.state().expect("WHERE").tcp;
        assert!(at.distance_mm(&to) < 0.05, "{at} vs {to}");
    }
}

#[test]
#[ignore = "needs the real cell: SEAMPILOT_PORT"]
fn stop_halts_a_move() {
    let mut c = cell();
    let from = c.robot.state().expect("WHERE").tcp;
    let stop = c.stop.clone();
    let raiser = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        stop.raise();
    });
    let e = c
        .robot
        .move_to(&MoveRequest::operator(
            from.shift(0.0, 0.0, 20.0),
            10.0,
            MotionKind::Linear,
        ))
        .expect_err("stopped");
    raiser.join().expect("raiser");
    assert!(matches!(e, DeviceError::Stopped), "{e:?}");
    c.stop.clear();
    let at = c.robot.state().expect("WHERE");
    assert!(!at.status.moving);
    assert!(at.tcp.distance_mm(&from) < 10.0);
}

#[test]
#[ignore = "needs the real cell: SEAMPILOT_PORT"]
fn the_sensor_streams_at_its_rate() {
    let mut c = cell();
    let rate = c.sensor.info().rate_hz;
    let t = Instant::now();
    for _ in 0..(rate as usize) {
        c.sensor.read().expect("sample");
    }
    let s = t.elapsed().as_secs_f64();
    assert!((0.8..1.5).contains(&s), "{rate} samples in {s} s");
}

#[test]
#[ignore = "needs the beam analyzer: SEAMPILOT_PORT and SEAMPILOT_ANALYZER_PORT"]
fn the_analyzer_answers() {
    let _ = port("SEAMPILOT_ANALYZER_PORT");
    let mut c = cell();
    let info = c.analyzer().expect("analyzer").info();
    assert!(
        info.rated_power_w > 0.0 && info.half_aperture_mm > 0.0,
        "{info:?}"
    );
    // Without the laser firing there is no beam.
    assert!(matches!(
        c.analyzer().expect("analyzer").measure(),
        Err(DeviceError::NoBeam)
    ));
}
