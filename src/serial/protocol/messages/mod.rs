//! What the lines say: requests, replies and their payloads, events, the
//! compact sample, error codes.

use std::fmt::Write as _;

use super::fields::{
    JOINTS, POSE, field, flag, kind_letter, no_more, num_field, parse_kind, push_six, seq_of, six,
};
use super::{ProtocolError, clean_message, num};
use crate::backend::devices::{MotionKind, RobotStatus};

/// A request from the PC to the controller (the body after the sequence number).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Request {
    /// `HELLO version`: handshake; the reply gives the controller's version and name.
    Hello {
        /// The PC's protocol version.
        version: u32,
    },
    /// `INFO`: sensor and laser properties, watchdog time.
    Info,
    /// `HB`: heartbeat; the reply carries the status.
    Heartbeat,
    /// `STATUS`: the status flags.
    Status,
    /// `WHERE`: TCP, joints, tool and status.
    Where,
    /// `TOOL x y z yaw pitch roll`: set the active tool (refused during motion).
    Tool {
        /// `trans(..)` of the tool on the flange (mm, deg).
        tool: [f64; 6],
    },
    /// `CHECK L|J x y z yaw pitch roll [q1 … q6]`: would this motion be
    /// accepted? Nothing moves.
    Check {
        /// Line or joint motion.
        kind: MotionKind,
        /// The TCP target (mm, deg).
        target: [f64; 6],
        /// A joint move's precision point (deg), if the PC chose the configuration.
        joints: Option<[f64; 6]>,
    },
    /// `MOVE L|J x y z yaw pitch roll speed [q1 … q6]`: start a motion.
    /// Never retried. With joints (joint moves only) the controller moves to
    /// that precision point, in that configuration.
    Move {
        /// Line or joint motion.
        kind: MotionKind,
        /// The TCP target (mm, deg).
        target: [f64; 6],
        /// TCP speed (mm/s).
        speed_mm_s: f64,
        /// A joint move's precision point (deg), if the PC chose the configuration.
        joints: Option<[f64; 6]>,
    },
    /// `LAST`: the last motion command the controller received, and its state.
    Last,
    /// `STOP`: stop any motion now.
    Stop,
    /// `STREAM rate`: sensor samples at `rate` Hz (0 = off).
    Stream {
        /// Samples per second.
        rate_hz: f64,
    },
    /// `ARM`: arm the laser source.
    Arm,
    /// `FIRE power duration`: one timed pulse. Never retried.
    Fire {
        /// Power (W).
        power_w: f64,
        /// Pulse length (s).
        duration_s: f64,
    },
    /// `OFF`: laser off and disarmed.
    LaserOff,
    /// `LASER`: the laser's state.
    LaserState,
}

