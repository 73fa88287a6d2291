//! The beam analyzer on its own serial line, with its own small codec:
//! NMEA-style sentences `$FIELD,FIELD,…*HH\r\n` where `HH` is the XOR of the
//! bytes between `$` and `*` in two uppercase hex digits, at most
//! [`MAX_SENTENCE`] characters. Each request carries an id (0 … 99) that the
//! reply echoes, so a late reply to an earlier request is recognised and
//! dropped. Both requests are idempotent and retried after a timeout.
//!
//! | PC → analyzer | analyzer → PC |
//! |---|---|
//! | `$INFO,id` | `$INFO,id,rated_w,half_aperture_mm` |
//! | `$MEAS,id` | `$BEAM,id,d4s_x_um,d4s_y_um,cx_mm,cy_mm,power_w` |
//! | | `$ERR,id,1` no beam · `$ERR,id,2,power_w,rated_w` saturated · `$ERR,id,3,offset_mm,footprint_mm,half_aperture_mm` outside · `$ERR,id,9,text` other |
//!
//! This module is the driver (`SerialAnalyzer`); `sentence` is the codec
//! and `messages` the requests and replies.

mod messages;
mod sentence;

pub use messages::{AnalyzerReply, AnalyzerRequest};
pub use sentence::{MAX_SENTENCE, SentenceError, decode_sentence, encode_sentence, xor_checksum};

use std::io::Write;
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::thread;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::link::Connector;
use super::protocol::{Frame, LineReader};
use crate::backend::cell::Clock;
use crate::backend::devices::{AnalyzerInfo, BeamAnalyzer, BeamMeasurement, DeviceError};

/// Timeouts of the analyzer line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalyzerTimings {
    /// Wait this long for a reply; a measurement takes one frame (s).
    pub reply_timeout_s: f64,
    /// Extra attempts after a timeout.
    pub retries: u32,
    /// First reconnect delay (s); doubles per failure.
    pub reconnect_initial_s: f64,
    /// Its cap (s).
    pub reconnect_max_s: f64,
}

impl Default for AnalyzerTimings {
    fn default() -> Self {
        Self {
            reply_timeout_s: 2.0,
            retries: 2,
            reconnect_initial_s: 0.05,
            reconnect_max_s: 2.0,
        }
    }
}

/// The open line: our writer and the reader thread's sentences.
struct Open {
    writer: Box<dyn Write + Send>,
    lines: Receiver<Option<Vec<u8>>>,
}

/// The beam analyzer behind its own serial line.
pub struct SerialAnalyzer {
    connector: Box<dyn Connector>,
    port: String,
    line: Option<Open>,
    info: AnalyzerInfo,
    timings: AnalyzerTimings,
    clock: Arc<dyn Clock>,
    next_id: u8,
    backoff_s: f64,
    next_attempt: Instant,
    /// Replies with an id nobody waited for (late or mismatched).
    pub stale_replies: u64,
    /// Sentences that failed their checksum or framing.
    pub bad_sentences: u64,
}

impl std::fmt::Debug for SerialAnalyzer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialAnalyzer")
            .field("port", &self.port)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

fn open_line(connector: &mut dyn Connector) -> Result<Open, DeviceError> {
    let port = connector.port().to_owned();
    let (reader, writer) = connector.connect().map_err(|e| DeviceError::Unavailable {
        reason: e.to_string(),
        port: port.clone(),
    })?;
    let (tx, rx) = mpsc::channel();
    thread::Builder::new()
        .name(format!("analyzer-reader {port}"))
        .spawn(move || {
            let mut lr = LineReader::new(reader);
            loop {
                let msg = match lr.read_frame() {
                    Ok(Frame::Line(l)) => Some(l),
                    Ok(Frame::TooLong { .. }) => Some(Vec::new()),
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::TimedOut
                                | std::io::ErrorKind::WouldBlock
                                | std::io::ErrorKind::Interrupted
                        ) =>
                    {
                        continue;
                    }
                    Ok(Frame::Eof) | Err(_) => None,
                };
                let end = msg.is_none();
                if tx.send(msg).is_err() || end {
                    return;
                }
            }
        })
        .map_err(|e| DeviceError::Unavailable {
            reason: format!("cannot start a thread ({e})"),
            port,
        })?;
    Ok(Open { writer, lines: rx })
}

