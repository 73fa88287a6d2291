//! The cards and tables both wizards draw: notices, the procedure's
//! position question, the failure card, the tool and µm tables, the
//! iteration table, the run's progress, and the "go to" move.

use egui::{
    Color32, Frame, Grid, Margin, Rect, RichText, Sense, Stroke, StrokeKind, Ui, Vec2, vec2,
};

use super::reports::{self, IterationRow};
use crate::backend::cell::ToolKind;
use crate::backend::devices::MotionKind;
use crate::backend::procedure::{ConfirmRequest, ProcedureError};
use crate::geometry::Location;
use crate::runtime::Command;
use crate::ui::actions::Action;
use crate::ui::live::{LiveState, ProcedureRun};
use crate::ui::panel::PanelContext;
use crate::ui::theme::{Palette, Status};
use crate::ui::widgets::{muted, num};

/// A tinted card with a coloured border: notices, questions, failures.
pub fn notice<R>(
    ui: &mut Ui,
    p: &Palette,
    status: Status,
    add_contents: impl FnOnce(&mut Ui) -> R,
) -> R {
    let c = p.status(status);
    Frame::new()
        .fill(c.gamma_multiply(if p.dark { 0.16 } else { 0.07 }))
        .stroke(Stroke::new(1.5, c.gamma_multiply(0.8)))
        .corner_radius(6)
        .inner_margin(Margin::symmetric(12, 10))
        .show(ui, |ui| {
            ui.set_width(ui.available_width());
            add_contents(ui)
        })
        .inner
}

/// The procedure asks whether the robot is positioned: the question, and
/// the answer from this step.
pub fn confirm_positioned(
    ui: &mut Ui,
    cx: &mut PanelContext<'_>,
    req: &ConfirmRequest,
    yes: &str,
    no: &str,
) {
    let p = cx.palette;
    notice(ui, &p, Status::Attention, |ui| {
        ui.label(
            RichText::new("The calibration waits for you")
                .strong()
                .color(p.attention),
        );
        ui.label(RichText::new(req.message.as_str()).color(p.strong));
        ui.add_space(4.0);
        ui.horizontal(|ui| {
            if ui
                .add(egui::Button::new(RichText::new(yes).strong()).min_size(vec2(0.0, 32.0)))
                .clicked()
            {
                cx.act(Action::Send(Command::Confirm(true)));
            }
            if ui
                .add(egui::Button::new(no).min_size(vec2(0.0, 32.0)))
                .clicked()
            {
                cx.act(Action::Send(Command::Confirm(false)));
            }
        });
    });
}

/// A run that ended without its result: why, and that the cell is safe.
pub fn failure(ui: &mut Ui, p: &Palette, live: &LiveState, e: &ProcedureError) {
    notice(ui, p, Status::Fault, |ui| {
        ui.label(
            RichText::new(reports::failure_title(e))
                .strong()
                .size(16.0)
                .color(p.fault),
        );
        ui.label(RichText::new(e.to_string()).color(p.strong));
        let robot = match live.status() {
            Some(s) if s.moving => "The robot reports that it is moving.".to_owned(),
            Some(s) => format!(
                "The robot is halted{}.",
                if s.enabled { "" } else { " and not enabled" }
            ),
            None => "The robot's state is not known.".to_owned(),
        };
        ui.label(format!(
            "{robot} The procedure halted the cell and switched the laser off; the tool table is unchanged."
        ));
    });
}

/// The tool values of a few rows, with their units: mm and degrees.
pub fn tool_grid(ui: &mut Ui, p: &Palette, id: &str, rows: &[(&str, Option<[f64; 6]>)]) {
    Grid::new(id)
        .num_columns(7)
        .striped(true)
        .spacing([14.0, 4.0])
        .show(ui, |ui| {
            ui.label("");
            for h in [
                "X (mm)",
                "Y (mm)",
                "Z (mm)",
                "yaw (°)",
                "pitch (°)",
                "roll (°)",
            ] {
                ui.label(RichText::new(h).color(p.muted));
            }
            ui.end_row();
            for (name, v) in rows {
                let Some(v) = v else {
                    continue;
                };
                ui.label(RichText::new(*name).strong());
                for x in v {
                    ui.label(RichText::new(num(*x, 3)).monospace().color(p.strong));
                }
                ui.end_row();
            }
        });
}

