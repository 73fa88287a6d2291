//! The teach journal: nothing taught is lost if the program dies.
//!
//! One JSON record a line, appended, flushed and synced (`fsync`) as each
//! location is stored: a header (cell, date, tool, the teach parameters),
//! one `taught` record per location, and an `end` record when teaching ends
//! normally. Every line carries a CRC-32 of its record, so a damaged line is
//! told from a good one even when it still parses:
//!
//! ```text
//! {"kind":"taught","index":3,"location":[…],"point":{…},"arc_mm":3.0,"step_mm":1.0,"t_s":2.1,"crc":"1c291ca3"}
//! ```
//!
//! (the CRC is over the line up to `,"crc"`, with the closing brace.)
//! [`recover`] reads a journal back: a crash can only cut the *last* line
//! short, so a bad last line is skipped with a warning; a bad line anywhere
//! else is an error naming the line.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{TaughtPoint, TeachEnd, TeachParams};
use crate::files::path::PathTool;
use crate::geometry::Location;

/// The schema name of a journal's header.
pub const JOURNAL_SCHEMA: &str = "seampilot.journal";
/// The journal format's version.
pub const JOURNAL_VERSION: u32 = 2;

/// A journal that cannot be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum JournalError {
    /// The file system said no.
    #[error("{action} failed: {source}: {path}")]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A journal is already there (it may hold an unrecovered teach).
    #[error(
        "a journal already exists (recover it with `seampilot recover --journal FILE`, or remove it): {path}"
    )]
    Exists {
        /// The file.
        path: String,
    },
    /// The content is not a valid journal.
    #[error("invalid journal: line {line}: {message}: {path}")]
    Invalid {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// The first record: what is being taught, and how.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JournalHeader {
    /// Always [`JOURNAL_SCHEMA`].
    pub schema: String,
    /// [`JOURNAL_VERSION`].
    pub version: u32,
    /// The cell (scenario name or port).
    pub cell: String,
    /// When teaching started (RFC 3339, UTC).
    pub date: String,
    /// The sensor tool the locations are taught with.
    pub tool: PathTool,
    /// The teach parameters.
    pub params: TeachParams,
}

impl JournalHeader {
    /// A header for a teach starting now.
    #[must_use]
    pub fn new(cell: &str, date: &str, tool: &Location, params: &TeachParams) -> Self {
        Self {
            schema: JOURNAL_SCHEMA.to_owned(),
            version: JOURNAL_VERSION,
            cell: cell.to_owned(),
            date: date.to_owned(),
            tool: PathTool {
                name: "sensor".to_owned(),
                trans: tool.to_array(),
            },
            params: params.clone(),
        }
    }
}

/// The last record of a teach that ended normally.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JournalEnd {
    /// Why it ended.
    pub reason: TeachEnd,
    /// In words.
    pub detail: String,
    /// Locations taught.
    pub locations: usize,
}

/// One line of a journal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // one header a journal, its parameters inline
pub enum Record {
    /// The first line.
    Header(JournalHeader),
    /// A stored location.
    Taught(TaughtPoint),
    /// A re-configuration between two locations (backed off along −zs,
    /// moved in joint space, came back): replay does the same there.
    Manoeuvre(Manoeuvre),
    /// Raw readings and position reports of a teach on the move (version 2):
    /// everything measured is kept, whatever the locations made of it.
    Stream(StreamRecord),
    /// The end of a teach.
    End(JournalEnd),
}

/// A batch of what the sensor and the controller sent on the move.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StreamRecord {
    /// The sensor's readings, stamped on its clock.
    pub readings: Vec<crate::backend::devices::SeamReading>,
    /// The controller's position reports, stamped on its clock.
    pub poses: Vec<crate::model::timing::StampedPose>,
}

/// A change of arm configuration mid-seam, as the journal keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manoeuvre {
    /// Locations stored before it (it happened on the way to this index).
    pub before_location: usize,
    /// The configuration left (V+ keywords).
    pub from_config: String,
    /// The configuration taken.
    pub to_config: String,
    /// The joints at the target, in the new configuration (deg).
    pub joints: [f64; 6],
    /// How far the sensor backed off along −zs (mm).
    pub clearance_mm: f64,
    /// Why: the refusal of the straight way.
    pub reason: String,
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320).
#[must_use]
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c = TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

const CRC_KEY: &str = ",\"crc\":\"";

/// A record as one journal line (no newline): its JSON with the CRC appended.
///
/// # Errors
/// Serialization failed (a bug).
pub fn encode(record: &Record) -> Result<String, serde_json::Error> {
    let body = serde_json::to_string(record)?;
    let crc = crc32(body.as_bytes());
    let open = &body[..body.len() - 1]; // without the closing brace
    Ok(format!("{open}{CRC_KEY}{crc:08x}\"}}"))
}

