//! The controller program itself — `assets/controller/seampilot.v2`, run by
//! the V+ interpreter (`vplus::interp`) against the simulated cell behind a
//! real pty — with the PC's driver, compared with the same scenario
//! in-process, as `tests/serial_pty.rs` compares the Rust emulator: the
//! handshake, moves (straight, joint, a pure reorientation), readings, STOP
//! part way, the program's watchdog with the PC silent, and a robot error
//! that the program's REACTE turns into a fault with the laser off. The
//! controller runs on real time (the PC's timeouts are real).

mod support {
    pub mod device;
    pub mod scenarios;
}

use std::io::Write;
use std::time::{Duration, Instant};

use seampilot::backend::devices::{MotionKind, MoveRequest, SeamPoint};
use seampilot::backend::{Cell, DeviceError, ToolKind};
use seampilot::geometry::Location;
use seampilot::serial::LinkTimings;
use seampilot::serial::protocol::{
    Frame, Incoming, LineReader, MotionOutcome, ReplyBody, Request, code, decode_line, encode_line,
};
use seampilot::sim::vplus::{
    VplusDeviceConfig, VplusPtyCell, shipped_program, spawn_vplus_pty, vplus_pty_cell,
};
use seampilot::sim::{SimCell, TimeMode};

use support::scenarios::NoisePreset;

/// One test at a time: each runs the interpreter in real time (most of a
/// CPU core) behind a pty; on a 2-core machine two at once would starve.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn timings() -> LinkTimings {
    LinkTimings {
        stream_rate_hz: Some(200.0),
        ..LinkTimings::default()
    }
}

fn over_program(noise: NoisePreset) -> VplusPtyCell {
    let sim = SimCell::new(support::scenarios::paper(noise), TimeMode::Virtual);
    vplus_pty_cell(
        sim,
        &shipped_program(),
        &VplusDeviceConfig::default(),
        timings(),
    )
    .expect("the program serves")
}

fn in_process(noise: NoisePreset) -> Cell {
    SimCell::new(support::scenarios::paper(noise), TimeMode::Virtual).cell()
}

fn go(cell: &mut Cell, to: Location, kind: MotionKind) {
    cell.robot
        .move_to(&MoveRequest::operator(to, 100.0, kind))
        .unwrap_or_else(|e| panic!("move to {to}: {e}"));
}

fn point(cell: &mut Cell, n: usize) -> SeamPoint {
    cell.sensor
        .read_averaged(n)
        .expect("reads")
        .point
        .expect("seam in view")
}

#[test]
fn without_noise_the_program_gives_the_in_process_numbers() {
    let _serial = one_at_a_time();
    let mut pc = over_program(NoisePreset::None);
    let mut local = in_process(NoisePreset::None);
    assert_eq!(pc.cell.layout, local.layout);
    for cell in [&mut pc.cell, &mut local] {
        cell.use_tool(ToolKind::Sensor).expect("tool");
    }
    let start = local.layout.calibration_start.expect("plates");
    // A joint move to the plates, a straight line, and a reorientation in
    // place (a MOVES whose position does not change).
    let targets = [
        (start, MotionKind::Joint),
        (
            start * Location::translation(3.0, 1.0, -2.0),
            MotionKind::Linear,
        ),
        (
            start * Location::translation(3.0, 1.0, -2.0) * Location::rx(8.0),
            MotionKind::Linear,
        ),
    ];
    for (to, kind) in targets {
        go(&mut pc.cell, to, kind);
        go(&mut local, to, kind);
        let (a, b) = (
            pc.cell.robot.state().expect("where"),
            local.robot.state().expect("where"),
        );
        // Over the line: four decimals, REAL (f32) arithmetic in the program.
        assert!(
            a.tcp.approx_eq(&b.tcp, 2e-3, 1e-5),
            "{} vs {}",
            a.tcp,
            b.tcp
        );
        for j in 0..6 {
            assert!(
                (a.joints[j] - b.joints[j]).abs() < 2e-3,
                "{:?} {:?}",
                a.joints,
                b.joints
            );
        }
        assert!(!a.status.moving);
        let (p, q) = (point(&mut pc.cell, 3), point(&mut local, 3));
        // Samples travel in µm and 0.01°; the program reads the sensor's
        // records at 0.1 µm.
        assert!((p.ys_mm - q.ys_mm).abs() <= 0.001, "{p:?} {q:?}");
        assert!((p.zs_mm - q.zs_mm).abs() <= 0.001, "{p:?} {q:?}");
        assert!((p.rho_deg - q.rho_deg).abs() <= 0.01, "{p:?} {q:?}");
    }
    let c = pc.link.counters();
    assert_eq!(c.bad_lines + c.malformed, 0, "{c:?}");
    eprintln!("link counters over the program: {c:?}");
}

