//! The backend thread over the simulator: connect, jog, run a procedure,
//! STOP pre-empting queued work and a running procedure, and a slow GUI that
//! never blocks the backend.

mod support {
    pub mod scenarios;
}

use std::time::{Duration, Instant};

use seampilot::backend::center::CenterParams;
use seampilot::backend::devices::MotionKind;
use seampilot::backend::procedure::ProcedureError;
use seampilot::geometry::Location;
use seampilot::runtime::{
    Backend, CellConfig, Command, Event, JogFrame, ProcedureOutcome, ProcedureRequest, Snapshot,
};
use seampilot::sim::TimeMode;

use support::scenarios::NoisePreset;

fn connect(time: TimeMode) -> Backend {
    let b = Backend::spawn(Box::new(|| {}));
    b.send(Command::Connect(CellConfig::Simulator {
        scenario: Box::new(support::scenarios::exact_paper()),
        time,
    }))
    .expect("send");
    wait_for(&b, Duration::from_secs(10), |e| {
        matches!(e, Event::Connected(_))
    });
    b
}

/// Drain events until `pred` matches one; panics after `timeout`.
fn wait_for(b: &Backend, timeout: Duration, mut pred: impl FnMut(&Event) -> bool) -> Event {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if let Some(e) = b.recv_timeout(Duration::from_millis(50))
            && pred(&e)
        {
            return e;
        }
    }
    panic!("no matching event within {timeout:?}");
}

fn latest_state(b: &Backend) -> Box<Snapshot> {
    // A fresh snapshot comes at least every 50 ms.
    let mut last = None;
    let end = Instant::now() + Duration::from_millis(300);
    while Instant::now() < end {
        if let Some(Event::State(s)) = b.recv_timeout(Duration::from_millis(20)) {
            last = Some(s);
        }
    }
    last.expect("state snapshots")
}

fn over_seam() -> Location {
    Location::trans(600.0, 0.0, -200.0, 0.0, 0.0, 0.0) * Location::rx(180.0)
}

