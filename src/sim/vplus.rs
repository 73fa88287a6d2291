//! The controller program itself, run by the V+ interpreter (`vplus::interp`)
//! against the simulated cell, behind a pseudo-terminal: what
//! `seampilot sim-device --controller assets/controller/seampilot.v2` serves.
//!
//! [`SimMachine`] is the controller's world as the interpreter sees it
//! (`vplus::interp::machine::Machine`):
//! - `SERIAL:1` is the PC's line, the pty; `SERIAL:2` the seam sensor,
//!   whose records (`ys zs rho t`, mm and degrees, `t` the sensor's clock in
//!   ms; `L t` when the seam is lost — the record `sp.sensor` reads) are made
//!   from the simulator's readings at the sensor's rate;
//! - `MOVES` follow the simulator's blended trajectory (the one the Rust
//!   emulator uses), `MOVE` is joint-interpolated here, one motion ahead as V+
//!   plans; collisions and unreachable poses are robot errors;
//! - inputs 1001 (E-stop circuit closed) and 1002 (enabling device held),
//!   outputs 1 (laser armed) and 2 (laser emission) — the program's `SITE`
//!   signals — drive the simulated source, which fires at
//!   [`VplusDeviceConfig::laser_power_w`] (the program cannot set a power:
//!   it is set on the source).
//!
//! The interpreter runs on controller time: [`VplusDeviceConfig::speed`]
//! controller seconds per wall-clock second (1: real time), paced by a
//! thread that catches the interpreter up with the wall clock every
//! millisecond.

use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use vplus::interp::machine::{Machine, MotionParams, RobotError, Target};
use vplus::interp::{Config, Interpreter, TaskState};

use super::device::MotionRecord;
use super::vplus_line::{FaultyLine, LineFaultCounters, LineFaults, Way};
use super::{SimCell, SimWorld, lock};
use crate::backend::devices::PathRequest;
use crate::geometry::{Joints, Location, RobotModel};

/// The PC's line.
const PORT_PC: usize = 1;
/// The seam sensor's line.
const PORT_SENSOR: usize = 2;
/// SITE inputs and outputs of the controller program (`sp.config`).
const SIG_ESTOP_OK: u32 = 1001;
const SIG_ENABLE: u32 = 1002;
const SIG_LASER_ARM: u32 = 1;
const SIG_LASER_FIRE: u32 = 2;
/// The V+ error code given to a robot error of the simulated arm. ASSUMED:
/// the numbers of V+'s motion errors are not in the sources available; the
/// program forwards the code in its `X … 60` line, the PC reads the words.
pub const ROBOT_ERROR_CODE: i32 = -1000;

/// How the interpreted controller runs.
#[derive(Clone, Debug)]
pub struct VplusDeviceConfig {
    /// Controller seconds per wall-clock second (1: real time).
    pub speed: f64,
    /// The line's speed (bit/s) for `WRITE`'s wait.
    pub baud: u32,
    /// The power the simulated source fires at while output 2 is on (W).
    pub laser_power_w: f64,
    /// The interpreter's scheduling and cost settings.
    pub interpreter: Config,
    /// Faults on the PC's line (none by default).
    pub line_faults: LineFaults,
}

impl Default for VplusDeviceConfig {
    fn default() -> Self {
        Self {
            speed: 1.0,
            baud: 115_200,
            laser_power_w: 500.0,
            interpreter: program_priorities(Config::default()),
            line_faults: LineFaults::default(),
        }
    }
}

/// The task priorities `assets/controller/README.md` tells the integrator to
/// configure (`CONFIG_C`): task 5 (the position samples) 30 in every slice,
/// task 4 (the watchdog) 28, task 3 (the sensor) 26, task 2 (the PC's line)
/// 15 in slices 0–12 and 20 in 13–15; tasks 0 and 1 keep V+'s defaults
/// (User's Guide p. 58, the interpreter's `Config`).
#[must_use]
pub fn program_priorities(config: Config) -> Config {
    let mut c = config
        .with_priority_everywhere(5, 30)
        .with_priority_everywhere(4, 28)
        .with_priority_everywhere(3, 26);
    for slice in 0..16 {
        c = c.with_priority(2, slice, if slice < 13 { 15 } else { 20 });
    }
    c
}

