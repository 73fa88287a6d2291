//! The PC's end of the controller line, shared by the robot, sensor and laser
//! drivers. A reader thread routes every line: replies to the request with
//! the same sequence number, motion ends to the waiting `move_to`, sensor
//! samples into a small buffer, status events into the cached status. A
//! heartbeat thread sends `HB` every period and watches the cell's
//! [`StopSignal`] every couple of milliseconds, so STOP goes out at once
//! whatever the backend is doing. When the line fails (end of stream, an I/O
//! error) the reader reconnects with capped exponential backoff and
//! re-runs the handshake. While STOP stays raised, STOP is repeated every
//! heartbeat period.

use std::collections::{HashMap, VecDeque};
use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread;
use std::time::{Duration, Instant};

use super::rtt::ReplyTimer;

use serde::{Deserialize, Serialize};

use super::protocol::{
    self, Frame, Incoming, InfoReply, LineReader, MotionOutcome, PROTOCOL_VERSION, ReplyBody,
    Request, Sample, code, encode_line,
};
use crate::backend::cell::{Clock, StopSignal};
use crate::backend::devices::{DeviceError, RobotStatus};

/// A byte stream split into its two directions.
pub type Halves = (Box<dyn Read + Send>, Box<dyn Write + Send>);

/// Opens (and re-opens) a line: a serial port, a pseudo-terminal, or an
/// in-process pipe in tests.
pub trait Connector: Send {
    /// The port's name, for error messages.
    fn port(&self) -> &str;

    /// Open the line.
    ///
    /// # Errors
    /// The port cannot be opened.
    fn connect(&mut self) -> io::Result<Halves>;
}

/// A serial port (or a pty's slave device) by path, 8N1.
#[derive(Debug, Clone)]
pub struct PortConnector {
    path: String,
    baud: u32,
}

impl PortConnector {
    /// The port at `path` at `baud` bits per second.
    #[must_use]
    pub fn new(path: &str, baud: u32) -> Self {
        Self {
            path: path.to_owned(),
            baud,
        }
    }
}

/// How long the reader blocks before it looks at the shutdown flag.
const READ_POLL: Duration = Duration::from_millis(20);
/// How long a write may wait for room in the port's buffer.
const WRITE_TIMEOUT: Duration = Duration::from_millis(500);

impl Connector for PortConnector {
    fn port(&self) -> &str {
        &self.path
    }

    fn connect(&mut self) -> io::Result<Halves> {
        use serialport::SerialPort as _;
        let reader = serialport::new(&self.path, self.baud)
            .timeout(READ_POLL)
            .open_native()
            .map_err(io::Error::from)?;
        let mut writer = reader.try_clone_native().map_err(io::Error::from)?;
        writer.set_timeout(WRITE_TIMEOUT).map_err(io::Error::from)?;
        // Whatever waited in the buffers belongs to an earlier session.
        reader
            .clear(serialport::ClearBuffer::All)
            .map_err(io::Error::from)?;
        Ok((Box::new(reader), Box::new(writer)))
    }
}

/// Timeouts, retries and periods of the controller line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkTimings {
    /// Wait at least this long for a reply (s); on a slower line the wait
    /// follows the reply time measured (`serial::rtt`).
    pub reply_timeout_s: f64,
    /// Never wait longer than this for a reply (s), however slow the line.
    pub max_reply_timeout_s: f64,
    /// Extra attempts of an idempotent request after a timeout.
    pub retries: u32,
    /// Period of the PC's heartbeat (s); the controller stops motion after
    /// its watchdog time without a line from the PC.
    pub heartbeat_period_s: f64,
    /// Ask `LAST` when a running motion has sent no event for this long (s).
    pub motion_poll_s: f64,
    /// After STOP, wait this long for the motion's end (s).
    pub stop_timeout_s: f64,
    /// Wait this long for a sensor sample (s).
    pub sample_timeout_s: f64,
    /// Samples kept for `read` (the oldest goes when it is full).
    pub sample_buffer: usize,
    /// Sensor stream rate requested at connect (Hz); `None`: the sensor's rate.
    pub stream_rate_hz: Option<f64>,
    /// First delay before a reconnect attempt (s); it doubles per failure.
    pub reconnect_initial_s: f64,
    /// The cap of the reconnect delay (s).
    pub reconnect_max_s: f64,
    /// How often waits look at the STOP signal (s).
    pub stop_poll_s: f64,
}

