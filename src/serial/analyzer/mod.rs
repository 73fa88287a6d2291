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

/// Longest sentence, `$`, `*HH` and `\r\n` included (the NMEA 0183 limit).
pub const MAX_SENTENCE: usize = 82;

/// Why a sentence could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SentenceError {
    /// Longer than [`MAX_SENTENCE`].
    #[error("sentence of {len} bytes exceeds {max}")]
    TooLong {
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// No leading `$`, or no `*HH`.
    #[error("not a sentence: '{0}'")]
    Framing(String),
    /// A byte outside printable ASCII, or a `$`/`*` inside.
    #[error("byte 0x{0:02X} not allowed in a sentence")]
    BadByte(u8),
    /// The checksum does not match.
    #[error("checksum mismatch: sentence says {received:02X}, body gives {computed:02X}")]
    Checksum {
        /// In the sentence.
        received: u8,
        /// Of the body.
        computed: u8,
    },
    /// A field is missing or does not parse.
    #[error("bad or missing field {0}")]
    Field(&'static str),
    /// An unknown sentence.
    #[error("unknown sentence '{0}'")]
    Unknown(String),
}

/// XOR of the bytes (NMEA 0183 checksum).
#[must_use]
pub fn xor_checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |a, b| a ^ b)
}

/// `$f1,f2,…*HH\r\n`.
///
/// # Errors
/// A field with a forbidden byte (`$`, `*`, `,`, non-printable) or too long.
pub fn encode_sentence(fields: &[&str]) -> Result<Vec<u8>, SentenceError> {
    for f in fields {
        if let Some(&b) = f
            .as_bytes()
            .iter()
            .find(|&&b| !(0x20..=0x7E).contains(&b) || b == b'$' || b == b'*' || b == b',')
        {
            return Err(SentenceError::BadByte(b));
        }
    }
    let body = fields.join(",");
    let len = body.len() + 6;
    if len > MAX_SENTENCE {
        return Err(SentenceError::TooLong {
            len,
            max: MAX_SENTENCE,
        });
    }
    Ok(format!("${body}*{:02X}\r\n", xor_checksum(body.as_bytes())).into_bytes())
}

/// The fields of a received sentence (without its line feed).
///
/// # Errors
/// Framing, bytes, checksum, length.
pub fn decode_sentence(raw: &[u8]) -> Result<Vec<String>, SentenceError> {
    let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
    if raw.len() + 2 > MAX_SENTENCE {
        return Err(SentenceError::TooLong {
            len: raw.len() + 2,
            max: MAX_SENTENCE,
        });
    }
    let text = String::from_utf8_lossy(raw).into_owned();
    let framing = || SentenceError::Framing(text.clone());
    let rest = raw.strip_prefix(b"$").ok_or_else(framing)?;
    let star = rest.iter().rposition(|&b| b == b'*').ok_or_else(framing)?;
    let (body, hh) = (&rest[..star], &rest[star + 1..]);
    if let Some(&b) = body
        .iter()
        .find(|&&b| !(0x20..=0x7E).contains(&b) || b == b'$' || b == b'*')
    {
        return Err(SentenceError::BadByte(b));
    }
    let received = std::str::from_utf8(hh)
        .ok()
        .filter(|h| {
            h.len() == 2
                && h.bytes()
                    .all(|b| b.is_ascii_digit() || (b'A'..=b'F').contains(&b))
        })
        .and_then(|h| u8::from_str_radix(h, 16).ok())
        .ok_or_else(framing)?;
    let computed = xor_checksum(body);
    if received != computed {
        return Err(SentenceError::Checksum { received, computed });
    }
    Ok(String::from_utf8_lossy(body)
        .split(',')
        .map(str::to_owned)
        .collect())
}

/// A request to the analyzer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnalyzerRequest {
    /// Its rating and measuring area.
    Info {
        /// Request id, echoed.
        id: u8,
    },
    /// One measurement.
    Measure {
        /// Request id, echoed.
        id: u8,
    },
}

impl AnalyzerRequest {
    /// The sentence.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let (word, id) = match self {
            Self::Info { id } => ("INFO", id),
            Self::Measure { id } => ("MEAS", id),
        };
        // Fixed words and a number: always encodable.
        encode_sentence(&[word, &id.to_string()]).unwrap_or_default()
    }

    /// Parse a request (the analyzer's side).
    ///
    /// # Errors
    /// Unknown word or a bad id.
    pub fn decode(fields: &[String]) -> Result<Self, SentenceError> {
        let id = parse_id(fields)?;
        match fields.first().map(String::as_str) {
            Some("INFO") if fields.len() == 2 => Ok(Self::Info { id }),
            Some("MEAS") if fields.len() == 2 => Ok(Self::Measure { id }),
            _ => Err(SentenceError::Unknown(fields.join(","))),
        }
    }
}

fn parse_id(fields: &[String]) -> Result<u8, SentenceError> {
    fields
        .get(1)
        .and_then(|t| t.parse::<u8>().ok())
        .filter(|&id| id < 100)
        .ok_or(SentenceError::Field("id"))
}

