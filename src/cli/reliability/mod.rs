//! `seampilot reliability`: the hostile-input campaign of issue 17. Each case
//! runs this very binary as a careless or unlucky user would — broken
//! scenario files, `--out` at odd targets, a closed pipe, a full device,
//! runaway sizes, deep nesting, optionally a slow serial line — under a
//! deadline, and judges how it ended: `ok`, `clear error`, or one of the
//! outcomes that must never happen: `panic`, `abort`, `hang`, `data lost`,
//! `unclear error`. The table goes into `docs/reliability.md`.
//!
//! This module holds the arguments, the outcomes and the campaign's loop;
//! `cases` is the catalogue of cases (`round2` the second probe's, issue 26)
//! and `run` runs one and judges it.

mod cases;
mod round2;
mod run;

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;

use cases::cases;
use run::{run_case, slow_line, teach_short_path};

/// Arguments of `seampilot reliability`.
#[derive(Debug, Args)]
pub struct ReliabilityArgs {
    /// Also the long probes: calibrate-tcp over a pty whose every line comes
    /// 100 ms late (about a minute), judged on finishing and on never being
    /// silent for more than 10 s.
    #[arg(long)]
    pub slow: bool,
    /// Print every case as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run the cases against another seampilot binary (e.g. an older
    /// build, to compare); default: this one.
    #[arg(long, value_name = "PATH")]
    pub binary: Option<PathBuf>,
}

/// How a case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Exit 0 (or the documented verdict code) and the files as they should be.
    Ok,
    /// A non-zero exit with one `seampilot:` message, nothing destroyed.
    ClearError,
    /// A non-zero exit whose message shows Rust internals or is missing.
    UnclearError,
    /// Exit 101.
    Panic,
    /// Killed by a signal (stack overflow, out of memory).
    Abort,
    /// Still running at the deadline (killed).
    Hang,
    /// A file that had to survive was changed or removed.
    DataLost,
    /// Exit 0 on input that must be refused (silently accepted nonsense).
    Accepted,
    /// Exit 0 where a failing verdict needs its own code.
    WrongExit,
}

impl Outcome {
    pub(super) fn label(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::ClearError => "clear error",
            Self::UnclearError => "unclear error",
            Self::Panic => "panic",
            Self::Abort => "abort",
            Self::Hang => "hang",
            Self::DataLost => "data lost",
            Self::Accepted => "accepted nonsense",
            Self::WrongExit => "wrong exit code",
        }
    }
}

/// One case's result.
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// What was probed.
    pub case: String,
    /// How it ended.
    pub outcome: Outcome,
    /// It ended as it must: refused clearly, or the expected exit code.
    pub pass: bool,
    /// The exit code, if it exited.
    pub code: Option<i32>,
    /// The wall time (s).
    pub seconds: f64,
    /// The first line of the message on stderr (shortened).
    pub message: String,
}

/// Run `seampilot reliability`.
///
/// # Errors
/// A case ended in an outcome other than `ok` or `clear error`, or the
/// campaign could not run.
pub fn run(args: &ReliabilityArgs) -> anyhow::Result<()> {
    let exe = match &args.binary {
        Some(b) => b
            .canonicalize()
            .with_context(|| format!("no such binary: {}", b.display()))?,
        None => std::env::current_exe().context("cannot find this program's own binary")?,
    };
    let root = std::env::temp_dir().join(format!("seampilot-reliability-{}", std::process::id()));
    std::fs::create_dir_all(&root)
        .with_context(|| format!("cannot make the campaign's folder: {}", root.display()))?;
    let mut results = Vec::new();
    for (i, c) in cases().iter().enumerate() {
        let dir = root.join(i.to_string());
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot make a case folder: {}", dir.display()))?;
        if c.args.first().is_some_and(|a| a == "replay") {
            teach_short_path(&exe, &dir)?;
        }
        results.push(run_case(&exe, &dir, c)?);
    }
    if args.slow {
        results.push(slow_line(&exe, &root)?);
    }
    let _ = std::fs::remove_dir_all(&root);
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&results)?)?;
    } else {
        outln!("| case | outcome | as it must | exit | s | message |")?;
        outln!("|---|---|---|---|---|---|")?;
        for r in &results {
            outln!(
                "| {} | {} | {} | {} | {:.2} | {} |",
                r.case,
                r.outcome.label(),
                if r.pass { "yes" } else { "**no**" },
                r.code.map_or_else(|| "—".to_owned(), |c| c.to_string()),
                r.seconds,
                r.message.replace('|', "\\|")
            )?;
        }
    }
    let bad: Vec<&CaseResult> = results.iter().filter(|r| !r.pass).collect();
    anyhow::ensure!(
        bad.is_empty(),
        "{} of {} cases ended badly: {}",
        bad.len(),
        results.len(),
        bad.iter()
            .map(|r| format!("{} ({})", r.case, r.outcome.label()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
