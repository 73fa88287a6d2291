//! The simulated controller: serves a [`SimCell`] over any byte stream with
//! the controller-line protocol (`docs/protocol.md`), and the beam analyzer
//! over a second stream with its own codec. It behaves like the reference V+
//! program in `assets/controller/`: motions run on their own thread while
//! the command loop keeps answering (STOP, WHERE, heartbeats), a watchdog
//! stops any motion when the PC falls silent, a motion command is executed
//! at most once, and the sensor streams compact sample lines.
//!
//! Faults are injected on the line, each from its own seeded stream so a run
//! repeats exactly: `corrupt=P` and `drop=P` per line in both directions,
//! `delay-ms=N` on every line it sends, `disconnect-after=N` commands (the
//! line goes dead for `outage-ms`, or hangs up), `estop-at-s=T` and
//! `enable-off-at-s=T` after the server started.
//!
//! [`spawn_pty`] serves on a pseudo-terminal (what `seampilot sim-device`
//! does) and [`pty_cell`] returns a serial [`Cell`] connected to it — the
//! helper for running any procedure over a real pty in tests.

pub mod campaign;
mod faults;
mod pty;
mod stats;

pub use faults::{FaultError, Faults};
pub use pty::{PtyCell, RunningDevice, pty_cell, spawn, spawn_pty};
pub use stats::{DeviceCounters, DeviceStats, MotionRecord};

use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::beam::{SimAnalyzer, SimLaser};
use super::robot::SimRobot;
use super::{SimCell, SimWorld, lock, sensor};
use crate::backend::cell::StopSignal;
use crate::backend::devices::{
    BeamAnalyzer, DeviceError, Laser, MoveOrigin, MoveRequest, Robot, RobotStatus,
};
use crate::geometry::Location;
use crate::serial::Halves;
use crate::serial::analyzer::{AnalyzerReply, AnalyzerRequest, decode_sentence};
use crate::serial::protocol::{
    self, Frame, Incoming, InfoReply, LastReply, LineReader, MotionOutcome, ReplyBody, Request,
    Sample, WhereReply, code, decode_line, encode_line,
};
use stats::bump;

/// How the simulated controller behaves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeviceConfig {
    /// The faults to inject.
    pub faults: Faults,
    /// Stop any motion after this long without a line from the PC (ms).
    pub watchdog_ms: f64,
    /// The highest sensor stream rate it accepts (Hz).
    pub max_stream_hz: f64,
    /// At `disconnect-after`, close the stream (end of file for the PC)
    /// instead of going silent for `outage-ms`.
    pub hang_up: bool,
}

impl Default for DeviceConfig {
    fn default() -> Self {
        Self {
            faults: Faults::default(),
            watchdog_ms: 500.0,
            max_stream_hz: 2000.0,
            hang_up: false,
        }
    }
}

/// Is the line dead (an injected outage) right now?
#[derive(Debug, Default)]
struct LineState {
    dead_until: Mutex<Option<Instant>>,
}

impl LineState {
    fn dead(&self) -> bool {
        lock(&self.dead_until).is_some_and(|t| Instant::now() < t)
    }
}

/// Flip one random bit of a line (the line feed included: a merged line is a
/// realistic failure too).
fn flip_bit(line: &mut [u8], rng: &mut ChaCha8Rng) {
    if line.is_empty() {
        return;
    }
    let i = rng.random_range(0..line.len());
    line[i] ^= 1 << rng.random_range(0..8);
}

/// Everything the device sends goes through here: faults are applied, and
/// the lock that orders lines is held while a line's content is computed, so
/// a sample taken before a motion's end can never be sent after its `D`.
struct Out {
    tx: Mutex<mpsc::Sender<(Instant, Vec<u8>)>>,
    rng: Mutex<ChaCha8Rng>,
    faults: Faults,
    stats: Arc<DeviceStats>,
}

impl Out {
    fn send(&self, msg: &Incoming) {
        self.send_with(|| msg.encode().ok());
    }

    fn send_with(&self, make: impl FnOnce() -> Option<String>) {
        let tx = lock(&self.tx);
        let Some(body) = make() else { return };
        let Ok(mut line) = encode_line(&body) else {
            return;
        };
        {
            let mut rng = lock(&self.rng);
            if self.faults.drop > 0.0 && rng.random_bool(self.faults.drop) {
                bump(&self.stats.dropped_out);
                return;
            }
            if self.faults.corrupt > 0.0 && rng.random_bool(self.faults.corrupt) {
                flip_bit(&mut line, &mut rng);
                bump(&self.stats.corrupted_out);
            }
        }
        let due = Instant::now() + Duration::from_millis(self.faults.delay_ms);
        let _ = tx.send((due, line));
    }
}