impl Default for LinkTimings {
    fn default() -> Self {
        Self {
            reply_timeout_s: 0.3,
            max_reply_timeout_s: 3.0,
            retries: 2,
            heartbeat_period_s: 0.1,
            motion_poll_s: 0.5,
            stop_timeout_s: 2.0,
            sample_timeout_s: 0.25,
            sample_buffer: 8,
            stream_rate_hz: None,
            reconnect_initial_s: 0.05,
            reconnect_max_s: 2.0,
            stop_poll_s: 0.002,
        }
    }
}

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s.clamp(0.0, 3600.0))
}

/// What happened on the line so far.
#[derive(Debug, Default)]
pub struct LinkStats {
    lines_in: AtomicU64,
    lines_out: AtomicU64,
    bad_lines: AtomicU64,
    malformed: AtomicU64,
    overlong: AtomicU64,
    stale_replies: AtomicU64,
    timeouts: AtomicU64,
    retries: AtomicU64,
    samples: AtomicU64,
    sample_gaps: AtomicU64,
    samples_overflowed: AtomicU64,
    samples_flushed: AtomicU64,
    heartbeats_missed: AtomicU64,
    stops_sent: AtomicU64,
    unclaimed_motion_ends: AtomicU64,
    disconnects: AtomicU64,
    reconnects: AtomicU64,
    reconnect_attempts: AtomicU64,
}

/// A snapshot of [`LinkStats`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkCounters {
    /// Lines received.
    pub lines_in: u64,
    /// Lines sent.
    pub lines_out: u64,
    /// Lines with a bad CRC, bad bytes or no checksum (discarded).
    pub bad_lines: u64,
    /// Lines with a good CRC that did not parse (discarded).
    pub malformed: u64,
    /// Over-long lines (discarded).
    pub overlong: u64,
    /// Replies with no request waiting (late, or a sequence mismatch).
    pub stale_replies: u64,
    /// Requests that got no reply in time.
    pub timeouts: u64,
    /// Idempotent requests sent again.
    pub retries: u64,
    /// Sensor samples received.
    pub samples: u64,
    /// Samples missing from the controller's counter (lost on the line).
    pub sample_gaps: u64,
    /// Samples dropped because nobody read them (the buffer was full).
    pub samples_overflowed: u64,
    /// Samples discarded at a motion's end (taken before standstill).
    pub samples_flushed: u64,
    /// Heartbeats without a reply.
    pub heartbeats_missed: u64,
    /// STOP lines sent.
    pub stops_sent: u64,
    /// Motion ends nobody waited for.
    pub unclaimed_motion_ends: u64,
    /// Times the line failed.
    pub disconnects: u64,
    /// Times it was opened again.
    pub reconnects: u64,
    /// Attempts to open it again.
    pub reconnect_attempts: u64,
}

impl LinkStats {
    fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    /// One more request without a reply.
    pub(super) fn count_timeout(&self) {
        Self::bump(&self.timeouts);
    }

    /// The counters now.
    #[must_use]
    pub fn snapshot(&self) -> LinkCounters {
        let g = |c: &AtomicU64| c.load(Ordering::Relaxed);
        LinkCounters {
            lines_in: g(&self.lines_in),
            lines_out: g(&self.lines_out),
            bad_lines: g(&self.bad_lines),
            malformed: g(&self.malformed),
            overlong: g(&self.overlong),
            stale_replies: g(&self.stale_replies),
            timeouts: g(&self.timeouts),
            retries: g(&self.retries),
            samples: g(&self.samples),
            sample_gaps: g(&self.sample_gaps),
            samples_overflowed: g(&self.samples_overflowed),
            samples_flushed: g(&self.samples_flushed),
            heartbeats_missed: g(&self.heartbeats_missed),
            stops_sent: g(&self.stops_sent),
            unclaimed_motion_ends: g(&self.unclaimed_motion_ends),
            disconnects: g(&self.disconnects),
            reconnects: g(&self.reconnects),
            reconnect_attempts: g(&self.reconnect_attempts),
        }
    }
}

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

