//! One accept-and-save path for both calibrations: what a wizard says of
//! its tool ([`CalibrationSpec`]), the report it accepts
//! ([`CalibrationReport`]), and what was accepted and saved
//! ([`Acceptance`]) — accepting sends `SetTool`; saving writes the tool file
//! with its calibration record (built by the backend, as the CLI builds it)
//! and archives it with the run's report in the calibration history.

use egui::{Button, Grid, RichText, Ui, Vec2, vec2};
use serde::Serialize;

use super::cards::{cell_name, now_rfc3339};
use super::illustrate;
use super::skeleton::{Do, WizardStep, step_header};
use super::stepper::{Mark, StepItem};
use crate::backend::calibration::tool_file;
use crate::backend::cell::ToolKind;
use crate::backend::focus::FocusReport;
use crate::backend::tcp::TcpReport;
use crate::files::tool::CalibrationRecord;
use crate::geometry::Location;
use crate::runtime::{Command, Level};
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::panel::{Panel, PanelContext};
use crate::ui::theme::Status;
use crate::ui::widgets::{muted, num, pill};

/// What a wizard says of the tool it calibrates.
#[derive(Debug)]
pub struct CalibrationSpec<S> {
    /// The wizard's title over its steps.
    pub title: &'static str,
    /// The tool calibrated.
    pub tool: ToolKind,
    /// The step a discarded result returns to.
    pub restart: S,
    /// Where the "go to" move goes ("the calibration seam").
    pub start_name: &'static str,
    /// The save dialog's purpose.
    pub save_dialog: &'static str,
    /// The save dialog's title.
    pub save_title: &'static str,
    /// The tool file's suggested name.
    pub file_name: &'static str,
    /// The id of the record's grid.
    pub record_id: &'static str,
    /// The log's note when the operator iterates.
    pub iterate_note: &'static str,
    /// The accept button's hover text.
    pub accept_hover: &'static str,
    /// The iterate button's hover text.
    pub iterate_hover: &'static str,
    /// The save step's instruction.
    pub save_instruction: &'static str,
    /// What a result step says before there is a result.
    pub not_yet: &'static str,
}

/// A calibration's report, as the accept and save path reads it.
pub trait CalibrationReport: Serialize {
    /// The calibrated tool (`[x, y, z, yaw, pitch, roll]`).
    fn calibrated(&self) -> [f64; 6];
    /// calibrated − assumed, tool axes (µm).
    fn correction_um(&self) -> [f64; 3];
    /// The record its tool file carries.
    fn record(&self, date: String, cell: String) -> CalibrationRecord;
}

impl CalibrationReport for TcpReport {
    fn calibrated(&self) -> [f64; 6] {
        self.calibrated_tool
    }
    fn correction_um(&self) -> [f64; 3] {
        self.correction_um
    }
    fn record(&self, date: String, cell: String) -> CalibrationRecord {
        Self::record(self, date, cell)
    }
}

impl CalibrationReport for FocusReport {
    fn calibrated(&self) -> [f64; 6] {
        self.calibrated_tool
    }
    fn correction_um(&self) -> [f64; 3] {
        self.correction_um
    }
    fn record(&self, date: String, cell: String) -> CalibrationRecord {
        Self::record(self, date, cell)
    }
}

/// The record of `r` as the cell and the application's clock stand now.
fn record_now(cx: &PanelContext<'_>, r: &impl CalibrationReport) -> CalibrationRecord {
    r.record(now_rfc3339(cx.live), cell_name(cx.live))
}

/// The word for a tool in the log and on the buttons.
const fn tool_word(kind: ToolKind) -> &'static str {
    match kind {
        ToolKind::Sensor => "sensor",
        ToolKind::Laser => "laser",
    }
}

/// What the operator did with a wizard's result: the tool accepted into
/// the cell, the name for its file, the file saved and how saving went.
#[derive(Debug)]
pub struct Acceptance {
    /// The calibrated tool the operator accepted into the cell.
    pub accepted: Option<[f64; 6]>,
    /// The name written into the tool file.
    pub tool_name: String,
    /// The last file saved (its name).
    pub saved: Option<String>,
    /// How the last save went.
    pub message: Option<(Status, String)>,
}

impl Acceptance {
    /// Nothing accepted yet; `tool_name` is the file's default name.
    #[must_use]
    pub fn new(tool_name: &str) -> Self {
        Self {
            accepted: None,
            tool_name: tool_name.to_owned(),
            saved: None,
            message: None,
        }
    }

