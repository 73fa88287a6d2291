//! The PC's end of the controller line, shared by the robot, sensor and laser
//! drivers. A reader thread routes every line: replies to the request with
//! the same sequence number, motion ends to the waiting `move_to`, sensor
//! samples into a small buffer, position reports into a queue (their stamps
//! unwrapped), status events into the cached status. A
//! heartbeat thread sends `HB` every period and watches the cell's
//! [`StopSignal`] every couple of milliseconds, so STOP goes out at once
//! whatever the backend is doing. When the line fails (end of stream, an I/O
//! error) the reader reconnects with capped exponential backoff and
//! re-runs the handshake. While STOP stays raised, STOP is repeated every
//! heartbeat period.
//!
//! This module holds the [`Link`] handle, the state its threads share and
//! the request/reply exchange; `connector` opens the line, `timings` and
//! `stats` are its settings and counters, `samples` buffers the sensor
//! stream, `streams` unwraps the stamps and queues the position reports,
//! and `threads` runs the reader and the heartbeat.

mod connector;
mod samples;
mod stats;
mod streams;
mod threads;
mod timings;

pub use connector::{Connector, Halves, PortConnector};
pub use stats::{LinkCounters, LinkStats};
pub use timings::LinkTimings;

use std::collections::HashMap;
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread;
use std::time::{Duration, Instant};

use super::protocol::{InfoReply, MotionOutcome, ReplyBody, Request, code, encode_line};
use super::rtt::ReplyTimer;
use crate::backend::cell::{Clock, StopSignal};
use crate::backend::devices::{DeviceError, RobotStatus};
use samples::SampleQueue;
use streams::{PositionQueue, StreamClocks};
use threads::{heartbeat_loop, reader_loop};
use timings::secs;

/// Who waits for a reply.
enum Waiter {
    /// A request in progress.
    Reply(mpsc::Sender<Answer>),
    /// A heartbeat: its reply refreshes the status.
    Heartbeat,
    /// A fire-and-forget STOP.
    Ignore,
}

/// What a waiting request receives.
pub(super) enum Answer {
    /// The reply, and how many samples had arrived before it.
    Body(ReplyBody, u64),
    /// The line failed while waiting.
    Down,
}

/// The two kinds of motion whose end the link routes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum MotionKindOnLine {
    /// `MOVE`: the samples before its end predate standstill and are dropped.
    Move,
    /// `PATH`: its samples are stamped and paired by time; they stay.
    Path,
}

/// What a waiting motion receives.
pub(super) enum MotionEvent {
    /// The motion's end.
    End(MotionOutcome),
    /// The line failed while waiting.
    Down,
}

pub(super) struct Shared {
    pub port: String,
    pub timings: LinkTimings,
    pub clock: Arc<dyn Clock>,
    pub stop: StopSignal,
    pub stats: LinkStats,
    writer: Mutex<Option<Box<dyn Write + Send>>>,
    seq: Mutex<u16>,
    waiters: Mutex<HashMap<u16, Waiter>>,
    /// Who waits for which motion's end, and whether it is a continuous
    /// path (whose stamped samples stay when it ends).
    motions: Mutex<HashMap<u16, (mpsc::Sender<MotionEvent>, MotionKindOnLine)>>,
    samples: Mutex<SampleQueue>,
    samples_cv: Condvar,
    positions: Mutex<PositionQueue>,
    clocks: Mutex<StreamClocks>,
    status: Mutex<Option<RobotStatus>>,
    info: Mutex<Option<InfoReply>>,
    last_heartbeat: Mutex<Option<u16>>,
    up: AtomicBool,
    shutdown: AtomicBool,
    resync: AtomicBool,
    /// When STOP was last sent during the current raise (`None`: lowered).
    last_stop: Mutex<Option<Instant>>,
    /// The reply time the line has, and the timeout it implies.
    reply_timer: Mutex<ReplyTimer>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A handle on the controller line; clones share it. When the last device
/// handle is dropped the threads stop and the line is closed.
#[derive(Clone)]
pub struct Link {
    pub(super) sh: Arc<Shared>,
    _owner: Arc<Owner>,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link")
            .field("port", &self.sh.port)
            .finish_non_exhaustive()
    }
}

/// Shuts the threads down when the last device handle goes.
struct Owner(Arc<Shared>);

