//! `seampilot replay`: run a saved path again on the cell and judge how
//! well it still fits the seam.

use std::path::PathBuf;

use anyhow::{anyhow, bail};
use clap::Args;
use serde_json::{Value, json};

use super::super::common::CellArgs;
use super::{ToolArg, ToolOverrides, open, session};
use crate::backend::cell::ToolKind;
use crate::backend::teach::{ReplayParams, ReplayReport};
use crate::files::path::PathFile;
use crate::geometry::Location;
use crate::runtime::{ProcedureOutcome, ProcedureRequest};

/// Arguments of `seampilot replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The cell.
    #[command(flatten)]
    pub cell: CellArgs,
    /// Tool overrides.
    #[command(flatten)]
    pub tools: ToolOverrides,
    /// The taught path (`*.path.json`).
    #[arg(long)]
    pub path: PathBuf,
    /// Which tool's TCP goes to the locations.
    #[arg(long, value_enum, default_value = "sensor")]
    pub tool: ToolArg,
    /// Readings averaged at each location.
    #[arg(long, default_value_t = 1)]
    pub samples: usize,
    /// Move every location by `DX,DY,DZ` in its own frame first (mm): a
    /// deliberately wrong path, to see the verification fail.
    #[arg(long, value_name = "DX,DY,DZ", allow_hyphen_values = true)]
    pub offset_mm: Option<String>,
    /// Follow the path without stopping at this speed (mm/s), every 200 Hz
    /// reading judged where the robot was (sensor tool; the clock of
    /// `--sensor-tool`, the simulator's with `true`).
    #[arg(long, value_name = "MM_S")]
    pub on_the_move: Option<f64>,
    /// Print `{"readings":[..],"max_abs_ys_um","max_abs_zs_um","pass",..}`.
    #[arg(long)]
    pub json: bool,
}

/// Run `seampilot replay`.
pub fn run_replay(args: &ReplayArgs) -> anyhow::Result<()> {
    let mut path = PathFile::load(&args.path)?;
    if let Some(o) = &args.offset_mm {
        let v: Vec<f64> = o
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow!("--offset-mm {o}: {e} (expected DX,DY,DZ in mm)"))?;
        let [dx, dy, dz] = v[..] else {
            bail!("--offset-mm {o}: expected three numbers DX,DY,DZ (mm)");
        };
        path = path.offset(dx, dy, dz);
    }
    args.tools.check(&args.cell)?;
    let opened = open(&args.cell, None)?;
    let clock = match args.on_the_move {
        Some(_) => args.tools.sensor_clock(&opened)?,
        None => None,
    };
    if args.on_the_move.is_some() && clock.is_none() {
        eprintln!(
            "seampilot: warning: the sensor tool holds no clock (run calibrate-timing): readings are paired as if the sensor's clock were the controller's"
        );
    }
    let session = session(opened, &args.tools, !args.json)?;
    let kind: ToolKind = args.tool.into();
    let taught_with = path.tool_location();
    if kind == ToolKind::Sensor && !taught_with.approx_eq(&session.tools.sensor, 1e-6, 1e-9) {
        eprintln!(
            "seampilot: warning: the path was taught with sensor tool {taught_with}, the cell's is {}",
            session.tools.sensor
        );
    }
    let mut p = ReplayParams::for_path(&path, kind);
    p.samples = args.samples;
    if let Some(v) = args.on_the_move {
        p.on_the_move = true;
        p.speed_mm_s = v;
        p.sensor_clock = clock.unwrap_or_default();
    }
    let first = *p
        .locations
        .first()
        .ok_or_else(|| anyhow!("the path has no locations: {}", args.path.display()))?;
    let planned = p.locations.len();
    session.operator_to(
        kind,
        Some(first * Location::translation(0.0, 0.0, -p.approach_mm)),
        "approach of the path's first location",
    )?;
    let (result, _) = session.run(ProcedureRequest::Replay(Box::new(p)))?;
    drop(session);
    let r = match result {
        Ok(ProcedureOutcome::Replay(r)) => r,
        Ok(_) => bail!("the backend returned another procedure's result"),
        Err(e) => return Err(e.into()),
    };
    if args.json {
        outln!("{}", replay_json(&r))?;
    } else {
        outln!(
            "replay of {} with the {} tool: {} of {} locations, {} moves, {:.1} s",
            args.path.display(),
            match kind {
                ToolKind::Sensor => "sensor",
                ToolKind::Laser => "laser",
            },
            r.visited,
            planned,
            r.moves,
            r.robot_time_s
        )?;
        if let Some(f) = &r.focus {
            outln!(
                "true focus to seam: RMS {:.1} µm, max {:.1} µm (lateral {:.1}, height {:.1} µm RMS)",
                f.rms_um,
                f.max_um,
                f.lateral_rms_um,
                f.height_rms_um
            )?;
        }
        outln!("{}", r.verdict)?;
    }
    replay_exit(&r)
}

/// A failing verdict fails the process, with a code per outcome
/// (`cli::exit`): incomplete, seam lost, or out of bounds.
fn replay_exit(r: &ReplayReport) -> anyhow::Result<()> {
    use crate::cli::exit;
    let code = if !r.completed {
        exit::REPLAY_INCOMPLETE
    } else if r.readings.iter().any(|x| !x.valid) {
        exit::REPLAY_SEAM_LOST
    } else if !r.pass {
        exit::REPLAY_FAIL
    } else {
        return Ok(());
    };
    Err(crate::cli::ReplayFailed {
        code,
        verdict: r.verdict.clone(),
    }
    .into())
}

fn replay_json(r: &ReplayReport) -> Value {
    let mut v = serde_json::to_value(r).unwrap_or(Value::Null);
    if let Some(f) = v.get_mut("focus").and_then(Value::as_object_mut) {
        f.remove("per_location");
        if let Some(per) = &r.focus {
            f.insert(
                "distance_um".into(),
                json!(
                    per.per_location
                        .iter()
                        .map(|e| e.distance_um)
                        .collect::<Vec<_>>()
                ),
            );
        }
    }
    v
}
