//! The history panel: every archived calibration of the sensor or the laser
//! focus ([`crate::files::history`]), each tool component (x, y, z) plotted
//! over time with ±2σ bars, and a table with each calibration's drift from the
//! one before (flagged beyond 3σ combined). The wizards read the same history
//! (through [`shared`]) to flag a drift before a calibration is accepted.
//!
//! The data folder is read only when the application may look at the machine
//! (the flag that also lists serial ports); renders that must look the same
//! on every machine show an empty history.

use std::path::PathBuf;
use std::sync::Arc;

use egui::{Grid, RichText, Vec2};
use egui_plot::{Line, Plot, PlotPoints, Points};

use super::PanelContext;
use crate::backend::cell::ToolKind;
use crate::files::history::{History, data_folder, drift, history_folder, human_date};
use crate::ui::theme::Status;
use crate::ui::widgets::{card_sized, muted};

/// Where the loaded history is shared with the wizards (egui temp data).
const SHARED_ID: &str = "seampilot.history.shared";

/// The history the panels share this frame, if the data folder may be read.
#[must_use]
pub fn shared(ctx: &egui::Context) -> Option<Arc<History>> {
    ctx.data(|d| d.get_temp::<Option<Arc<History>>>(egui::Id::unique(SHARED_ID)))
        .flatten()
}

/// The history panel's state.
#[derive(Debug, Default)]
pub struct HistoryPanel {
    /// Whether the data folder may be read.
    enabled: bool,
    /// The folder read, once read.
    folder: Option<PathBuf>,
    /// The history as last read.
    loaded: Option<Arc<History>>,
    /// Which tool is shown.
    tool: Option<ToolKind>,
}

impl HistoryPanel {
    /// A panel that reads the data folder when `read_machine` is true.
    #[must_use]
    pub fn new(read_machine: bool) -> Self {
        Self {
            enabled: read_machine,
            ..Self::default()
        }
    }

    /// A panel that reads `folder` (a history folder) instead of the data
    /// folder's.
    #[must_use]
    pub fn with_folder(folder: PathBuf) -> Self {
        Self {
            enabled: true,
            folder: Some(folder),
            ..Self::default()
        }
    }

    /// The history, read the first time it is needed.
    pub fn history(&mut self) -> Option<Arc<History>> {
        if !self.enabled {
            return None;
        }
        if self.loaded.is_none() {
            let folder = self
                .folder
                .clone()
                .or_else(|| data_folder().map(|d| history_folder(&d)));
            self.loaded = Some(Arc::new(
                folder.as_deref().map(History::load).unwrap_or_default(),
            ));
            self.folder = folder;
        }
        self.loaded.clone()
    }

    /// Read the folder again (after a calibration was archived).
    pub fn reload(&mut self) {
        self.loaded = None;
    }

    /// Share the history with the wizards for this frame.
    pub fn share(&mut self, ctx: &egui::Context) {
        let h = self.history();
        ctx.data_mut(|d| d.insert_temp(egui::Id::unique(SHARED_ID), h));
    }

