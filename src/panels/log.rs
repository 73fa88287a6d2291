//! The log panel: every event and error with its time, filterable by level
//! and text, saved to a file on request. Only the visible rows are laid out,
//! so a long session's log scrolls as fast as a short one's.

use egui::{Button, RichText, TextEdit};

use super::PanelContext;
use super::status_strip::level_status;
use crate::runtime::Level;
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::live::LogEntry;
use crate::ui::widgets::{clock_time, muted};

const SAVE_DIALOG: &str = "log.save";

/// The log panel's state.
#[derive(Debug)]
pub struct LogPanel {
    show: [bool; 3],
    filter: String,
    follow: bool,
    saved: Option<Result<String, String>>,
}

impl Default for LogPanel {
    fn default() -> Self {
        Self {
            show: [true; 3],
            filter: String::new(),
            follow: true,
            saved: None,
        }
    }
}

fn level_index(l: Level) -> usize {
    match l {
        Level::Info => 0,
        Level::Warning => 1,
        Level::Error => 2,
    }
}

fn level_name(l: Level) -> &'static str {
    match l {
        Level::Info => "info",
        Level::Warning => "warning",
        Level::Error => "error",
    }
}

/// A log line as written to a file: RFC 3339 time, level, source, message.
#[must_use]
pub fn format_line(e: &LogEntry) -> String {
    let ms = ((e.unix_s.fract()) * 1e3).floor() as u32;
    let stamp = crate::files::rfc3339_from_unix(e.unix_s.max(0.0) as u64);
    let stamp = stamp.trim_end_matches('Z');
    format!(
        "{stamp}.{ms:03}Z\t{}\t{}\t{}",
        level_name(e.level),
        e.source.name(),
        e.message
    )
}

impl LogPanel {
    /// Draw the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        let Self {
            show,
            filter,
            follow,
            saved,
        } = self;
        let p = cx.palette;
        let log = &cx.live.log;
        if let Some(path) = cx.dialogs.take(SAVE_DIALOG) {
            let text: String = log.iter().map(|e| format_line(e) + "\n").collect();
            // The save dialog asked before replacing a file: force; written
            // atomically, never to a device node or over a folder.
            *saved = Some(
                crate::files::output::OutputTarget::new(&path, true)
                    .write(text.as_bytes())
                    .map(|()| format!("Saved {} lines to {}", log.len(), path.display()))
                    .map_err(|e| format!("saving the log: {e}")),
            );
            let (level, m) = match saved.as_ref() {
                Some(Ok(m)) => (Level::Info, m.clone()),
                Some(Err(m)) => (Level::Error, m.clone()),
                None => (Level::Info, String::new()),
            };
            cx.act(Action::Note(level, m));
        }
        let mut counts = [0usize; 3];
        for e in log {
            counts[level_index(e.level)] += 1;
        }
        ui.horizontal(|ui| {
            for (i, l) in [Level::Info, Level::Warning, Level::Error]
                .into_iter()
                .enumerate()
            {
                let text = RichText::new(format!("{} {}", counts[i], level_name(l)))
                    .color(p.status(level_status(l)));
                if ui.selectable_label(show[i], text).clicked() {
                    show[i] = !show[i];
                }
            }
            ui.separator();
            ui.add(
                TextEdit::singleline(filter)
                    .hint_text("filter text")
                    .desired_width(220.0),
            );
            ui.checkbox(follow, "Follow newest");
            ui.separator();
            if ui
                .add_enabled(
                    !cx.dialogs.is_open() && !log.is_empty(),
                    Button::new("Save log…"),
                )
                .clicked()
            {
                let ctx = ui.ctx().clone();
                cx.dialogs.request(
                    &ctx,
                    SAVE_DIALOG,
                    DialogSpec {
                        title: "Save the log".into(),
                        kind: DialogKind::Save {
                            file_name: "seampilot.log".into(),
                        },
                        filters: vec![("Log".into(), vec!["log".into(), "txt".into()])],
                    },
                );
            }
            match saved {
                Some(Ok(m)) => muted(ui, &p, m.as_str()),
                Some(Err(m)) => ui.label(RichText::new(m.as_str()).color(p.fault)),
                None => muted(ui, &p, "Time in UTC"),
            };
        });
        ui.separator();
        let needle = filter.to_lowercase();
        let rows: Vec<&LogEntry> = log
            .iter()
            .filter(|e| show[level_index(e.level)])
            .filter(|e| needle.is_empty() || e.message.to_lowercase().contains(&needle))
            .collect();
        if rows.is_empty() {
            muted(
                ui,
                &p,
                if log.is_empty() {
                    "Nothing logged yet."
                } else {
                    "No line matches the filter."
                },
            );
            return;
        }
        let row_h = ui.text_style_height(&egui::TextStyle::Monospace) + 4.0;
        egui::ScrollArea::vertical()
            .auto_shrink(false)
            .stick_to_bottom(*follow)
            .show_rows(ui, row_h, rows.len(), |ui, range| {
                egui::Grid::new("log-rows")
                    .num_columns(4)
                    .striped(true)
                    .spacing([12.0, 4.0])
                    .min_row_height(row_h - 4.0)
                    .start_row(range.start)
                    .show(ui, |ui| {
                        for e in &rows[range] {
                            ui.label(
                                RichText::new(clock_time(e.unix_s))
                                    .monospace()
                                    .color(p.muted),
                            );
                            let c = p.status(level_status(e.level));
                            ui.label(RichText::new(level_name(e.level)).color(c).strong());
                            ui.label(RichText::new(e.source.name()).color(p.muted));
                            let text = RichText::new(&e.message);
                            ui.label(if e.level == Level::Info {
                                text
                            } else {
                                text.color(c)
                            });
                            ui.end_row();
                        }
                    });
            });
    }
}