fn parse_f(fields: &[String], i: usize, name: &'static str) -> Result<f64, SentenceError> {
    fields
        .get(i)
        .and_then(|t| t.parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .ok_or(SentenceError::Field(name))
}

/// A reply from the analyzer.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalyzerReply {
    /// `$INFO`.
    Info {
        /// Echoed id.
        id: u8,
        /// Its properties.
        info: AnalyzerInfo,
    },
    /// `$BEAM`: a measurement (the PC stamps the time).
    Beam {
        /// Echoed id.
        id: u8,
        /// D4σ along x (µm).
        d4s_x_um: f64,
        /// D4σ along y (µm).
        d4s_y_um: f64,
        /// Centroid x (mm).
        centroid_x_mm: f64,
        /// Centroid y (mm).
        centroid_y_mm: f64,
        /// Power (W).
        power_w: f64,
    },
    /// `$ERR`: why there is no measurement.
    Error {
        /// Echoed id.
        id: u8,
        /// The reason as a device error (no beam, saturated, outside, other).
        error: DeviceError,
    },
}

fn n(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "0".into()
    }
}

impl AnalyzerReply {
    /// The reply's id.
    #[must_use]
    pub fn id(&self) -> u8 {
        match self {
            Self::Info { id, .. } | Self::Beam { id, .. } | Self::Error { id, .. } => *id,
        }
    }

    /// The sentence.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let fields: Vec<String> = match self {
            Self::Info { id, info } => vec![
                "INFO".into(),
                id.to_string(),
                n(info.rated_power_w, 2),
                n(info.half_aperture_mm, 4),
            ],
            Self::Beam {
                id,
                d4s_x_um,
                d4s_y_um,
                centroid_x_mm,
                centroid_y_mm,
                power_w,
            } => vec![
                "BEAM".into(),
                id.to_string(),
                n(*d4s_x_um, 1),
                n(*d4s_y_um, 1),
                n(*centroid_x_mm, 4),
                n(*centroid_y_mm, 4),
                n(*power_w, 2),
            ],
            Self::Error { id, error } => {
                let mut f = vec!["ERR".into(), id.to_string()];
                match error {
                    DeviceError::NoBeam => f.push("1".into()),
                    DeviceError::Saturated { power_w, rated_w } => {
                        f.extend(["2".into(), n(*power_w, 2), n(*rated_w, 2)]);
                    }
                    DeviceError::BeamOutside {
                        offset_mm,
                        footprint_mm,
                        half_aperture_mm,
                    } => f.extend([
                        "3".into(),
                        n(*offset_mm, 4),
                        n(*footprint_mm, 4),
                        n(*half_aperture_mm, 4),
                    ]),
                    other => {
                        let text: String = other
                            .to_string()
                            .chars()
                            .filter(|c| c.is_ascii_graphic() || *c == ' ')
                            .filter(|c| !matches!(c, '$' | '*' | ','))
                            .take(50)
                            .collect();
                        f.extend(["9".into(), text]);
                    }
                }
                f
            }
        };
        let refs: Vec<&str> = fields.iter().map(String::as_str).collect();
        encode_sentence(&refs).unwrap_or_default()
    }

    /// Parse a reply.
    ///
    /// # Errors
    /// Unknown sentence, bad fields.
    pub fn decode(fields: &[String]) -> Result<Self, SentenceError> {
        let id = parse_id(fields)?;
        let exact = |k: usize| -> Result<(), SentenceError> {
            if fields.len() == k {
                Ok(())
            } else {
                Err(SentenceError::Unknown(fields.join(",")))
            }
        };
        match fields.first().map(String::as_str) {
            Some("INFO") => {
                exact(4)?;
                Ok(Self::Info {
                    id,
                    info: AnalyzerInfo {
                        rated_power_w: parse_f(fields, 2, "rated_w")?,
                        half_aperture_mm: parse_f(fields, 3, "half_aperture_mm")?,
                    },
                })
            }
            Some("BEAM") => {
                exact(7)?;
                Ok(Self::Beam {
                    id,
                    d4s_x_um: parse_f(fields, 2, "d4s_x_um")?,
                    d4s_y_um: parse_f(fields, 3, "d4s_y_um")?,
                    centroid_x_mm: parse_f(fields, 4, "cx_mm")?,
                    centroid_y_mm: parse_f(fields, 5, "cy_mm")?,
                    power_w: parse_f(fields, 6, "power_w")?,
                })
            }
            Some("ERR") => {
                let error = match fields.get(2).map(String::as_str) {
                    Some("1") => {
                        exact(3)?;
                        DeviceError::NoBeam
                    }
                    Some("2") => {
                        exact(5)?;
                        DeviceError::Saturated {
                            power_w: parse_f(fields, 3, "power_w")?,
                            rated_w: parse_f(fields, 4, "rated_w")?,
                        }
                    }
                    Some("3") => {
                        exact(6)?;
                        DeviceError::BeamOutside {
                            offset_mm: parse_f(fields, 3, "offset_mm")?,
                            footprint_mm: parse_f(fields, 4, "footprint_mm")?,
                            half_aperture_mm: parse_f(fields, 5, "half_aperture_mm")?,
                        }
                    }
                    Some("9") => DeviceError::Remote {
                        code: 9,
                        message: fields[3..].join(","),
                    },
                    _ => return Err(SentenceError::Field("code")),
                };
                Ok(Self::Error { id, error })
            }
            _ => Err(SentenceError::Unknown(fields.join(","))),
        }
    }
}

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
