//! `seampilot loc` and `seampilot ik`: the location calculator integrators use
//! to check offsets before they type them into a controller.

use std::path::PathBuf;

use anyhow::{Context, anyhow};
use clap::Args;
use serde_json::json;

use crate::geometry::expr;
use crate::geometry::kinematics::format_joints;
use crate::geometry::{Location, RobotModel};

/// Arguments of `seampilot loc`.
#[derive(Debug, Args)]
pub struct LocArgs {
    /// The expression, e.g. 'trans(600,0,400,0,180,0) : rx(20)'.
    pub expr: String,
    /// Print `{"x":..,"y":..,"z":..,"yaw":..,"pitch":..,"roll":..}` (mm, degrees).
    #[arg(long)]
    pub json: bool,
    /// A robot model file (TOML or JSON) for `joints(..)`; default: the Stäubli RX90.
    #[arg(long)]
    pub robot: Option<PathBuf>,
}

/// Arguments of `seampilot ik`.
#[derive(Debug, Args)]
pub struct IkArgs {
    /// The flange location, as a calculator expression.
    pub expr: String,
    /// Print `{"solutions":[[q1,..,q6], ...]}` (degrees).
    #[arg(long)]
    pub json: bool,
    /// A robot model file (TOML or JSON); default: the Stäubli RX90.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Current joints (deg, comma-separated): the nearest solution is listed first.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub near: Option<Vec<f64>>,
}

fn model(path: Option<&PathBuf>) -> anyhow::Result<RobotModel> {
    match path {
        Some(p) => {
            // Before the model's own reader opens it: `/dev/zero` has no end.
            use crate::files::input::{MAX_INPUT_BYTES, check_input_file};
            check_input_file(p, MAX_INPUT_BYTES)
                .map_err(|e| anyhow!("cannot read robot model: {e}: {}", p.display()))?;
            Ok(RobotModel::from_file(p)?)
        }
        None => Ok(RobotModel::rx90()),
    }
}

fn evaluate(text: &str, model: &RobotModel) -> anyhow::Result<Location> {
    expr::eval(text, model).map_err(|e| anyhow!("{}", e.render(text)))
}

/// Run `seampilot loc`.
///
/// # Errors
/// A syntax error (with the column) or a degenerate frame.
pub fn run_loc(args: &LocArgs) -> anyhow::Result<()> {
    let m = model(args.robot.as_ref())?;
    let l = evaluate(&args.expr, &m)?;
    let p = l.decompose();
    if args.json {
        outln!(
            "{}",
            json!({"x": p.x, "y": p.y, "z": p.z, "yaw": p.yaw, "pitch": p.pitch, "roll": p.roll})
        )?;
    } else {
        outln!("{p}")?;
    }
    Ok(())
}

/// Run `seampilot ik`.
///
/// # Errors
/// A syntax error, or a location out of reach or past a joint limit.
pub fn run_ik(args: &IkArgs) -> anyhow::Result<()> {
    let m = model(args.robot.as_ref())?;
    let l = evaluate(&args.expr, &m)?;
    let near: [f64; 6] = match &args.near {
        Some(v) if v.len() == 6 => std::array::from_fn(|i| v[i]),
        Some(v) => anyhow::bail!("--near needs six joint angles q1,..,q6, got {}", v.len()),
        None => [0.0; 6],
    };
    let mut all = m
        .inverse_all(&l, &near)
        .with_context(|| format!("no joint solution for {}", args.expr))?;
    let first = m.inverse_nearest(&l, &near)?;
    // The nearest first; the others in the order IK found them.
    all.sort_by_key(|q| q.iter().zip(&first).any(|(a, b)| (a - b).abs() > 1e-12));
    if args.json {
        outln!("{}", json!({ "solutions": all }))?;
    } else {
        outln!("{} solution(s) for flange at {l}:", all.len())?;
        for q in &all {
            outln!("  {}", format_joints(q))?;
        }
    }
    Ok(())
}