    /// Show the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let history = self.history();
        let Self {
            enabled,
            folder,
            loaded: _,
            tool,
        } = self;
        let p = cx.palette;
        let kind = *tool.get_or_insert(ToolKind::Sensor);
        ui.horizontal(|ui| {
            ui.heading("Calibration history");
            ui.add_space(12.0);
            for (k, label) in [
                (ToolKind::Sensor, "Sensor TCP"),
                (ToolKind::Laser, "Laser focus"),
            ] {
                if ui.selectable_label(kind == k, label).clicked() {
                    *tool = Some(k);
                }
            }
        });
        let where_ = match (&*enabled, folder.as_ref()) {
            (false, _) => "the data folder is not read in this render".to_owned(),
            (true, Some(f)) => f.display().to_string(),
            (true, None) => "no data folder (set SEAMPILOT_DATA)".to_owned(),
        };
        muted(
            ui,
            &p,
            format!("Every accepted calibration, oldest first: {where_}"),
        );
        let h = history.unwrap_or_default();
        let entries: Vec<_> = h.of_kind(Some(kind)).collect();
        if entries.is_empty() {
            ui.add_space(8.0);
            ui.label("No calibration of this tool archived yet. Accept one in its wizard (Save tool file…).");
            return;
        }
        let t0 = days(&entries[0].calibration.date).unwrap_or(0.0);
        ui.add_space(6.0);
        let width = (ui.available_width() - 24.0) / 3.0;
        ui.horizontal(|ui| {
            for (axis, name) in ["x", "y", "z"].iter().enumerate() {
                card_sized(
                    ui,
                    &p,
                    &format!("Tool {name} (mm), ±2σ"),
                    Vec2::new(width, 220.0),
                    |ui| {
                        let mut points = Vec::new();
                        Plot::new(format!("history-{name}"))
                            .height(190.0)
                            .x_axis_label("days since the first")
                            .allow_scroll(false)
                            .show(ui, |pu| {
                                for e in &entries {
                                    let x = days(&e.calibration.date).unwrap_or(t0) - t0;
                                    let v = e.trans[axis];
                                    let s2 = 2.0 * e.calibration.sigma_um[axis] * 1e-3;
                                    pu.line(
                                        Line::new(
                                            "",
                                            PlotPoints::new(vec![[x, v - s2], [x, v + s2]]),
                                        )
                                        .color(p.path)
                                        .width(1.5),
                                    );
                                    points.push([x, v]);
                                }
                                pu.points(
                                    Points::new(name.to_owned(), PlotPoints::new(points.clone()))
                                        .radius(3.0)
                                        .color(p.path),
                                );
                            });
                    },
                );
            }
        });
        ui.add_space(6.0);
        Grid::new("history-table")
            .striped(true)
            .spacing([14.0, 3.0])
            .show(ui, |ui| {
                for head in [
                    "Date",
                    "Cell",
                    "Method",
                    "x, y, z (mm)",
                    "σ (µm)",
                    "Since the one before",
                ] {
                    muted(ui, &p, head);
                }
                ui.end_row();
                let mut previous: Vec<&crate::files::history::HistoryEntry> = Vec::new();
                for e in &entries {
                    let c = &e.calibration;
                    ui.label(human_date(&c.date));
                    ui.label(&c.cell);
                    ui.label(&c.method);
                    ui.label(format!(
                        "{:.3}, {:.3}, {:.3}",
                        e.trans[0], e.trans[1], e.trans[2]
                    ));
                    ui.label(format!(
                        "{:.1}, {:.1}, {:.1}",
                        c.sigma_um[0], c.sigma_um[1], c.sigma_um[2]
                    ));
                    match previous.iter().rev().find(|q| q.calibration.cell == c.cell) {
                        Some(prev) => {
                            let d = drift(&e.trans, &c.sigma_um, prev);
                            let status = if d.flagged {
                                Status::Fault
                            } else {
                                Status::Good
                            };
                            ui.label(RichText::new(d.message(e.kind)).color(p.status(status)));
                        }
                        None => {
                            ui.label("—");
                        }
                    }
                    ui.end_row();
                    previous.push(e);
                }
            });
        for problem in &h.problems {
            ui.label(RichText::new(problem).color(p.status(Status::Attention)));
        }
    }
}

/// Days since 1970 of an RFC 3339 UTC date-time (`None` when it is not one).
fn days(rfc3339: &str) -> Option<f64> {
    let n = |a: usize, b: usize| rfc3339.get(a..b)?.parse::<i64>().ok();
    let (y, m, d) = (n(0, 4)?, n(5, 7)?, n(8, 10)?);
    let (hh, mm, ss) = (
        n(11, 13).unwrap_or(0),
        n(14, 16).unwrap_or(0),
        n(17, 19).unwrap_or(0),
    );
    // Howard Hinnant's days-from-civil.
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    #[allow(clippy::cast_precision_loss)] // days since 1970 and seconds of a day are small
    Some(days as f64 + (hh * 3600 + mm * 60 + ss) as f64 / 86_400.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn days_since_1970() {
        assert_eq!(super::days("1970-01-02T00:00:00Z"), Some(1.0));
        // 2000-02-29 is day 11 016 (951 782 400 s / 86 400).
        assert_eq!(super::days("2000-02-29T12:00:00Z"), Some(11_016.5));
    }
}
