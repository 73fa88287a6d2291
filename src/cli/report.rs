//! `seampilot report RECORD -o report.html`: the calibration report of a
//! tool file a calibration saved, or of a history entry
//! ([`crate::files::report`]). For a tool file the run's raw data (error
//! table, verification) comes from its entry in the calibration history
//! when that is there; the tool's history is read from the data folder.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;

use crate::files::declared_schema;
use crate::files::history::{History, HistoryEntry, data_folder, history_folder};
use crate::files::output::OutputTarget;
use crate::files::report::report_html;
use crate::files::tool::ToolFile;

/// Arguments of `seampilot report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A calibrated tool file (`*.tool.json`) or a history entry.
    pub record: PathBuf,
    /// The HTML file to write (never the record itself; an existing file
    /// only with `--force`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The entry of a record file, and the history of its tool on its cell.
///
/// # Errors
/// An unreadable file, a tool file without a calibration record or kind.
pub fn load(record: &std::path::Path) -> anyhow::Result<(HistoryEntry, Vec<HistoryEntry>)> {
    let shown = record.display().to_string();
    let text = crate::files::input::read_text_limited(record, crate::files::input::MAX_INPUT_BYTES)
        .with_context(|| format!("reading failed: {shown}"))?;
    let history = data_folder()
        .map(|d| History::load(&history_folder(&d)))
        .unwrap_or_default();
    let entry = if declared_schema(&text).as_deref() == Some(crate::files::history::HISTORY_SCHEMA)
    {
        HistoryEntry::parse(&text, &shown)?
    } else {
        let tool = ToolFile::parse(&text, &shown)?;
        let Some(c) = &tool.calibration else {
            bail!(
                "field `calibration`: this tool file has no calibration record to report on: {shown}"
            );
        };
        if tool.kind.is_none() {
            bail!("field `kind`: say which tool it is (sensor or laser) to report on it: {shown}");
        }
        // The archived entry of the same calibration carries the raw data.
        history
            .of_kind(tool.kind)
            .find(|e| {
                e.calibration.date == c.date
                    && e.trans
                        .iter()
                        .zip(&tool.trans)
                        .all(|(a, b)| (a - b).abs() < 1e-9)
            })
            .cloned()
            .or_else(|| HistoryEntry::of(&tool, serde_json::Value::Null))
            .with_context(|| format!("not a calibrated tool file: {shown}"))?
    };
    let same: Vec<HistoryEntry> = history
        .of_kind(Some(entry.kind))
        .filter(|e| e.calibration.cell == entry.calibration.cell)
        .cloned()
        .collect();
    Ok((entry, same))
}

/// Run `seampilot report`.
///
/// # Errors
/// As [`load`], and an unwritable output.
pub fn run(args: &ReportArgs) -> anyhow::Result<()> {
    // The output policy every command shares, before any work: not over
    // the record, not a device node, an existing file only with --force.
    let target = OutputTarget::new(&args.output, args.force).input("record", &args.record);
    target.check()?;
    let (entry, history) = load(&args.record)?;
    let refs: Vec<&HistoryEntry> = history.iter().collect();
    let html = report_html(&entry, &refs);
    target.write(html.as_bytes())?;
    outln!(
        "report of the {} calibration of {} written: {}",
        entry.calibration.method,
        crate::files::history::human_date(&entry.calibration.date),
        args.output.display()
    )?;
    Ok(())
}