/// A motion under way.
#[derive(Clone, Debug)]
enum Motion {
    /// Joint-interpolated from `from` to `to`, starting at `t0_s` for `dur_s`.
    Joint {
        from: Joints,
        to: Joints,
        t0_s: f64,
        dur_s: f64,
    },
    /// One straight line from `from` to `to` (the orientation turned along
    /// it), starting at `t0_s` for `dur_s`: a `MOVES` started at rest.
    Line {
        from: Location,
        to: Location,
        t0_s: f64,
        dur_s: f64,
    },
    /// Straight lines blended on the simulator's continuous trajectory (a
    /// `MOVES` that came while another ran); the length of the segment
    /// queued last, to tell when the arm has reached it.
    Path { last_segment_mm: f64 },
}

/// The pose a fraction `f` of the way from `a` to `b`: the position on the
/// line, the orientation turned by the same fraction (slerp).
fn between(a: &Location, b: &Location, f: f64) -> Location {
    use nalgebra::{Rotation3, UnitQuaternion};
    let qa = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*a.rotation()));
    let qb = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*b.rotation()));
    let q = qa
        .try_slerp(&qb, f, 1e-9)
        .unwrap_or(if f < 0.5 { qa } else { qb });
    let p = a.position() + (b.position() - a.position()) * f;
    Location::from_parts(p, *q.to_rotation_matrix().matrix())
}

/// The controller's world: the simulated cell, its lines and signals.
pub struct SimMachine {
    sim: SimCell,
    model: RobotModel,
    now_s: f64,
    baud: u32,
    laser_power_w: f64,
    pc_rx: Receiver<u8>,
    pc_tx: Box<dyn Write + Send>,
    /// The faults on the way to the PC.
    pc_out: FaultyLine,
    pc_attached: bool,
    sensor_attached: bool,
    sensor_bytes: VecDeque<u8>,
    next_sample_s: f64,
    sample_period_s: f64,
    motion: Option<Motion>,
    /// The last waypoint queued on the path under way.
    last_waypoint: Option<Location>,
    /// The motion waiting behind the one under way (a joint move follows
    /// only when the one before has ended).
    queued: Option<(Target, MotionParams)>,
    robot_error: Option<RobotError>,
    outputs: [bool; 8],
    was_estop: bool,
    /// What the program printed on the terminal.
    pub terminal: Arc<Mutex<Vec<String>>>,
    /// Every motion the program started, for the fault campaign's check
    /// that none ran twice (`seq` is the order of starting; the target is
    /// the TCP's, a precision point's by the model and the tool).
    pub motions: Arc<Mutex<Vec<MotionRecord>>>,
}

impl std::fmt::Debug for SimMachine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimMachine")
            .field("now_s", &self.now_s)
            .finish_non_exhaustive()
    }
}

impl SimMachine {
    /// The world of `sim`, the PC's line as a byte source and sink.
    #[must_use]
    pub fn new(
        sim: SimCell,
        pc_rx: Receiver<u8>,
        pc_tx: Box<dyn Write + Send>,
        cfg: &VplusDeviceConfig,
        faults: Arc<LineFaultCounters>,
    ) -> Self {
        let sc = sim.scenario();
        let model = sc.robot.model.clone();
        let rate = sc.sensor.info.rate_hz.max(1.0);
        Self {
            sim,
            model,
            now_s: 0.0,
            baud: cfg.baud,
            laser_power_w: cfg.laser_power_w,
            pc_rx,
            pc_tx,
            pc_out: FaultyLine::new(cfg.line_faults, Way::Out, faults),
            pc_attached: false,
            sensor_attached: false,
            sensor_bytes: VecDeque::new(),
            next_sample_s: 0.0,
            sample_period_s: 1.0 / rate,
            motion: None,
            last_waypoint: None,
            queued: None,
            robot_error: None,
            outputs: [false; 8],
            was_estop: false,
            terminal: Arc::new(Mutex::new(Vec::new())),
            motions: Arc::new(Mutex::new(Vec::new())),
        }
    }

    /// The motions under way have ended: `reached` or not.
    fn close_records(&self, reached: bool) {
        for r in lock(&self.motions).iter_mut().filter(|r| r.done.is_none()) {
            r.done = Some(reached);
        }
    }

