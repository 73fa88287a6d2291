//! Moving to a location: the move-to card (a target typed in the
//! calculator's syntax, linear or joint) and the go-to card.

use egui::{Button, RichText, TextEdit, Vec2};

use crate::backend::cell::ToolKind;
use crate::backend::center::CenterParams;
use crate::backend::devices::MotionKind;
use crate::geometry::expr;
use crate::panels::PanelContext;
use crate::runtime::{Command, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::widgets::{card_sized, muted, num};

use super::MOVE_TARGET_LABEL;

pub(super) fn move_card(
    ui: &mut egui::Ui,
    cx: &mut PanelContext<'_>,
    expr_text: &mut String,
    expr_error: &mut Option<(usize, String)>,
    kind: &mut MotionKind,
    w: f32,
) {
    let p = cx.palette;
    card_sized(ui, &p, "Move to", Vec2::new(w, 0.0), |ui| {
        let label = muted(ui, &p, MOVE_TARGET_LABEL);
        let r = ui
            .add(
                TextEdit::singleline(expr_text)
                    .font(egui::TextStyle::Monospace)
                    .hint_text("trans(650, 0, -580, 0, 180, 0) : rx(10)")
                    .desired_width(f32::INFINITY),
            )
            .labelled_by(label.id);
        let r = r.on_hover_text("The TCP's target in the world, in the calculator's syntax: trans, :, rx/ry/rz, inverse, shift, frame, joints");
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let mut go = enter;
        ui.horizontal(|ui| {
            ui.selectable_value(kind, MotionKind::Linear, "Linear")
                .on_hover_text("Straight line of the TCP (V+ MOVES)");
            ui.selectable_value(kind, MotionKind::Joint, "Joint")
                .on_hover_text("Joint-interpolated (V+ MOVE)");
            ui.separator();
            if ui
                .add_enabled(cx.live.snapshot.is_some(), Button::new("Here"))
                .on_hover_text("Put the current TCP location in the field")
                .clicked()
                && let Some(s) = &cx.live.snapshot
            {
                let v = s.robot.tcp.decompose().to_array();
                *expr_text = format!(
                    "trans({}, {}, {}, {}, {}, {})",
                    num(v[0], 3),
                    num(v[1], 3),
                    num(v[2], 3),
                    num(v[3], 3),
                    num(v[4], 3),
                    num(v[5], 3)
                );
                *expr_error = None;
            }
            go |= ui
                .add_enabled(
                    cx.live.can_jog().is_ok(),
                    Button::new(RichText::new("Move").strong()),
                )
                .clicked();
        });
        if go {
            match expr::eval(expr_text, &cx.live.model()) {
                Ok(target) => {
                    *expr_error = None;
                    cx.move_to(None, target, *kind, format!("move to {target}"));
                }
                Err(e) => *expr_error = Some((e.column(), e.to_string())),
            }
        }
        if let Some((col, message)) = expr_error {
            let caret = format!("{}^", " ".repeat(col.saturating_sub(1)));
            ui.label(RichText::new(expr_text.as_str()).monospace().color(p.muted));
            ui.label(RichText::new(caret).monospace().color(p.fault).strong());
            ui.label(RichText::new(message.as_str()).color(p.fault));
        }
    });
}

pub(super) fn goto_card(ui: &mut egui::Ui, cx: &mut PanelContext<'_>, w: f32) {
    let p = cx.palette;
    let layout = cx.live.connection().map(|c| c.layout.clone());
    let can = cx.live.can_jog().is_ok();
    card_sized(ui, &p, "Go to", Vec2::new(w, 0.0), |ui| {
        ui.horizontal_wrapped(|ui| {
            let targets = [
                (
                    "Calibration seam",
                    layout.as_ref().and_then(|l| l.calibration_start),
                ),
                ("Seam to teach", layout.as_ref().and_then(|l| l.teach_start)),
            ];
            for (name, target) in targets {
                if ui
                    .add_enabled(can && target.is_some(), Button::new(name))
                    .on_hover_text(
                        "Joint move of the sensor TCP onto the start pose the cell's layout gives",
                    )
                    .clicked()
                    && let Some(target) = target
                {
                    cx.move_to(
                        Some(ToolKind::Sensor),
                        target,
                        MotionKind::Joint,
                        format!("go to the {}", name.to_lowercase()),
                    );
                }
            }
            if ui
                .add_enabled(can, Button::new("Center on seam"))
                .on_hover_text("Servo the TCP until the sensor reads ys = zs = ρs = 0")
                .clicked()
            {
                cx.act(Action::Send(Command::Start(
                    ProcedureRequest::CenterOnSeam(CenterParams {
                        speed_mm_s: cx.prefs.speed_mm_s.min(CenterParams::default().speed_mm_s),
                        ..CenterParams::default()
                    }),
                )));
            }
        });
    });
}
