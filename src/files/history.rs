//! The calibration history: every accepted calibration (sensor TCP, laser
//! focus) archived with its raw data — the procedure's whole report (poses,
//! readings, caustic planes), the method, its σ, the cell, the date — in the
//! data folder (`$SEAMPILOT_DATA` when set, else the platform's data folder,
//! on Linux `~/.local/share/seampilot`), under `history/`, one file per
//! calibration. Append-only: a file is written once (atomically) and never
//! replaced; a name already taken gets a suffix.
//!
//! [`drift`] compares a calibration with the last one of the same tool on the
//! same cell: a difference beyond 3σ combined on any tool axis is flagged
//! ("the sensor moved by 0.21 mm since 12 Dec 2026 — check the mount").

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::FileError;
use super::tool::{CalibrationRecord, ToolFile};
use crate::geometry::Location;
use crate::model::ToolKind;

/// The schema name every history entry carries.
pub const HISTORY_SCHEMA: &str = "seampilot.history";
/// The current history-entry version.
pub const HISTORY_VERSION: u32 = 1;

/// How many combined σ a difference must exceed to be flagged.
pub const DRIFT_SIGMAS: f64 = 3.0;

/// One archived calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HistoryEntry {
    /// Always [`HISTORY_SCHEMA`].
    pub schema: String,
    /// [`HISTORY_VERSION`] when written.
    pub version: u32,
    /// Which tool.
    pub kind: ToolKind,
    /// The tool's name as saved.
    pub name: String,
    /// The calibrated tool (`trans`, mm and deg).
    pub trans: [f64; 6],
    /// Method, σ, date, assumed tool, cell, caustics.
    pub calibration: CalibrationRecord,
    /// The procedure's whole report as `--json` prints it (poses, readings,
    /// iterations, verification), or `null`.
    #[serde(default)]
    pub raw: serde_json::Value,
}

impl HistoryEntry {
    /// The entry of a calibrated tool file (`None` without a kind or a record).
    #[must_use]
    pub fn of(tool: &ToolFile, raw: serde_json::Value) -> Option<Self> {
        Some(Self {
            schema: HISTORY_SCHEMA.to_owned(),
            version: HISTORY_VERSION,
            kind: tool.kind?,
            name: tool.name.clone(),
            trans: tool.trans,
            calibration: tool.calibration.clone()?,
            raw,
        })
    }

    /// The tool file this entry archived.
    #[must_use]
    pub fn tool_file(&self) -> ToolFile {
        let mut t = ToolFile::new(
            &self.name,
            Some(self.kind),
            &Location::from_array(self.trans),
        );
        t.trans = self.trans;
        t.calibration = Some(self.calibration.clone());
        t
    }

    /// Parse one entry; `shown` names it in errors.
    ///
    /// # Errors
    /// Not an entry (schema, version, a field), naming the field.
    pub fn parse(text: &str, shown: &str) -> Result<Self, FileError> {
        super::parse_json(
            text,
            shown,
            "history entry",
            HISTORY_SCHEMA,
            HISTORY_VERSION,
        )
    }
}

/// The data folder: `$SEAMPILOT_DATA` when set, else the platform's.
#[must_use]
pub fn data_folder() -> Option<PathBuf> {
    match std::env::var_os("SEAMPILOT_DATA") {
        Some(d) if !d.is_empty() => Some(PathBuf::from(d)),
        _ => eframe::storage_dir("seampilot"),
    }
}

/// The history folder in a data folder.
#[must_use]
pub fn history_folder(data: &Path) -> PathBuf {
    data.join("history")
}