/// Check a line's CRC and parse its record; the error says what is wrong.
///
/// # Errors
/// No CRC, a CRC mismatch, or JSON that is not a record.
pub fn decode(line: &str) -> Result<Record, String> {
    let line = line.trim_end_matches(['\r', '\n']);
    let at = line
        .rfind(CRC_KEY)
        .ok_or_else(|| "no CRC (cut short?)".to_owned())?;
    let tail = &line[at + CRC_KEY.len()..];
    if tail.len() != 10 || !tail.ends_with("\"}") {
        return Err("malformed CRC field (cut short?)".to_owned());
    }
    let stated = u32::from_str_radix(&tail[..8], 16).map_err(|_| "malformed CRC".to_owned())?;
    let body = format!("{}}}", &line[..at]);
    let actual = crc32(body.as_bytes());
    if actual != stated {
        return Err(format!(
            "CRC mismatch (stated {stated:08x}, computed {actual:08x}): the line is damaged"
        ));
    }
    serde_json::from_str(&body).map_err(|e| format!("not a journal record: {e}"))
}

/// Appends records to a journal, each flushed and synced to disk.
#[derive(Debug)]
pub struct JournalWriter {
    file: File,
    path: PathBuf,
    locations: usize,
}

impl JournalWriter {
    /// Create a new journal at `path` and write its header. An existing file
    /// is never overwritten: it may hold the only copy of a crashed teach.
    ///
    /// # Errors
    /// The file exists, or the file system fails.
    pub fn create(path: &Path, header: &JournalHeader) -> Result<Self, JournalError> {
        let shown = path.display().to_string();
        // A journal of 0 bytes holds nothing to recover: a teach that could
        // not write its header (a full disk). Issue 26: it blocked every
        // later teach ("a journal already exists") while `recover` said
        // only "empty". It is replaced; anything longer is never touched.
        if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file() && m.len() == 0) {
            let _ = std::fs::remove_file(path);
        }
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|source| {
                if source.kind() == std::io::ErrorKind::AlreadyExists {
                    JournalError::Exists {
                        path: shown.clone(),
                    }
                } else {
                    JournalError::Io {
                        action: "creating the journal",
                        path: shown.clone(),
                        source,
                    }
                }
            })?;
        let mut w = Self {
            file,
            path: path.to_owned(),
            locations: 0,
        };
        if let Err(e) = w.write(&Record::Header(header.clone())) {
            // Nothing of this teach is in it: leave no empty journal behind.
            let _ = std::fs::remove_file(path);
            return Err(e);
        }
        // The new directory entry must survive a crash too.
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
            && let Ok(d) = File::open(dir)
        {
            let _ = d.sync_all();
        }
        Ok(w)
    }

    /// The journal's file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&mut self, record: &Record) -> Result<(), JournalError> {
        let io = |source| JournalError::Io {
            action: "writing the journal",
            path: self.path.display().to_string(),
            source,
        };
        let mut line = encode(record).map_err(|e| io(std::io::Error::other(e)))?;
        line.push('\n');
        // One write per line: a crash leaves at most the last line short.
        self.file.write_all(line.as_bytes()).map_err(io)?;
        self.file.flush().map_err(io)?;
        self.file.sync_data().map_err(io)
    }

    /// Append a stored location (flushed and synced before it returns).
    ///
    /// # Errors
    /// The file system.
    pub fn append(&mut self, point: &TaughtPoint) -> Result<(), JournalError> {
        self.write(&Record::Taught(*point))?;
        self.locations += 1;
        Ok(())
    }

    /// Record a re-configuration (flushed and synced before it returns).
    ///
    /// # Errors
    /// The file system.
    pub fn manoeuvre(&mut self, m: &Manoeuvre) -> Result<(), JournalError> {
        self.write(&Record::Manoeuvre(m.clone()))
    }

    /// Append a batch of raw readings and position reports (flushed and
    /// synced before it returns).
    ///
    /// # Errors
    /// The file system.
    pub fn stream(&mut self, batch: &StreamRecord) -> Result<(), JournalError> {
        self.write(&Record::Stream(batch.clone()))
    }

    /// Write the end record.
    ///
    /// # Errors
    /// The file system.
    pub fn finish(&mut self, reason: TeachEnd, detail: &str) -> Result<(), JournalError> {
        self.write(&Record::End(JournalEnd {
            reason,
            detail: detail.to_owned(),
            locations: self.locations,
        }))
    }
}