impl SerialAnalyzer {
    /// Open the analyzer's line and ask for its `INFO`.
    ///
    /// # Errors
    /// The port cannot be opened or the analyzer does not answer.
    pub fn open(
        mut connector: Box<dyn Connector>,
        timings: AnalyzerTimings,
        clock: Arc<dyn Clock>,
    ) -> Result<Self, DeviceError> {
        let port = connector.port().to_owned();
        let line = open_line(connector.as_mut())?;
        let mut a = Self {
            connector,
            port,
            line: Some(line),
            info: AnalyzerInfo {
                rated_power_w: 0.0,
                half_aperture_mm: 0.0,
            },
            backoff_s: timings.reconnect_initial_s,
            timings,
            clock,
            next_id: 0,
            next_attempt: Instant::now(),
            stale_replies: 0,
            bad_sentences: 0,
        };
        match a.request(|id| AnalyzerRequest::Info { id })? {
            AnalyzerReply::Info { info, .. } => a.info = info,
            other => {
                return Err(DeviceError::Protocol(format!(
                    "analyzer answered INFO with {other:?} on {}",
                    a.port
                )));
            }
        }
        Ok(a)
    }

    fn disconnected(&self) -> DeviceError {
        DeviceError::Disconnected {
            port: self.port.clone(),
        }
    }

    /// The open line, reconnecting (with capped backoff) if it failed.
    fn ensure_line(&mut self) -> Result<(), DeviceError> {
        if self.line.is_some() {
            return Ok(());
        }
        if Instant::now() < self.next_attempt {
            return Err(self.disconnected());
        }
        match open_line(self.connector.as_mut()) {
            Ok(l) => {
                self.line = Some(l);
                self.backoff_s = self.timings.reconnect_initial_s;
                Ok(())
            }
            Err(e) => {
                self.next_attempt = Instant::now() + Duration::from_secs_f64(self.backoff_s);
                self.backoff_s = (self.backoff_s * 2.0).min(self.timings.reconnect_max_s);
                Err(e)
            }
        }
    }

    fn request(
        &mut self,
        make: impl Fn(u8) -> AnalyzerRequest,
    ) -> Result<AnalyzerReply, DeviceError> {
        let timeout = Duration::from_secs_f64(self.timings.reply_timeout_s.clamp(0.001, 60.0));
        let attempts = 1 + self.timings.retries;
        for _ in 0..attempts {
            self.ensure_line()?;
            let id = self.next_id;
            self.next_id = (self.next_id + 1) % 100;
            let Some(line) = self.line.as_mut() else {
                return Err(self.disconnected());
            };
            let (got, stale, bad) = exchange(line, &make(id).encode(), id, timeout);
            self.stale_replies += stale;
            self.bad_sentences += bad;
            match got {
                Got::Reply(r) => return Ok(r),
                Got::Timeout => {}
                Got::Down => {
                    self.line = None;
                    return Err(self.disconnected());
                }
            }
        }
        Err(DeviceError::Timeout {
            what: format!("the beam analyzer ({attempts} attempts) on {}", self.port),
            after_s: f64::from(attempts) * self.timings.reply_timeout_s,
        })
    }
}

/// What one request/reply exchange gave.
enum Got {
    Reply(AnalyzerReply),
    Timeout,
    Down,
}

/// Send `sentence` and wait for the reply with `id`; also returns the stale
/// and the bad sentences seen meanwhile.
fn exchange(line: &mut Open, sentence: &[u8], id: u8, timeout: Duration) -> (Got, u64, u64) {
    let (mut stale, mut bad) = (0, 0);
    // Drop whatever arrived since the last request.
    while let Ok(Some(_)) = line.lines.try_recv() {
        stale += 1;
    }
    if line
        .writer
        .write_all(sentence)
        .and_then(|()| line.writer.flush())
        .is_err()
    {
        return (Got::Down, stale, bad);
    }
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match line.lines.recv_timeout(left) {
            Ok(Some(raw)) => match decode_sentence(&raw).and_then(|f| AnalyzerReply::decode(&f)) {
                Ok(reply) if reply.id() == id => return (Got::Reply(reply), stale, bad),
                Ok(_) => stale += 1,
                Err(_) => bad += 1,
            },
            Ok(None) | Err(RecvTimeoutError::Disconnected) => return (Got::Down, stale, bad),
            Err(RecvTimeoutError::Timeout) => return (Got::Timeout, stale, bad),
        }
    }
}

impl BeamAnalyzer for SerialAnalyzer {
    fn info(&self) -> AnalyzerInfo {
        self.info
    }

    fn measure(&mut self) -> Result<BeamMeasurement, DeviceError> {
        match self.request(|id| AnalyzerRequest::Measure { id })? {
            AnalyzerReply::Beam {
                d4s_x_um,
                d4s_y_um,
                centroid_x_mm,
                centroid_y_mm,
                power_w,
                ..
            } => Ok(BeamMeasurement {
                t_s: self.clock.now_s(),
                d4s_x_um,
                d4s_y_um,
                centroid_x_mm,
                centroid_y_mm,
                power_w,
            }),
            AnalyzerReply::Error { error, .. } => Err(error),
            AnalyzerReply::Info { .. } => Err(DeviceError::Protocol(format!(
                "the analyzer answered MEAS with INFO on {}",
                self.port
            ))),
        }
    }
}
