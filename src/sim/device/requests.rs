//! The device's command loop: reads the PC's lines, injects the inbound
//! faults and the scheduled disconnect, and answers each request.

use std::io::{self, Read};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::line::{flip_bit, transient};
use super::stats::bump;
use super::{Ctl, ServeEnd};
use crate::backend::devices::{DeviceError, Laser, MotionKind, MoveOrigin, MoveRequest, Robot};
use crate::geometry::Location;
use crate::serial::protocol::{
    self, Frame, Incoming, InfoReply, LineReader, ReplyBody, Request, WhereReply, code,
    decode_line, encode_six,
};
use crate::sim::lock;

/// The [`code`] for a device error.
pub(super) fn code_of(e: &DeviceError) -> u16 {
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
    /// `WHERE`, `WHERE J`, `WHERE T`: one part of the robot's state each.
    fn where_reply(&self, part: &Request) -> ReplyBody {
        // The robot's lock is released before the motion slot is taken.
        let state = lock(&self.robot).state();
        match state {
            Ok(st) => {
                let fields = match part {
                    Request::WhereJoints => encode_six(&st.joints),
                    Request::WhereTool => encode_six(&st.tool.decompose().to_array()),
                    _ => {
                        let mut status = st.status;
                        status.moving = lock(&self.motion).running.is_some();
                        WhereReply {
                            tcp: st.tcp.decompose().to_array(),
                            status,
                        }
                        .encode()
                    }
                };
                fields.map_or_else(|e| internal(&e), ok)
            }
            Err(e) => err(&e),
        }
    }

    /// A precision point (`MOVE P`, `CHECK P`) as the controller takes it:
    /// each joint inside its limits (V+ `INRANGE`), and the TCP the joints
    /// give with the tool inside the workspace; the move's target is that
    /// TCP, by the controller's own kinematics. Else the code and why.
    pub(super) fn precision_point(
        &self,
        joints: &[f64; 6],
        speed_mm_s: f64,
    ) -> Result<MoveRequest, (u16, String)> {
        let model = lock(&self.robot).model().clone();
        for j in 0..6 {
            let (lo, hi) = (model.joint_min_deg[j], model.joint_max_deg[j]);
            if !(lo..=hi).contains(&joints[j]) {
                return Err((
                    code::UNREACHABLE,
                    format!(
                        "precision point: joint {} at {:.4} deg outside {lo} ... {hi} deg",
                        j + 1,
                        joints[j]
                    ),
                ));
            }
        }
        let tool = self.sim.world().tool;
        let target = model.forward(joints) * tool;
        let p = target.position();
        let safety = &self.sim.scenario().safety;
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let (lo, hi) = (safety.workspace_min_mm[k], safety.workspace_max_mm[k]);
            if !(lo..=hi).contains(&p[k]) {
                return Err((
                    code::UNREACHABLE,
                    format!(
                        "precision point: TCP {axis} = {:.3} mm outside the workspace {lo} ... {hi} mm",
                        p[k]
                    ),
                ));
            }
        }
        Ok(MoveRequest {
            target,
            speed_mm_s,
            kind: MotionKind::Joint,
            origin: MoveOrigin::Operator,
            joints: Some(*joints),
        })
    }

    /// Answer one request; `None` when the handler has replied itself.
    fn handle(&self, seq: u16, req: Request) -> Option<ReplyBody> {
        Some(match req {
            // Its own version whatever the PC asked: the PC refuses another.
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
            Request::Where | Request::WhereJoints | Request::WhereTool => self.where_reply(&req),
            Request::Tool { tool } => {
                if lock(&self.motion).running.is_some() {
                    ReplyBody::Err {
                        code: code::BUSY,
                        message: "cannot change the tool during a motion".into(),
                    }
                } else if !tool_in_bounds(&tool) {
                    // A tool no flange carries (issue 26: `TOOL 1e308 0 0 0
                    // 0 0` was taken): the importers' bounds, as the V+
                    // program checks them.
                    ReplyBody::Err {
                        code: code::BAD_ARGUMENT,
                        message: "TOOL beyond 5000 mm or 360 deg".into(),
                    }
                } else {
                    match lock(&self.robot).set_tool(&Location::from_array(tool)) {
                        Ok(()) => ok(String::new()),
                        Err(e) => err(&e),
                    }
                }
            }
            Request::Check { kind, target } => {
                let req = MoveRequest {
                    target: Location::from_array(target),
                    speed_mm_s: 1.0,
                    kind,
                    origin: MoveOrigin::Operator,
                    joints: None,
                };
                match lock(&self.robot).check_move(&req) {
                    Ok(()) => ok(String::new()),
                    Err(e) => err(&e),
                }
            }
            Request::CheckPoint { joints } => match self.precision_point(&joints, 1.0) {
                Ok(req) => match lock(&self.robot).check_move(&req) {
                    Ok(()) => ok(String::new()),
                    Err(e) => err(&e),
                },
                Err((code, message)) => ReplyBody::Err { code, message },
            },
            Request::Move {
                kind,
                target,
                speed_mm_s,
            } => {
                self.start_motion(
                    seq,
                    Ok(MoveRequest {
                        target: Location::from_array(target),
                        speed_mm_s,
                        kind,
                        origin: MoveOrigin::Operator,
                        joints: None,
                    }),
                );
                return None;
            }
            Request::MovePoint { speed_mm_s, joints } => {
                self.start_motion(seq, self.precision_point(&joints, speed_mm_s));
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
            // A negative rate, or one no sensor gives (`STREAM 1e9`), is
            // refused; a rate above this controller's is its rate.
            Request::Stream { rate_hz } if !(0.0..=MAX_STREAM_REQUEST_HZ).contains(&rate_hz) => {
                ReplyBody::Err {
                    code: code::BAD_ARGUMENT,
                    message: "STREAM rate 0 to 10000 Hz".into(),
                }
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
            Request::Clock => self.clock_reply(),
            Request::Path {
                id,
                index,
                speed_mm_s,
                blend_mm,
                waypoint,
            } => self.path_line(id, index, speed_mm_s, blend_mm, waypoint),
            Request::LaserState => match lock(&self.laser).state() {
                Ok(s) => protocol::encode_laser(&s).map_or_else(|e| internal(&e), ok),
                Err(e) => err(&e),
            },
        })
    }
}

pub(super) fn command_loop(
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
                // Discarded up to its line feed (the receive buffer holds
                // 128 characters) and answered under sequence 0: the number
                // of a line not read whole cannot be trusted.
                bump(&ctl.stats.bad_lines);
                bump(&ctl.stats.overlong_in);
                if !ctl.line.dead() {
                    ctl.out.send(&Incoming::Reply {
                        seq: 0,
                        body: ReplyBody::Err {
                            code: code::BAD_REQUEST,
                            message: "line too long".into(),
                        },
                    });
                }
                continue;
            }
            Ok(Frame::Eof) => return Ok(ServeEnd::Eof),
            Err(e) if transient(&e) => continue,
            Err(e) => return Err(e),
        };
        if ctl.line.dead() {
            continue;
        }
        ctl.stats
            .bytes_in
            .fetch_add(raw.len() as u64 + 1, Ordering::Relaxed);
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

/// The highest rate a `STREAM` may ask for (Hz): the fastest sensor a
/// scenario may have (`sensor.rate_hz`, 10 kHz).
const MAX_STREAM_REQUEST_HZ: f64 = 10_000.0;

/// Whether a `TOOL`'s six numbers are a tool a flange can carry: each
/// offset within [`MAX_TOOL_OFFSET_MM`](crate::files::import::MAX_TOOL_OFFSET_MM),
/// each angle within ±360°.
fn tool_in_bounds(tool: &[f64; 6]) -> bool {
    tool[..3]
        .iter()
        .all(|v| v.abs() <= crate::files::import::MAX_TOOL_OFFSET_MM)
        && tool[3..]
            .iter()
            .all(|a| a.abs() <= crate::files::import::MAX_ANGLE_DEG)
}
