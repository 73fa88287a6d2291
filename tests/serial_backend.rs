//! The backend thread on the serial cell (`CellConfig::Serial`) against the
//! simulated controller on a real pty: connect, jog, STOP in the middle of a
//! real-time motion (on the wire, the arm stopped part way, the motion queued
//! behind it discarded), disconnect (the robot stopped first), and a port that
//! cannot be opened (the reason names it).

mod support {
    pub mod scenarios;
}

use std::time::{Duration, Instant};

use seampilot::backend::CellMode;
use seampilot::backend::devices::MotionKind;
use seampilot::geometry::Location;
use seampilot::runtime::{Backend, CellConfig, CellError, Command, Event, JogFrame, Snapshot};
use seampilot::serial::SerialConfig;
use seampilot::sim::device::{DeviceConfig, RunningDevice, spawn_pty};
use seampilot::sim::{Scenario, SimCell, TimeMode};

fn paper_without_noise() -> Scenario {
    support::scenarios::exact_paper()
}

fn wait_for(b: &Backend, timeout: Duration, mut pred: impl FnMut(&Event) -> bool) -> Event {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if let Some(e) = b.recv_timeout(Duration::from_millis(20))
            && pred(&e)
        {
            return e;
        }
    }
    panic!("no matching event within {timeout:?}");
}

/// Wait until the backend has done everything sent, then the next snapshot.
fn settled_state(b: &Backend) -> Box<Snapshot> {
    let end = Instant::now() + Duration::from_secs(20);
    while b.pending_commands() > 0 {
        assert!(Instant::now() < end, "the backend is still busy");
        let _ = b.recv_timeout(Duration::from_millis(10));
    }
    let Event::State(s) = wait_for(b, Duration::from_secs(5), |e| matches!(e, Event::State(_)))
    else {
        unreachable!()
    };
    s
}

fn connect(sim: &SimCell) -> (Backend, RunningDevice) {
    let device = spawn_pty(sim, DeviceConfig::default()).expect("pty");
    let b = Backend::spawn(Box::new(|| {}));
    let cfg = SerialConfig::describing(&device.port, sim.scenario().description());
    b.send(Command::Connect(CellConfig::Serial(Box::new(cfg))))
        .expect("send");
    let Event::Connected(c) = wait_for(&b, Duration::from_secs(10), |e| {
        matches!(e, Event::Connected(_) | Event::Disconnected { .. })
    }) else {
        panic!("not connected")
    };
    assert_eq!(
        c.mode,
        CellMode::Hardware {
            port: device.port.clone()
        }
    );
    assert!(c.scenario.is_none(), "no truth over the line");
    assert!(
        c.layout.calibration_start.is_some(),
        "the description's layout"
    );
    b.send(Command::StreamSensor(false)).expect("send");
    (b, device)
}

fn over_seam() -> Location {
    Location::trans(600.0, 0.0, -200.0, 0.0, 0.0, 0.0) * Location::rx(180.0)
}

