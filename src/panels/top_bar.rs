//! The top bar: the cell's state at a glance (connection, simulator or
//! hardware, enabled / E-stop, the active tool, a running procedure) and the
//! STOP button, which is always visible (Esc and Space do the same).

use egui::{Align, Layout, RichText, Vec2};

use super::{Panel, PanelContext};
use crate::backend::cell::ToolKind;
use crate::backend::procedure::ConfirmKind;
use crate::runtime::Command;
use crate::ui::actions::Action;
use crate::ui::live::Link;
use crate::ui::theme::{Palette, Status, ThemeChoice};
use crate::ui::widgets::{pill, stop_button};

/// Height of the top bar (points).
pub const HEIGHT: f32 = 52.0;

/// The top bar (stateless).
#[derive(Debug, Default)]
pub struct TopBar;

impl TopBar {
    /// Draw the bar.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {} = self;
        // The bar is dark in both themes; its status colours come from the dark palette.
        let bar = Palette::of(ThemeChoice::Dark);
        // STOP first, at the right edge, so nothing can push it off the bar.
        ui.with_layout(Layout::right_to_left(Align::Center), |ui| {
            if stop_button(ui, &bar, Vec2::new(124.0, 38.0)).clicked() {
                cx.act(Action::Stop);
            }
            ui.add_space(8.0);
            ui.with_layout(Layout::left_to_right(Align::Center), |ui| {
                // On a narrow window the status is cut off, never drawn over STOP.
                ui.shrink_clip_rect(ui.max_rect());
                status_items(ui, cx, &bar);
            });
        });
    }
}

/// The state of the cell, left to right.
fn status_items(ui: &mut egui::Ui, cx: &mut PanelContext<'_>, bar: &Palette) {
    let bar = *bar;
    let live = cx.live;
    ui.spacing_mut().item_spacing.x = 10.0;
    ui.label(
        RichText::new("seampilot")
            .strong()
            .size(20.0)
            .color(bar.strong),
    );
    ui.separator();
    let (status, text) = match &live.link {
        Link::Connected(_) => (Status::Good, "Connected".to_owned()),
        Link::Connecting { .. } => (Status::Info, "Connecting…".to_owned()),
        Link::Disconnected { reason: Some(_) } => (Status::Fault, "Connection lost".to_owned()),
        Link::Disconnected { reason: None } => (Status::Idle, "Not connected".to_owned()),
    };
    pill(ui, &bar, status, &text);
    ui.label(RichText::new(live.mode_text()).color(bar.muted));
    ui.separator();
    let (status, text) = match live.status() {
        None => (Status::Idle, "Robot: —".to_owned()),
        Some(s) if s.estop => (Status::Fault, "E-STOP".to_owned()),
        Some(s) if s.fault.is_some() => (Status::Fault, "Controller fault".to_owned()),
        Some(s) if !s.enabled => (Status::Attention, "Not enabled".to_owned()),
        Some(s) if s.moving => (Status::Info, "Enabled · moving".to_owned()),
        Some(_) => (Status::Good, "Enabled".to_owned()),
    };
    pill(ui, &bar, status, &text).on_hover_text(
        live.status()
            .and_then(|s| s.fault.clone())
            .unwrap_or_else(|| "Arm power and enabling device".to_owned()),
    );
    if let Some(s) = &live.snapshot {
        let tool = match s.tool_kind {
            ToolKind::Sensor => "sensor TCP",
            ToolKind::Laser => "laser focus",
        };
        ui.label(RichText::new("Active tool").color(bar.muted));
        ui.label(RichText::new(tool).strong().color(bar.strong));
    }
    if let Some(p) = live.procedure.as_ref().filter(|p| p.running) {
        ui.separator();
        let step = p
            .step
            .as_ref()
            .map(|(i, n, _)| format!(" · step {i}/{n}"))
            .unwrap_or_default();
        pill(
            ui,
            &bar,
            Status::Info,
            &format!("Running: {}{step}", p.kind),
        );
        if let Some((f, _)) = p.progress {
            ui.add(egui::ProgressBar::new(f as f32).desired_width(90.0));
        }
        if let Some(req) = &p.awaiting {
            // Wizards ask in their own panel; this is the answer from anywhere.
            pill(ui, &bar, Status::Attention, "Waiting for you")
                .on_hover_text(req.message.as_str());
            if req.kind == ConfirmKind::ArmLaser {
                // Arming the laser is a deliberate step of the focus wizard,
                // never a generic "Confirm".
                if ui
                    .button("Arm in the wizard…")
                    .on_hover_text(req.message.as_str())
                    .clicked()
                {
                    cx.act(Action::Show(Panel::FocusWizard));
                }
            } else if ui
                .button("Confirm")
                .on_hover_text(req.message.as_str())
                .clicked()
            {
                cx.act(Action::Send(Command::Confirm(true)));
            }
            if ui.button("Decline").clicked() {
                cx.act(Action::Send(Command::Confirm(false)));
            }
        }
        if ui.button("Abort").clicked() {
            cx.act(Action::Send(Command::Abort));
        }
    }
}