/// Archive `entry` in `folder` (created if need be) as a new file; its path.
///
/// # Errors
/// The file system.
pub fn archive(folder: &Path, entry: &HistoryEntry) -> Result<PathBuf, FileError> {
    std::fs::create_dir_all(folder).map_err(|source| FileError::Io {
        action: "writing",
        path: folder.display().to_string(),
        source,
    })?;
    let stem: String = format!(
        "{}-{}",
        entry.calibration.date,
        match entry.kind {
            ToolKind::Sensor => "sensor",
            ToolKind::Laser => "laser",
        }
    )
    .chars()
    .map(|c| {
        if c.is_ascii_alphanumeric() || c == '-' {
            c
        } else {
            '-'
        }
    })
    .collect();
    let text = super::json_text(folder, entry)?;
    // Append-only and collision-free: a name is taken only by creating it
    // (issue 26: eight calibrations saved in the same second overwrote each
    // other's entries — 30 of 40 were left). Another process taking the
    // same name first makes this one try the next.
    for n in 1..=MAX_SAME_SECOND {
        let path = if n == 1 {
            folder.join(format!("{stem}.json"))
        } else {
            folder.join(format!("{stem}-{n}.json"))
        };
        // `exists` only skips names surely taken; creating decides.
        if !path.exists() && super::output::write_new(&path, text.as_bytes())? {
            return Ok(path);
        }
    }
    Err(FileError::Io {
        action: "writing",
        path: folder.join(format!("{stem}.json")).display().to_string(),
        source: std::io::Error::other(format!(
            "{MAX_SAME_SECOND} entries of this tool in one second already"
        )),
    })
}

/// The most entries of one tool archived within one second.
const MAX_SAME_SECOND: usize = 10_000;

/// The archived calibrations, oldest first, and the files that could not be
/// read (each message names its file).
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Entries and their files, by date.
    pub entries: Vec<(PathBuf, HistoryEntry)>,
    /// Files in the folder that are not valid entries.
    pub problems: Vec<String>,
}

impl History {
    /// Read every `*.json` of `folder` (a missing folder is an empty history).
    #[must_use]
    pub fn load(folder: &Path) -> Self {
        let mut h = Self::default();
        let Ok(dir) = std::fs::read_dir(folder) else {
            return h;
        };
        for f in dir.filter_map(Result::ok).map(|e| e.path()) {
            if f.extension().is_none_or(|e| e != "json") {
                continue;
            }
            let shown = f.display().to_string();
            match super::input::read_text_limited(&f, super::input::MAX_INPUT_BYTES)
                .map_err(|e| format!("reading failed: {e}: {shown}"))
                .and_then(|t| HistoryEntry::parse(&t, &shown).map_err(|e| e.to_string()))
            {
                Ok(e) => h.entries.push((f, e)),
                Err(m) => h.problems.push(m),
            }
        }
        // By date; within one second in the order archived (`x.json`, then
        // `x-2.json`, `x-3.json`, ... `x-10.json`: shorter names first).
        h.entries.sort_by(|a, b| {
            a.1.calibration
                .date
                .cmp(&b.1.calibration.date)
                .then(a.0.as_os_str().len().cmp(&b.0.as_os_str().len()))
                .then(a.0.cmp(&b.0))
        });
        h
    }

    /// The entries of one tool (all when `kind` is `None`).
    pub fn of_kind(&self, kind: Option<ToolKind>) -> impl Iterator<Item = &HistoryEntry> {
        self.entries
            .iter()
            .map(|(_, e)| e)
            .filter(move |e| kind.is_none_or(|k| e.kind == k))
    }

    /// The last entry of `kind` on `cell` dated no later than `date`.
    #[must_use]
    pub fn last_before(&self, kind: ToolKind, cell: &str, date: &str) -> Option<&HistoryEntry> {
        self.of_kind(Some(kind))
            .filter(|e| e.calibration.cell == cell && e.calibration.date.as_str() <= date)
            .last()
    }
}

