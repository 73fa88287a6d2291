//! `seampilot recover`: read an interrupted teach's journal back into a
//! path file.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;
use serde_json::json;

use crate::backend::teach::{build_path, journal};
use crate::files::input::check_input_file;
use crate::files::output::OutputTarget;
use crate::geometry::Location;

#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// The journal of a teach (`*.journal.jsonl`).
    #[arg(long)]
    pub journal: PathBuf,
    /// Save the recovered path here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the --out file if it exists.
    #[arg(long)]
    pub force: bool,
    /// The locations as taught, without the smoothing the teach would have done.
    #[arg(long)]
    pub raw: bool,
    /// Print `{"locations":[..],"stops","ended","warnings":[..]}`.
    #[arg(long)]
    pub json: bool,
}

/// The largest journal `recover` reads (bytes): 256 MiB, a million locations.
const MAX_JOURNAL_BYTES: u64 = 256 << 20;

/// Run `seampilot recover`.
pub fn run_recover(args: &RecoverArgs) -> anyhow::Result<()> {
    let target = args
        .out
        .as_deref()
        .map(|o| OutputTarget::new(o, args.force).input("journal", &args.journal));
    if let Some(t) = &target {
        t.check()?;
    }
    // A journal grows with the seam, a few hundred bytes per location; a
    // device node or a FIFO is no journal.
    check_input_file(&args.journal, MAX_JOURNAL_BYTES)
        .map_err(|e| anyhow!("cannot read the journal: {e}: {}", args.journal.display()))?;
    let rec = journal::recover(&args.journal)?;
    for w in &rec.warnings {
        eprintln!("seampilot: warning: {w}");
    }
    let mut p = rec.header.params.clone();
    if args.raw {
        p.options.smooth = false;
    }
    let tool = Location::from_array(rec.header.tool.trans);
    let ended = rec.end.as_ref().map(|e| e.reason);
    let mut path = build_path(
        &rec.points,
        &p,
        &rec.header.cell,
        &rec.header.date,
        &tool,
        ended,
    );
    path.meta.note = if rec.end.is_some() {
        p.note.clone()
    } else {
        format!(
            "recovered from {} (teaching did not end normally){}",
            args.journal.display(),
            if p.note.is_empty() {
                String::new()
            } else {
                format!("; {}", p.note)
            }
        )
    };
    if let Some(t) = &target {
        t.check()?;
        path.save(t.path())?;
    }
    if args.json {
        outln!(
            "{}",
            json!({
                "journal": args.journal,
                "stops": rec.points.len(),
                "locations": path.points.iter().map(|q| q.location).collect::<Vec<_>>(),
                "ended": ended,
                "complete": rec.end.is_some(),
                "warnings": rec.warnings,
                "out": args.out,
            })
        )?;
    } else {
        outln!(
            "{}: {} locations taught{}; {} in the path{}",
            args.journal.display(),
            rec.points.len(),
            match &rec.end {
                Some(e) => format!(", ended: {}", e.reason.describe()),
                None => ", teaching did not end normally".to_owned(),
            },
            path.points.len(),
            args.out
                .as_ref()
                .map(|o| format!(", saved: {}", o.display()))
                .unwrap_or_default()
        )?;
    }
    Ok(())
}