#[test]
fn stop_over_the_program_halts_a_motion_part_way() {
    let _serial = one_at_a_time();
    let mut pc = over_program(NoisePreset::None);
    pc.cell.use_tool(ToolKind::Sensor).expect("tool");
    let from = pc.cell.robot.state().expect("where").tcp;
    // 100 mm at 20 mm/s: five seconds, unless stopped.
    let to = from.shift(100.0, 0.0, 0.0);
    let stop = pc.cell.stop.clone();
    let raiser = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(500));
        stop.raise();
        Instant::now()
    });
    let e = pc
        .cell
        .robot
        .move_to(&MoveRequest::operator(to, 20.0, MotionKind::Linear))
        .expect_err("stopped");
    let raised = raiser.join().expect("raiser");
    eprintln!("move_to returned {:?} after the raise", raised.elapsed());
    assert!(matches!(e, DeviceError::Stopped), "{e:?}");
    pc.cell.stop.clear();
    let at = pc.cell.robot.state().expect("where");
    assert!(!at.status.moving);
    let travelled = at.tcp.distance_mm(&from);
    assert!(travelled > 1.0 && travelled < 50.0, "{travelled} mm");
    // The arm really stands where the program says.
    let w = pc.sim.world();
    let truth = w.scenario.robot.model.forward(&w.joints) * w.tool;
    assert!(
        truth.approx_eq(&at.tcp, 2e-3, 1e-5),
        "{truth} vs {}",
        at.tcp
    );
}

/// The PC's side of the program's pty, by hand.
struct Bare {
    port: serialport::TTYPort,
    lines: LineReader<serialport::TTYPort>,
}

impl Bare {
    fn open(port: &str) -> Self {
        let port = serialport::new(port, 115_200)
            .timeout(Duration::from_millis(20))
            .open_native()
            .expect("open the pty");
        let reader = port.try_clone_native().expect("clone");
        Self {
            port,
            lines: LineReader::new(reader),
        }
    }

    fn send(&mut self, seq: u16, req: &Request) {
        let line = encode_line(&req.encode(seq).expect("fits")).expect("line");
        self.port.write_all(&line).expect("write");
    }

    /// Lines until `pick` takes one, for at most `max`.
    fn until<T>(&mut self, max: Duration, mut pick: impl FnMut(&Incoming) -> Option<T>) -> T {
        let t0 = Instant::now();
        loop {
            assert!(t0.elapsed() < max, "nothing wanted came within {max:?}");
            match self.lines.read_frame() {
                Ok(Frame::Line(raw)) => {
                    if std::env::var_os("SHOW_LINES").is_some() && raw.first() != Some(&b'S') {
                        eprintln!("< {}", String::from_utf8_lossy(&raw).trim_end());
                    }
                    if let Ok(i) = Incoming::decode(decode_line(&raw).expect("a valid line"))
                        && let Some(t) = pick(&i)
                    {
                        return t;
                    }
                }
                Ok(_) => {}
                Err(e) => assert_eq!(e.kind(), std::io::ErrorKind::TimedOut, "{e}"),
            }
        }
    }
}

