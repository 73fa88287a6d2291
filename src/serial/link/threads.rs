//! The link's two threads and what they do on the line: the reader routes
//! every received line and reconnects (re-running the handshake) when the
//! line fails; the heartbeat sends `HB` every period and STOP as soon as the
//! cell's stop signal is raised, repeated while it stays up.

use std::io::{self, Read};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread;
use std::time::{Duration, Instant};

use super::{
    Answer, Connector, LinkStats, MotionEvent, MotionKindOnLine, Shared, Waiter, lock, secs,
};
use crate::backend::devices::DeviceError;
use crate::serial::protocol::{
    self, ClockReply, Frame, Incoming, InfoReply, LineReader, MotionOutcome, PROTOCOL_VERSION,
    ReplyBody, Request,
};

impl Shared {
    /// While the STOP signal is raised: send STOP now if it has not been sent
    /// during this raise, and again every heartbeat period as long as the
    /// signal stays up (a lost STOP line, or a lower-and-raise too quick to be
    /// seen, costs at most one period). Called by the heartbeat thread and by
    /// a waiting `move_to`; whichever sees the raise first sends.
    pub(in crate::serial) fn stop_on_raise(&self) {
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
    pub(in crate::serial) fn send_stop(&self) {
        let seq = self.next_seq();
        lock(&self.waiters).insert(seq, Waiter::Ignore);
        if self.send(&format!("{seq} STOP")).is_ok() {
            LinkStats::bump(&self.stats.stops_sent);
        } else {
            self.forget_reply(seq);
        }
    }

    /// `HELLO`, `INFO`, `STATUS`, `CLOCK`, `STREAM`: at open and after each
    /// reconnect.
    pub(super) fn handshake(&self) -> Result<(), DeviceError> {
        let hello = self.request(&Request::Hello {
            version: PROTOCOL_VERSION,
        });
        let hello = match hello {
            Ok(h) => h,
            // An older controller program may refuse the version outright.
            Err(DeviceError::Remote { code, message }) => {
                let on_port = format!(" on {}", self.port);
                let message = message.strip_suffix(&on_port).unwrap_or(&message);
                return Err(DeviceError::Protocol(format!(
                    "the controller refused HELLO {PROTOCOL_VERSION} (ERR {code} {message}): {}",
                    wrong_program(self)
                )));
            }
            Err(e) => return Err(e),
        };
        let version = hello.split(' ').next().unwrap_or("");
        if version != PROTOCOL_VERSION.to_string() {
            return Err(DeviceError::Protocol(format!(
                "the controller speaks protocol version {version}, this program version {PROTOCOL_VERSION}: {}",
                wrong_program(self)
            )));
        }
        let info = InfoReply::decode(&self.request(&Request::Info)?)
            .map_err(|e| DeviceError::Protocol(format!("INFO reply: {e} on {}", self.port)))?;
        *lock(&self.info) = Some(info);
        let status = protocol::parse_status(&self.request(&Request::Status)?)
            .map_err(|e| DeviceError::Protocol(format!("STATUS reply: {e} on {}", self.port)))?;
        *lock(&self.status) = Some(status);
        let clock = ClockReply::decode(&self.request(&Request::Clock)?)
            .map_err(|e| DeviceError::Protocol(format!("CLOCK reply: {e} on {}", self.port)))?;
        let rate_hz = self.timings.stream_rate_hz.unwrap_or(info.rate_hz);
        self.set_clocks(&clock, rate_hz, info.rate_hz);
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
            Incoming::Position(p) => self.push_position(&p),
            Incoming::MotionEnd { seq, outcome } => {
                // A path's `D` keeps its waiter: waypoints that reached the
                // controller while it was ending the path start it again
                // under the same id, and that run ends with its own line.
                let waiter = {
                    let mut motions = lock(&self.motions);
                    match motions.get(&seq) {
                        Some((tx, MotionKindOnLine::Path))
                            if matches!(outcome, MotionOutcome::Done { .. }) =>
                        {
                            Some((tx.clone(), MotionKindOnLine::Path))
                        }
                        _ => motions.remove(&seq),
                    }
                };
                // Every sample after a motion's end was taken at standstill;
                // the ones before it are of no use to anyone who waited —
                // except on a path, where each is paired by its stamp.
                if !matches!(waiter, Some((_, MotionKindOnLine::Path))) {
                    self.flush_samples();
                }
                match waiter {
                    Some((tx, _)) => {
                        let _ = tx.send(MotionEvent::End(outcome));
                    }
                    None => LinkStats::bump(&self.stats.unclaimed_motion_ends),
                }
            }
            Incoming::Status(s) => *lock(&self.status) = Some(s),
        }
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
        for (_, (tx, _)) in lock(&self.motions).drain() {
            let _ = tx.send(MotionEvent::Down);
        }
        {
            let mut q = lock(&self.samples);
            q.buf.clear();
            q.last_stamp_s = None;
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

/// What to do about a controller of another protocol version, naming the port last.
fn wrong_program(sh: &Shared) -> String {
    format!(
        "load the controller program of protocol version {PROTOCOL_VERSION} \
         (assets/controller/seampilot.v2, see assets/controller/README.md) on {}",
        sh.port
    )
}

fn transient(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

/// The reader thread: route every line; when the line fails, tell everyone
/// waiting and reconnect.
pub(super) fn reader_loop(
    sh: &Arc<Shared>,
    mut connector: Box<dyn Connector>,
    first: Box<dyn Read + Send>,
) {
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

/// The heartbeat thread: watch the STOP signal, re-run the handshake after
/// a reconnect, and send `HB` every period.
pub(super) fn heartbeat_loop(sh: &Arc<Shared>) {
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

/// One heartbeat; counts the previous one missed if it got no reply.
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