/// What a waiting motion receives.
pub(super) enum MotionEvent {
    /// The motion's end.
    End(MotionOutcome),
    /// The line failed while waiting.
    Down,
}

/// A received sample with its arrival time on the cell's clock.
#[derive(Clone, Copy, Debug)]
pub(super) struct Stamped {
    pub sample: Sample,
    pub t_s: f64,
    /// Its place in the order of arrival (0, 1, 2, …).
    pub arrival: u64,
}

#[derive(Default)]
struct SampleQueue {
    buf: VecDeque<Stamped>,
    last_counter: Option<u8>,
    /// Samples that have arrived so far.
    arrivals: u64,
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
    motions: Mutex<HashMap<u16, mpsc::Sender<MotionEvent>>>,
    samples: Mutex<SampleQueue>,
    samples_cv: Condvar,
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

fn transient(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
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
        let (tx, rx) = mpsc::channel();
        lock(&self.motions).insert(seq, tx);
        rx
    }

    /// Forget the motion waiter for `seq`.
    pub(super) fn forget_motion(&self, seq: u16) {
        lock(&self.motions).remove(&seq);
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
            let seq = self.next_seq();
            let body = req
                .encode(seq)
                .map_err(|e| DeviceError::Protocol(format!("{e} on {}", self.port)))?;
            let rx = self.expect_reply(seq);
            if let Err(e) = self.send(&body) {
                self.forget_reply(seq);
                return Err(e);
            }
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
            code::COLLISION if let Some(e) = parse_collision(message) => e,
            _ => DeviceError::Remote {
                code,
                message: format!("{message} on {}", self.port),
            },
        }
    }

    /// While the STOP signal is raised: send STOP now if it has not been sent
    /// during this raise, and again every heartbeat period as long as the
    /// signal stays up (a lost STOP line, or a lower-and-raise too quick to be
    /// seen, costs at most one period). Called by the heartbeat thread and by
    /// a waiting `move_to`; whichever sees the raise first sends.
    pub(super) fn stop_on_raise(&self) {
        let now = Instant::now();
        let mut last = lock(&self.last_stop);
        let due =
            last.is_none_or(|t| now.duration_since(t) >= secs(self.timings.heartbeat_period_s));
        if due {
            *last = Some(now);
            drop(last);
            self.send_stop();
        }
    }

    /// The STOP signal is lowered: the next raise sends STOP at once.
    fn stop_lowered(&self) {
        lock(&self.last_stop).take();
    }

    /// Send a STOP line now without waiting for its reply.
    pub(super) fn send_stop(&self) {
        let seq = self.next_seq();
        lock(&self.waiters).insert(seq, Waiter::Ignore);
        if self.send(&format!("{seq} STOP")).is_ok() {
            LinkStats::bump(&self.stats.stops_sent);
        } else {
            self.forget_reply(seq);
        }
    }

    /// Discard the buffered samples that arrived before the `mark`-th: the
    /// motion ended (learned from a reply that came after them, not from its
    /// `D` line), so they may predate standstill.
    pub(super) fn flush_samples_before(&self, mark: u64) {
        let mut q = lock(&self.samples);
        let before = q.buf.len();
        q.buf.retain(|s| s.arrival >= mark);
        self.stats
            .samples_flushed
            .fetch_add((before - q.buf.len()) as u64, Ordering::Relaxed);
    }

    /// Discard every buffered sample (a motion's `D`/`X` line arrived).
    fn flush_samples(&self) {
        self.flush_samples_before(u64::MAX);
    }

    /// The next sensor sample from the buffer, waiting up to `timeout`.
    pub(super) fn next_sample(&self, timeout: Duration) -> Result<Stamped, DeviceError> {
        let deadline = Instant::now() + timeout;
        let mut q = lock(&self.samples);
        loop {
            if let Some(s) = q.buf.pop_front() {
                return Ok(s);
            }
            if !self.is_up() {
                return Err(self.disconnected());
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(DeviceError::Timeout {
                    what: format!("a sensor sample on {}", self.port),
                    after_s: timeout.as_secs_f64(),
                });
            }
            q = self
                .samples_cv
                .wait_timeout(q, deadline - now)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
        }
    }

    /// `HELLO`, `INFO`, `STATUS`, `STREAM`: at open and after each reconnect.
    fn handshake(&self) -> Result<(), DeviceError> {
        let hello = self.request(&Request::Hello {
            version: PROTOCOL_VERSION,
        })?;
        let version = hello.split(' ').next().unwrap_or("");
        if version != PROTOCOL_VERSION.to_string() {
            return Err(DeviceError::Protocol(format!(
                "the controller speaks protocol version '{version}', this program {PROTOCOL_VERSION}, on {}",
                self.port
            )));
        }
        let info = InfoReply::decode(&self.request(&Request::Info)?)
            .map_err(|e| DeviceError::Protocol(format!("INFO reply: {e} on {}", self.port)))?;
        *lock(&self.info) = Some(info);
        let status = protocol::parse_status(&self.request(&Request::Status)?)
            .map_err(|e| DeviceError::Protocol(format!("STATUS reply: {e} on {}", self.port)))?;
        *lock(&self.status) = Some(status);
        let rate_hz = self.timings.stream_rate_hz.unwrap_or(info.rate_hz);
        self.request(&Request::Stream { rate_hz })?;
        Ok(())
    }

    /// Route one received line.
    fn on_line(&self, raw: &[u8]) {
        LinkStats::bump(&self.stats.lines_in);
        let Ok(body) = protocol::decode_line(raw) else {
            LinkStats::bump(&self.stats.bad_lines);
            return;
        };
        let Ok(msg) = Incoming::decode(body) else {
            LinkStats::bump(&self.stats.malformed);
            return;
        };
        match msg {
            Incoming::Reply { seq, body } => {
                let waiter = lock(&self.waiters).remove(&seq);
                match waiter {
                    Some(Waiter::Reply(tx)) => {
                        let mark = lock(&self.samples).arrivals;
                        let _ = tx.send(Answer::Body(body, mark));
                    }
                    Some(Waiter::Heartbeat) => {
                        if let ReplyBody::Ok(fields) = body
                            && let Ok(s) = protocol::parse_status(&fields)
                        {
                            *lock(&self.status) = Some(s);
                        }
                    }
                    Some(Waiter::Ignore) => {}
                    None => LinkStats::bump(&self.stats.stale_replies),
                }
            }
            Incoming::Sample(sample) => self.push_sample(sample),
            Incoming::MotionEnd { seq, outcome } => {
                // Every sample after a motion's end was taken at standstill;
                // the ones before it are of no use to anyone who waited.
                self.flush_samples();
                let waiter = lock(&self.motions).remove(&seq);
                match waiter {
                    Some(tx) => {
                        let _ = tx.send(MotionEvent::End(outcome));
                    }
                    None => LinkStats::bump(&self.stats.unclaimed_motion_ends),
                }
            }
            Incoming::Status(s) => *lock(&self.status) = Some(s),
        }
    }

    fn push_sample(&self, sample: Sample) {
        LinkStats::bump(&self.stats.samples);
        let t_s = self.clock.now_s();
        let mut q = lock(&self.samples);
        if let Some(last) = q.last_counter {
            let gap = sample.counter.wrapping_sub(last).wrapping_sub(1);
            self.stats
                .sample_gaps
                .fetch_add(u64::from(gap), Ordering::Relaxed);
        }
        q.last_counter = Some(sample.counter);
        if q.buf.len() >= self.timings.sample_buffer.max(1) {
            q.buf.pop_front();
            LinkStats::bump(&self.stats.samples_overflowed);
        }
        let arrival = q.arrivals;
        q.arrivals += 1;
        q.buf.push_back(Stamped {
            sample,
            t_s,
            arrival,
        });
        drop(q);
        self.samples_cv.notify_all();
    }

    /// The line failed: everyone waiting hears it now.
    fn set_down(&self) {
        if self.up.swap(false, Ordering::SeqCst) {
            LinkStats::bump(&self.stats.disconnects);
        }
        lock(&self.writer).take();
        for (_, w) in lock(&self.waiters).drain() {
            if let Waiter::Reply(tx) = w {
                let _ = tx.send(Answer::Down);
            }
        }
        for (_, tx) in lock(&self.motions).drain() {
            let _ = tx.send(MotionEvent::Down);
        }
        {
            let mut q = lock(&self.samples);
            q.buf.clear();
            q.last_counter = None;
        }
        *lock(&self.status) = None;
        self.samples_cv.notify_all();
    }

    /// Sleep up to `d`, waking early on shutdown; false when shut down.
    fn nap(&self, d: Duration) -> bool {
        let end = Instant::now() + d;
        while Instant::now() < end {
            if self.shutdown.load(Ordering::SeqCst) {
                return false;
            }
            thread::sleep(Duration::from_millis(5).min(end - Instant::now()));
        }
        !self.shutdown.load(Ordering::SeqCst)
    }

    /// Re-open the line with capped exponential backoff, until it opens or
    /// the link is shut down.
    fn reconnect(&self, connector: &mut dyn Connector) -> Option<Box<dyn Read + Send>> {
        let mut delay = self.timings.reconnect_initial_s.max(0.001);
        loop {
            if !self.nap(secs(delay)) {
                return None;
            }
            LinkStats::bump(&self.stats.reconnect_attempts);
            match connector.connect() {
                Ok((r, w)) => {
                    *lock(&self.writer) = Some(w);
                    self.up.store(true, Ordering::SeqCst);
                    self.resync.store(true, Ordering::SeqCst);
                    LinkStats::bump(&self.stats.reconnects);
                    return Some(r);
                }
                Err(_) => delay = (delay * 2.0).min(self.timings.reconnect_max_s),
            }
        }
    }
}