/// The motion slot: at most one motion at a time.
struct MotionSlot {
    running: Option<u16>,
    last: LastReply,
    last_seq: Option<u16>,
    /// Why the running motion is being stopped (a [`code`]).
    cause: Option<u16>,
}

/// The simulated controller's state, shared by its threads.
struct Ctl {
    sim: SimCell,
    robot: Mutex<SimRobot>,
    laser: Mutex<SimLaser>,
    out: Arc<Out>,
    stats: Arc<DeviceStats>,
    motion: Mutex<MotionSlot>,
    jobs: Mutex<Option<mpsc::Sender<(u16, MoveRequest)>>>,
    stream_hz: Mutex<f64>,
    last_rx: Mutex<Instant>,
    line: LineState,
    cfg: DeviceConfig,
    shutdown: Arc<AtomicBool>,
    started: Instant,
}

/// The [`code`] for a device error.
fn code_of(e: &DeviceError) -> u16 {
    match e {
        DeviceError::NotEnabled => code::NOT_ENABLED,
        DeviceError::EStop => code::ESTOP,
        DeviceError::Fault(_) => code::FAULT,
        DeviceError::Stopped => code::STOPPED,
        DeviceError::Unreachable(_) => code::UNREACHABLE,
        DeviceError::Collision { .. } => code::COLLISION,
        DeviceError::Laser(_) => code::LASER,
        DeviceError::Refused(_) => code::BAD_ARGUMENT,
        _ => code::INTERNAL,
    }
}

fn err(e: &DeviceError) -> ReplyBody {
    let message = match e {
        DeviceError::Fault(m) | DeviceError::Laser(m) => m.clone(),
        other => other.to_string(),
    };
    ReplyBody::Err {
        code: code_of(e),
        message,
    }
}

fn ok(fields: String) -> ReplyBody {
    ReplyBody::Ok(fields)
}

fn internal(e: &protocol::ProtocolError) -> ReplyBody {
    ReplyBody::Err {
        code: code::INTERNAL,
        message: e.to_string(),
    }
}

impl Ctl {
    fn status(&self) -> RobotStatus {
        let mut s = self.sim.world().status.clone();
        s.moving = lock(&self.motion).running.is_some();
        s
    }

    /// Stop the running motion, if any, for `cause`.
    fn halt(&self, cause: u16) -> bool {
        let mut m = lock(&self.motion);
        if m.running.is_some() && m.cause.is_none() {
            m.cause = Some(cause);
            self.sim.stop.raise();
            return true;
        }
        false
    }

    fn where_reply(&self) -> ReplyBody {
        // The robot's lock is released before the motion slot is taken.
        let state = lock(&self.robot).state();
        match state {
            Ok(st) => {
                let mut status = st.status;
                status.moving = lock(&self.motion).running.is_some();
                WhereReply {
                    tcp: st.tcp.decompose().to_array(),
                    joints: st.joints,
                    tool: st.tool.decompose().to_array(),
                    status,
                }
                .encode()
                .map_or_else(|e| internal(&e), ok)
            }
            Err(e) => err(&e),
        }
    }