/// A journal read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Recovered {
    /// Its header.
    pub header: JournalHeader,
    /// Every location it holds, in order.
    pub points: Vec<TaughtPoint>,
    /// The end record, if teaching ended normally.
    pub end: Option<JournalEnd>,
    /// The re-configurations mid-seam, in order.
    pub manoeuvres: Vec<Manoeuvre>,
    /// The raw readings and position reports of a teach on the move, in order.
    pub stream: Vec<StreamRecord>,
    /// What was skipped, and why (a cut-short or damaged last line).
    pub warnings: Vec<String>,
}

/// Read a journal file back ([`parse`] on its text).
///
/// # Errors
/// Unreadable file, or as [`parse`].
pub fn recover(path: &Path) -> Result<Recovered, JournalError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| JournalError::Io {
        action: "reading the journal",
        path: shown.clone(),
        source,
    })?;
    // A crash mid-write can leave bytes that are not UTF-8 on the last line.
    let text = String::from_utf8_lossy(&bytes);
    parse(&text, &shown)
}

/// Parse a journal's text; `shown` names it in errors and warnings.
///
/// The header must be intact. A bad *last* line (cut short by a crash, or
/// damaged) is skipped with a warning; a bad line before it, a second header,
/// a record after the end, or locations out of order are errors.
///
/// # Errors
/// [`JournalError::Invalid`] with the line number.
pub fn parse(text: &str, shown: &str) -> Result<Recovered, JournalError> {
    let invalid = |line: usize, message: String| JournalError::Invalid {
        path: shown.to_owned(),
        line,
        message,
    };
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    // A final line without its newline was being written when the program
    // died; its CRC tells whether all of it made it to the disk.
    let last_complete = text.ends_with('\n');
    let mut header: Option<JournalHeader> = None;
    let mut points: Vec<TaughtPoint> = Vec::new();
    let mut end: Option<JournalEnd> = None;
    let mut manoeuvres = Vec::new();
    let mut stream = Vec::new();
    let mut warnings = Vec::new();
    let n = lines.len();
    for (i, raw) in lines.iter().enumerate() {
        let number = i + 1;
        let is_last = i + 1 == n;
        if raw.trim().is_empty() {
            if is_last {
                continue;
            }
            return Err(invalid(number, "empty line inside the journal".into()));
        }
        let record = match decode(raw) {
            Ok(r) => {
                if is_last && !last_complete {
                    warnings.push(format!(
                        "{shown}: line {number} lacks its newline but is complete (CRC correct); kept"
                    ));
                }
                r
            }
            Err(why) if is_last && number > 1 => {
                warnings.push(format!("{shown}: line {number} skipped: {why}"));
                continue;
            }
            Err(why) => return Err(invalid(number, why)),
        };
        if end.is_some() {
            return Err(invalid(number, "a record after the end record".into()));
        }
        match record {
            Record::Header(h) => {
                if number != 1 {
                    return Err(invalid(number, "a second header".into()));
                }
                if h.schema != JOURNAL_SCHEMA || h.version == 0 || h.version > JOURNAL_VERSION {
                    return Err(invalid(
                        number,
                        format!(
                            "schema \"{}\" version {} is not a journal this seampilot reads",
                            h.schema, h.version
                        ),
                    ));
                }
                header = Some(h);
            }
            _ if header.is_none() => {
                return Err(invalid(
                    number,
                    "the journal must start with its header".into(),
                ));
            }
            Record::Taught(t) => {
                if t.index != points.len() {
                    return Err(invalid(
                        number,
                        format!(
                            "location {} where location {} was expected",
                            t.index,
                            points.len()
                        ),
                    ));
                }
                if !(t.location.is_finite() && t.point.is_finite() && t.arc_mm.is_finite()) {
                    return Err(invalid(number, "numbers must be finite".into()));
                }
                points.push(t);
            }
            Record::Manoeuvre(m) => manoeuvres.push(m),
            Record::Stream(batch) => stream.push(batch),
            Record::End(e) => end = Some(e),
        }
    }
    let header = header.ok_or_else(|| {
        invalid(
            1,
            "no header: the journal is empty, nothing was taught into it (a teach that could not write, a full disk?); a new teach replaces it".into(),
        )
    })?;
    Ok(Recovered {
        header,
        points,
        end,
        manoeuvres,
        stream,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_known_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn a_line_round_trips_and_a_flipped_digit_is_caught() {
        let r = Record::End(JournalEnd {
            reason: TeachEnd::SeamLost,
            detail: "x".into(),
            locations: 3,
        });
        let line = encode(&r).expect("encodes");
        assert_eq!(decode(&line), Ok(r));
        let damaged = line.replacen("\"locations\":3", "\"locations\":8", 1);
        assert!(
            decode(&damaged)
                .expect_err("damaged")
                .contains("CRC mismatch")
        );
    }
}
