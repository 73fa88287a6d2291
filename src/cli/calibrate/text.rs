//! The log-book texts of the calibrations: what `calibrate-tcp` and
//! `calibrate-focus` print, with the tool before and after, its predicted
//! σ, and the error against the simulator's truth where there is one.

use std::fmt::Write as _;

use crate::backend::calibration::ToolCalibration;
use crate::backend::focus::FocusReport;
use crate::backend::tcp::TcpReport;
use crate::geometry::Location;

fn fmt6(a: &[f64; 6]) -> String {
    Location::from_array(*a).to_string()
}

fn fmt3(a: &[f64; 3], digits: usize) -> String {
    format!("({:.d$}, {:.d$}, {:.d$})", a[0], a[1], a[2], d = digits)
}

/// The cell in a report's title: the scenario, or the port.
fn cell_text(mode: &crate::backend::CellMode) -> String {
    match mode {
        crate::backend::CellMode::Simulator { scenario } => {
            format!("simulator, scenario {scenario}")
        }
        crate::backend::CellMode::Hardware { port } => format!("cell on {port}"),
    }
}

/// A report's tool rows: assumed, calibrated and (simulator) true.
fn tool_rows(s: &mut String, assumed: &[f64; 6], calibrated: &[f64; 6], truth: Option<&[f64; 6]>) {
    let _ = writeln!(s, "    assumed     {}", fmt6(assumed));
    let _ = writeln!(s, "    calibrated  {}", fmt6(calibrated));
    if let Some(t) = truth {
        let _ = writeln!(s, "    true        {}", fmt6(t));
    }
}

/// What both reports open with: the title and the cell, the tool before,
/// after and (simulated) as it really is, the correction V in the tool's
/// axes, its predicted σ and the error against the truth.
fn head<M>(
    s: &mut String,
    title: &str,
    mode: &crate::backend::CellMode,
    (tool, axes): (&str, &str),
    c: &ToolCalibration<M>,
) {
    let _ = writeln!(s, "{title} — {}", cell_text(mode));
    let _ = writeln!(s, "  {tool} (x y z yaw pitch roll, mm/deg)");
    tool_rows(s, &c.assumed_tool, &c.calibrated_tool, c.true_tool.as_ref());
    let _ = writeln!(
        s,
        "  correction V       {} µm ({axes})",
        fmt3(&c.correction_um, 1)
    );
    let _ = writeln!(
        s,
        "  predicted 1σ       {} µm",
        fmt3(&c.predicted_sigma_um, 1)
    );
    if let Some(e) = &c.error_um {
        let _ = writeln!(s, "  error vs truth     {} µm (flange axes)", fmt3(e, 1));
    }
}

/// The log-book report of a sensor TCP calibration.
#[must_use]
pub fn tcp_text(r: &TcpReport, mode: &crate::backend::CellMode) -> String {
    let mut s = String::new();
    head(
        &mut s,
        &format!("Sensor TCP calibration — {} method", r.method.name()),
        mode,
        ("tool", "tool axes"),
        &r.calibration,
    );
    if let Some(pd) = &r.paper {
        let picks: Vec<String> = pd
            .choice
            .iter()
            .map(|c| {
                format!(
                    "V{} from {}A {}",
                    c.component.name(),
                    c.axis.name(),
                    c.method.name()
                )
            })
            .collect();
        let _ = writeln!(s, "  choice (eq. 7)     {}", picks.join(", "));
    }
    for h in &r.iterations {
        let _ = writeln!(
            s,
            "  iteration {}        V = {} µm  (σ {})",
            h.index,
            fmt3(&h.v_um, 1),
            fmt3(&h.sigma_um, 1)
        );
    }
    if let Some(b) = &r.best {
        let _ = writeln!(
            s,
            "  poses              {} used of {} planned ({} of {} candidates reachable), χ² = {:.1} / {} dof",
            b.estimate.poses_used,
            b.observations.len(),
            b.plan.reachable,
            b.plan.candidates,
            b.estimate.chi2,
            b.estimate.dof
        );
        for f in &b.estimate.flagged {
            let _ = writeln!(
                s,
                "  flagged            pose {} (χ² {:.1}, residual ys {:.0} µm, zs {:.0} µm)",
                f.index + 1,
                f.chi2,
                f.residual_um[0],
                f.residual_um[1]
            );
        }
        let _ = writeln!(
            s,
            "  seam               offset y0 {:.3} mm, z0 {:.3} mm, slopes {:.5}, {:.5}",
            b.estimate.seam_offset_mm[0],
            b.estimate.seam_offset_mm[1],
            b.estimate.seam_slope[0],
            b.estimate.seam_slope[1]
        );
    }
    let _ = writeln!(
        s,
        "  robot              {} moves, {} readings, {:.1} s",
        r.moves, r.readings, r.robot_time_s
    );
    match &r.verification {
        Some(v) => {
            let _ = writeln!(
                s,
                "  verification       {} — max |xs|, |ys|, |zs| = {} µm, band ±{:.0} µm, {} samples{}",
                if v.pass { "PASS" } else { "FAIL" },
                fmt3(&v.max_abs_um, 0),
                v.band_um,
                v.samples.len(),
                if v.skipped.is_empty() {
                    String::new()
                } else {
                    format!(", {} angles out of reach", v.skipped.len())
                }
            );
        }
        None => {
            let _ = writeln!(s, "  verification       not run");
        }
    }
    s
}

/// The log-book report of a laser-focus calibration.
#[must_use]
pub fn focus_text(
    r: &FocusReport,
    mode: &crate::backend::CellMode,
    sensor_calibrated: bool,
) -> String {
    let mut s = String::new();
    head(
        &mut s,
        &format!("Laser-focus calibration — {} method", r.method.name()),
        mode,
        ("laser tool", "tool axes; z along the beam"),
        &r.calibration,
    );
    let c = &r.caustic;
    let _ = writeln!(
        s,
        "  beam               d0 {:.1} µm, zR {:.3} mm, Θ {:.1} mrad, M² {:.2}",
        c.d0_um, c.rayleigh_mm, c.theta_mrad, c.m2
    );
    for k in &r.caustics {
        let _ = writeln!(
            s,
            "  caustic {:<11}z0 {:.4} mm ± {:.1} µm, d0 {:.1} µm, centroid ({:.3}, {:.3}) mm, {} planes ({} within zR)",
            k.orientation,
            k.fit.z0_mm,
            k.fit.s0_sigma_um,
            k.fit.d0_um,
            k.centroid_mm[0],
            k.centroid_mm[1],
            k.fit.planes,
            k.fit.within_rayleigh
        );
    }
    for h in &r.iterations {
        let _ = writeln!(
            s,
            "  iteration {}        V = {} µm  (σ {})",
            h.index,
            fmt3(&h.v_um, 1),
            fmt3(&h.sigma_um, 1)
        );
    }
    for k in &r.skipped {
        let _ = writeln!(s, "  left out           {k} (out of reach)");
    }
    let _ = writeln!(
        s,
        "  sensor → focus     {} ({} sensor tool)",
        fmt6(&r.sensor_to_laser),
        if sensor_calibrated {
            "calibrated"
        } else {
            "table's"
        }
    );
    if let Some(t) = &r.true_sensor_to_laser {
        let _ = writeln!(s, "    true             {}", fmt6(t));
    }
    let _ = writeln!(
        s,
        "  robot              {} moves, {:.1} s; laser {} pulses, {:.1} s on",
        r.moves, r.robot_time_s, r.pulses, r.laser_on_s
    );
    s
}