/// The program serving the paper cell on a pty, the TCP where it starts, and
/// a bare PC on the pty (keep the device: dropping it stops the program).
fn bare_program() -> (SimCell, Location, seampilot::sim::vplus::RunningVplus, Bare) {
    let sim = SimCell::new(
        support::scenarios::paper(NoisePreset::None),
        TimeMode::Virtual,
    );
    let from = sim.cell().robot.state().expect("where").tcp;
    let device =
        spawn_vplus_pty(&sim, &shipped_program(), &VplusDeviceConfig::default()).expect("serves");
    let pc = Bare::open(&device.port);
    (sim, from, device, pc)
}

#[test]
fn the_program_stops_the_arm_when_the_pc_falls_silent_while_it_streams() {
    let _serial = one_at_a_time();
    let (sim, from, _device, mut pc) = bare_program();
    pc.send(1, &Request::Hello { version: 3 });
    pc.until(Duration::from_secs(2), |i| {
        matches!(i, Incoming::Reply { seq: 1, .. }).then_some(())
    });
    // The sensor stream keeps the writing task busy: the watchdog is in a
    // task that never writes.
    pc.send(2, &Request::Stream { rate_hz: 200.0 });
    let to = from.shift(100.0, 0.0, 0.0).decompose().to_array();
    pc.send(
        3,
        &Request::Move {
            kind: MotionKind::Linear,
            target: to,
            speed_mm_s: 20.0,
        },
    );
    let sent = Instant::now();
    let outcome = pc.until(Duration::from_secs(3), |i| match i {
        Incoming::MotionEnd { seq: 3, outcome } => Some(outcome.clone()),
        _ => None,
    });
    let after = sent.elapsed();
    eprintln!("the program's watchdog stopped the motion {after:?} after the last line");
    assert!(
        matches!(outcome, MotionOutcome::Failed { code: c, .. } if c == code::HEARTBEAT),
        "{outcome:?}"
    );
    // 0.5 s of watchdog, the settle and the line: well before 100 mm at 20 mm/s.
    assert!(
        after >= Duration::from_millis(450) && after < Duration::from_millis(1500),
        "{after:?}"
    );
    assert!(!sim.world().status.moving);
}

#[test]
fn a_robot_error_mid_move_is_a_fault_with_the_laser_off() {
    let _serial = one_at_a_time();
    let (sim, from, _device, mut pc) = bare_program();
    let mut seq = 0;
    let mut ask = |pc: &mut Bare, req: Request| {
        seq += 1;
        let s = seq;
        pc.send(s, &req);
        // The MOVE goes as the fourth line.
        pc.until(Duration::from_secs(2), |i| match i {
            Incoming::Reply { seq: r, body } if *r == s => Some(body.clone()),
            _ => None,
        })
    };
    ask(&mut pc, Request::Hello { version: 3 });
    ask(&mut pc, Request::Arm);
    ask(
        &mut pc,
        Request::Fire {
            power_w: 100.0,
            duration_s: 3.0,
        },
    );
    assert!(sim.world().laser.pulse.is_some(), "the laser fires");
    let to = from.shift(60.0, 0.0, 0.0).decompose().to_array();
    let mv = 4;
    ask(
        &mut pc,
        Request::Move {
            kind: MotionKind::Linear,
            target: to,
            speed_mm_s: 20.0,
        },
    );
    let started = Instant::now();
    // Keep the line alive while the arm moves, then the arm fails.
    while started.elapsed() < Duration::from_millis(600) {
        ask(&mut pc, Request::Heartbeat);
        std::thread::sleep(Duration::from_millis(50));
    }
    sim.set_fault(Some("joint 3: following error".into()));
    let failed = Instant::now();
    let outcome = pc.until(Duration::from_secs(3), |i| match i {
        Incoming::MotionEnd { seq: s, outcome } if *s == mv => Some(outcome.clone()),
        _ => None,
    });
    eprintln!("X after {:?}: {outcome:?}", failed.elapsed());
    assert!(
        matches!(outcome, MotionOutcome::Failed { code: 60, .. }),
        "{outcome:?}"
    );
    let w = sim.world();
    assert!(
        w.laser.pulse.is_none() && !w.laser.armed,
        "laser off: {:?}",
        w.laser
    );
    assert!(!w.status.moving);
}