/// How a calibration differs from the previous one of the same tool.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Drift {
    /// The previous calibration's date.
    pub since: String,
    /// new − previous translation along the previous tool's x, y, z (µm).
    pub delta_um: [f64; 3],
    /// `√(σ_new² + σ_previous²)` per axis (µm).
    pub combined_sigma_um: [f64; 3],
    /// The largest `|Δ| / σ_combined` over the axes.
    pub sigmas: f64,
    /// |Δ| (mm).
    pub distance_mm: f64,
    /// Whether `sigmas` exceeds [`DRIFT_SIGMAS`].
    pub flagged: bool,
}

impl Drift {
    /// A line for the operator: "the sensor moved by 0.21 mm since 12 Dec
    /// 2026 — check the mount" when flagged, else how far it is within.
    #[must_use]
    pub fn message(&self, kind: ToolKind) -> String {
        let (tool, what) = match kind {
            ToolKind::Sensor => ("sensor", "the mount"),
            ToolKind::Laser => ("laser focus", "the optics and the head's mount"),
        };
        let since = human_date(&self.since);
        if self.flagged {
            format!(
                "the {tool} moved by {:.2} mm since {since} ({:.1}σ combined) — check {what}",
                self.distance_mm, self.sigmas
            )
        } else {
            format!(
                "within {:.1}σ of the calibration of {since} ({:.3} mm)",
                self.sigmas, self.distance_mm
            )
        }
    }
}

/// `2026-12-12T…` → `12 Dec 2026` (the text itself when it is not a date).
#[must_use]
pub fn human_date(rfc3339: &str) -> String {
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let parts = (
        rfc3339.get(0..4),
        rfc3339.get(5..7).and_then(|m| m.parse::<usize>().ok()),
        rfc3339.get(8..10).and_then(|d| d.parse::<u32>().ok()),
    );
    match parts {
        (Some(y), Some(m @ 1..=12), Some(d)) => format!("{d} {} {y}", MONTHS[m - 1]),
        _ => rfc3339.to_owned(),
    }
}

/// The difference of a new calibration from `previous` (translation in the
/// previous tool's axes, σ combined per axis).
#[must_use]
pub fn drift(trans: &[f64; 6], sigma_um: &[f64; 3], previous: &HistoryEntry) -> Drift {
    let old = Location::from_array(previous.trans);
    let new = Location::from_array(*trans);
    let d = old.rotation().transpose() * (new.position() - old.position());
    let delta_um = [d.x * 1e3, d.y * 1e3, d.z * 1e3];
    let s_old = previous.calibration.sigma_um;
    let combined_sigma_um: [f64; 3] = std::array::from_fn(|i| sigma_um[i].hypot(s_old[i]));
    let sigmas = (0..3)
        .map(|i| delta_um[i].abs() / combined_sigma_um[i].max(1e-9))
        .fold(0.0, f64::max);
    Drift {
        since: previous.calibration.date.clone(),
        delta_um,
        combined_sigma_um,
        sigmas,
        distance_mm: d.norm(),
        flagged: sigmas > DRIFT_SIGMAS,
    }
}

/// Archive a calibrated tool file in the data folder's history, with the
/// drift from the previous calibration of that tool on that cell (before this
/// one is added). `None` when there is no data folder or the file has no
/// kind or record.
///
/// # Errors
/// The file system.
pub fn archive_tool(
    tool: &ToolFile,
    raw: serde_json::Value,
) -> Result<Option<(PathBuf, Option<Drift>)>, FileError> {
    let (Some(data), Some(entry)) = (data_folder(), HistoryEntry::of(tool, raw)) else {
        return Ok(None);
    };
    let folder = history_folder(&data);
    let history = History::load(&folder);
    let c = &entry.calibration;
    let d = history
        .last_before(entry.kind, &c.cell, &c.date)
        .map(|prev| drift(&entry.trans, &c.sigma_um, prev));
    let path = archive(&folder, &entry)?;
    Ok(Some((path, d)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_for_people() {
        assert_eq!(human_date("2026-12-12T10:00:00Z"), "12 Dec 2026");
        assert_eq!(human_date("soon"), "soon");
    }
}