    fn raise(&mut self, w: &mut SimWorld, message: String) {
        // V+ prints a robot error on the terminal.
        lock(&self.terminal).push(format!("*robot error* {message}"));
        w.path_halt();
        self.motion = None;
        self.queued = None;
        w.status.moving = false;
        self.close_records(false);
        self.robot_error.get_or_insert(RobotError {
            code: ROBOT_ERROR_CODE,
            message,
        });
    }

    /// The motion under way has ended: start the one queued behind it.
    fn ended(&mut self, w: &mut SimWorld) {
        self.motion = None;
        w.status.moving = false;
        // Reached; the motion queued behind it (the last record) starts now.
        let keep = usize::from(self.queued.is_some());
        {
            let mut log = lock(&self.motions);
            let n = log.len().saturating_sub(keep);
            for r in log[..n].iter_mut().filter(|r| r.done.is_none()) {
                r.done = Some(true);
            }
        }
        if let Some((target, params)) = self.queued.take()
            && let Err(e) = self.begin(w, target, params)
        {
            self.robot_error.get_or_insert(e);
        }
    }

    fn tcp(&self, w: &SimWorld) -> Location {
        self.model.forward(&w.joints) * w.tool
    }

    /// Start `target` now (nothing under way, or a straight line blended
    /// onto the path under way).
    fn begin(
        &mut self,
        w: &mut SimWorld,
        target: Target,
        params: MotionParams,
    ) -> Result<(), RobotError> {
        let refuse = |message: String| RobotError {
            code: ROBOT_ERROR_CODE,
            message,
        };
        if w.status.estop {
            return Err(refuse("emergency stop: arm power off".into()));
        }
        if !w.status.enabled {
            return Err(refuse("arm power off (enabling device released)".into()));
        }
        match (target, params.straight) {
            (Target::Trans(c), true) => {
                let to = Location::from_array(c);
                let speed = if params.mmps {
                    params.speed
                } else {
                    params.speed * 2.5
                };
                let speed = speed.clamp(0.1, 2000.0);
                let here = self.tcp(w);
                // A line under way with a length of its own: the two are
                // blended from here on the continuous trajectory (a PATH's
                // MOVES, one after the other without BREAK).
                let blend_from = match &self.motion {
                    Some(Motion::Line { to: end, .. }) if end.distance_mm(&here) > 0.05 => {
                        Some(*end)
                    }
                    _ => None,
                };
                let on_path = matches!(self.motion, Some(Motion::Path { .. }));
                if blend_from.is_some() || on_path {
                    // Onto the trajectory: from the line's end (then to the
                    // new target), or after the path's last waypoint.
                    let (waypoints, from) = match blend_from {
                        Some(end) => (vec![end, to], end),
                        None => (vec![to], self.last_waypoint.unwrap_or(here)),
                    };
                    let req = PathRequest {
                        waypoints,
                        speed_mm_s: speed,
                        blend_mm: 0.0,
                        basis: None,
                    };
                    w.path_request(self.now_s, &self.model, &req)
                        .map_err(|e| refuse(e.to_string()))?;
                    self.last_waypoint = Some(to);
                    self.motion = Some(Motion::Path {
                        last_segment_mm: from.distance_mm(&to),
                    });
                    return Ok(());
                }
                // At rest: one line, position and orientation together.
                let flange = to * w.tool.inverse();
                self.model
                    .inverse_nearest(&flange, &w.joints)
                    .map_err(|e| refuse(e.to_string()))?;
                let setup = &w.scenario.robot;
                let d_mm = here.distance_mm(&to);
                let dur_s = [
                    d_mm / speed,
                    here.angle_to_deg(&to) / setup.rot_speed_deg_s.max(1.0),
                    2.0 * (d_mm / setup.accel_mm_s2.max(1.0)).sqrt(),
                ]
                .into_iter()
                .fold(0.0, f64::max)
                .max(1e-3);
                w.status.moving = true;
                w.moves += 1;
                self.last_waypoint = Some(to);
                self.motion = Some(Motion::Line {
                    from: here,
                    to,
                    t0_s: self.now_s,
                    dur_s,
                });
                Ok(())
            }
            (target, _) => {
                let to = match target {
                    Target::Joints(q) => q,
                    Target::Trans(c) => {
                        let flange = Location::from_array(c) * w.tool.inverse();
                        self.model
                            .inverse_nearest(&flange, &w.joints)
                            .map_err(|e| refuse(e.to_string()))?
                    }
                };
                if !self.model.within_limits(&to) {
                    return Err(refuse(
                        "joint limit: the target is outside the joint range".into(),
                    ));
                }
                let from = w.joints;
                let travel_deg = (0..6).map(|j| (to[j] - from[j]).abs()).fold(0.0, f64::max);
                let setup = &w.scenario.robot;
                let d_mm = (self.model.forward(&to) * w.tool).distance_mm(&self.tcp(w));
                let v = if params.mmps {
                    params.speed
                } else {
                    params.speed * 2.5
                };
                let dur_s = [
                    travel_deg / setup.rot_speed_deg_s.max(1.0),
                    d_mm / v.max(0.1),
                    2.0 * (d_mm / setup.accel_mm_s2.max(1.0)).sqrt(),
                ]
                .into_iter()
                .fold(0.0, f64::max)
                .max(1e-3);
                w.status.moving = true;
                w.moves += 1;
                self.motion = Some(Motion::Joint {
                    from,
                    to,
                    t0_s: self.now_s,
                    dur_s,
                });
                Ok(())
            }
        }
    }
}