/// `calibrate-timing --port` against `sim-device --controller`, as an
/// operator types it: the program's stamped samples and position reports
/// give the simulated sensor clock (7.3 ms, 30 ppm). About 10 s of real time,
/// and a CPU core for the interpreter: outside the default run
/// (`cargo test --test serial_vplus -- --ignored`). At the interpreter's
/// assumed 20 µs a step the program cannot carry the 200 Hz stream, so the
/// controller runs at 5 µs a step here (docs/vplus.md).
#[test]
#[ignore = "real time, a CPU core for 10 s"]
fn calibrate_timing_over_the_program() {
    let _serial = one_at_a_time();
    let program = format!(
        "{}/assets/controller/seampilot.v2",
        env!("CARGO_MANIFEST_DIR")
    );
    let (dev, _) = support::device::SimDevice::start_with(
        "sine",
        &[
            "--controller",
            &program,
            "--statement-us",
            "5",
            "--max-s",
            "120",
        ],
        false,
    );
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("timing-over-the-program");
    std::fs::create_dir_all(&dir).expect("dir");
    let tool = dir.join("sensor.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seampilot"))
        .args([
            "calibrate-timing",
            "--port",
            &dev.port,
            "--scenario",
            "sine",
            "--force",
            "--json",
            "--out",
        ])
        .arg(&tool)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let num = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"));
    let truth_ms = 7.3 + 30e-3 * num("epoch_s");
    eprintln!(
        "over the program: {} ± {} ms against {truth_ms:.3}",
        num("offset_ms"),
        num("sigma_ms")
    );
    assert!((num("offset_ms") - truth_ms).abs() < 0.5, "{v}");
    assert!(num("sigma_ms") <= 0.2, "{v}");
}

/// Issue 22's sensor TCP calibration over the program, best method, without
/// noise, against the same calibration in-process: the calibrated tools
/// agree within 2 µm. The PC's guard holds the cell's parts (the scenario's
/// description, as an integrator's cell file would give them): the program,
/// like a real controller, knows none and accepts a move into the plates,
/// which stopped this calibration at pose 1 of 27 before the guard had them.
/// Real time (the best method's pre-flight asks `CHECK` for every candidate
/// pose) and a CPU core for the interpreter: outside the default run.
#[test]
#[ignore = "real time, a CPU core for several minutes"]
fn calibrate_tcp_over_the_program_matches_in_process() {
    let _serial = one_at_a_time();
    let p = seampilot::backend::tcp::TcpParams {
        method: seampilot::backend::tcp::TcpMethod::Best,
        verify: false,
        ..seampilot::backend::tcp::TcpParams::default()
    };
    let local = seampilot::sim::monte_carlo::tcp_on_sim(
        support::scenarios::paper(NoisePreset::None),
        1,
        &p,
    )
    .expect("in-process");
    let sim = SimCell::new(
        support::scenarios::paper(NoisePreset::None),
        TimeMode::Virtual,
    );
    let mut config = VplusDeviceConfig::default();
    config.interpreter.statement_us = 5;
    let mut pc = vplus_pty_cell(sim, &shipped_program(), &config, timings()).expect("serves");
    let start = pc.cell.layout.calibration_start;
    seampilot::sim::monte_carlo::operator_to(&mut pc.cell, ToolKind::Sensor, start, "start")
        .expect("to the plates");
    let mut ctx = seampilot::backend::procedure::RecordingContext::quiet(pc.cell.stop.clone());
    let t0 = Instant::now();
    let over = seampilot::backend::tcp::calibrate_tcp(&mut pc.cell, &mut ctx, &p)
        .expect("calibrates over the program");
    let a = Location::from_array(over.calibration.calibrated_tool);
    let b = Location::from_array(local.calibration.calibrated_tool);
    eprintln!(
        "over the program in {:.0} s: {a} against {b} in-process ({:.2} µm apart)",
        t0.elapsed().as_secs_f64(),
        a.distance_mm(&b) * 1e3
    );
    assert!(a.distance_mm(&b) <= 2e-3, "{a} vs {b}");
}