#[test]
fn connect_jog_and_center_on_seam() {
    let b = connect(TimeMode::Virtual);
    b.send(Command::MoveTo {
        target: over_seam() * Location::translation(1.0, 2.0, -3.0),
        speed_mm_s: 100.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    let before = latest_state(&b).robot.tcp;
    b.send(Command::Jog {
        frame: JogFrame::World,
        axis: 2,
        step: 5.0,
        speed_mm_s: 50.0,
    })
    .expect("send");
    let after = latest_state(&b).robot.tcp;
    assert!(
        ((after.position() - before.position()).z - 5.0).abs() < 1e-6,
        "{before} → {after}"
    );
    // A tool-frame jog along zs (pointing down) lowers the TCP again.
    b.send(Command::Jog {
        frame: JogFrame::Tool,
        axis: 2,
        step: 5.0,
        speed_mm_s: 50.0,
    })
    .expect("send");
    let back = latest_state(&b).robot.tcp;
    assert!(back.distance_mm(&before) < 1e-6, "{before} vs {back}");

    b.send(Command::Start(ProcedureRequest::CenterOnSeam(
        CenterParams::default(),
    )))
    .expect("send");
    let done = wait_for(&b, Duration::from_secs(10), |e| {
        matches!(e, Event::Finished { .. })
    });
    let Event::Finished { result, .. } = done else {
        unreachable!()
    };
    let outcome = result.expect("centered");
    let ProcedureOutcome::Centered(c) = *outcome else {
        panic!("unexpected outcome")
    };
    // Noise-free: the true TCP is 0.8/−0.5/1.2 mm from the assumed one, so
    // the centered assumed TCP sits that far from the seam point.
    assert!(
        c.point.ys_mm.abs() < 1e-9 && c.point.zs_mm.abs() < 1e-9,
        "{c:?}"
    );
}

#[test]
fn stop_preempts_a_running_procedure_and_queued_moves() {
    // Real time so that moves take time and STOP lands mid-motion.
    let b = connect(TimeMode::Real { speed: 1.0 });
    b.send(Command::StreamSensor(false)).expect("send");
    b.send(Command::MoveTo {
        target: over_seam() * Location::translation(0.0, 4.0, -6.0),
        speed_mm_s: 250.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    wait_for(&b, Duration::from_secs(20), |e| {
        matches!(e, Event::State(_))
    });
    // Queue a long series of jogs, then press STOP while they run.
    for _ in 0..40 {
        b.send(Command::Jog {
            frame: JogFrame::World,
            axis: 0,
            step: 2.0,
            speed_mm_s: 20.0,
        })
        .expect("send");
    }
    std::thread::sleep(Duration::from_millis(300));
    let x_at_stop = latest_state(&b).robot.tcp.position().x;
    b.stop();
    let stopped = wait_for(&b, Duration::from_secs(5), |e| {
        matches!(e, Event::Stopped { .. })
    });
    let Event::Stopped { latency } = stopped else {
        unreachable!()
    };
    println!("STOP latency to the halt: {latency:?}");
    std::thread::sleep(Duration::from_millis(500));
    let x_after = latest_state(&b).robot.tcp.position().x;
    // 40 jogs of 2 mm would be 80 mm; at most the jog in progress (2 mm) and
    // the one that was being dequeued may have run after the snapshot.
    assert!(
        x_after - x_at_stop < 4.5,
        "moved {} mm after STOP",
        x_after - x_at_stop
    );

    // A procedure: STOP ends it at its next checkpoint with Stopped.
    b.send(Command::Start(ProcedureRequest::CenterOnSeam(
        CenterParams {
            samples: 400, // 2 s of readings per check in real time
            ..CenterParams::default()
        },
    )))
    .expect("send");
    wait_for(&b, Duration::from_secs(5), |e| {
        matches!(e, Event::Started { .. })
    });
    std::thread::sleep(Duration::from_millis(200));
    b.stop();
    let done = wait_for(&b, Duration::from_secs(10), |e| {
        matches!(e, Event::Finished { .. })
    });
    let Event::Finished { result, .. } = done else {
        unreachable!()
    };
    assert!(matches!(result, Err(ProcedureError::Stopped)), "{result:?}");
    let s = latest_state(&b);
    assert!(!s.robot.status.moving);
}

#[test]
fn a_slow_gui_never_blocks_the_backend() {
    let b = connect(TimeMode::Real { speed: 1.0 });
    // Do not drain for 7 s while the 200 Hz stream runs: the lossy channel
    // (1024 samples) overflows and the drops are counted.
    std::thread::sleep(Duration::from_secs(7));
    assert!(b.dropped_samples() > 0, "nothing dropped");
    // The backend still answers at once, and reliable events are not lost.
    b.send(Command::SetTool {
        kind: seampilot::backend::ToolKind::Laser,
        tool: Location::translation(0.0, 60.0, 301.0),
    })
    .expect("send");
    let t0 = Instant::now();
    wait_for(
        &b,
        Duration::from_secs(5),
        |e| matches!(e, Event::Log { message, .. } if message.contains("Laser tool set")),
    );
    assert!(t0.elapsed() < Duration::from_secs(5));
    assert!(b.is_alive());
}

#[test]
fn pending_commands_count_queued_and_running_work() {
    // Real time, so that a jog takes time: 3 jogs of 2 mm at 20 mm/s.
    let b = connect(TimeMode::Real { speed: 1.0 });
    b.send(Command::StreamSensor(false)).expect("send");
    let end = Instant::now() + Duration::from_secs(5);
    while b.pending_commands() > 0 && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(b.pending_commands(), 0, "connect and stream switch done");
    for _ in 0..3 {
        b.send(Command::Jog {
            frame: JogFrame::World,
            axis: 0,
            step: 2.0,
            speed_mm_s: 20.0,
        })
        .expect("send");
    }
    assert_eq!(b.pending_commands(), 3, "nothing finishes in no time");
    std::thread::sleep(Duration::from_millis(50));
    let mid = b.pending_commands();
    assert!((1..=3).contains(&mid), "the first jog runs: {mid} pending");
    // STOP discards the queued ones and halts the running one: all finished.
    b.stop();
    let end = Instant::now() + Duration::from_secs(5);
    while b.pending_commands() > 0 && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(b.pending_commands(), 0, "discarded jogs count as finished");
}

/// Run a request through the backend, answering confirmations with `answer`.
fn run(
    b: &Backend,
    request: ProcedureRequest,
    answer: bool,
) -> Result<Box<ProcedureOutcome>, ProcedureError> {
    b.send(Command::Start(request)).expect("send");
    let end = Instant::now() + Duration::from_mins(2);
    while Instant::now() < end {
        match b.recv_timeout(Duration::from_millis(50)) {
            Some(Event::AwaitingConfirmation(_)) => b.send(Command::Confirm(answer)).expect("send"),
            Some(Event::Finished { result, .. }) => return result,
            _ => {}
        }
    }
    panic!("the procedure did not finish");
}

#[test]
fn sensor_tcp_calibration_through_the_backend() {
    use seampilot::backend::tcp::{TcpMethod, TcpParams};
    let b = connect(TimeMode::Virtual);
    b.send(Command::MoveTo {
        target: over_seam(),
        speed_mm_s: 100.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    // Declined: nothing moves, the procedure says why.
    let before = latest_state(&b).robot.joints;
    let declined = run(&b, ProcedureRequest::CalibrateTcp(Box::default()), false);
    assert!(
        matches!(declined, Err(ProcedureError::Declined(_))),
        "{declined:?}"
    );
    assert_eq!(
        latest_state(&b).robot.joints.map(f64::to_bits),
        before.map(f64::to_bits)
    );
    // Confirmed: the paper method recovers the simulator's true tool (noise-free).
    let p = TcpParams {
        method: TcpMethod::Paper,
        ..TcpParams::default()
    };
    let outcome = run(&b, ProcedureRequest::CalibrateTcp(Box::new(p)), true).expect("calibrated");
    let ProcedureOutcome::Tcp(report) = *outcome else {
        panic!("unexpected outcome");
    };
    let truth = report.true_tool.expect("simulator truth");
    for i in 0..3 {
        assert!(
            (report.calibrated_tool[i] - truth[i]).abs() < 1e-3,
            "{:?} vs {truth:?}",
            report.calibrated_tool
        );
    }
}

#[test]
fn teach_and_replay_through_the_backend() {
    use seampilot::backend::procedure::ProcedureEvent;
    use seampilot::backend::teach::ReplayParams;
    let scenario = support::scenarios::shipped("sine.toml", NoisePreset::None);
    let b = Backend::spawn(Box::new(|| {}));
    b.send(Command::Connect(CellConfig::Simulator {
        scenario: Box::new(scenario),
        time: TimeMode::Virtual,
    }))
    .expect("send");
    let Event::Connected(conn) = wait_for(&b, Duration::from_secs(10), |e| {
        matches!(e, Event::Connected(_))
    }) else {
        unreachable!()
    };
    let start = conn
        .layout
        .teach_start
        .expect("the scenario has a teach start");
    b.send(Command::MoveTo {
        target: start,
        speed_mm_s: 100.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    // Teach, counting the locations the GUI would plot live.
    b.send(Command::Start(ProcedureRequest::Teach(Box::default())))
        .expect("send");
    let mut taught_events = 0usize;
    let end = Instant::now() + Duration::from_mins(2);
    let report = loop {
        assert!(Instant::now() < end, "the teach did not finish");
        match b.recv_timeout(Duration::from_millis(50)) {
            Some(Event::AwaitingConfirmation(_)) => b.send(Command::Confirm(true)).expect("send"),
            Some(Event::Procedure(ProcedureEvent::Taught { .. })) => taught_events += 1,
            Some(Event::Finished { result, .. }) => {
                let ProcedureOutcome::Teach(r) = *result.expect("taught") else {
                    panic!("unexpected outcome");
                };
                break r;
            }
            _ => {}
        }
    };
    assert_eq!(
        taught_events,
        report.raw.len(),
        "every stop reached the GUI"
    );
    assert!(report.length_mm > 50.0, "{} mm", report.length_mm);
    // Noise-free, taught with the assumed sensor tool: the path is the true
    // seam carried by the tool's error (about 1.3 mm here), the same at
    // every location to within a few tens of µm.
    let acc = report.accuracy.as_ref().expect("simulator truth");
    assert_eq!(acc.points, report.path.points.len());
    let lo = acc
        .per_point_um
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = acc.per_point_um.iter().copied().fold(0.0, f64::max);
    assert!(lo > 500.0 && hi - lo < 40.0, "{lo:.0}…{hi:.0} µm");
    // Replay with the same tool: the sensor sees the seam where the path
    // says. The approach is an automatic move (short steps only): the
    // operator brings the robot near the path's start first.
    b.send(Command::MoveTo {
        target: report.locations()[0] * Location::translation(0.0, 0.0, -10.0),
        speed_mm_s: 100.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    let p = ReplayParams {
        locations: report.locations(),
        ..ReplayParams::default()
    };
    let outcome = run(&b, ProcedureRequest::Replay(Box::new(p)), true).expect("replayed");
    let ProcedureOutcome::Replay(r) = *outcome else {
        panic!("unexpected outcome");
    };
    assert!(r.completed && r.pass, "{}", r.verdict);
    assert_eq!(r.visited, report.path.points.len());
    assert!(r.max_abs_ys_um < 30.0 && r.max_abs_zs_um < 30.0, "{r:?}");
}

/// Receive events for up to `timeout`, answering confirmations and counting
/// the taught locations in `taught`, until `until(event, taught)` holds;
/// returns that event.
fn drain(
    b: &Backend,
    taught: &mut usize,
    timeout: Duration,
    until: impl Fn(&Event, usize) -> bool,
) -> Option<Event> {
    use seampilot::backend::procedure::ProcedureEvent;
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        match b.recv_timeout(Duration::from_millis(10)) {
            Some(Event::AwaitingConfirmation(_)) => b.send(Command::Confirm(true)).expect("send"),
            Some(e) => {
                if matches!(e, Event::Procedure(ProcedureEvent::Taught { .. })) {
                    *taught += 1;
                }
                if until(&e, *taught) {
                    return Some(e);
                }
            }
            None => {}
        }
    }
    None
}

#[test]
fn pause_holds_a_teach_at_rest_resume_goes_on_and_stop_ends_it() {
    use seampilot::backend::teach::TeachEnd;
    let scenario = support::scenarios::shipped("sine.toml", NoisePreset::None);
    let b = Backend::spawn(Box::new(|| {}));
    b.send(Command::Connect(CellConfig::Simulator {
        scenario: Box::new(scenario),
        // Real time, ten times faster: the teach takes seconds, long
        // enough to pause in the middle.
        time: TimeMode::Real { speed: 10.0 },
    }))
    .expect("send");
    let Event::Connected(conn) = wait_for(&b, Duration::from_secs(10), |e| {
        matches!(e, Event::Connected(_))
    }) else {
        unreachable!()
    };
    b.send(Command::MoveTo {
        target: conn.layout.teach_start.expect("teach start"),
        speed_mm_s: 250.0,
        kind: MotionKind::Joint,
    })
    .expect("send");
    b.send(Command::Start(ProcedureRequest::Teach(Box::default())))
        .expect("send");
    let mut taught = 0usize;
    let paused =
        |want: bool| move |e: &Event, _: usize| matches!(e, Event::Paused(p) if *p == want);
    // Teach a while, then pause.
    drain(&b, &mut taught, Duration::from_mins(1), |_, n| n >= 10).expect("ten locations");
    b.send(Command::Pause).expect("send");
    drain(&b, &mut taught, Duration::from_secs(5), paused(true)).expect("paused");
    // At most the device action under way finishes; then nothing more.
    drain(&b, &mut taught, Duration::from_millis(200), |_, _| false);
    let held = taught;
    drain(&b, &mut taught, Duration::from_millis(800), |_, _| false);
    assert_eq!(taught, held, "no location taught while paused");
    // Resume: teaching goes on.
    b.send(Command::Resume).expect("send");
    drain(&b, &mut taught, Duration::from_secs(5), paused(false)).expect("resumed");
    drain(&b, &mut taught, Duration::from_secs(10), |_, n| n > held)
        .expect("more locations after resuming");
    // Paused again, STOP ends the teach with everything kept.
    b.send(Command::Pause).expect("send");
    drain(&b, &mut taught, Duration::from_secs(5), paused(true)).expect("paused again");
    b.stop();
    let Some(Event::Finished { result, .. }) =
        drain(&b, &mut taught, Duration::from_secs(10), |e, _| {
            matches!(e, Event::Finished { .. })
        })
    else {
        panic!("the teach did not end");
    };
    let ProcedureOutcome::Teach(r) = *result.expect("STOP ends a teach with a report") else {
        panic!("unexpected outcome");
    };
    assert_eq!(r.ended, TeachEnd::Stopped, "{}", r.end_message);
    assert_eq!(r.raw.len(), taught, "every location taught is kept");
}