/// A smooth 0 → 1 profile (zero speed at both ends).
fn smooth(f: f64) -> f64 {
    let f = f.clamp(0.0, 1.0);
    f * f * (3.0 - 2.0 * f)
}

impl Machine for SimMachine {
    fn advance(&mut self, now_s: f64) {
        self.now_s = now_s;
        let sim = self.sim.clone();
        let mut w = sim.world();
        // The E-stop cuts arm power: the motion stops, a robot error.
        if w.status.estop && !self.was_estop && (self.motion.is_some() || w.status.moving) {
            self.raise(&mut w, "emergency stop: arm power off".into());
        }
        self.was_estop = w.status.estop;
        // A fault of the arm (a drive, a following error) during a motion.
        if let Some(f) = w.status.fault.clone()
            && (self.motion.is_some() || self.queued.is_some())
        {
            self.raise(&mut w, f);
        }
        if w.status.estop {
            w.laser.off(now_s);
            self.outputs[SIG_LASER_ARM as usize] = false;
            self.outputs[SIG_LASER_FIRE as usize] = false;
        }
        match self.motion.clone() {
            Some(Motion::Joint {
                from,
                to,
                t0_s,
                dur_s,
            }) => {
                let f = smooth((now_s - t0_s) / dur_s);
                let q: Joints = std::array::from_fn(|j| from[j] + (to[j] - from[j]) * f);
                if let Err(e) = w.check_collision(&q) {
                    let msg = e.to_string();
                    self.raise(&mut w, msg);
                } else {
                    w.set_joints(q);
                    if f >= 1.0 {
                        self.ended(&mut w);
                    }
                }
            }
            Some(Motion::Line {
                from,
                to,
                t0_s,
                dur_s,
            }) => {
                let f = smooth((now_s - t0_s) / dur_s);
                let flange = between(&from, &to, f) * w.tool.inverse();
                match self.model.inverse_nearest(&flange, &w.joints) {
                    Ok(q) if self.model.within_limits(&q) => {
                        // Collisions at the line's end, as the emulator and
                        // the in-process simulator judge a straight move.
                        let collided = if f >= 1.0 {
                            w.check_collision(&q).err()
                        } else {
                            None
                        };
                        if let Some(e) = collided {
                            let msg = e.to_string();
                            self.raise(&mut w, msg);
                        } else {
                            w.set_joints(q);
                            if f >= 1.0 {
                                self.ended(&mut w);
                            }
                        }
                    }
                    Ok(_) => self.raise(&mut w, "joint limit reached on the line".into()),
                    Err(e) => {
                        let msg = format!("the line leaves the arm's reach: {e}");
                        self.raise(&mut w, msg);
                    }
                }
            }
            Some(Motion::Path { .. }) => {
                w.path_sync(now_s);
                if let Some(f) = w.status.fault.clone() {
                    self.raise(&mut w, f);
                } else if !w.path_moving() {
                    self.ended(&mut w);
                }
            }
            None => {}
        }
        w.laser.settle(now_s);
        // The sensor's records, at its rate, each as it is complete.
        if self.sensor_attached {
            while self.next_sample_s <= now_s {
                let t = self.next_sample_s;
                self.next_sample_s += self.sample_period_s;
                let r = w.sensor_reading(t);
                let stamp_ms = (r.stamp_s.unwrap_or(t).max(0.0) * 1000.0).round();
                let line = match r.point {
                    Some(p) => format!(
                        "{:.4} {:.4} {:.4} {stamp_ms:.0}\n",
                        p.ys_mm, p.zs_mm, p.rho_deg
                    ),
                    None => format!("L {stamp_ms:.0}\n"),
                };
                self.sensor_bytes.extend(line.bytes());
            }
        } else {
            self.next_sample_s = now_s;
        }
    }