impl Request {
    /// The request's verb on the wire.
    #[must_use]
    pub fn verb(&self) -> &'static str {
        match self {
            Self::Hello { .. } => "HELLO",
            Self::Info => "INFO",
            Self::Heartbeat => "HB",
            Self::Status => "STATUS",
            Self::Where => "WHERE",
            Self::Tool { .. } => "TOOL",
            Self::Check { .. } => "CHECK",
            Self::Move { .. } => "MOVE",
            Self::Last => "LAST",
            Self::Stop => "STOP",
            Self::Stream { .. } => "STREAM",
            Self::Arm => "ARM",
            Self::Fire { .. } => "FIRE",
            Self::LaserOff => "OFF",
            Self::LaserState => "LASER",
        }
    }

    /// May the PC send it again after a timeout? Everything but the commands
    /// that start something (a motion, a laser pulse).
    #[must_use]
    pub fn is_idempotent(&self) -> bool {
        !matches!(self, Self::Move { .. } | Self::Fire { .. })
    }

    /// The line body `SEQ VERB ARGS`.
    ///
    /// # Errors
    /// A non-finite number.
    pub fn encode(&self, seq: u16) -> Result<String, ProtocolError> {
        let mut s = format!("{seq} {}", self.verb());
        match self {
            Self::Hello { version } => {
                let _ = write!(s, " {version}");
            }
            Self::Tool { tool } => push_six(&mut s, "tool", tool)?,
            Self::Check {
                kind,
                target,
                joints,
            } => {
                s.push(' ');
                s.push_str(kind_letter(*kind));
                push_six(&mut s, "target", target)?;
                if let Some(q) = joints {
                    push_six(&mut s, "joints", q)?;
                }
            }
            Self::Move {
                kind,
                target,
                speed_mm_s,
                joints,
            } => {
                s.push(' ');
                s.push_str(kind_letter(*kind));
                push_six(&mut s, "target", target)?;
                s.push(' ');
                s.push_str(&num("speed", *speed_mm_s)?);
                if let Some(q) = joints {
                    push_six(&mut s, "joints", q)?;
                }
            }
            Self::Stream { rate_hz } => {
                s.push(' ');
                s.push_str(&num("rate", *rate_hz)?);
            }
            Self::Fire {
                power_w,
                duration_s,
            } => {
                s.push(' ');
                s.push_str(&num("power", *power_w)?);
                s.push(' ');
                s.push_str(&num("duration", *duration_s)?);
            }
            Self::Info
            | Self::Heartbeat
            | Self::Status
            | Self::Where
            | Self::Last
            | Self::Stop
            | Self::Arm
            | Self::LaserOff
            | Self::LaserState => {}
        }
        Ok(s)
    }

    /// Parse a request body `SEQ VERB ARGS` (the controller's side).
    /// A line whose sequence number is readable but whose verb or arguments
    /// are not gives `Err((Some(seq), error))`, so the controller can answer
    /// `ERR` to it.
    ///
    /// # Errors
    /// The problem, with the sequence number when it was readable.
    pub fn decode(body: &str) -> Result<(u16, Self), (Option<u16>, ProtocolError)> {
        let mut rest = body;
        let seq_text = field(&mut rest, "seq", body).map_err(|e| (None, e))?;
        let seq = seq_of(seq_text).map_err(|e| (None, e))?;
        Self::decode_args(&mut rest, body)
            .map(|r| (seq, r))
            .map_err(|e| (Some(seq), e))
    }

    fn decode_args(rest: &mut &str, line: &str) -> Result<Self, ProtocolError> {
        let verb = field(rest, "verb", line)?;
        let req = match verb {
            "HELLO" => {
                let v = field(rest, "version", line)?;
                Self::Hello {
                    version: v.parse().map_err(|_| ProtocolError::BadField {
                        field: "version",
                        text: v.to_owned(),
                    })?,
                }
            }
            "INFO" => Self::Info,
            "HB" => Self::Heartbeat,
            "STATUS" => Self::Status,
            "WHERE" => Self::Where,
            "TOOL" => Self::Tool {
                tool: six(rest, POSE, line)?,
            },
            "CHECK" => Self::Check {
                kind: parse_kind(field(rest, "kind", line)?)?,
                target: six(rest, POSE, line)?,
                joints: optional_joints(rest, line)?,
            },
            "MOVE" => Self::Move {
                kind: parse_kind(field(rest, "kind", line)?)?,
                target: six(rest, POSE, line)?,
                speed_mm_s: num_field(rest, "speed", line)?,
                joints: optional_joints(rest, line)?,
            },
            "LAST" => Self::Last,
            "STOP" => Self::Stop,
            "STREAM" => Self::Stream {
                rate_hz: num_field(rest, "rate", line)?,
            },
            "ARM" => Self::Arm,
            "FIRE" => Self::Fire {
                power_w: num_field(rest, "power", line)?,
                duration_s: num_field(rest, "duration", line)?,
            },
            "OFF" => Self::LaserOff,
            "LASER" => Self::LaserState,
            v => {
                return Err(ProtocolError::Unknown {
                    kind: "verb",
                    text: v.to_owned(),
                });
            }
        };
        no_more(rest)?;
        Ok(req)
    }
}

/// Error codes of `ERR code message` and of motion-end (`X`) events.
pub mod code {
    /// The line was understood but the verb or an argument is wrong.
    pub const BAD_REQUEST: u16 = 1;
    /// An argument is out of the controller's own limits (e.g. speed).
    pub const BAD_ARGUMENT: u16 = 2;
    /// A motion is in progress.
    pub const BUSY: u16 = 3;
    /// A motion command with the sequence number of the last one: not executed again.
    pub const DUPLICATE: u16 = 4;
    /// Arm power off or the enabling device released.
    pub const NOT_ENABLED: u16 = 10;
    /// Emergency stop pressed.
    pub const ESTOP: u16 = 11;
    /// A controller fault.
    pub const FAULT: u16 = 12;
    /// The motion was stopped by `STOP`.
    pub const STOPPED: u16 = 13;
    /// The target cannot be reached.
    pub const UNREACHABLE: u16 = 20;
    /// The tool would hit something.
    pub const COLLISION: u16 = 21;
    /// The laser refused (not armed, power or pulse out of range).
    pub const LASER: u16 = 30;
    /// The PC's heartbeat stopped: the watchdog stopped the motion.
    pub const HEARTBEAT: u16 = 40;
    /// Anything else.
    pub const INTERNAL: u16 = 50;
}

