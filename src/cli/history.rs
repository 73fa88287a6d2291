//! `seampilot history [--tool sensor|laser] [--json]`: the archived
//! calibrations ([`crate::files::history`]), oldest first, each with its drift
//! from the previous one of the same tool on the same cell (flagged beyond 3σ
//! combined).

use anyhow::anyhow;
use clap::Args;
use serde_json::json;

use crate::backend::cell::ToolKind;
use crate::files::history::{History, data_folder, drift, history_folder, human_date};

fn parse_kind(s: &str) -> Result<ToolKind, String> {
    match s.to_ascii_lowercase().as_str() {
        "sensor" => Ok(ToolKind::Sensor),
        "laser" => Ok(ToolKind::Laser),
        _ => Err(format!("`{s}` is not a tool (sensor, laser)")),
    }
}

/// Arguments of `seampilot history`.
#[derive(Debug, Args)]
pub struct HistoryArgs {
    /// Only this tool (sensor, laser).
    #[arg(long, value_parser = parse_kind)]
    pub tool: Option<ToolKind>,
    /// Print JSON instead of a table (the raw reports left out).
    #[arg(long)]
    pub json: bool,
}

/// Run `seampilot history`.
///
/// # Errors
/// No data folder.
pub fn run(args: &HistoryArgs) -> anyhow::Result<()> {
    let data = data_folder().ok_or_else(|| {
        anyhow!("no data folder: set SEAMPILOT_DATA (the platform's is not known here)")
    })?;
    let folder = history_folder(&data);
    let h = History::load(&folder);
    let mut rows = Vec::new();
    for (i, (file, e)) in h.entries.iter().enumerate() {
        if args.tool.is_some_and(|k| k != e.kind) {
            continue;
        }
        let c = &e.calibration;
        let prev = h.entries[..i]
            .iter()
            .rev()
            .map(|(_, p)| p)
            .find(|p| p.kind == e.kind && p.calibration.cell == c.cell);
        let d = prev.map(|p| drift(&e.trans, &c.sigma_um, p));
        rows.push((file, e, d));
    }
    if args.json {
        let v: Vec<_> = rows
            .iter()
            .map(|(file, e, d)| {
                json!({
                    "file": file,
                    "kind": e.kind,
                    "name": e.name,
                    "date": e.calibration.date,
                    "cell": e.calibration.cell,
                    "method": e.calibration.method,
                    "trans": e.trans,
                    "sigma_um": e.calibration.sigma_um,
                    "assumed": e.calibration.assumed,
                    "drift": d,
                })
            })
            .collect();
        outln!(
            "{}",
            json!({ "folder": folder, "entries": v, "problems": h.problems })
        )?;
        return Ok(());
    }
    outln!("calibration history: {}", folder.display())?;
    if rows.is_empty() {
        outln!("  (no calibrations archived yet)")?;
    }
    for (_, e, d) in &rows {
        let c = &e.calibration;
        let t = e.trans;
        outln!(
            "  {}  {:<6} {:<10} {:<18} x {:>9.3}  y {:>9.3}  z {:>9.3} mm  σ {:.1}/{:.1}/{:.1} µm",
            human_date(&c.date),
            match e.kind {
                ToolKind::Sensor => "sensor",
                ToolKind::Laser => "laser",
            },
            c.cell,
            c.method,
            t[0],
            t[1],
            t[2],
            c.sigma_um[0],
            c.sigma_um[1],
            c.sigma_um[2]
        )?;
        if let Some(d) = d {
            let mark = if d.flagged { "  DRIFT: " } else { "    " };
            outln!("    {mark}{}", d.message(e.kind))?;
        }
    }
    for p in &h.problems {
        outln!("  unreadable: {p}")?;
    }
    Ok(())
}