    /// A new run: nothing accepted, saved or said.
    pub fn clear(&mut self) {
        self.accepted = None;
        self.saved = None;
        self.message = None;
    }

    /// Send `tool` to the cell's tool table as the `kind` tool.
    fn set_tool(cx: &mut PanelContext<'_>, kind: ToolKind, tool: [f64; 6]) {
        let tool = Location::from_array(tool);
        cx.act(Action::Note(
            Level::Info,
            format!("calibrated {} tool accepted: {tool}", tool_word(kind)),
        ));
        cx.act(Action::Send(Command::SetTool { kind, tool }));
    }

    /// Accept `tool` into the cell.
    pub fn accept(&mut self, cx: &mut PanelContext<'_>, kind: ToolKind, tool: [f64; 6]) {
        Self::set_tool(cx, kind, tool);
        self.accepted = Some(tool);
    }

    /// Set `tool` in the cell to calibrate again from it: the result to come
    /// is not accepted yet.
    pub fn iterate(&mut self, cx: &mut PanelContext<'_>, kind: ToolKind, tool: [f64; 6]) {
        Self::set_tool(cx, kind, tool);
        self.accepted = None;
        self.saved = None;
    }

    /// Open the save dialog for the tool file.
    pub fn ask_where<S>(ui: &Ui, cx: &mut PanelContext<'_>, spec: &CalibrationSpec<S>) {
        let ctx = ui.ctx().clone();
        cx.dialogs.request(
            &ctx,
            spec.save_dialog,
            DialogSpec {
                title: spec.save_title.into(),
                kind: DialogKind::Save {
                    file_name: spec.file_name.into(),
                },
                filters: vec![("Tool file".into(), vec!["json".into()])],
            },
        );
    }

    /// When the save dialog answered, write the tool file of `r` (if there
    /// is a result) with its
    /// record and archive it with the whole report in the history.
    pub fn save_if_chosen<S>(
        &mut self,
        cx: &mut PanelContext<'_>,
        spec: &CalibrationSpec<S>,
        r: Option<&impl CalibrationReport>,
    ) {
        // The dialog's answer is taken even without a result to save.
        let (Some(path), Some(r)) = (cx.dialogs.take(spec.save_dialog), r) else {
            return;
        };
        let report = serde_json::to_value(r).unwrap_or(serde_json::Value::Null);
        let f = tool_file(
            &self.tool_name,
            spec.tool,
            r.calibrated(),
            record_now(cx, r),
        );
        match f.save(&path) {
            Ok(()) => {
                cx.act(Action::Archive(Box::new(f), Box::new(report)));
                let shown = path.display().to_string();
                self.message = Some((Status::Good, format!("Saved {shown}")));
                self.saved = Some(
                    path.file_name()
                        .map_or_else(|| shown.clone(), |f| f.to_string_lossy().into_owned()),
                );
                cx.act(Action::Note(
                    Level::Info,
                    format!("tool file saved: {shown}"),
                ));
            }
            Err(e) => {
                self.message = Some((Status::Fault, e.to_string()));
                cx.act(Action::Note(Level::Error, e.to_string()));
            }
        }
    }

    /// The stepper's item of the result step: the correction once there is
    /// a result (`before` until then), done once accepted.
    #[must_use]
    pub fn result_item(
        &self,
        title: &'static str,
        correction_um: Option<[f64; 3]>,
        before: &str,
    ) -> StepItem {
        StepItem {
            title,
            note: correction_um.map_or_else(
                || before.into(),
                |v| {
                    format!(
                        "V = ({}, {}, {}) µm",
                        num(v[0], 0),
                        num(v[1], 0),
                        num(v[2], 0)
                    )
                },
            ),
            mark: match (correction_um, self.accepted) {
                (Some(_), Some(_)) => Mark::Done,
                (Some(_), None) => Mark::Next,
                _ => Mark::Todo,
            },
            enabled: correction_um.is_some(),
        }
    }

    /// The stepper's item of the save step (open once there is a result).
    #[must_use]
    pub fn save_item(&self, title: &'static str, done: bool) -> StepItem {
        StepItem {
            title,
            note: match (self.accepted, &self.saved) {
                (_, Some(f)) => format!("Saved {f}"),
                (Some(_), None) => "Accepted: in the cell's tool table".into(),
                _ => "Set the tool in the cell, save the file".into(),
            },
            mark: match (self.accepted, &self.saved) {
                (Some(_), Some(_)) => Mark::Done,
                (Some(_), None) | (None, Some(_)) => Mark::Next,
                _ => Mark::Todo,
            },
            enabled: done,
        }
    }