/// The controller's status as four fields: `enabled estop moving fault`
/// (`1`/`0` flags, the fault text or `-`).
#[must_use]
pub fn encode_status(s: &RobotStatus) -> String {
    format!(
        "{} {} {} {}",
        u8::from(s.enabled),
        u8::from(s.estop),
        u8::from(s.moving),
        s.fault
            .as_deref()
            .map_or_else(|| "-".to_owned(), clean_message)
    )
}

fn decode_status(rest: &mut &str, line: &str) -> Result<RobotStatus, ProtocolError> {
    let enabled = flag(rest, "enabled", line)?;
    let estop = flag(rest, "estop", line)?;
    let moving = flag(rest, "moving", line)?;
    let fault = rest.trim();
    *rest = "";
    if fault.is_empty() {
        return Err(ProtocolError::Missing {
            field: "fault",
            line: line.to_owned(),
        });
    }
    Ok(RobotStatus {
        enabled,
        estop,
        moving,
        fault: (fault != "-").then(|| fault.to_owned()),
    })
}

/// Parse a status (`STATUS`, `HB` replies; `E` events).
///
/// # Errors
/// A missing or bad field.
pub fn parse_status(fields: &str) -> Result<RobotStatus, ProtocolError> {
    let mut rest = fields;
    decode_status(&mut rest, fields)
}

/// The reply to `WHERE`.
#[derive(Debug, Clone, PartialEq)]
pub struct WhereReply {
    /// The TCP by the controller's kinematics (mm, deg).
    pub tcp: [f64; 6],
    /// Joint angles (deg).
    pub joints: [f64; 6],
    /// The active tool (mm, deg).
    pub tool: [f64; 6],
    /// The status.
    pub status: RobotStatus,
}

impl WhereReply {
    /// The reply's fields after `OK`.
    ///
    /// # Errors
    /// A non-finite number.
    pub fn encode(&self) -> Result<String, ProtocolError> {
        let mut s = String::new();
        push_six(&mut s, "tcp", &self.tcp)?;
        push_six(&mut s, "joints", &self.joints)?;
        push_six(&mut s, "tool", &self.tool)?;
        s.push(' ');
        s.push_str(&encode_status(&self.status));
        Ok(s.trim_start().to_owned())
    }

    /// Parse the fields after `OK`.
    ///
    /// # Errors
    /// A missing or bad field.
    pub fn decode(fields: &str) -> Result<Self, ProtocolError> {
        let mut rest = fields;
        Ok(Self {
            tcp: six(&mut rest, POSE, fields)?,
            joints: six(&mut rest, JOINTS, fields)?,
            tool: six(&mut rest, POSE, fields)?,
            status: decode_status(&mut rest, fields)?,
        })
    }
}

/// The reply to `INFO`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InfoReply {
    /// Sensor triangulation angle (deg).
    pub alpha_deg: f64,
    /// Sensor sample rate (Hz).
    pub rate_hz: f64,
    /// Sensor half field of view across the seam (mm).
    pub fov_y_mm: f64,
    /// Sensor half depth of view (mm).
    pub fov_z_mm: f64,
    /// Highest laser power (W); 0 without a laser.
    pub laser_max_w: f64,
    /// The controller stops motion after this long without a line from the PC (ms).
    pub watchdog_ms: f64,
}

impl InfoReply {
    /// The reply's fields after `OK`.
    ///
    /// # Errors
    /// A non-finite number.
    pub fn encode(&self) -> Result<String, ProtocolError> {
        Ok([
            num("alpha", self.alpha_deg)?,
            num("rate", self.rate_hz)?,
            num("fov_y", self.fov_y_mm)?,
            num("fov_z", self.fov_z_mm)?,
            num("laser_max", self.laser_max_w)?,
            num("watchdog", self.watchdog_ms)?,
        ]
        .join(" "))
    }