    /// Answer one request; `None` when the handler has replied itself.
    fn handle(&self, seq: u16, req: Request) -> Option<ReplyBody> {
        Some(match req {
            Request::Hello { .. } => ok(format!(
                "{} seampilot-sim {}",
                protocol::PROTOCOL_VERSION,
                protocol::clean_message(&self.sim.scenario().name).replace(' ', "_")
            )),
            Request::Info => {
                let sc = self.sim.scenario();
                let info = InfoReply {
                    alpha_deg: sc.sensor.info.alpha_deg,
                    rate_hz: sc.sensor.info.rate_hz,
                    fov_y_mm: sc.sensor.info.fov_y_mm,
                    fov_z_mm: sc.sensor.info.fov_z_mm,
                    laser_max_w: sc.laser.max_power_w,
                    watchdog_ms: self.cfg.watchdog_ms,
                };
                info.encode().map_or_else(|e| internal(&e), ok)
            }
            Request::Heartbeat | Request::Status => ok(protocol::encode_status(&self.status())),
            Request::Where => self.where_reply(),
            Request::Tool { tool } => {
                if lock(&self.motion).running.is_some() {
                    ReplyBody::Err {
                        code: code::BUSY,
                        message: "cannot change the tool during a motion".into(),
                    }
                } else {
                    match lock(&self.robot).set_tool(&Location::from_array(tool)) {
                        Ok(()) => ok(String::new()),
                        Err(e) => err(&e),
                    }
                }
            }
            Request::Check {
                kind,
                target,
                joints,
            } => {
                let req = MoveRequest {
                    target: Location::from_array(target),
                    speed_mm_s: 1.0,
                    kind,
                    origin: MoveOrigin::Operator,
                    joints,
                };
                match lock(&self.robot).check_move(&req) {
                    Ok(()) => ok(String::new()),
                    Err(e) => err(&e),
                }
            }
            Request::Move {
                kind,
                target,
                speed_mm_s,
                joints,
            } => {
                self.start_motion(
                    seq,
                    MoveRequest {
                        target: Location::from_array(target),
                        speed_mm_s,
                        kind,
                        origin: MoveOrigin::Operator,
                        joints,
                    },
                );
                return None;
            }
            Request::Last => lock(&self.motion)
                .last
                .encode()
                .map_or_else(|e| internal(&e), ok),
            Request::Stop => {
                bump(&self.stats.stops);
                self.halt(code::STOPPED);
                let _ = lock(&self.robot).stop();
                ok(String::new())
            }
            Request::Stream { rate_hz } => {
                *lock(&self.stream_hz) = rate_hz.clamp(0.0, self.cfg.max_stream_hz);
                ok(String::new())
            }
            Request::Arm => match lock(&self.laser).arm() {
                Ok(()) => ok(String::new()),
                Err(e) => err(&e),
            },
            Request::Fire {
                power_w,
                duration_s,
            } => match lock(&self.laser).fire(power_w, duration_s) {
                Ok(()) => ok(String::new()),
                Err(e) => err(&e),
            },
            Request::LaserOff => match lock(&self.laser).off() {
                Ok(()) => ok(String::new()),
                Err(e) => err(&e),
            },
            Request::LaserState => match lock(&self.laser).state() {
                Ok(s) => protocol::encode_laser(&s).map_or_else(|e| internal(&e), ok),
                Err(e) => err(&e),
            },
        })
    }

    /// `MOVE`: refuse, or reply `OK` and hand the motion to the motion thread
    /// (the `OK` leaves before the motion can end, so it precedes the `D`).
    fn start_motion(&self, seq: u16, req: MoveRequest) {
        let reply = |body| {
            self.out.send(&Incoming::Reply { seq, body });
        };
        let mut m = lock(&self.motion);
        if m.last_seq == Some(seq) {
            bump(&self.stats.duplicate_motion_lines);
            return reply(ReplyBody::Err {
                code: code::DUPLICATE,
                message: format!("motion {seq} was received already; not executed again"),
            });
        }
        if let Some(running) = m.running {
            return reply(ReplyBody::Err {
                code: code::BUSY,
                message: format!("motion {running} is running"),
            });
        }
        m.last_seq = Some(seq);
        let refuse = |m: &mut MotionSlot, code: u16, message: String| {
            m.last = LastReply::Ended {
                seq,
                outcome: MotionOutcome::Failed {
                    code,
                    message: message.clone(),
                },
            };
            reply(ReplyBody::Err { code, message });
        };
        let status = self.sim.world().status.clone();
        if status.estop {
            return refuse(&mut m, code::ESTOP, "emergency stop".into());
        }
        if let Some(f) = status.fault {
            return refuse(&mut m, code::FAULT, f);
        }
        if !status.enabled {
            return refuse(&mut m, code::NOT_ENABLED, "robot not enabled".into());
        }
        let max = self.sim.scenario().safety.max_speed_mm_s;
        if !(req.speed_mm_s > 0.0 && req.speed_mm_s <= max + 1e-9) {
            return refuse(
                &mut m,
                code::BAD_ARGUMENT,
                format!("speed {} mm/s outside 0 … {max} mm/s", req.speed_mm_s),
            );
        }
        if let Err(e) = lock(&self.robot).check_move(&req) {
            return refuse(&mut m, code_of(&e), e.to_string());
        }
        let Some(jobs) = lock(&self.jobs).clone() else {
            return refuse(&mut m, code::INTERNAL, "shutting down".into());
        };
        m.running = Some(seq);
        m.cause = None;
        m.last = LastReply::Running { seq };
        self.stats.started(seq, &req);
        reply(ReplyBody::Ok(String::new()));
        let _ = jobs.send((seq, req));
    }