/// Three values in µm with a label: "V", "σ", "error".
pub fn um_row(ui: &mut Ui, p: &Palette, label: &str, v: &[f64; 3], decimals: usize) {
    ui.label(RichText::new(label).color(p.muted));
    for x in v {
        ui.label(RichText::new(num(*x, decimals)).monospace().color(p.strong));
    }
    ui.label(RichText::new("µm").color(p.muted));
    ui.end_row();
}

/// Every iteration: V and its σ (µm), settled or not.
pub fn iteration_grid(ui: &mut Ui, p: &Palette, id: &str, rows: &[IterationRow]) {
    Grid::new(id)
        .num_columns(8)
        .striped(true)
        .spacing([12.0, 3.0])
        .show(ui, |ui| {
            for h in ["It.", "Vx", "Vy", "Vz", "σx", "σy", "σz", ""] {
                ui.label(RichText::new(h).color(p.muted));
            }
            ui.end_row();
            for r in rows {
                ui.label(r.index.to_string());
                for x in r.v_um.iter().chain(r.sigma_um.iter()) {
                    ui.label(RichText::new(num(*x, 1)).monospace());
                }
                if r.settled {
                    ui.label(RichText::new("settled").color(p.good));
                } else {
                    ui.label(RichText::new("go on").color(p.muted));
                }
                ui.end_row();
            }
        });
    muted(ui, p, "V and σ in µm, tool axes.");
}

/// Is the robot at `target` with the `kind` tool active (within 2 mm and 2°)?
#[must_use]
pub fn at_pose(live: &LiveState, kind: ToolKind, target: Option<&Location>) -> bool {
    match (live.snapshot.as_ref(), target) {
        (Some(s), Some(t)) => {
            s.tool_kind == kind
                && s.robot.tcp.distance_mm(t) < 2.0
                && s.robot.tcp.angle_to_deg(t) < 2.0
        }
        _ => false,
    }
}

/// Move to `target` with the `kind` tool active: an operator's joint move at
/// the pendant's speed.
pub fn go_to(cx: &mut PanelContext<'_>, kind: ToolKind, target: Location, what: &str) {
    cx.move_to(
        Some(kind),
        target,
        MotionKind::Joint,
        format!("go to {what}"),
    );
}

/// The name of the cell for a calibration record: the scenario or the port.
#[must_use]
pub fn cell_name(live: &LiveState) -> String {
    live.connection()
        .map_or_else(|| "unknown".to_owned(), |c| c.mode.cell_name())
}

/// Now as RFC 3339 (UTC), from the application's clock.
#[must_use]
pub fn now_rfc3339(live: &LiveState) -> String {
    crate::files::rfc3339_from_unix(live.now().max(0.0) as u64)
}

/// A square swatch of a status colour before a label (legend rows).
pub fn swatch(ui: &mut Ui, color: Color32) {
    let (rect, _) = ui.allocate_exact_size(Vec2::splat(12.0), Sense::hover());
    ui.painter().rect(
        Rect::from_center_size(rect.center(), Vec2::splat(10.0)),
        2.0,
        color,
        Stroke::NONE,
        StrokeKind::Inside,
    );
}

/// A run's progress: the procedure's step, a bar `width` points wide at
/// most (full once `done`), and its latest message.
pub fn run_progress(ui: &mut Ui, p: &Palette, run: &ProcedureRun, done: bool, width: f32) {
    if let Some((i, total, name)) = &run.step {
        ui.label(RichText::new(format!("Step {i} of {total}: {name}")).strong());
    }
    let (fraction, message) = run.progress.clone().unwrap_or((0.0, "waiting".to_owned()));
    let fraction = if done { 1.0 } else { fraction };
    ui.add(
        egui::ProgressBar::new(fraction as f32)
            .desired_width(ui.available_width().min(width))
            .show_percentage(),
    );
    ui.label(RichText::new(message).color(p.muted));
}