    /// Parse the fields after `OK`.
    ///
    /// # Errors
    /// A missing or bad field.
    pub fn decode(fields: &str) -> Result<Self, ProtocolError> {
        let mut r = fields;
        let out = Self {
            alpha_deg: num_field(&mut r, "alpha", fields)?,
            rate_hz: num_field(&mut r, "rate", fields)?,
            fov_y_mm: num_field(&mut r, "fov_y", fields)?,
            fov_z_mm: num_field(&mut r, "fov_z", fields)?,
            laser_max_w: num_field(&mut r, "laser_max", fields)?,
            watchdog_ms: num_field(&mut r, "watchdog", fields)?,
        };
        no_more(r)?;
        Ok(out)
    }
}

/// How a motion ended (the `D` / `X` events and the `LAST` reply).
#[derive(Debug, Clone, PartialEq)]
pub enum MotionOutcome {
    /// At the target, settled: duration (s) and final joints (deg).
    Done {
        /// From the command to standstill (s).
        duration_s: f64,
        /// Joints at the end (deg).
        joints: [f64; 6],
    },
    /// Ended without reaching the target.
    Failed {
        /// One of [`code`].
        code: u16,
        /// Why.
        message: String,
    },
}

impl MotionOutcome {
    fn encode_fields(&self) -> Result<String, ProtocolError> {
        match self {
            Self::Done { duration_s, joints } => {
                let mut s = num("duration", *duration_s)?;
                push_six(&mut s, "joints", joints)?;
                Ok(s)
            }
            Self::Failed { code, message } => Ok(format!("{code} {}", clean_message(message))),
        }
    }
}

/// The reply to `LAST`.
#[derive(Debug, Clone, PartialEq)]
pub enum LastReply {
    /// No motion command received since the controller program started.
    None,
    /// Motion `seq` is running.
    Running {
        /// Its sequence number.
        seq: u16,
    },
    /// Motion `seq` has ended.
    Ended {
        /// Its sequence number.
        seq: u16,
        /// How.
        outcome: MotionOutcome,
    },
}

impl LastReply {
    /// The reply's fields after `OK`: `0 NONE`, `SEQ RUN`, `SEQ DONE dur q1..q6`,
    /// `SEQ FAIL code message`.
    ///
    /// # Errors
    /// A non-finite number.
    pub fn encode(&self) -> Result<String, ProtocolError> {
        Ok(match self {
            Self::None => "0 NONE".to_owned(),
            Self::Running { seq } => format!("{seq} RUN"),
            Self::Ended { seq, outcome } => {
                let word = if matches!(outcome, MotionOutcome::Done { .. }) {
                    "DONE"
                } else {
                    "FAIL"
                };
                format!("{seq} {word} {}", outcome.encode_fields()?)
            }
        })
    }

    /// Parse the fields after `OK`.
    ///
    /// # Errors
    /// A missing or bad field.
    pub fn decode(fields: &str) -> Result<Self, ProtocolError> {
        let mut r = fields;
        let seq_text = field(&mut r, "seq", fields)?;
        let state = field(&mut r, "state", fields)?;
        if seq_text == "0" && state == "NONE" {
            no_more(r)?;
            return Ok(Self::None);
        }
        let seq = seq_of(seq_text)?;
        let out = match state {
            "RUN" => Self::Running { seq },
            "DONE" => Self::Ended {
                seq,
                outcome: decode_done(&mut r, fields)?,
            },
            "FAIL" => Self::Ended {
                seq,
                outcome: decode_failed(&mut r, fields)?,
            },
            t => {
                return Err(ProtocolError::BadField {
                    field: "state",
                    text: t.to_owned(),
                });
            }
        };
        no_more(r)?;
        Ok(out)
    }
}

fn decode_done(r: &mut &str, line: &str) -> Result<MotionOutcome, ProtocolError> {
    Ok(MotionOutcome::Done {
        duration_s: num_field(r, "duration", line)?,
        joints: six(r, JOINTS, line)?,
    })
}

fn decode_failed(r: &mut &str, line: &str) -> Result<MotionOutcome, ProtocolError> {
    let (code, message) = code_and_message(r, line)?;
    Ok(MotionOutcome::Failed { code, message })
}