    /// The motion thread: one motion at a time, then its `D` or `X`.
    fn run_motions(&self, jobs: &mpsc::Receiver<(u16, MoveRequest)>) {
        let mut robot = SimRobot::new(
            Arc::clone(&self.sim.world),
            self.sim.clock(),
            self.sim.stop_signal(),
        );
        while let Ok((seq, req)) = jobs.recv() {
            let result = robot.move_to(&req);
            let mut m = lock(&self.motion);
            let cause = m.cause.take();
            self.sim.stop.clear();
            let outcome = match result {
                Ok(r) => MotionOutcome::Done {
                    duration_s: r.duration_s,
                    joints: r.joints,
                },
                Err(e) => MotionOutcome::Failed {
                    code: match e {
                        DeviceError::Stopped => cause.unwrap_or(code::STOPPED),
                        ref other => code_of(other),
                    },
                    message: e.to_string(),
                },
            };
            self.stats
                .ended(seq, matches!(outcome, MotionOutcome::Done { .. }));
            m.running = None;
            m.last = LastReply::Ended {
                seq,
                outcome: outcome.clone(),
            };
            self.out.send(&Incoming::MotionEnd { seq, outcome });
        }
    }

    /// The ticker: heartbeat watchdog, scheduled faults, status events.
    fn run_ticker(&self) {
        let mut last_sent: Option<(bool, bool, Option<String>)> = None;
        let (mut estop_done, mut enable_done) = (false, false);
        let watchdog = Duration::from_secs_f64(self.cfg.watchdog_ms.max(1.0) / 1000.0);
        while !self.shutdown.load(Ordering::SeqCst) {
            let t = self.started.elapsed().as_secs_f64();
            if let Some(at) = self.cfg.faults.estop_at_s
                && !estop_done
                && t >= at
            {
                estop_done = true;
                self.sim.set_estop(true);
                self.halt(code::ESTOP);
            }
            if let Some(at) = self.cfg.faults.enable_off_at_s
                && !enable_done
                && t >= at
            {
                enable_done = true;
                self.sim.set_enabled(false);
                self.halt(code::NOT_ENABLED);
            }
            if lock(&self.last_rx).elapsed() > watchdog && self.halt(code::HEARTBEAT) {
                bump(&self.stats.watchdog_trips);
            }
            let s = self.sim.world().status.clone();
            let key = (s.enabled, s.estop, s.fault.clone());
            if last_sent.as_ref() != Some(&key) {
                last_sent = Some(key);
                self.out.send(&Incoming::Status(self.status()));
            }
            thread::sleep(Duration::from_millis(2));
        }
    }

    /// The sensor stream: one compact sample line per period.
    fn run_stream(&self) {
        let never = StopSignal::new();
        let clock = self.sim.clock();
        let sensor_period_s = 1.0 / self.sim.scenario().sensor.info.rate_hz;
        let mut counter: u8 = 0;
        let mut next = Instant::now();
        while !self.shutdown.load(Ordering::SeqCst) {
            let hz = *lock(&self.stream_hz);
            if !(hz > 0.0) {
                thread::sleep(Duration::from_millis(5));
                next = Instant::now();
                continue;
            }
            // One sensor period of cell time passes per sample: instantly on
            // a virtual clock, by sleeping on a real one.
            clock.wait(sensor_period_s, &never);
            next += Duration::from_secs_f64(1.0 / hz);
            let now = Instant::now();
            if next > now {
                thread::sleep(next - now);
            } else if now - next > Duration::from_millis(50) {
                next = now;
            }
            if self.line.dead() {
                continue;
            }
            self.out.send_with(|| {
                let point = noisy_reading(&mut self.sim.world());
                let s = Sample::from_mm(counter, point);
                counter = counter.wrapping_add(1);
                Some(s.encode())
            });
            bump(&self.stats.samples_sent);
        }
    }
}

/// One reading as the simulated sensor takes it (the same model and noise
/// as `SimSensor::read`, without its wait): `(ys, zs, ρs)` or `None` when
/// the seam is lost.
fn noisy_reading(w: &mut SimWorld) -> Option<(f64, f64, f64)> {
    w.readings += 1;
    let exact = sensor::exact_reading(w)?;
    let noise = w.scenario.noise;
    let s_mm = noise.sensor_um * 1e-3;
    let rng = &mut w.sensor_rng;
    let mut draw = |s: f64| -> f64 {
        let z: f64 = rng.sample(StandardNormal);
        z * s
    };
    let ys = exact.ys_mm + draw(s_mm);
    let zs = exact.zs_mm + draw(s_mm);
    let rho = exact.rho_deg + draw(noise.rho_deg);
    Some((ys, zs, rho))
}

