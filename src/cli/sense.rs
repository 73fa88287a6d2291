//! `seampilot sense`: put the assumed sensor TCP at a location and take one reading.

use anyhow::anyhow;
use clap::Args;
use serde_json::json;

use crate::geometry::expr;

/// Arguments of `seampilot sense`.
#[derive(Debug, Args)]
pub struct SenseArgs {
    /// The cell.
    #[command(flatten)]
    pub cell: super::common::CellArgs,
    /// Where the assumed sensor TCP goes, in calculator syntax.
    #[arg(long)]
    pub at: String,
    /// Print `{"valid":..,"xs":..,"ys":..,"zs":..,"rho":..}` (mm, degrees).
    #[arg(long)]
    pub json: bool,
}

/// Run `seampilot sense`.
pub fn run(args: &SenseArgs) -> anyhow::Result<()> {
    let mut cell = args.cell.open()?.cell;
    let model = cell.robot.model().clone();
    let target = expr::eval(&args.at, &model).map_err(|e| anyhow!("{}", e.render(&args.at)))?;
    crate::backend::motion::position_tool(&mut cell, crate::backend::ToolKind::Sensor, target)
        .map_err(|e| anyhow!("cannot move the sensor TCP to {target}: {e}"))?;
    let r = cell.sensor.read()?;
    match (args.json, r.point) {
        (true, Some(p)) => outln!(
            "{}",
            json!({"valid": true, "xs": p.xs_mm, "ys": p.ys_mm, "zs": p.zs_mm, "rho": p.rho_deg})
        )?,
        (true, None) => outln!("{}", json!({"valid": false}))?,
        (false, Some(p)) => outln!(
            "seam at xs {:.3} mm  ys {:.3} mm  zs {:.3} mm  ρs {:.2}°",
            p.xs_mm,
            p.ys_mm,
            p.zs_mm,
            p.rho_deg
        )?,
        (false, None) => outln!("seam lost")?,
    }
    Ok(())
}