fn reader_loop(sh: &Arc<Shared>, mut connector: Box<dyn Connector>, first: Box<dyn Read + Send>) {
    let mut reader = LineReader::new(first);
    loop {
        if sh.shutdown.load(Ordering::SeqCst) {
            return;
        }
        match reader.read_frame() {
            Ok(Frame::Line(raw)) => sh.on_line(&raw),
            Ok(Frame::TooLong { .. }) => LinkStats::bump(&sh.stats.overlong),
            Err(e) if transient(&e) => {}
            Ok(Frame::Eof) | Err(_) => {
                if sh.shutdown.load(Ordering::SeqCst) {
                    return;
                }
                sh.set_down();
                match sh.reconnect(connector.as_mut()) {
                    Some(r) => reader = LineReader::new(r),
                    None => return,
                }
            }
        }
    }
}

fn heartbeat_loop(sh: &Arc<Shared>) {
    let period = secs(sh.timings.heartbeat_period_s);
    let poll = secs(sh.timings.stop_poll_s).max(Duration::from_micros(200));
    let mut next_beat = Instant::now() + period;
    while !sh.shutdown.load(Ordering::SeqCst) {
        if sh.stop.is_raised() {
            sh.stop_on_raise();
        } else {
            sh.stop_lowered();
        }
        if sh.is_up() && sh.resync.swap(false, Ordering::SeqCst) {
            let sh2 = Arc::clone(sh);
            // The handshake waits for replies; the reader must stay free to route them.
            let _ = thread::Builder::new()
                .name(format!("serial-resync {}", sh.port))
                .spawn(move || {
                    if sh2.handshake().is_err() {
                        // Try again on the next beat.
                        sh2.resync.store(true, Ordering::SeqCst);
                    }
                });
        }
        if Instant::now() >= next_beat {
            next_beat = Instant::now() + period;
            if sh.is_up() {
                beat(sh);
            }
        }
        thread::sleep(poll);
    }
}

fn beat(sh: &Shared) {
    let seq = sh.next_seq();
    let previous = lock(&sh.last_heartbeat).replace(seq);
    {
        let mut w = lock(&sh.waiters);
        if let Some(p) = previous
            && matches!(w.remove(&p), Some(Waiter::Heartbeat))
        {
            LinkStats::bump(&sh.stats.heartbeats_missed);
        }
        w.insert(seq, Waiter::Heartbeat);
    }
    if sh.send(&format!("{seq} HB")).is_err() {
        sh.forget_reply(seq);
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