impl Drop for Owner {
    fn drop(&mut self) {
        self.0.shutdown.store(true, Ordering::SeqCst);
        // Closing our half tells an in-process peer that we are gone.
        lock(&self.0.writer).take();
        self.0.samples_cv.notify_all();
    }
}

/// `ERR 21`'s message in the documented form (`docs/protocol.md`,
/// `collision: the PART would be D mm inside the WITH`, what the simulated
/// controller sends) as the typed [`DeviceError::Collision`], so that the
/// planners skip a colliding pose over the line as they do in-process.
/// Any other message stays a [`DeviceError::Remote`].
fn parse_collision(message: &str) -> Option<DeviceError> {
    let rest = message.strip_prefix("collision: the ")?;
    let (part, rest) = rest.split_once(" would be ")?;
    let (depth, with) = rest.split_once(" mm inside the ")?;
    let depth_mm: f64 = depth.trim().parse().ok()?;
    (!part.is_empty() && !with.is_empty() && depth_mm.is_finite()).then(|| DeviceError::Collision {
        part: part.to_owned(),
        with: with.to_owned(),
        depth_mm,
    })
}

impl Link {
    /// Open the line through `connector`, start the reader and heartbeat
    /// threads, and run the handshake (`HELLO`, `INFO`, `STATUS`, `STREAM`).
    ///
    /// # Errors
    /// The port cannot be opened, or the controller does not answer the
    /// handshake or speaks another protocol version.
    pub fn open(
        mut connector: Box<dyn Connector>,
        timings: LinkTimings,
        clock: Arc<dyn Clock>,
        stop: StopSignal,
    ) -> Result<Self, DeviceError> {
        let port = connector.port().to_owned();
        let (reader, writer) = connector.connect().map_err(|e| DeviceError::Unavailable {
            reason: e.to_string(),
            port: port.clone(),
        })?;
        let reply_timer = ReplyTimer::new(timings.reply_timeout_s, timings.max_reply_timeout_s);
        let sh = Arc::new(Shared {
            port: port.clone(),
            timings,
            clock,
            stop,
            stats: LinkStats::default(),
            writer: Mutex::new(Some(writer)),
            seq: Mutex::new(0),
            waiters: Mutex::new(HashMap::new()),
            motions: Mutex::new(HashMap::new()),
            samples: Mutex::new(SampleQueue::default()),
            samples_cv: Condvar::new(),
            positions: Mutex::new(PositionQueue::new()),
            clocks: Mutex::new(StreamClocks::default()),
            status: Mutex::new(None),
            info: Mutex::new(None),
            last_heartbeat: Mutex::new(None),
            up: AtomicBool::new(true),
            shutdown: AtomicBool::new(false),
            resync: AtomicBool::new(false),
            last_stop: Mutex::new(None),
            reply_timer: Mutex::new(reply_timer),
        });
        let link = Self {
            sh: Arc::clone(&sh),
            _owner: Arc::new(Owner(Arc::clone(&sh))),
        };
        let spawn_err = |e: io::Error| DeviceError::Unavailable {
            reason: format!("cannot start a thread ({e})"),
            port: port.clone(),
        };
        {
            let sh = Arc::clone(&sh);
            thread::Builder::new()
                .name(format!("serial-reader {port}"))
                .spawn(move || reader_loop(&sh, connector, reader))
                .map_err(spawn_err)?;
        }
        {
            let sh = Arc::clone(&sh);
            thread::Builder::new()
                .name(format!("serial-heartbeat {port}"))
                .spawn(move || heartbeat_loop(&sh))
                .map_err(spawn_err)?;
        }
        link.sh.handshake()?;
        Ok(link)
    }

    /// The port's name.
    #[must_use]
    pub fn port(&self) -> &str {
        &self.sh.port
    }

    /// The line's smoothed reply time and the reply timeout now in force (s).
    #[must_use]
    pub fn reply_time(&self) -> (Option<f64>, f64) {
        let t = lock(&self.sh.reply_timer);
        (t.smoothed_s(), t.timeout_s())
    }

    /// The line's counters.
    #[must_use]
    pub fn counters(&self) -> LinkCounters {
        self.sh.stats.snapshot()
    }

    /// Is the line open (not failed and waiting for a reconnect)?
    #[must_use]
    pub fn is_up(&self) -> bool {
        self.sh.up.load(Ordering::SeqCst)
    }