/// `code message…`: the message is the rest of the line.
fn code_and_message(r: &mut &str, line: &str) -> Result<(u16, String), ProtocolError> {
    let c = field(r, "code", line)?;
    let code = c.parse().map_err(|_| ProtocolError::BadField {
        field: "code",
        text: c.to_owned(),
    })?;
    let message = r.trim().to_owned();
    *r = "";
    Ok((
        code,
        if message.is_empty() {
            "-".into()
        } else {
            message
        },
    ))
}

/// The laser's state in the `LASER` reply: `OFF`, `ARMED`, `FIRING power remaining_s`.
///
/// # Errors
/// A missing or bad field.
pub fn parse_laser(fields: &str) -> Result<crate::backend::devices::LaserState, ProtocolError> {
    use crate::backend::devices::LaserState;
    let mut r = fields;
    let out = match field(&mut r, "state", fields)? {
        "OFF" => LaserState::Off,
        "ARMED" => LaserState::Armed,
        "FIRING" => LaserState::Firing {
            power_w: num_field(&mut r, "power", fields)?,
            remaining_s: num_field(&mut r, "remaining", fields)?,
        },
        t => {
            return Err(ProtocolError::BadField {
                field: "state",
                text: t.to_owned(),
            });
        }
    };
    no_more(r)?;
    Ok(out)
}

/// Encode a laser state for the `LASER` reply.
///
/// # Errors
/// A non-finite number.
pub fn encode_laser(s: &crate::backend::devices::LaserState) -> Result<String, ProtocolError> {
    use crate::backend::devices::LaserState;
    Ok(match s {
        LaserState::Off => "OFF".into(),
        LaserState::Armed => "ARMED".into(),
        LaserState::Firing {
            power_w,
            remaining_s,
        } => format!(
            "FIRING {} {}",
            num("power", *power_w)?,
            num("remaining", remaining_s.max(0.0))?
        ),
    })
}

/// One sensor sample in its compact form: ys, zs in µm, ρs in 0.01°.
/// xs is not sent: the PC computes it as zs / tan α (paper §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// The controller's sample counter, modulo 256 (gaps are dropped samples).
    pub counter: u8,
    /// `(ys µm, zs µm, ρs 0.01°)`, or `None` for *seam lost*.
    pub value: Option<(i16, i16, i16)>,
}

impl Sample {
    /// A sample from a reading (mm, deg); values outside the format's range
    /// ([`SAMPLE_RANGE_MM`]) or not finite become *seam lost*.
    #[must_use]
    pub fn from_mm(counter: u8, point: Option<(f64, f64, f64)>) -> Self {
        let to_i16 = |v: f64, scale: f64| -> Option<i16> {
            let x = (v * scale).round();
            (x.is_finite() && x.abs() <= f64::from(i16::MAX)).then_some(x as i16)
        };
        let value = point.and_then(|(ys, zs, rho)| {
            Some((
                to_i16(ys, 1000.0)?,
                to_i16(zs, 1000.0)?,
                to_i16(rho, 100.0)?,
            ))
        });
        Self { counter, value }
    }

    /// `(ys mm, zs mm, ρs deg)`, or `None` for *seam lost*.
    #[must_use]
    pub fn to_mm(&self) -> Option<(f64, f64, f64)> {
        self.value.map(|(y, z, r)| {
            (
                f64::from(y) / 1000.0,
                f64::from(z) / 1000.0,
                f64::from(r) / 100.0,
            )
        })
    }

    /// The body: `S` + counter (2 hex) + ys, zs, ρs (4 hex each, two's
    /// complement), or `S` + counter + `L` for *seam lost*.
    #[must_use]
    pub fn encode(&self) -> String {
        match self.value {
            Some((y, z, r)) => format!(
                "S{:02X}{:04X}{:04X}{:04X}",
                self.counter,
                y.cast_unsigned(),
                z.cast_unsigned(),
                r.cast_unsigned()
            ),
            None => format!("S{:02X}L", self.counter),
        }
    }

    fn decode(body: &str) -> Result<Self, ProtocolError> {
        let bad = || ProtocolError::BadField {
            field: "sample",
            text: body.to_owned(),
        };
        let hex = |s: &str| -> Result<u16, ProtocolError> {
            if s.bytes().all(|b| b.is_ascii_hexdigit()) {
                u16::from_str_radix(s, 16).map_err(|_| bad())
            } else {
                Err(bad())
            }
        };
        let t = body.strip_prefix('S').ok_or_else(bad)?;
        match t.len() {
            3 if t.ends_with('L') => Ok(Self {
                counter: hex(&t[..2])? as u8,
                value: None,
            }),
            14 => Ok(Self {
                counter: hex(&t[..2])? as u8,
                value: Some((
                    hex(&t[2..6])?.cast_signed(),
                    hex(&t[6..10])?.cast_signed(),
                    hex(&t[10..14])?.cast_signed(),
                )),
            }),
            _ => Err(bad()),
        }
    }
}

