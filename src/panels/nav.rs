//! The side navigation between the panels, with the count of unread errors
//! on the log's entry and the switch for the getting-started strip.

use egui::{Align, Button, Layout, RichText, Vec2};

use super::{Panel, PanelContext};
use crate::ui::actions::Action;
use crate::ui::theme::ThemeChoice;

/// Width of the navigation (points).
pub const WIDTH: f32 = 168.0;

/// The side navigation (stateless).
#[derive(Debug, Default)]
pub struct Nav;

impl Nav {
    /// Draw the navigation.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {} = self;
        ui.add_space(10.0);
        for panel in Panel::ALL {
            let selected = cx.prefs.panel == panel;
            let mut text = RichText::new(panel.title()).size(15.0);
            if selected {
                text = text.strong();
            }
            let mut button =
                Button::selectable(selected, text).min_size(Vec2::new(ui.available_width(), 38.0));
            if let Some(b) = badge(panel, cx) {
                button = button.right_text(b);
            }
            if ui.add(button).on_hover_text(panel.purpose()).clicked() {
                cx.act(Action::Show(panel));
            }
        }
        ui.with_layout(Layout::bottom_up(Align::Min), |ui| {
            ui.add_space(8.0);
            let next = cx.prefs.theme.toggled();
            let label = match next {
                ThemeChoice::Light => "Light theme",
                ThemeChoice::Dark => "Dark theme",
            };
            if ui
                .add(Button::new(label).min_size(Vec2::new(ui.available_width(), 30.0)))
                .clicked()
            {
                cx.prefs.theme = next;
            }
            let guide = if cx.prefs.show_guide {
                "Hide getting started"
            } else {
                "Getting started"
            };
            if ui
                .add(Button::new(guide).min_size(Vec2::new(ui.available_width(), 30.0)))
                .clicked()
            {
                cx.prefs.show_guide = !cx.prefs.show_guide;
            }
        });
    }
}

/// The unread-error count on the log's entry.
fn badge(panel: Panel, cx: &PanelContext<'_>) -> Option<RichText> {
    match panel {
        Panel::Log if cx.live.unread_errors > 0 => Some(
            RichText::new(format!("{} new", cx.live.unread_errors))
                .color(cx.palette.fault)
                .strong(),
        ),
        _ => None,
    }
}