    fn attach_serial(&mut self, device: &str) -> Result<usize, i32> {
        match device.to_ascii_uppercase().as_str() {
            "SERIAL:1" => {
                self.pc_attached = true;
                Ok(PORT_PC)
            }
            "SERIAL:2" => {
                self.sensor_attached = true;
                Ok(PORT_SENSOR)
            }
            // V+ "*Illegal I/O device*"-like: ASSUMED code (see ROBOT_ERROR_CODE).
            _ => Err(-500),
        }
    }

    fn baud(&self, _port: usize) -> u32 {
        self.baud
    }

    fn read_byte(&mut self, port: usize) -> Option<u8> {
        match port {
            PORT_PC => self.pc_rx.try_recv().ok(),
            PORT_SENSOR => self.sensor_bytes.pop_front(),
            _ => None,
        }
    }

    fn write_bytes(&mut self, port: usize, bytes: &[u8]) {
        if port == PORT_PC {
            let bytes = self.pc_out.pass(bytes);
            // A PC that went away loses the bytes, as a serial line would.
            if let Err(e) = self
                .pc_tx
                .write_all(&bytes)
                .and_then(|()| self.pc_tx.flush())
            {
                log::debug!("sim vplus: the PC's line is closed: {e}");
            }
        }
    }

    fn here(&self) -> [f64; 6] {
        let w = self.sim.world();
        self.tcp(&w).to_array()
    }

    fn joints(&self) -> [f64; 6] {
        self.sim.world().joints
    }

    fn set_tool(&mut self, tool: [f64; 6]) {
        self.sim.world().tool = Location::from_array(tool);
    }

    fn in_range(&self, target: &Target) -> i32 {
        let w = self.sim.world();
        let q = match target {
            Target::Joints(q) => Some(*q),
            Target::Trans(c) => {
                let flange = Location::from_array(*c) * w.tool.inverse();
                self.model.inverse_nearest(&flange, &w.joints).ok()
            }
        };
        // INRANGE knows the arm, not the cell: reach and joint limits only
        // (a real controller has no model of the plates; the PC's guard
        // checks the cell's parts, and a collision on the way is a crash).
        match q {
            None => 1,
            Some(q) if !self.model.within_limits(&q) => 2,
            Some(_) => 0,
        }
    }

    fn start_motion(&mut self, target: Target, params: MotionParams) -> Result<(), RobotError> {
        let sim = self.sim.clone();
        let mut w = sim.world();
        let tcp = match target {
            Target::Trans(t) => t,
            Target::Joints(q) => (self.model.forward(&q) * w.tool).decompose().to_array(),
        };
        {
            let mut log = lock(&self.motions);
            let seq = u16::try_from(log.len() % 65_536).unwrap_or(u16::MAX);
            log.push(MotionRecord {
                seq,
                target: tcp,
                done: None,
            });
        }
        match (&self.motion, params.straight, target) {
            (None, ..) => self.begin(&mut w, target, params),
            // A straight line after a straight line: blended onto the path.
            (Some(Motion::Path { .. } | Motion::Line { .. }), true, Target::Trans(_)) => {
                self.begin(&mut w, target, params)
            }
            _ => {
                self.queued = Some((target, params));
                Ok(())
            }
        }
    }

    fn ready_for_next(&self) -> bool {
        if self.queued.is_some() {
            return false;
        }
        match &self.motion {
            None | Some(Motion::Joint { .. } | Motion::Line { .. }) => true,
            Some(Motion::Path { last_segment_mm }) => {
                let w = self.sim.world();
                // One motion ahead: the arm is on the last segment queued.
                w.path
                    .as_ref()
                    .is_none_or(|m| m.remaining_mm() <= *last_segment_mm + 1e-6)
            }
        }
    }

    fn moving(&self) -> bool {
        self.motion.is_some() || self.queued.is_some()
    }

