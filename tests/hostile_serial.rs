//! The controller line under load (issue 17, case 8): with the PC busy the
//! controller's replies take longer to arrive than the configured reply
//! timeout. The link measures the reply time the line actually has and
//! waits accordingly (within its bounds), so the cell keeps working instead
//! of failing every request with a timeout.

mod support {
    pub mod scenarios;
}

use std::time::{Duration, Instant};

use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::serial::LinkTimings;
use seampilot::sim::device::{DeviceConfig, pty_cell};
use seampilot::sim::{Scenario, SimCell, TimeMode};

fn scenario() -> Scenario {
    support::scenarios::exact_paper()
}

#[test]
fn a_line_slower_than_the_reply_timeout_is_measured_and_followed() {
    let t0 = Instant::now();
    let mut cfg = DeviceConfig::default();
    // Every line from the controller arrives 450 ms late: 1.5 × the
    // configured reply timeout of 300 ms.
    cfg.faults.delay_ms = 450;
    let timings = LinkTimings {
        stream_rate_hz: Some(200.0),
        ..LinkTimings::default()
    };
    assert!(timings.reply_timeout_s < 0.45);
    let sim = SimCell::new(scenario(), TimeMode::Virtual);
    let mut pc = pty_cell(sim, cfg, timings.clone()).expect("the handshake succeeds");
    let start = pc.cell.layout.calibration_start.expect("plates");
    for dz in [0.0, -2.0, 0.0] {
        pc.cell
            .robot
            .move_to(&MoveRequest::operator(
                start * seampilot::geometry::Location::translation(0.0, 0.0, dz),
                100.0,
                MotionKind::Joint,
            ))
            .unwrap_or_else(|e| panic!("a move on the slow line: {e}"));
    }
    let (smoothed, timeout) = pc.link.reply_time();
    let smoothed = smoothed.expect("replies were measured");
    assert!((0.4..1.0).contains(&smoothed), "reply time {smoothed} s");
    assert!(timeout > smoothed, "timeout {timeout} s");
    assert!(timeout <= timings.max_reply_timeout_s);
    assert!(t0.elapsed() < Duration::from_secs(30), "{:?}", t0.elapsed());
    eprintln!(
        "reply time {:.0} ms, timeout {:.0} ms, counters {:?}",
        smoothed * 1e3,
        timeout * 1e3,
        pc.link.counters()
    );
}
