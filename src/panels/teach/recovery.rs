//! Journal recovery for the teach panel: find the journals of teaches that
//! were never saved in the paths folder, read each back for its card, and
//! turn the one the operator picks into the panel's path, as
//! `seampilot recover` does.

use std::path::{Path, PathBuf};

use egui::{Button, RichText, Vec2};

use super::{RECOVER_LABEL, TaughtPath, TeachPanel};
use crate::backend::teach::{build_path, journal};
use crate::geometry::Location;
use crate::panels::PanelContext;
use crate::runtime::Level;
use crate::ui::actions::Action;
use crate::ui::theme::Status;
use crate::ui::widgets::{card_sized, muted};

/// A journal found in the paths folder.
#[derive(Clone, Debug)]
struct FoundJournal {
    path: PathBuf,
    /// Locations, and whether teaching ended normally; or why it does not read.
    summary: Result<(usize, Option<String>), String>,
}

/// The journals found in the paths folder, and whether to offer them.
#[derive(Debug, Default)]
pub(super) struct Recovery {
    /// The folder scanned last; none: scan again when the cell is idle.
    scanned: Option<PathBuf>,
    found: Vec<FoundJournal>,
    /// The operator said "Not now" (for as long as the panel lives).
    dismissed: bool,
}

impl Recovery {
    /// Was `folder` scanned, and nothing changed since?
    pub(super) fn scanned(&self, folder: &Path) -> bool {
        self.scanned.as_deref() == Some(folder)
    }

    /// Scan `folder` for journals, leaving out `exclude`.
    pub(super) fn scan(&mut self, folder: &Path, exclude: &[PathBuf]) {
        self.found = scan(folder, exclude);
        self.scanned = Some(folder.to_owned());
    }

    /// Scan again next time (a journal was written, saved or recovered).
    pub(super) fn rescan(&mut self) {
        self.scanned = None;
    }
}

impl TeachPanel {
    /// The journals the scan leaves out: this panel's own (the running
    /// teach's, and the held path's).
    pub(super) fn exclusions(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self.journal.iter().cloned().collect();
        if let Some(j) = self.path.as_ref().and_then(|p| p.journal.clone()) {
            v.push(j);
        }
        v
    }

    /// The card that offers the interrupted teaches found (none while the
    /// cell is busy, or once the operator said "Not now").
    pub(super) fn recovery_card(
        &mut self,
        ui: &mut egui::Ui,
        cx: &mut PanelContext<'_>,
        folder: &Path,
        w: f32,
    ) {
        if self.recovery.found.is_empty() || self.recovery.dismissed || cx.live.busy() {
            return;
        }
        let p = cx.palette;
        let mut recover = None;
        card_sized(ui, &p, "Interrupted teach found", Vec2::new(w, 0.0), |ui| {
            ui.label(
                RichText::new(format!(
                    "{} holds the journal of a teach that was never saved as a path. Nothing taught is lost: recover it, check it, save it.",
                    folder.display()
                ))
                .color(p.attention),
            );
            for f in &self.recovery.found {
                let name = f
                    .path
                    .file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
                match &f.summary {
                    Ok((n, ended)) => {
                        let how = ended.as_deref().map_or_else(
                            || "did not end normally".to_owned(),
                            |e| format!("ended: {e}"),
                        );
                        ui.horizontal_wrapped(|ui| {
                            ui.label(RichText::new(&name).monospace());
                            muted(ui, &p, format!("{n} locations, {how}"));
                            if ui
                                .add_enabled(!cx.live.busy(), Button::new(RECOVER_LABEL))
                                .clicked()
                            {
                                recover = Some(f.path.clone());
                            }
                        });
                    }
                    Err(e) => {
                        ui.label(RichText::new(&name).monospace());
                        ui.label(RichText::new(e).color(p.fault));
                    }
                }
            }
            if ui.small_button("Not now").clicked() {
                self.recovery.dismissed = true;
            }
        });
        if let Some(j) = recover {
            self.recover(&j, cx);
        }
    }

    /// Read a journal back into a path, as `seampilot recover` does.
    fn recover(&mut self, j: &Path, cx: &mut PanelContext<'_>) {
        match journal::recover(j) {
            Ok(rec) => {
                for w in &rec.warnings {
                    cx.act(Action::Note(Level::Warning, format!("recovery: {w}")));
                }
                let params = rec.header.params.clone();
                let tool = Location::from_array(rec.header.tool.trans);
                let ended = rec.end.as_ref().map(|e| e.reason);
                let mut file = build_path(
                    &rec.points,
                    &params,
                    &rec.header.cell,
                    &rec.header.date,
                    &tool,
                    ended,
                );
                if rec.end.is_none() {
                    file.meta.note = format!(
                        "recovered from {} (teaching did not end normally)",
                        j.display()
                    );
                }
                let n = rec.points.len();
                self.stops = rec.points;
                self.ended = None;
                self.follow.forget();
                self.reading = None;
                self.path = Some(TaughtPath {
                    origin: format!("recovered from {}", j.display()),
                    journal: Some(j.to_owned()),
                    saved: None,
                    file,
                });
                self.message = Some((
                    Status::Info,
                    format!("Recovered {n} locations; save the path to keep it."),
                ));
                cx.act(Action::Note(
                    Level::Info,
                    format!("recovered {n} taught locations from {}", j.display()),
                ));
                self.recovery.rescan();
            }
            Err(e) => {
                self.message = Some((Status::Fault, format!("Cannot recover: {e}")));
                cx.act(Action::Note(Level::Error, format!("cannot recover: {e}")));
            }
        }
    }
}

/// Journals in `folder` (`*.journal.jsonl`), except `exclude`, each read back.
fn scan(folder: &Path, exclude: &[PathBuf]) -> Vec<FoundJournal> {
    let Ok(dir) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = dir
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().ends_with(".journal.jsonl"))
                && !exclude.iter().any(|x| x == p)
        })
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let summary = journal::recover(&path)
                .map(|r| {
                    (
                        r.points.len(),
                        r.end.map(|e| e.reason.describe().to_owned()),
                    )
                })
                .map_err(|e| e.to_string());
            FoundJournal { path, summary }
        })
        .collect()
}