    fn brake(&mut self) {
        let sim = self.sim.clone();
        let mut w = sim.world();
        w.path_halt();
        w.status.moving = false;
        self.motion = None;
        self.queued = None;
        self.close_records(false);
    }

    fn take_robot_error(&mut self) -> Option<RobotError> {
        self.robot_error.take()
    }

    fn signal(&self, n: u32) -> bool {
        let w = self.sim.world();
        match n {
            SIG_ESTOP_OK => !w.status.estop,
            SIG_ENABLE => w.status.enabled,
            n if (n as usize) < self.outputs.len() => self.outputs[n as usize],
            _ => false,
        }
    }

    fn set_signal(&mut self, n: u32, on: bool) {
        if (n as usize) >= self.outputs.len() {
            return;
        }
        let sim = self.sim.clone();
        let mut w = sim.world();
        let now = self.now_s;
        match n {
            SIG_LASER_ARM => {
                if on && !w.status.estop {
                    w.laser.armed = true;
                } else {
                    w.laser.off(now);
                    self.outputs[SIG_LASER_FIRE as usize] = false;
                }
                self.outputs[n as usize] = w.laser.armed;
                return;
            }
            SIG_LASER_FIRE => {
                if on && w.laser.armed && !w.status.estop {
                    if w.laser.pulse.is_none() {
                        w.laser.pulse = Some((self.laser_power_w, now, f64::INFINITY));
                        w.laser.pulses += 1;
                    }
                } else if let Some((p, start, _)) = w.laser.pulse {
                    // Off now: the pulse ends here.
                    w.laser.pulse = Some((p, start, now));
                    w.laser.settle(now);
                }
                self.outputs[n as usize] = w.laser.pulse.is_some();
                return;
            }
            _ => {}
        }
        self.outputs[n as usize] = on;
    }

    fn terminal(&mut self, line: &str) {
        log::info!("controller terminal: {line}");
        lock(&self.terminal).push(line.to_string());
    }
}

/// The interpreted controller program serving on a pseudo-terminal.
pub struct RunningVplus {
    /// The device the PC opens.
    pub port: String,
    /// What the program printed on the controller's terminal.
    pub terminal: Arc<Mutex<Vec<String>>>,
    /// Each task's state, refreshed every few milliseconds.
    pub tasks: Arc<Mutex<Vec<TaskState>>>,
    /// What the line's faults did.
    pub line_faults: Arc<LineFaultCounters>,
    /// The motions the program started ([`SimMachine::motions`]).
    pub motions: Arc<Mutex<Vec<MotionRecord>>>,
    shutdown: Arc<AtomicBool>,
    _slave: serialport::TTYPort,
}

impl std::fmt::Debug for RunningVplus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunningVplus")
            .field("port", &self.port)
            .finish_non_exhaustive()
    }
}

impl RunningVplus {
    /// Stop the controller (its threads end within a few milliseconds).
    pub fn shutdown(&self) {
        self.shutdown.store(true, Ordering::SeqCst);
    }
}