    /// The controller's last reported status (heartbeat replies and `E`
    /// events), without asking it.
    #[must_use]
    pub fn cached_status(&self) -> Option<RobotStatus> {
        lock(&self.sh.status).clone()
    }

    /// Send an idempotent request (retried after timeouts) and return the
    /// fields after `OK`: for diagnostics, status panels and benchmarks.
    /// Motions and laser pulses go through the robot and laser drivers only.
    ///
    /// # Errors
    /// A motion or pulse request; the controller's `ERR`; no reply; the line is down.
    pub fn query(&self, req: &Request) -> Result<String, DeviceError> {
        if !req.is_idempotent() {
            return Err(DeviceError::Protocol(format!(
                "{} starts something and is sent by its driver only, not as a query, on {}",
                req.verb(),
                self.sh.port
            )));
        }
        self.sh.request(req)
    }

    /// The controller's `INFO` from the last handshake.
    #[must_use]
    pub fn info(&self) -> Option<InfoReply> {
        *lock(&self.sh.info)
    }
}

impl Shared {
    pub(super) fn next_seq(&self) -> u16 {
        let mut s = lock(&self.seq);
        *s = if *s == u16::MAX { 1 } else { *s + 1 };
        *s
    }

    /// Send one line now.
    pub(super) fn send(&self, body: &str) -> Result<(), DeviceError> {
        let line = encode_line(body)
            .map_err(|e| DeviceError::Protocol(format!("cannot encode '{body}' ({e})")))?;
        let mut w = lock(&self.writer);
        let Some(w) = w.as_mut() else {
            return Err(self.disconnected());
        };
        match w.write_all(&line).and_then(|()| w.flush()) {
            Ok(()) => {
                LinkStats::bump(&self.stats.lines_out);
                Ok(())
            }
            Err(_) => Err(self.disconnected()),
        }
    }

    pub(super) fn disconnected(&self) -> DeviceError {
        DeviceError::Disconnected {
            port: self.port.clone(),
        }
    }

    pub(super) fn is_up(&self) -> bool {
        self.up.load(Ordering::SeqCst) && !self.shutdown.load(Ordering::SeqCst)
    }

    /// Register a reply waiter for `seq`.
    pub(super) fn expect_reply(&self, seq: u16) -> mpsc::Receiver<Answer> {
        let (tx, rx) = mpsc::channel();
        lock(&self.waiters).insert(seq, Waiter::Reply(tx));
        rx
    }

    /// Forget the waiter for `seq` (after a timeout).
    pub(super) fn forget_reply(&self, seq: u16) {
        lock(&self.waiters).remove(&seq);
    }

    /// Register a motion waiter for `seq`.
    pub(super) fn expect_motion(&self, seq: u16) -> mpsc::Receiver<MotionEvent> {
        self.expect_end(seq, MotionKindOnLine::Move)
    }

    /// Register a waiter for the end of continuous path `id`.
    pub(super) fn expect_path_end(&self, id: u16) -> mpsc::Receiver<MotionEvent> {
        self.expect_end(id, MotionKindOnLine::Path)
    }

    fn expect_end(&self, seq: u16, kind: MotionKindOnLine) -> mpsc::Receiver<MotionEvent> {
        let (tx, rx) = mpsc::channel();
        lock(&self.motions).insert(seq, (tx, kind));
        rx
    }

    /// Forget the motion waiter for `seq`.
    pub(super) fn forget_motion(&self, seq: u16) {
        lock(&self.motions).remove(&seq);
    }

    /// Send `req` under a new sequence number without waiting: its answer
    /// comes on the returned receiver (forget it with [`Self::forget_reply`]).
    pub(super) fn send_unanswered(
        &self,
        req: &Request,
    ) -> Result<(u16, mpsc::Receiver<Answer>), DeviceError> {
        if !self.is_up() {
            return Err(self.disconnected());
        }
        let seq = self.next_seq();
        let body = req
            .encode(seq)
            .map_err(|e| DeviceError::Protocol(format!("{e} on {}", self.port)))?;
        let rx = self.expect_reply(seq);
        if let Err(e) = self.send(&body) {
            self.forget_reply(seq);
            return Err(e);
        }
        Ok((seq, rx))
    }