fn transient(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

/// Why [`serve`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServeEnd {
    /// The PC closed the line.
    Eof,
    /// Shut down from outside.
    Shutdown,
    /// An injected hang-up (`disconnect-after` with `hang_up`).
    HungUp,
}

/// Serve the controller protocol for `sim` until the PC closes the line,
/// `shutdown` is raised, or an injected hang-up. Blocks; the motion, ticker,
/// stream and writer threads end with it.
///
/// # Errors
/// A thread cannot be started, or the reader fails for good.
pub fn serve(
    sim: &SimCell,
    (reader, writer): Halves,
    cfg: &DeviceConfig,
    stats: &Arc<DeviceStats>,
    shutdown: &Arc<AtomicBool>,
) -> io::Result<ServeEnd> {
    let f = &cfg.faults;
    let (out_tx, out_rx) = mpsc::channel::<(Instant, Vec<u8>)>();
    let out = Arc::new(Out {
        tx: Mutex::new(out_tx),
        rng: Mutex::new(ChaCha8Rng::seed_from_u64(f.seed ^ 0x0D0D_0001)),
        faults: f.clone(),
        stats: Arc::clone(stats),
    });
    let (job_tx, job_rx) = mpsc::channel();
    let ctl = Arc::new(Ctl {
        robot: Mutex::new(SimRobot::new(
            Arc::clone(&sim.world),
            sim.clock(),
            sim.stop_signal(),
        )),
        laser: Mutex::new(SimLaser::new(Arc::clone(&sim.world), sim.clock())),
        sim: sim.clone(),
        out: Arc::clone(&out),
        stats: Arc::clone(stats),
        motion: Mutex::new(MotionSlot {
            running: None,
            last: LastReply::None,
            last_seq: None,
            cause: None,
        }),
        jobs: Mutex::new(Some(job_tx)),
        stream_hz: Mutex::new(0.0),
        last_rx: Mutex::new(Instant::now()),
        line: LineState::default(),
        cfg: cfg.clone(),
        shutdown: Arc::new(AtomicBool::new(false)),
        started: Instant::now(),
    });
    let writer_thread = {
        let ctl = Arc::clone(&ctl);
        let mut writer = writer;
        thread::Builder::new()
            .name("sim-device-writer".into())
            .spawn(move || {
                for (due, line) in out_rx {
                    let now = Instant::now();
                    if due > now {
                        thread::sleep(due - now);
                    }
                    if ctl.line.dead() {
                        continue;
                    }
                    match writer.write_all(&line).and_then(|()| writer.flush()) {
                        Ok(()) => bump(&ctl.stats.lines_out),
                        Err(e) if transient(&e) => {}
                        Err(_) => break,
                    }
                }
            })?
    };
    let mut helpers = Vec::new();
    {
        let ctl = Arc::clone(&ctl);
        helpers.push(
            thread::Builder::new()
                .name("sim-device-motion".into())
                .spawn(move || ctl.run_motions(&job_rx))?,
        );
    }
    {
        let ctl = Arc::clone(&ctl);
        helpers.push(
            thread::Builder::new()
                .name("sim-device-ticker".into())
                .spawn(move || ctl.run_ticker())?,
        );
    }
    {
        let ctl = Arc::clone(&ctl);
        helpers.push(
            thread::Builder::new()
                .name("sim-device-stream".into())
                .spawn(move || ctl.run_stream())?,
        );
    }
    let end = command_loop(&ctl, reader, shutdown);
    // Wind down: no new motions, helpers stop, then the writer drains.
    ctl.shutdown.store(true, Ordering::SeqCst);
    ctl.halt(code::HEARTBEAT);
    lock(&ctl.jobs).take();
    for h in helpers {
        let _ = h.join();
    }
    drop(out);
    drop(ctl);
    let _ = writer_thread.join();
    end
}

