//! The status strip at the bottom: the latest log line (coloured by its
//! level) and the cell's vital numbers — its clock, the sensor's rate, the
//! samples the GUI dropped — and the STOP keys.

use egui::{Align, Layout, RichText};

use super::PanelContext;
use crate::runtime::Level;
use crate::ui::theme::Status;
use crate::ui::widgets::{clock_time, muted};

/// The status strip (stateless).
#[derive(Debug, Default)]
pub struct StatusStrip;

/// The status colour of a log level.
#[must_use]
pub fn level_status(level: Level) -> Status {
    match level {
        Level::Info => Status::Info,
        Level::Warning => Status::Attention,
        Level::Error => Status::Fault,
    }
}

impl StatusStrip {
    /// Draw the strip.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {} = self;
        let p = cx.palette;
        let live = cx.live;
        ui.with_layout(Layout::right_to_left(Align::Center), |ui| {
            muted(ui, &p, "Esc / Space = STOP");
            ui.separator();
            if let Some(s) = &live.snapshot {
                let dropped = s.dropped_samples;
                if dropped > 0 {
                    ui.label(
                        RichText::new(format!("{dropped} samples dropped")).color(p.attention),
                    );
                    ui.separator();
                }
                muted(ui, &p, format!("sensor {:.0} Hz", live.sensor.rate_hz()));
                ui.separator();
                muted(ui, &p, format!("cell time {:.1} s", s.t_s));
                ui.separator();
            }
            ui.with_layout(Layout::left_to_right(Align::Center), |ui| {
                if let Some(e) = live.log.last() {
                    muted(ui, &p, clock_time(e.unix_s));
                    let color = match e.level {
                        Level::Info => p.strong,
                        other => p.status(level_status(other)),
                    };
                    ui.add(egui::Label::new(RichText::new(&e.message).color(color)).truncate());
                } else {
                    muted(ui, &p, "Ready");
                }
            });
        });
    }
}
