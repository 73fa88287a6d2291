//! The getting-started strip: the workflow of a new cell in five numbered
//! steps — calibrate the sensor TCP, calibrate the laser focus, teach the
//! seam, replay and verify it, export. A step links to its panel once that
//! panel exists; until then it is shown as a next step of the workflow.
//! Shown on first run until the operator hides it.

use egui::{Align, Align2, FontId, Frame, Layout, Margin, RichText, Sense, Stroke, Vec2};

use super::{Panel, PanelContext};
use crate::ui::actions::Action;

/// One step of the workflow.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    /// What the operator does.
    pub title: &'static str,
    /// One line on why.
    pub hint: &'static str,
    /// The panel where it is done, once there is one.
    pub panel: Option<Panel>,
}

/// The workflow of a new cell, in order.
pub const STEPS: [Step; 5] = [
    Step {
        title: "Calibrate sensor TCP",
        hint: "Where the sensor's measuring point really is on the flange (paper §3)",
        panel: Some(Panel::TcpWizard),
    },
    Step {
        title: "Calibrate laser focus",
        hint: "Where the focus really is, with the beam analyzer (paper §3)",
        panel: Some(Panel::FocusWizard),
    },
    Step {
        title: "Teach the seam",
        hint: "The robot follows the seam with the sensor and stores it in 6-D (paper §4)",
        panel: Some(Panel::Teach),
    },
    Step {
        title: "Replay & verify",
        hint: "Run the taught path and check every location against ±ε (Fig. 6b)",
        panel: Some(Panel::Replay),
    },
    Step {
        title: "Export",
        hint: "Save the calibrated tools (and later the path) for the controller",
        panel: Some(Panel::Tools),
    },
];

/// The strip (stateless).
#[derive(Debug, Default)]
pub struct GettingStarted;

impl GettingStarted {
    /// Draw the strip.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {} = self;
        let p = cx.palette;
        Frame::new()
            .fill(p.info.gamma_multiply(if p.dark { 0.18 } else { 0.08 }))
            .stroke(Stroke::new(1.0, p.info.gamma_multiply(0.5)))
            .corner_radius(6)
            .inner_margin(Margin::symmetric(12, 6))
            .show(ui, |ui| {
                ui.set_width(ui.available_width());
                ui.horizontal(|ui| {
                    ui.label(RichText::new("Getting started").strong().color(p.info));
                    ui.add_space(6.0);
                    for (i, step) in STEPS.iter().enumerate() {
                        if i > 0 {
                            ui.label(RichText::new("›").color(p.muted).size(16.0));
                        }
                        if calibrated(cx.live, i) {
                            tick(ui, &p, step.title);
                        } else {
                            number(ui, &p, i + 1, step.panel.is_some());
                        }
                        let r = match step.panel {
                            Some(panel) => {
                                let r = ui.link(RichText::new(step.title).strong());
                                if r.clicked() {
                                    cx.act(Action::Show(panel));
                                }
                                r
                            }
                            None => ui.label(RichText::new(step.title).color(p.strong)),
                        };
                        r.on_hover_text(step.hint);
                    }
                    ui.with_layout(Layout::right_to_left(Align::Center), |ui| {
                        if ui.button("Hide").clicked() {
                            cx.prefs.show_guide = false;
                        }
                        if cx.prefs.panel != Panel::Pendant
                            && ui.link("Jog on the Pendant").clicked()
                        {
                            cx.act(Action::Show(Panel::Pendant));
                        }
                    });
                });
            });
    }
}

/// Is step `i` a calibration whose tool in the cell is no longer the
/// assumed one (accepted from its wizard, or set on the Tools panel)?
fn calibrated(live: &crate::ui::live::LiveState, i: usize) -> bool {
    let (Some(assumed), Some(s)) = (live.assumed_tools.as_ref(), live.snapshot.as_ref()) else {
        return false;
    };
    let differs = |a: &crate::geometry::Location, b: &crate::geometry::Location| {
        a.distance_mm(b) > 1e-6 || a.angle_to_deg(b) > 1e-6
    };
    match i {
        0 => differs(&assumed.sensor, &s.tools.sensor),
        1 => differs(&assumed.laser, &s.tools.laser),
        _ => false,
    }
}

/// A done step: a tick in a green circle (named "TITLE: done").
fn tick(ui: &mut egui::Ui, p: &crate::ui::theme::Palette, title: &str) {
    let (rect, response) = ui.allocate_exact_size(Vec2::splat(20.0), Sense::hover());
    let name = format!("{title}: done");
    response.widget_info(move || {
        egui::WidgetInfo::labeled(egui::accesskit::Role::Image, true, name.clone())
    });
    let painter = ui.painter();
    let c = rect.center();
    painter.circle_filled(c, 9.5, p.good);
    let s = Stroke::new(2.0, egui::Color32::WHITE);
    painter.line_segment([c + egui::vec2(-4.5, 0.5), c + egui::vec2(-1.2, 3.8)], s);
    painter.line_segment([c + egui::vec2(-1.2, 3.8), c + egui::vec2(4.5, -3.2)], s);
}

/// A step number in a circle, filled when the step can be opened.
fn number(ui: &mut egui::Ui, p: &crate::ui::theme::Palette, n: usize, linked: bool) {
    let (rect, _) = ui.allocate_exact_size(Vec2::splat(20.0), Sense::hover());
    let painter = ui.painter();
    if linked {
        painter.circle_filled(rect.center(), 9.5, p.info);
    } else {
        painter.circle_stroke(rect.center(), 9.0, Stroke::new(1.5, p.info));
    }
    painter.text(
        rect.center(),
        Align2::CENTER_CENTER,
        n.to_string(),
        FontId::proportional(12.0),
        if linked { egui::Color32::WHITE } else { p.info },
    );
}