    /// Accept (or the pill that says it is the cell's tool), and with
    /// `iterate` also iterate and discard; then the `next` step's button.
    #[allow(clippy::too_many_arguments)]
    pub fn accept_row<S: WizardStep, X>(
        &self,
        ui: &mut Ui,
        cx: &PanelContext<'_>,
        spec: &CalibrationSpec<S>,
        calibrated: [f64; 6],
        iterate: bool,
        next: Option<(&str, S)>,
        todo: &mut Vec<Do<S, X>>,
    ) {
        let p = cx.palette;
        let in_cell = cx
            .live
            .snapshot
            .as_ref()
            .map(|s| s.tools.get(spec.tool).to_array())
            .is_some_and(|t| (0..6).all(|i| (t[i] - calibrated[i]).abs() < 1e-6));
        let busy = cx.live.busy();
        ui.horizontal(|ui| {
            if self.accepted.is_some() && in_cell {
                let text = format!("Accepted: the cell's {} tool", tool_word(spec.tool));
                pill(ui, &p, Status::Good, &text);
            } else if ui
                .add_enabled(
                    !busy && cx.live.snapshot.is_some(),
                    Button::new(RichText::new("Accept this tool").strong())
                        .min_size(vec2(160.0, 32.0)),
                )
                .on_hover_text(spec.accept_hover)
                .clicked()
            {
                todo.push(Do::Accept(calibrated));
            }
            if iterate {
                if ui
                    .add_enabled(
                        !busy && cx.live.can_jog().is_ok(),
                        Button::new("Iterate from this tool").min_size(vec2(0.0, 32.0)),
                    )
                    .on_hover_text(spec.iterate_hover)
                    .clicked()
                {
                    todo.push(Do::Iterate(calibrated));
                }
                if ui
                    .add_enabled(!busy, Button::new("Discard").min_size(vec2(0.0, 32.0)))
                    .on_hover_text("Forget this result; the cell's tool table is not changed")
                    .clicked()
                {
                    todo.push(Do::Discard);
                }
            }
            if let Some((label, step)) = next
                && ui.button(label).clicked()
            {
                todo.push(Do::Show(step));
            }
        });
    }

    /// The accept-and-save step: the tool file, the accept row, the record
    /// the file will carry and the save button (`next` as in
    /// [`Self::accept_row`]).
    #[allow(clippy::too_many_arguments)]
    pub fn save_step<S: WizardStep, X>(
        &mut self,
        ui: &mut Ui,
        cx: &mut PanelContext<'_>,
        spec: &CalibrationSpec<S>,
        step: S,
        r: &impl CalibrationReport,
        next: Option<(&str, S)>,
        todo: &mut Vec<Do<S, X>>,
    ) {
        let p = cx.palette;
        step_header(
            ui,
            &p,
            step.number(),
            "Accept and save",
            spec.save_instruction,
        );
        ui.horizontal_top(|ui| {
            illustrate::tool_file(ui, &p, Vec2::new(240.0, 150.0), spec.file_name);
            ui.add_space(10.0);
            ui.vertical(|ui| {
                self.accept_row(ui, cx, spec, r.calibrated(), false, next, todo);
                ui.add_space(6.0);
                let record = record_now(cx, r);
                if record_and_save(
                    ui,
                    cx,
                    spec.record_id,
                    spec.tool,
                    &r.calibrated(),
                    &mut self.tool_name,
                    &record,
                    self.message.as_ref(),
                ) {
                    todo.push(Do::SaveDialog);
                }
            });
        });
    }

    /// What a result step says before there is a result.
    pub fn not_yet<S>(ui: &mut Ui, cx: &PanelContext<'_>, spec: &CalibrationSpec<S>) {
        muted(ui, &cx.palette, spec.not_yet);
    }
}