#[test]
fn connect_jog_and_disconnect_over_the_line() {
    let sim = SimCell::new(paper_without_noise(), TimeMode::Virtual);
    let (b, device) = connect(&sim);
    b.send(Command::MoveTo {
        target: over_seam() * Location::translation(1.0, 2.0, -3.0),
        speed_mm_s: 100.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    let before = settled_state(&b).robot.tcp;
    let true_before = sim.world().true_flange;
    b.send(Command::Jog {
        frame: JogFrame::World,
        axis: 2,
        step: 5.0,
        speed_mm_s: 50.0,
    })
    .expect("send");
    let after = settled_state(&b).robot.tcp;
    // The controller reports it, and the simulated arm really moved 5 mm up.
    let d = after.position() - before.position();
    assert!(
        (d.z - 5.0).abs() < 1e-3 && d.x.abs() < 1e-3 && d.y.abs() < 1e-3,
        "{d:?}"
    );
    let dt = sim.world().true_flange.position() - true_before.position();
    assert!((dt.z - 5.0).abs() < 1e-3, "{dt:?}");
    let c = device.counters();
    assert_eq!((c.motions_started, c.motions_done), (2, 2), "{c:?}");
    // Disconnect: the robot is stopped first, then the line closed.
    let stops = c.stops;
    b.send(Command::Disconnect).expect("send");
    wait_for(&b, Duration::from_secs(5), |e| {
        matches!(e, Event::Disconnected { reason: None })
    });
    assert!(device.counters().stops > stops, "STOP before closing");
    // The line is closed: the controller hears nothing more from the PC.
    std::thread::sleep(Duration::from_millis(200));
    let quiet = device.counters().commands;
    std::thread::sleep(Duration::from_millis(400));
    assert_eq!(
        device.counters().commands,
        quiet,
        "heartbeats after disconnect"
    );
}

#[test]
fn stop_reaches_the_line_and_discards_queued_motion() {
    // Real time: a 100 mm move at 20 mm/s takes five seconds unless stopped.
    let sim = SimCell::new(paper_without_noise(), TimeMode::Real { speed: 1.0 });
    let (b, device) = connect(&sim);
    let from = settled_state(&b).robot.tcp;
    b.send(Command::Jog {
        frame: JogFrame::World,
        axis: 0,
        step: 100.0,
        speed_mm_s: 20.0,
    })
    .expect("send");
    // Queued behind it: must never run.
    b.send(Command::Jog {
        frame: JogFrame::World,
        axis: 1,
        step: 50.0,
        speed_mm_s: 20.0,
    })
    .expect("send");
    let end = Instant::now() + Duration::from_secs(6);
    while device.counters().motions_started == 0 {
        assert!(Instant::now() < end, "the motion did not start");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    let pressed = Instant::now();
    b.stop();
    // STOP is on the wire long before the backend reports it.
    while device.counters().stops == 0 {
        assert!(
            pressed.elapsed() < Duration::from_secs(1),
            "no STOP on the wire"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    let on_wire = pressed.elapsed();
    let Event::Stopped { latency } = wait_for(&b, Duration::from_secs(5), |e| {
        matches!(e, Event::Stopped { .. })
    }) else {
        unreachable!()
    };
    eprintln!("STOP on the wire after {on_wire:?}; reported with latency {latency:?}");
    let at = settled_state(&b);
    assert!(!at.robot.status.moving);
    let travelled = at.robot.tcp.distance_mm(&from);
    assert!(travelled > 1.0 && travelled < 50.0, "{travelled} mm");
    // Only the first motion ever reached the controller, and it did not end.
    let log = device.motion_log();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].done, Some(false));
    assert!(!sim.world().status.moving);
}

#[test]
fn a_port_that_cannot_be_opened_is_named_in_the_reason() {
    let b = Backend::spawn(Box::new(|| {}));
    let mut cfg = seampilot::serial::SerialConfig::new("/dev/seampilot-missing");
    cfg.baud = 57_600;
    b.send(Command::Connect(CellConfig::Serial(Box::new(cfg))))
        .expect("send");
    let Event::Disconnected { reason: Some(r) } = wait_for(&b, Duration::from_secs(5), |e| {
        matches!(e, Event::Disconnected { .. } | Event::Connected(_))
    }) else {
        panic!("connected to nothing")
    };
    assert!(
        r.contains("/dev/seampilot-missing at 57600 baud") && r.contains("cannot open"),
        "{r}"
    );
    // Nothing is connected afterwards.
    b.send(Command::Jog {
        frame: JogFrame::World,
        axis: 0,
        step: 1.0,
        speed_mm_s: 10.0,
    })
    .expect("send");
    wait_for(&b, Duration::from_secs(5), |e| {
        matches!(e, Event::Error(CellError::NoCell))
    });
}

#[test]
fn disconnect_during_a_teach_ends_it_stops_the_robot_and_closes_the_line() {
    use seampilot::backend::ProcedureEvent;
    use seampilot::runtime::ProcedureRequest;
    let sim = SimCell::new(paper_without_noise(), TimeMode::Real { speed: 5.0 });
    let (b, device) = connect(&sim);
    let start = sim
        .scenario()
        .description()
        .layout
        .teach_start
        .expect("the scenario has a teach start");
    b.send(Command::MoveTo {
        target: start,
        speed_mm_s: 100.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    settled_state(&b);
    b.send(Command::Start(ProcedureRequest::Teach(Box::default())))
        .expect("send");
    // Confirmed as the operator would; some locations taught, then the
    // operator disconnects.
    let mut taught = 0;
    wait_for(&b, Duration::from_secs(20), |e| {
        match e {
            Event::AwaitingConfirmation(_) => b.send(Command::Confirm(true)).expect("send"),
            Event::Procedure(ProcedureEvent::Taught { .. }) => taught += 1,
            Event::Finished { result, .. } => panic!("the teach ended: {result:?}"),
            _ => {}
        }
        taught >= 3
    });
    let stops = device.counters().stops;
    b.send(Command::Disconnect).expect("send");
    let mut finished = false;
    wait_for(&b, Duration::from_secs(10), |e| {
        finished |= matches!(e, Event::Finished { .. });
        matches!(e, Event::Disconnected { reason: None })
    });
    assert!(finished, "the teach ended before the line closed");
    let c = device.counters();
    assert!(c.stops > stops, "STOP before closing: {c:?}");
    assert_eq!(
        c.motions_started,
        c.motions_done + c.motions_failed,
        "{c:?}"
    );
    assert!(!sim.world().status.moving);
    assert!(c.max_executions_per_motion <= 1);
}

#[test]
fn a_dead_line_is_reported_once_not_at_every_snapshot() {
    let sim = SimCell::new(paper_without_noise(), TimeMode::Virtual);
    let (b, device) = connect(&sim);
    let _ = settled_state(&b);
    device.shutdown();
    // The backend keeps asking for the state; each query fails after its
    // timeout and retries (0.9 s), the next one a few seconds later. The
    // operator is told once (before the fix: every ~3 s).
    let end = Instant::now() + Duration::from_secs(6);
    let mut reports = Vec::new();
    while Instant::now() < end {
        if let Some(Event::Error(e @ CellError::RobotSilent(_))) =
            b.recv_timeout(Duration::from_millis(20))
        {
            reports.push(e.to_string());
        }
    }
    assert_eq!(reports.len(), 1, "{reports:#?}");
    assert!(reports[0].ends_with(&device.port), "{}", reports[0]);
}