fn command_loop(
    ctl: &Ctl,
    reader: Box<dyn Read + Send>,
    shutdown: &AtomicBool,
) -> io::Result<ServeEnd> {
    let mut rng = ChaCha8Rng::seed_from_u64(ctl.cfg.faults.seed ^ 0x0D0D_0002);
    let f = &ctl.cfg.faults;
    let mut lines = LineReader::new(reader);
    let mut commands: u64 = 0;
    let mut disconnected = false;
    loop {
        if shutdown.load(Ordering::SeqCst) {
            return Ok(ServeEnd::Shutdown);
        }
        let raw = match lines.read_frame() {
            Ok(Frame::Line(raw)) => raw,
            Ok(Frame::TooLong { .. }) => {
                bump(&ctl.stats.bad_lines);
                continue;
            }
            Ok(Frame::Eof) => return Ok(ServeEnd::Eof),
            Err(e) if transient(&e) => continue,
            Err(e) => return Err(e),
        };
        if ctl.line.dead() {
            continue;
        }
        if f.drop > 0.0 && rng.random_bool(f.drop) {
            bump(&ctl.stats.dropped_in);
            continue;
        }
        let mut raw = raw;
        if f.corrupt > 0.0 && rng.random_bool(f.corrupt) {
            flip_bit(&mut raw, &mut rng);
            bump(&ctl.stats.corrupted_in);
        }
        let Ok(body) = decode_line(&raw) else {
            bump(&ctl.stats.bad_lines);
            continue;
        };
        *lock(&ctl.last_rx) = Instant::now();
        let reply = match Request::decode(body) {
            Ok((seq, req)) => {
                bump(&ctl.stats.commands);
                commands += 1;
                ctl.handle(seq, req).map(|b| (seq, b))
            }
            Err((Some(seq), e)) => {
                bump(&ctl.stats.commands);
                commands += 1;
                Some((
                    seq,
                    ReplyBody::Err {
                        code: code::BAD_REQUEST,
                        message: e.to_string(),
                    },
                ))
            }
            Err((None, _)) => {
                bump(&ctl.stats.bad_lines);
                None
            }
        };
        if let Some((seq, body)) = reply {
            ctl.out.send(&Incoming::Reply { seq, body });
        }
        if !disconnected && f.disconnect_after.is_some_and(|n| commands >= n) {
            disconnected = true;
            bump(&ctl.stats.disconnects);
            if ctl.cfg.hang_up {
                return Ok(ServeEnd::HungUp);
            }
            *lock(&ctl.line.dead_until) = Some(Instant::now() + Duration::from_millis(f.outage_ms));
        }
    }
}

/// Serve the beam analyzer's codec for `sim` until the PC closes the line or
/// `shutdown` is raised. Returns at once if the scenario has no analyzer.
///
/// # Errors
/// The reader or writer fails for good.
pub fn serve_analyzer(
    sim: &SimCell,
    (reader, mut writer): Halves,
    shutdown: &AtomicBool,
) -> io::Result<()> {
    let Some(mut analyzer) =
        SimAnalyzer::new(Arc::clone(&sim.world), sim.clock(), sim.stop_signal())
    else {
        return Ok(());
    };
    let mut lines = LineReader::new(reader);
    loop {
        if shutdown.load(Ordering::SeqCst) {
            return Ok(());
        }
        let raw = match lines.read_frame() {
            Ok(Frame::Line(raw)) => raw,
            Ok(Frame::TooLong { .. }) => continue,
            Ok(Frame::Eof) => return Ok(()),
            Err(e) if transient(&e) => continue,
            Err(e) => return Err(e),
        };
        // Hung up while the request was on its way: it goes unanswered and
        // the line closes (the writer is dropped).
        if shutdown.load(Ordering::SeqCst) {
            return Ok(());
        }
        let Ok(req) = decode_sentence(&raw).and_then(|f| AnalyzerRequest::decode(&f)) else {
            continue;
        };
        let reply = match req {
            AnalyzerRequest::Info { id } => AnalyzerReply::Info {
                id,
                info: analyzer.info(),
            },
            AnalyzerRequest::Measure { id } => match analyzer.measure() {
                Ok(m) => AnalyzerReply::Beam {
                    id,
                    d4s_x_um: m.d4s_x_um,
                    d4s_y_um: m.d4s_y_um,
                    centroid_x_mm: m.centroid_x_mm,
                    centroid_y_mm: m.centroid_y_mm,
                    power_w: m.power_w,
                },
                Err(error) => AnalyzerReply::Error { id, error },
            },
        };
        match writer
            .write_all(&reply.encode())
            .and_then(|()| writer.flush())
        {
            Ok(()) => {}
            Err(e) if transient(&e) => {}
            Err(e) => return Err(e),
        }
    }
}