/// A reply's result: the fields after `OK`, or the controller's error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReplyBody {
    /// `OK fields`.
    Ok(String),
    /// `ERR code message`.
    Err {
        /// One of [`code`].
        code: u16,
        /// Why.
        message: String,
    },
}

/// A line from the controller.
#[derive(Debug, Clone, PartialEq)]
pub enum Incoming {
    /// `SEQ OK ...` / `SEQ ERR code message`.
    Reply {
        /// The echoed sequence number.
        seq: u16,
        /// The result.
        body: ReplyBody,
    },
    /// `S…`: a sensor sample.
    Sample(Sample),
    /// `D seq duration q1..q6` (done) or `X seq code message` (ended otherwise).
    MotionEnd {
        /// The motion command's sequence number.
        seq: u16,
        /// How it ended.
        outcome: MotionOutcome,
    },
    /// `E enabled estop moving fault`: the status changed.
    Status(RobotStatus),
}

impl Incoming {
    /// The line body.
    ///
    /// # Errors
    /// A non-finite number.
    pub fn encode(&self) -> Result<String, ProtocolError> {
        Ok(match self {
            Self::Reply {
                seq,
                body: ReplyBody::Ok(f),
            } => {
                if f.is_empty() {
                    format!("{seq} OK")
                } else {
                    format!("{seq} OK {f}")
                }
            }
            Self::Reply {
                seq,
                body: ReplyBody::Err { code, message },
            } => format!("{seq} ERR {code} {}", clean_message(message)),
            Self::Sample(s) => s.encode(),
            Self::MotionEnd { seq, outcome } => {
                let letter = if matches!(outcome, MotionOutcome::Done { .. }) {
                    'D'
                } else {
                    'X'
                };
                format!("{letter} {seq} {}", outcome.encode_fields()?)
            }
            Self::Status(s) => format!("E {}", encode_status(s)),
        })
    }

    /// Parse a line body from the controller.
    ///
    /// # Errors
    /// Unknown event, bad sequence number, bad fields.
    pub fn decode(body: &str) -> Result<Self, ProtocolError> {
        let first = body
            .as_bytes()
            .first()
            .copied()
            .ok_or(ProtocolError::Empty)?;
        if first == b'S' {
            return Sample::decode(body).map(Self::Sample);
        }
        let mut r = body;
        let head = field(&mut r, "head", body)?;
        if first.is_ascii_digit() {
            let seq = seq_of(head)?;
            let body = match field(&mut r, "result", body)? {
                "OK" => ReplyBody::Ok(r.trim_start_matches(' ').to_owned()),
                "ERR" => {
                    let (code, message) = code_and_message(&mut r, body)?;
                    ReplyBody::Err { code, message }
                }
                t => {
                    return Err(ProtocolError::Unknown {
                        kind: "reply",
                        text: t.to_owned(),
                    });
                }
            };
            return Ok(Self::Reply { seq, body });
        }
        let out = match head {
            "D" => Self::MotionEnd {
                seq: seq_of(field(&mut r, "seq", body)?)?,
                outcome: decode_done(&mut r, body)?,
            },
            "X" => Self::MotionEnd {
                seq: seq_of(field(&mut r, "seq", body)?)?,
                outcome: decode_failed(&mut r, body)?,
            },
            "E" => Self::Status(decode_status(&mut r, body)?),
            t => {
                return Err(ProtocolError::Unknown {
                    kind: "event",
                    text: t.to_owned(),
                });
            }
        };
        no_more(r)?;
        Ok(out)
    }
}

/// The optional precision point at the end of `CHECK` and `MOVE`: six joint
/// angles, or nothing.
fn optional_joints(rest: &mut &str, line: &str) -> Result<Option<[f64; 6]>, ProtocolError> {
    if rest.trim().is_empty() {
        return Ok(None);
    }
    six(rest, JOINTS, line).map(Some)
}
