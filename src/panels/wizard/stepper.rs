//! The numbered steps down the left of a wizard: each with its mark (to do,
//! next, busy, waiting for the operator, done, failed), its title and a
//! one-line note; the operator clicks back through the enabled ones.

use egui::{Align2, Color32, FontId, Sense, Stroke, Ui, pos2, vec2};

use crate::ui::theme::Palette;

/// How a step stands, as the stepper marks it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// Not yet.
    Todo,
    /// The step to do now.
    Next,
    /// Running.
    Busy,
    /// Waiting for the operator.
    Attention,
    /// Done.
    Done,
    /// Failed.
    Failed,
}

/// One step of a wizard.
#[derive(Clone, Debug)]
pub struct StepItem {
    /// Its title.
    pub title: &'static str,
    /// One line on where it stands.
    pub note: String,
    /// Its mark.
    pub mark: Mark,
    /// Can it be opened now?
    pub enabled: bool,
}

/// The accessible name of step `n` (1-based): "Step 2: Center on seam".
#[must_use]
pub fn step_label(n: usize, title: &str) -> String {
    format!("Step {n}: {title}")
}

/// The steps, top to bottom; returns the one clicked.
pub fn stepper(ui: &mut Ui, p: &Palette, items: &[StepItem], shown: usize) -> Option<usize> {
    let mut clicked = None;
    let w = ui.available_width();
    for (i, item) in items.iter().enumerate() {
        let sense = if item.enabled {
            Sense::click()
        } else {
            Sense::hover()
        };
        let (rect, response) = ui.allocate_exact_size(vec2(w, 52.0), sense);
        let label = step_label(i + 1, item.title);
        let enabled = item.enabled;
        response.widget_info(|| {
            egui::WidgetInfo::labeled(egui::accesskit::Role::Button, enabled, label.clone())
        });
        let response = response.on_hover_text(&item.note);
        if response.clicked() {
            clicked = Some(i);
        }
        let painter = ui.painter();
        if i == shown {
            painter.rect_filled(
                rect,
                6.0,
                p.info.gamma_multiply(if p.dark { 0.28 } else { 0.12 }),
            );
        } else if response.hovered() && item.enabled {
            painter.rect_filled(rect, 6.0, p.grid.gamma_multiply(0.8));
        }
        // The connector to the next step.
        let c = pos2(rect.left() + 20.0, rect.top() + 19.0);
        if i + 1 < items.len() {
            painter.line_segment(
                [pos2(c.x, c.y + 13.0), pos2(c.x, rect.bottom() + 6.0)],
                Stroke::new(1.5, p.card_stroke),
            );
        }
        mark(ui, p, c, i + 1, item.mark);
        let text_color = if item.enabled { p.strong } else { p.muted };
        let painter = ui.painter();
        painter.text(
            pos2(rect.left() + 42.0, rect.top() + 19.0),
            Align2::LEFT_CENTER,
            item.title,
            FontId::proportional(14.5),
            text_color,
        );
        let note_color = match item.mark {
            Mark::Failed => p.fault,
            Mark::Attention => p.attention,
            Mark::Busy => p.info,
            _ => p.muted,
        };
        let note = painter.layout(
            item.note.clone(),
            FontId::proportional(11.5),
            note_color,
            w - 48.0,
        );
        painter.galley(
            pos2(rect.left() + 42.0, rect.top() + 30.0),
            note,
            note_color,
        );
    }
    clicked
}

/// A step's mark: its number in a circle, a tick when done, a cross when failed.
fn mark(ui: &Ui, p: &Palette, c: egui::Pos2, n: usize, m: Mark) {
    let painter = ui.painter();
    let r = 12.0;
    let (fill, ring, text) = match m {
        Mark::Todo => (Color32::TRANSPARENT, p.muted, p.muted),
        Mark::Next => (Color32::TRANSPARENT, p.info, p.info),
        Mark::Busy => (p.info, p.info, Color32::WHITE),
        Mark::Attention => (p.attention, p.attention, Color32::WHITE),
        Mark::Done => (p.good, p.good, Color32::WHITE),
        Mark::Failed => (p.fault, p.fault, Color32::WHITE),
    };
    painter.circle(c, r, fill, Stroke::new(1.5, ring));
    match m {
        Mark::Done => {
            let s = Stroke::new(2.2, Color32::WHITE);
            painter.line_segment([c + vec2(-5.5, 0.5), c + vec2(-1.5, 4.5)], s);
            painter.line_segment([c + vec2(-1.5, 4.5), c + vec2(5.5, -4.0)], s);
        }
        Mark::Failed => {
            let s = Stroke::new(2.2, Color32::WHITE);
            painter.line_segment([c + vec2(-4.5, -4.5), c + vec2(4.5, 4.5)], s);
            painter.line_segment([c + vec2(-4.5, 4.5), c + vec2(4.5, -4.5)], s);
        }
        _ => {
            painter.text(
                c,
                Align2::CENTER_CENTER,
                n.to_string(),
                FontId::proportional(13.0),
                text,
            );
        }
    }
}