/// The "accept and save" step's column below the accept row, shared by both
/// wizards: the tool name, the calibration record the file will carry, the
/// save button (true when clicked: the panel opens its dialog), a link to
/// the Tools panel, and how the last save went.
#[allow(clippy::too_many_arguments)]
pub fn record_and_save(
    ui: &mut Ui,
    cx: &mut PanelContext<'_>,
    id: &str,
    kind: ToolKind,
    calibrated: &[f64; 6],
    tool_name: &mut String,
    record: &CalibrationRecord,
    message: Option<&(Status, String)>,
) -> bool {
    let p = cx.palette;
    // Before it is accepted: how it compares with the last calibration of
    // this tool on this cell (flagged beyond 3σ combined).
    if let Some(h) = crate::panels::history::shared(ui.ctx())
        && let Some(prev) = h.last_before(kind, &record.cell, &record.date)
    {
        let d = crate::files::history::drift(calibrated, &record.sigma_um, prev);
        let (status, text) = if d.flagged {
            (Status::Fault, format!("DRIFT: {}", d.message(kind)))
        } else {
            (Status::Good, d.message(kind))
        };
        ui.label(RichText::new(text).strong().color(p.status(status)));
        ui.add_space(4.0);
    }
    ui.horizontal(|ui| {
        let label = muted(ui, &p, "Tool name");
        ui.add(egui::TextEdit::singleline(tool_name).desired_width(240.0))
            .labelled_by(label.id);
    });
    Grid::new(id)
        .num_columns(2)
        .spacing([12.0, 2.0])
        .show(ui, |ui| {
            muted(ui, &p, "Method");
            ui.label(&record.method);
            ui.end_row();
            muted(ui, &p, "σ (x, y, z)");
            ui.label(format!(
                "{:.1}, {:.1}, {:.1} µm",
                record.sigma_um[0], record.sigma_um[1], record.sigma_um[2]
            ));
            ui.end_row();
            muted(ui, &p, "Cell");
            ui.label(&record.cell);
            ui.end_row();
        });
    ui.add_space(4.0);
    let mut save = false;
    ui.horizontal(|ui| {
        save = ui
            .add_enabled(
                !cx.dialogs.is_open(),
                egui::Button::new(RichText::new("Save tool file…").strong()),
            )
            .on_hover_text("Choose where to write the *.tool.json file")
            .clicked();
        let report = ui
            .add_enabled(!cx.dialogs.is_open(), egui::Button::new("Report…"))
            .on_hover_text("Write a printable report of this calibration (HTML, A4)");
        if report.clicked() {
            let ctx = ui.ctx().clone();
            cx.dialogs.request(
                &ctx,
                REPORT_DIALOG,
                DialogSpec {
                    title: "Save the calibration report".into(),
                    kind: DialogKind::Save {
                        file_name: "calibration-report.html".into(),
                    },
                    filters: vec![("HTML".into(), vec!["html".into()])],
                },
            );
        }
        if ui.link("Open the Tools panel").clicked() {
            cx.act(Action::Show(Panel::Tools));
        }
    });
    if let Some(path) = cx.dialogs.take(REPORT_DIALOG) {
        let outcome = write_report(ui.ctx(), &path, kind, calibrated, tool_name, record);
        let (level, text) = match &outcome {
            Ok(()) => (Level::Info, format!("report written: {}", path.display())),
            Err(e) => (Level::Error, e.clone()),
        };
        cx.act(Action::Note(level, text.clone()));
        ui.data_mut(|d| d.insert_temp(egui::Id::unique(REPORT_DIALOG), text));
    }
    if let Some(text) = ui.data(|d| d.get_temp::<String>(egui::Id::unique(REPORT_DIALOG))) {
        ui.label(RichText::new(text).color(p.status(Status::Info)));
    }
    if let Some((status, m)) = message {
        ui.label(RichText::new(m).color(p.status(*status)));
    }
    save
}

/// The dialog purpose of the wizards' "Report…" button.
pub const REPORT_DIALOG: &str = "wizard-report";

/// Write the report of a calibration not yet archived (its run's raw data is
/// not in the view; the history comes from what the panels share).
fn write_report(
    ctx: &egui::Context,
    path: &std::path::Path,
    kind: ToolKind,
    calibrated: &[f64; 6],
    name: &str,
    record: &CalibrationRecord,
) -> Result<(), String> {
    let name = if name.trim().is_empty() {
        "calibrated tool"
    } else {
        name
    };
    let f = tool_file(name, kind, *calibrated, record.clone());
    let entry = crate::files::history::HistoryEntry::of(&f, serde_json::Value::Null)
        .ok_or_else(|| "no calibration to report on".to_owned())?;
    let shared = crate::panels::history::shared(ctx).unwrap_or_default();
    let same: Vec<_> = shared
        .of_kind(Some(kind))
        .filter(|e| e.calibration.cell == record.cell)
        .collect();
    let html = crate::files::report::report_html(&entry, &same);
    crate::files::output::write_atomic(path, html.as_bytes()).map_err(|e| e.to_string())
}