    /// One request: sent, and — if idempotent — sent again under a new
    /// sequence number after each timeout, up to `retries` times. Returns the
    /// fields after `OK`.
    pub(super) fn request(&self, req: &Request) -> Result<String, DeviceError> {
        self.request_marked(req).map(|(fields, _)| fields)
    }

    /// [`Self::request`], also returning how many samples had arrived before
    /// the reply (for [`Self::flush_samples_before`]).
    pub(super) fn request_marked(&self, req: &Request) -> Result<(String, u64), DeviceError> {
        let attempts = if req.is_idempotent() {
            1 + self.timings.retries
        } else {
            1
        };
        let mut waited_s = 0.0;
        for attempt in 0..attempts {
            let timeout = self.reply_timeout();
            if !self.is_up() {
                return Err(self.disconnected());
            }
            if attempt > 0 {
                LinkStats::bump(&self.stats.retries);
            }
            let (seq, rx) = self.send_unanswered(req)?;
            let sent = Instant::now();
            let answer = rx.recv_timeout(timeout);
            if matches!(answer, Ok(Answer::Body(..))) {
                self.observe_reply(sent.elapsed());
            }
            match answer {
                Ok(Answer::Body(ReplyBody::Ok(fields), mark)) => return Ok((fields, mark)),
                Ok(Answer::Body(ReplyBody::Err { code, message }, _)) => {
                    return Err(self.remote(code, &message));
                }
                Ok(Answer::Down) | Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(self.disconnected());
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    self.forget_reply(seq);
                    LinkStats::bump(&self.stats.timeouts);
                    self.observe_timeout();
                    waited_s += timeout.as_secs_f64();
                }
            }
        }
        Err(DeviceError::Timeout {
            what: format!(
                "{} ({attempts} attempt{}) on {}",
                req.verb(),
                if attempts == 1 { "" } else { "s" },
                self.port
            ),
            after_s: waited_s,
        })
    }

    /// How long to wait for the next reply: the line's measured reply time
    /// with its margin, within the configured bounds.
    pub(super) fn reply_timeout(&self) -> Duration {
        secs(lock(&self.reply_timer).timeout_s())
    }

    /// A reply arrived `after` its request was sent.
    pub(super) fn observe_reply(&self, after: Duration) {
        lock(&self.reply_timer).reply(after.as_secs_f64());
    }

    /// A request got no reply within [`Self::reply_timeout`].
    pub(super) fn observe_timeout(&self) {
        lock(&self.reply_timer).timed_out();
    }

    /// The device error for `ERR code message` (or a failed motion).
    pub(super) fn remote(&self, code: u16, message: &str) -> DeviceError {
        match code {
            code::NOT_ENABLED => DeviceError::NotEnabled,
            code::ESTOP => DeviceError::EStop,
            code::STOPPED => DeviceError::Stopped,
            code::FAULT => DeviceError::Fault(message.to_owned()),
            code::HEARTBEAT => DeviceError::Fault(format!(
                "the controller's heartbeat watchdog stopped the motion ({message})"
            )),
            code::LASER => DeviceError::Laser(message.to_owned()),
            // `robot error CODE`: V+ ended the motion on a robot error; the
            // controller is faulted until it is cleared there.
            code::ROBOT_ERROR => DeviceError::Fault(format!("the controller's {message}")),
            code::COLLISION if let Some(e) = parse_collision(message) => e,
            _ => DeviceError::Remote {
                code,
                message: format!("{message} on {}", self.port),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_collision_message_in_the_documented_form_is_typed() {
        let sent = DeviceError::Collision {
            part: "laser nozzle".into(),
            with: "calibration plates".into(),
            depth_mm: 1.25,
        }
        .to_string();
        match parse_collision(&sent) {
            Some(DeviceError::Collision {
                part,
                with,
                depth_mm,
            }) => {
                assert_eq!(
                    (part.as_str(), with.as_str()),
                    ("laser nozzle", "calibration plates")
                );
                // The message carries one decimal.
                assert!((depth_mm - 1.2).abs() < 0.051, "{depth_mm}");
            }
            other => panic!("{other:?}"),
        }
        for free in [
            "target out of range",
            "collision: the arm",
            "collision: the x would be NaN mm inside the y",
        ] {
            assert!(parse_collision(free).is_none(), "{free}");
        }
    }
}