impl Drop for RunningVplus {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// Load `files` (name, text) — refused as the controller would refuse them —
/// start `sp.main` in task 0 (the program's `EXECUTE 0 sp.main`) and serve
/// it on a new pty.
///
/// # Errors
/// The checker refuses the files, the program cannot start, no pty.
pub fn spawn_vplus_pty(
    sim: &SimCell,
    files: &[(String, String)],
    cfg: &VplusDeviceConfig,
) -> io::Result<RunningVplus> {
    let (master, slave) = serialport::TTYPort::pair().map_err(io::Error::from)?;
    let port = serialport::SerialPort::name(&slave)
        .ok_or_else(|| io::Error::other("the pty has no device name"))?;
    let mut reader = master.try_clone_native().map_err(io::Error::from)?;
    let (tx, rx) = channel();
    let shutdown = Arc::new(AtomicBool::new(false));
    let stop = Arc::clone(&shutdown);
    let faults = Arc::new(LineFaultCounters::default());
    let mut pc_in = FaultyLine::new(cfg.line_faults, Way::In, Arc::clone(&faults));
    thread::Builder::new()
        .name("vplus-rx".into())
        .spawn(move || {
            let mut buf = [0u8; 256];
            while !stop.load(Ordering::SeqCst) {
                match reader.read(&mut buf) {
                    Ok(0) => thread::sleep(Duration::from_millis(1)),
                    Ok(n) => {
                        if pc_in.pass(&buf[..n]).iter().any(|b| tx.send(*b).is_err()) {
                            return;
                        }
                    }
                    Err(e)
                        if e.kind() == io::ErrorKind::TimedOut
                            || e.kind() == io::ErrorKind::WouldBlock => {}
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                    Err(_) => thread::sleep(Duration::from_millis(5)),
                }
            }
        })?;
    let machine = SimMachine::new(sim.clone(), rx, Box::new(master), cfg, Arc::clone(&faults));
    let terminal = Arc::clone(&machine.terminal);
    let motions = Arc::clone(&machine.motions);
    let mut interp = Interpreter::load(files, machine, cfg.interpreter.clone())
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e.to_string()))?;
    interp.execute(0, "sp.main", &[]).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("EXECUTE 0 sp.main: {}", e.message),
        )
    })?;
    let tasks = Arc::new(Mutex::new(Vec::new()));
    let (stop, states) = (Arc::clone(&shutdown), Arc::clone(&tasks));
    let speed = cfg.speed.clamp(0.01, 100.0);
    thread::Builder::new()
        .name("vplus-controller".into())
        .spawn(move || {
            let start = Instant::now();
            let mut last_states = Instant::now();
            while !stop.load(Ordering::SeqCst) {
                interp.run_until(start.elapsed().as_secs_f64() * speed);
                if last_states.elapsed() > Duration::from_millis(5) {
                    last_states = Instant::now();
                    *lock(&states) = (0..7).map(|n| interp.task_state(n)).collect();
                }
                thread::sleep(Duration::from_micros(500));
            }
        })?;
    Ok(RunningVplus {
        port,
        terminal,
        tasks,
        line_faults: faults,
        motions,
        shutdown,
        _slave: slave,
    })
}

/// A serial cell talking to the controller program in the interpreter over
/// a real pty: the helper for running any procedure against the program.
pub struct VplusPtyCell {
    /// The cell: serial robot (guarded), sensor, laser, with the simulator's
    /// truth attached so procedure errors can be measured.
    pub cell: crate::backend::cell::Cell,
    /// The controller line (its counters).
    pub link: crate::serial::Link,
    /// The simulator behind the program.
    pub sim: SimCell,
    /// The interpreted controller.
    pub device: RunningVplus,
}

impl std::fmt::Debug for VplusPtyCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VplusPtyCell")
            .field("device", &self.device)
            .finish_non_exhaustive()
    }
}

/// Start the controller program `files` for `sim` on a pty and open a serial
/// cell on it, configured from the scenario with `timings` (as
/// `sim::device::pty_cell` does for the Rust emulator).
///
/// # Errors
/// The program does not load or start, no pty, or the cell cannot connect.
pub fn vplus_pty_cell(
    sim: SimCell,
    files: &[(String, String)],
    cfg: &VplusDeviceConfig,
    timings: crate::serial::LinkTimings,
) -> Result<VplusPtyCell, crate::backend::devices::DeviceError> {
    use crate::backend::cell::StopSignal;
    use crate::backend::devices::DeviceError;
    use crate::serial::{PortConnector, SerialConfig, open_cell_with};
    let device = spawn_vplus_pty(&sim, files, cfg).map_err(|e| DeviceError::Unavailable {
        reason: e.to_string(),
        port: "a new pty".into(),
    })?;
    let mut sc = SerialConfig::describing(&device.port, sim.scenario().description());
    sc.timings = timings;
    let controller = Box::new(PortConnector::new(&device.port, sc.baud));
    let (mut cell, link) = open_cell_with(controller, None, &sc, StopSignal::new())?;
    cell.truth = Some(Box::new(super::SimTruth {
        world: Arc::clone(&sim.world),
    }));
    Ok(VplusPtyCell {
        cell,
        link,
        sim,
        device,
    })
}

/// The shipped controller program, `assets/controller/seampilot.v2`, as
/// `(name, text)` for [`spawn_vplus_pty`] (compiled in, so tests and the
/// benches need no path).
#[must_use]
pub fn shipped_program() -> Vec<(String, String)> {
    vec![(
        "assets/controller/seampilot.v2".to_string(),
        include_str!("../../assets/controller/seampilot.v2").to_string(),
    )]
}