/// Issue 22: teaching the sine plate on the move at 50 mm/s over the
/// program (5 µs a step, as the timing test), then replaying it on the
/// move, with the simulator's true sensor tool and clock. Real time: outside
/// the default run, with the other real-time tests of the program in CI.
#[test]
#[ignore = "real time, a CPU core for about a minute"]
fn teach_and_replay_on_the_move_over_the_program() {
    use seampilot::backend::teach::{ReplayParams, TeachEnd, TeachParams, replay, teach};
    let _serial = one_at_a_time();
    let sc = support::scenarios::shipped("sine", NoisePreset::Paper);
    let sim = SimCell::new(sc, TimeMode::Virtual);
    let mut config = VplusDeviceConfig::default();
    config.interpreter.statement_us = 5;
    let mut pc = vplus_pty_cell(sim, &shipped_program(), &config, timings()).expect("serves");
    let truth = pc
        .cell
        .truth
        .as_ref()
        .expect("simulated")
        .true_sensor_tool();
    pc.cell.tools.sensor = truth;
    let start = pc.cell.layout.teach_start;
    seampilot::sim::monte_carlo::operator_to(&mut pc.cell, ToolKind::Sensor, start, "start")
        .expect("to the seam");
    let clock = pc.sim.world().timing.sensor_clock();
    let p = TeachParams {
        sensor_clock: clock,
        ..TeachParams::on_the_move(50.0, 1.0)
    };
    let mut ctx = seampilot::backend::procedure::RecordingContext::quiet(pc.cell.stop.clone());
    let r = teach(&mut pc.cell, &mut ctx, &p).expect("taught over the program");
    let a = r.accuracy.expect("the simulator's truth");
    eprintln!(
        "over the program: {:.1} mm, ended {:?} ({}), {:.1} µm RMS, {:.1} µm max; {:?}",
        r.length_mm,
        r.ended,
        r.end_message,
        a.rms_um,
        a.max_um,
        pc.link.counters()
    );
    assert_eq!(r.ended, TeachEnd::SeamLost, "{}", r.end_message);
    assert!(r.length_mm > 210.0, "{} mm of a 215.7 mm seam", r.length_mm);
    assert!(a.rms_um <= 30.0 && a.max_um <= 80.0, "{a:?}");
    let n = r.path.points.len();
    let rp = ReplayParams {
        on_the_move: true,
        sensor_clock: clock,
        speed_mm_s: 50.0,
        ..ReplayParams::for_path(&r.path, ToolKind::Sensor)
    };
    seampilot::backend::motion::position_tool(&mut pc.cell, ToolKind::Sensor, rp.locations[0])
        .expect("the path's start");
    let rr = replay(&mut pc.cell, &mut ctx, &rp).expect("replayed over the program");
    eprintln!(
        "replay over the program: {} readings, pass {}, visited {} of {n}",
        rr.readings.len(),
        rr.pass,
        rr.visited
    );
    assert!(rr.pass, "{}", rr.verdict);
    assert!(rr.completed && rr.visited == n, "{} of {n}", rr.visited);
}

