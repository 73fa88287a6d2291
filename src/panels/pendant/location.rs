//! Where the robot is: the TCP location as V+ prints it, and the joints
//! against their limits.

use egui::{Layout, RichText, Vec2};

use crate::backend::cell::ToolKind;
use crate::panels::PanelContext;
use crate::ui::theme::Palette;
use crate::ui::widgets::{card_sized, muted, num, readout, value_cell};

pub(super) fn location_card(ui: &mut egui::Ui, cx: &mut PanelContext<'_>, w: f32) {
    let p = cx.palette;
    let snap = cx.live.snapshot.as_deref();
    let tool = snap.map_or("TCP", |s| match s.tool_kind {
        ToolKind::Sensor => "Sensor TCP",
        ToolKind::Laser => "Laser focus",
    });
    card_sized(
        ui,
        &p,
        &format!("{tool} in the world"),
        Vec2::new(w, 0.0),
        |ui| {
            let pose = snap.map(|s| s.robot.tcp.decompose().to_array());
            let v = |i: usize| pose.map_or_else(|| "—".to_owned(), |a| num(a[i], 3));
            ui.columns(2, |cols| {
                egui::Grid::new("tcp-pos")
                    .num_columns(3)
                    .spacing([6.0, 3.0])
                    .show(&mut cols[0], |ui| {
                        for (i, n) in ["X", "Y", "Z"].iter().enumerate() {
                            readout(ui, &p, n, &v(i), "mm");
                            ui.end_row();
                        }
                    });
                egui::Grid::new("tcp-rot")
                    .num_columns(3)
                    .spacing([6.0, 3.0])
                    .show(&mut cols[1], |ui| {
                        for (i, n) in ["yaw", "pitch", "roll"].iter().enumerate() {
                            readout(ui, &p, n, &v(i + 3), "°");
                            ui.end_row();
                        }
                    });
            });
            if let Some(s) = snap {
                ui.horizontal(|ui| {
                    muted(ui, &p, "WHERE");
                    ui.add(
                        egui::Label::new(
                            RichText::new(s.robot.tcp.to_string())
                                .monospace()
                                .size(12.5),
                        )
                        .selectable(true),
                    )
                    .on_hover_text("As the controller prints it: X Y Z y p r (mm, °)");
                });
            }
            ui.add_space(2.0);
            joints(ui, &p, cx, w);
        },
    );
}

fn joints(ui: &mut egui::Ui, p: &Palette, cx: &PanelContext<'_>, w: f32) {
    let model = cx.live.model();
    let q = cx.live.snapshot.as_ref().map(|s| s.robot.joints);
    let cell_w = ((w - 26.0) / 3.0 - 8.0).max(90.0);
    egui::Grid::new("joints")
        .num_columns(3)
        .spacing([8.0, 4.0])
        .show(ui, |ui| {
            for row in 0..2 {
                for col in 0..3 {
                    let j = row * 3 + col;
                    ui.allocate_ui_with_layout(
                        Vec2::new(cell_w, 30.0),
                        Layout::top_down(egui::Align::Min),
                        |ui| {
                            ui.set_width(cell_w);
                            ui.horizontal(|ui| {
                                muted(ui, p, format!("J{}", j + 1));
                                let value = q.map_or_else(
                                    || "—".to_owned(),
                                    |q| format!("{}°", num(q[j], 2)),
                                );
                                value_cell(ui, p, &value, cell_w - 30.0);
                            });
                            let (rect, _) = ui
                                .allocate_exact_size(Vec2::new(cell_w, 6.0), egui::Sense::hover());
                            let track = egui::Rect::from_center_size(
                                rect.center(),
                                Vec2::new(rect.width(), 3.0),
                            );
                            ui.painter().rect_filled(track, 1.5, p.card_stroke);
                            if let Some(q) = q {
                                let (lo, hi) = (model.joint_min_deg[j], model.joint_max_deg[j]);
                                let f = ((q[j] - lo) / (hi - lo)).clamp(0.0, 1.0) as f32;
                                let near = (q[j] - lo).min(hi - q[j]) < 10.0;
                                let x = rect.left() + f * rect.width();
                                ui.painter().rect_filled(
                                    egui::Rect::from_center_size(
                                        egui::pos2(x, rect.center().y),
                                        Vec2::new(4.0, 8.0),
                                    ),
                                    1.0,
                                    if near { p.fault } else { p.info },
                                );
                            }
                        },
                    )
                    .response
                    .on_hover_text(format!(
                        "J{}: limits {} … {}°",
                        j + 1,
                        model.joint_min_deg[j],
                        model.joint_max_deg[j]
                    ));
                }
                ui.end_row();
            }
        });
}