/// The fault campaign's stand-in procedure (to the calibration seam, center
/// on it, step along it) against the program, as `tests/serial_faults.rs`
/// runs it against the emulator: 2 % of the lines lost or corrupted each
/// way, the E-stop pressed, the enabling device released part way. Every
/// run ends recovered or with a clear error, the arm at rest, no motion
/// started twice, every move the PC saw succeed done by the program.
#[test]
#[ignore = "real time, a CPU core for about a minute"]
fn faults_over_the_program_end_clear_with_the_arm_stopped_and_the_journal_intact() {
    use seampilot::sim::device::campaign::{
        CampaignSummary, FaultKind, RunOutcome, run_one_over_program,
    };
    let _serial = one_at_a_time();
    let scenario = seampilot::sim::Scenario::paper().expect("shipped");
    for kind in [
        FaultKind::Corrupt,
        FaultKind::Drop,
        FaultKind::EStop,
        FaultKind::EnableOff,
    ] {
        let runs: Vec<_> = (0..2)
            .map(|i| run_one_over_program(&scenario, kind, 100 + i).expect("simulated"))
            .collect();
        for r in &runs {
            assert!(
                !matches!(r.outcome, RunOutcome::UnclearError { .. }),
                "{r:#?}"
            );
            assert!(r.robot_stopped, "the arm still moving: {r:#?}");
            assert!(r.max_executions <= 1, "a motion started twice: {r:#?}");
            assert!(r.journal_intact, "the journal differs: {r:#?}");
            assert!(r.moves_ok <= r.motions_started, "{r:#?}");
        }
        let s = CampaignSummary::of(kind, &runs);
        eprintln!("over the program: {s:?}");
        assert!(s.all_hold(), "{s:#?}");
        assert!(runs.iter().any(|r| r.struck), "no fault struck: {runs:#?}");
    }
    let refused = run_one_over_program(&scenario, FaultKind::Delay, 1).expect_err("not simulated");
    assert!(refused.contains("not simulated"), "{refused}");
}

impl Bare {
    /// Send `body` (`SEQ VERB args`) as it is, framed: numbers the PC's own
    /// encoder would never write.
    fn send_raw(&mut self, body: &str) {
        let line = encode_line(body).expect("line");
        self.port.write_all(&line).expect("write");
    }

    /// The reply to `seq`: `Ok(body)` or `Err(code)`.
    fn reply(&mut self, seq: u16) -> Result<String, u16> {
        self.until(Duration::from_secs(3), |i| match i {
            Incoming::Reply { seq: s, body } if *s == seq => Some(match body {
                ReplyBody::Ok(b) => Ok(b.clone()),
                ReplyBody::Err { code, .. } => Err(*code),
            }),
            _ => None,
        })
    }
}

/// Issue 26, case 15: the Rust emulator took `TOOL 1e308 0 0 0 0 0`,
/// `STREAM -5` and `STREAM 1e9` with `OK`. Both it and the V+ program now
/// refuse them with `ERR 2` and take the ordinary values.
#[test]
fn both_controllers_refuse_a_tool_no_flange_carries_and_a_rate_no_sensor_gives() {
    let _serial = one_at_a_time();
    let (_sim, _from, _device, program) = bare_program();
    let sim = SimCell::new(
        support::scenarios::paper(NoisePreset::None),
        TimeMode::Virtual,
    );
    let emulator =
        seampilot::sim::device::spawn_pty(&sim, seampilot::sim::device::DeviceConfig::default())
            .expect("serves");
    let emulated = Bare::open(&emulator.port);
    for (who, mut pc) in [("the V+ program", program), ("the emulator", emulated)] {
        pc.send(1, &Request::Hello { version: 3 });
        assert!(pc.reply(1).is_ok(), "{who}: hello");
        for (seq, body) in [
            (2, "2 TOOL 1e308 0 0 0 0 0"),
            (3, "3 TOOL 0 0 250 0 0 400"),
            (4, "4 STREAM -5"),
            (5, "5 STREAM 1e9"),
        ] {
            pc.send_raw(body);
            assert_eq!(pc.reply(seq), Err(code::BAD_ARGUMENT), "{who}: {body}");
        }
        pc.send_raw("6 TOOL 0 0 250 0 0 0");
        assert!(pc.reply(6).is_ok(), "{who}: an ordinary tool");
        pc.send_raw("7 STREAM 100");
        assert!(pc.reply(7).is_ok(), "{who}: an ordinary rate");
        pc.send_raw("8 STREAM 0");
        assert!(pc.reply(8).is_ok(), "{who}: the stream off");
    }
}
