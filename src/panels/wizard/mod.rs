//! What the two calibration wizards share: the numbered steps down the left
//! (a stepper the operator can click back through), the tracking of the
//! procedure run a wizard started, the confirmation and failure cards, the
//! tool tables, the "go to" moves, and the illustrations, plots and report
//! readers in the submodules.

pub mod illustrate;
pub mod plots;
pub mod reports;

use egui::{
    Align2, Color32, FontId, Frame, Grid, Margin, Rect, RichText, Sense, Stroke, StrokeKind, Ui,
    Vec2, pos2, vec2,
};

use super::PanelContext;
use crate::backend::cell::ToolKind;
use crate::backend::devices::MotionKind;
use crate::backend::procedure::{ConfirmRequest, ProcedureError};
use crate::files::tool::{CalibrationRecord, ToolFile};
use crate::geometry::Location;
use crate::runtime::{Command, Level, ProcedureKind, ProcedureOutcome, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::live::{LiveState, ProcedureRun};
use crate::ui::theme::{Palette, Status};
use crate::ui::widgets::{card_sized, muted, num};
use reports::IterationRow;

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
    if let Some(h) = super::history::shared(ui.ctx())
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
            cx.act(Action::Show(super::Panel::Tools));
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
    let mut f = ToolFile::new(
        if name.trim().is_empty() {
            "calibrated tool"
        } else {
            name.trim()
        },
        Some(kind),
        &Location::from_array(*calibrated),
    );
    f.trans = *calibrated;
    f.calibration = Some(record.clone());
    let entry = crate::files::history::HistoryEntry::of(&f, serde_json::Value::Null)
        .ok_or_else(|| "no calibration to report on".to_owned())?;
    let shared = super::history::shared(ctx).unwrap_or_default();
    let same: Vec<_> = shared
        .of_kind(Some(kind))
        .filter(|e| e.calibration.cell == record.cell)
        .collect();
    let html = crate::files::report::report_html(&entry, &same);
    crate::files::output::write_atomic(path, html.as_bytes()).map_err(|e| e.to_string())
}

/// The pre-flight check a wizard shows before its start button: the
/// calibration's whole pose set from where the robot is now, as the
/// procedure checks it before its first move — ready (the posture, its
/// margin, what it will fit) or not possible here, and the way out.
#[derive(Debug)]
pub struct PreflightLine {
    at: Location,
    key: (ToolKind, crate::backend::tcp::TcpMethod),
    ready: bool,
    text: String,
}

impl PreflightLine {
    /// Recompute `slot` when the robot's TCP (of `tool`) or the method moved
    /// since it was computed. `angles` are the tilts about xA, yA, zA;
    /// `depth_mm` the scan depth at every pose (the focus's caustics).
    pub fn refresh(
        slot: &mut Option<Self>,
        live: &crate::ui::live::LiveState,
        tool: ToolKind,
        method: crate::backend::tcp::TcpMethod,
        angles: [f64; 3],
        depth_mm: f64,
    ) {
        let (Some(snap), Some(conn)) = (live.snapshot.as_ref(), live.connection()) else {
            return;
        };
        let t = conn.tools.get(tool);
        let tcp = snap.robot.flange * t;
        if slot
            .as_ref()
            .is_some_and(|l| l.key == (tool, method) && l.at.approx_eq(&tcp, 0.05, 1e-3))
        {
            return;
        }
        let (ready, text) = match crate::backend::tcp::preflight::fit_with_depth(
            &conn.model,
            &t,
            &tcp,
            &snap.robot.joints,
            angles,
            method,
            depth_mm,
        ) {
            Ok((_, pre)) => {
                let mut text = format!("Pre-flight: {}", pre.summary());
                for a in &pre.adaptations {
                    text.push('\n');
                    text.push_str(a);
                }
                (true, text)
            }
            Err(e) => (false, format!("Pre-flight: {e}")),
        };
        *slot = Some(Self {
            at: tcp,
            key: (tool, method),
            ready,
            text,
        });
    }

    /// Show it: muted when ready, in the attention colour when not.
    pub fn show(&self, ui: &mut egui::Ui, p: &Palette) {
        ui.add_space(4.0);
        ui.label(
            egui::RichText::new(&self.text)
                .color(if self.ready { p.muted } else { p.attention })
                .size(12.5),
        );
    }
}

/// Write a calibrated tool as a tool file with its calibration record
/// (`default_name` when the operator left the name empty); the outcome goes
/// to `message` (and the file name to `saved`) and to the log.
#[allow(clippy::too_many_arguments)]
pub fn save_tool_file(
    cx: &mut PanelContext<'_>,
    kind: ToolKind,
    calibrated: [f64; 6],
    record: CalibrationRecord,
    name: &str,
    default_name: &str,
    path: &std::path::Path,
    report: serde_json::Value,
    saved: &mut Option<String>,
    message: &mut Option<(Status, String)>,
) {
    let name = if name.trim().is_empty() {
        default_name
    } else {
        name.trim()
    };
    let mut f = ToolFile::new(name, Some(kind), &Location::from_array(calibrated));
    f.trans = calibrated;
    f.calibration = Some(record);
    match f.save(path) {
        Ok(()) => {
            cx.act(Action::Archive(Box::new(f.clone()), Box::new(report)));
            let shown = path.display().to_string();
            *message = Some((Status::Good, format!("Saved {shown}")));
            *saved = Some(
                path.file_name()
                    .map_or_else(|| shown.clone(), |f| f.to_string_lossy().into_owned()),
            );
            cx.act(Action::Note(
                Level::Info,
                format!("tool file saved: {shown}"),
            ));
        }
        Err(e) => {
            *message = Some((Status::Fault, e.to_string()));
            cx.act(Action::Note(Level::Error, e.to_string()));
        }
    }
}

/// Width of the steps column (points).
pub const STEPS_WIDTH: f32 = 248.0;

/// Where a run that a wizard started stands.
#[derive(Clone, Copy, Debug)]
pub enum Phase<'a> {
    /// Nothing started (or forgotten).
    Idle,
    /// Sent; the backend has not started it yet.
    Starting,
    /// Running and waiting for the operator.
    Awaiting(&'a ProcedureRun, &'a ConfirmRequest),
    /// Running.
    Running(&'a ProcedureRun),
    /// Finished with a result.
    Done(&'a ProcedureRun, &'a ProcedureOutcome),
    /// Finished with an error.
    Failed(&'a ProcedureRun, &'a ProcedureError),
}

/// A [`Phase`] without its data, to notice changes between frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseKey {
    /// [`Phase::Idle`].
    Idle,
    /// [`Phase::Starting`].
    Starting,
    /// [`Phase::Awaiting`], with the confirmation's kind.
    Awaiting(crate::backend::procedure::ConfirmKind),
    /// [`Phase::Running`], with the procedure's step.
    Running(usize),
    /// [`Phase::Done`].
    Done,
    /// [`Phase::Failed`].
    Failed,
}

impl Phase<'_> {
    /// The run, once there is one.
    #[must_use]
    pub fn run(&self) -> Option<&ProcedureRun> {
        match self {
            Self::Idle | Self::Starting => None,
            Self::Awaiting(r, _) | Self::Running(r) | Self::Done(r, _) | Self::Failed(r, _) => {
                Some(r)
            }
        }
    }

    /// Started and not finished.
    #[must_use]
    pub fn active(&self) -> bool {
        matches!(self, Self::Starting | Self::Awaiting(..) | Self::Running(_))
    }

    /// The key of this phase.
    #[must_use]
    pub fn key(&self) -> PhaseKey {
        match self {
            Self::Idle => PhaseKey::Idle,
            Self::Starting => PhaseKey::Starting,
            Self::Awaiting(_, req) => PhaseKey::Awaiting(req.kind),
            Self::Running(r) => PhaseKey::Running(r.step.as_ref().map_or(0, |s| s.0)),
            Self::Done(..) => PhaseKey::Done,
            Self::Failed(..) => PhaseKey::Failed,
        }
    }
}

/// The run of one procedure that a panel started: while it runs it is the
/// live state's current procedure; once it ends the panel keeps a copy, so
/// its result stays on screen whatever runs next.
#[derive(Debug)]
pub struct RunTracker {
    kind: ProcedureKind,
    /// `live.runs` when the panel sent its start: the next run of
    /// this name is the panel's own.
    pending: Option<u64>,
    finished: Option<ProcedureRun>,
}

impl RunTracker {
    /// A tracker for runs of `kind`.
    #[must_use]
    pub const fn new(kind: ProcedureKind) -> Self {
        Self {
            kind,
            pending: None,
            finished: None,
        }
    }

    /// Start `request` (it must be of this tracker's kind).
    pub fn start(&mut self, cx: &mut PanelContext<'_>, request: ProcedureRequest) {
        debug_assert_eq!(request.kind(), self.kind);
        self.pending = Some(cx.live.runs);
        cx.act(Action::Send(Command::Start(request)));
    }

    fn ours<'a>(&self, live: &'a LiveState) -> Option<&'a ProcedureRun> {
        let n = self.pending?;
        live.procedure
            .as_ref()
            .filter(|p| live.runs > n && p.kind == self.kind)
    }

    /// Keep a finished run (call once per frame before reading the phase).
    pub fn update(&mut self, live: &LiveState) {
        let Some(n) = self.pending else {
            return;
        };
        match self.ours(live) {
            Some(p) if !p.running => {
                self.finished = Some(p.clone());
                self.pending = None;
            }
            // Something else started instead (or the cell was reopened):
            // this start was refused or lost.
            None if live.runs > n || live.connection().is_none() => self.pending = None,
            Some(_) | None => {}
        }
    }

    /// Where the run stands.
    #[must_use]
    pub fn phase<'a>(&'a self, live: &'a LiveState) -> Phase<'a> {
        if let Some(p) = self.ours(live).filter(|p| p.running) {
            return match &p.awaiting {
                Some(req) => Phase::Awaiting(p, req),
                None => Phase::Running(p),
            };
        }
        if self.pending.is_some() {
            return Phase::Starting;
        }
        match self.finished.as_ref().map(|p| (p, p.result.as_ref())) {
            Some((p, Some(Ok(o)))) => Phase::Done(p, o),
            Some((p, Some(Err(e)))) => Phase::Failed(p, e),
            _ => Phase::Idle,
        }
    }

    /// Forget the last run (and a start still pending).
    pub fn forget(&mut self) {
        self.pending = None;
        self.finished = None;
    }
}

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

/// The wizard's frame: the steps on the left, the shown step on the right.
/// Returns the step clicked in the stepper.
pub fn frame(
    ui: &mut Ui,
    p: &Palette,
    title: &str,
    items: &[StepItem],
    shown: usize,
    content: impl FnOnce(&mut Ui),
) -> Option<usize> {
    let h = ui.available_height();
    let mut clicked = None;
    ui.horizontal_top(|ui| {
        card_sized(ui, p, title, Vec2::new(STEPS_WIDTH, h), |ui| {
            ui.add_space(6.0);
            clicked = stepper(ui, p, items, shown);
        });
        ui.add_space(2.0);
        let w = ui.available_width();
        card_sized(ui, p, "", Vec2::new(w, h), |ui| {
            egui::ScrollArea::vertical()
                .auto_shrink([false, false])
                .show(ui, content);
        });
    });
    clicked
}

/// A top-down column `width` wide (inside a row: text wraps in it).
pub fn column<R>(ui: &mut Ui, width: f32, add_contents: impl FnOnce(&mut Ui) -> R) -> R {
    ui.allocate_ui_with_layout(
        vec2(width, 0.0),
        egui::Layout::top_down(egui::Align::Min),
        |ui| {
            ui.set_width(width);
            add_contents(ui)
        },
    )
    .inner
}

/// A step's heading: its number, its title and a one-line instruction.
pub fn step_header(ui: &mut Ui, p: &Palette, n: usize, title: &str, instruction: &str) {
    ui.horizontal(|ui| {
        let (rect, _) = ui.allocate_exact_size(Vec2::splat(30.0), Sense::hover());
        ui.painter().circle_filled(rect.center(), 14.0, p.info);
        ui.painter().text(
            rect.center(),
            Align2::CENTER_CENTER,
            n.to_string(),
            FontId::proportional(16.0),
            Color32::WHITE,
        );
        ui.vertical(|ui| {
            ui.label(RichText::new(title).size(18.0).strong().color(p.strong));
            ui.label(RichText::new(instruction).color(p.muted));
        });
    });
    ui.add_space(6.0);
}

/// A tinted card with a coloured border: notices, questions, failures.
pub fn notice<R>(
    ui: &mut Ui,
    p: &Palette,
    status: Status,
    add_contents: impl FnOnce(&mut Ui) -> R,
) -> R {
    let c = p.status(status);
    Frame::new()
        .fill(c.gamma_multiply(if p.dark { 0.16 } else { 0.07 }))
        .stroke(Stroke::new(1.5, c.gamma_multiply(0.8)))
        .corner_radius(6)
        .inner_margin(Margin::symmetric(12, 10))
        .show(ui, |ui| {
            ui.set_width(ui.available_width());
            add_contents(ui)
        })
        .inner
}

/// The procedure asks whether the robot is positioned: the question, and
/// the answer from this step.
pub fn confirm_positioned(
    ui: &mut Ui,
    cx: &mut PanelContext<'_>,
    req: &ConfirmRequest,
    yes: &str,
    no: &str,
) {
    let p = cx.palette;
    notice(ui, &p, Status::Attention, |ui| {
        ui.label(
            RichText::new("The calibration waits for you")
                .strong()
                .color(p.attention),
        );
        ui.label(RichText::new(req.message.as_str()).color(p.strong));
        ui.add_space(4.0);
        ui.horizontal(|ui| {
            if ui
                .add(egui::Button::new(RichText::new(yes).strong()).min_size(vec2(0.0, 32.0)))
                .clicked()
            {
                cx.act(Action::Send(Command::Confirm(true)));
            }
            if ui
                .add(egui::Button::new(no).min_size(vec2(0.0, 32.0)))
                .clicked()
            {
                cx.act(Action::Send(Command::Confirm(false)));
            }
        });
    });
}

/// A run that ended without its result: why, and that the cell is safe.
pub fn failure(ui: &mut Ui, p: &Palette, live: &LiveState, e: &ProcedureError) {
    notice(ui, p, Status::Fault, |ui| {
        ui.label(
            RichText::new(reports::failure_title(e))
                .strong()
                .size(16.0)
                .color(p.fault),
        );
        ui.label(RichText::new(e.to_string()).color(p.strong));
        let robot = match live.status() {
            Some(s) if s.moving => "The robot reports that it is moving.".to_owned(),
            Some(s) => format!(
                "The robot is halted{}.",
                if s.enabled { "" } else { " and not enabled" }
            ),
            None => "The robot's state is not known.".to_owned(),
        };
        ui.label(format!(
            "{robot} The procedure halted the cell and switched the laser off; the tool table is unchanged."
        ));
    });
}

/// The tool values of a few rows, with their units: mm and degrees.
pub fn tool_grid(ui: &mut Ui, p: &Palette, id: &str, rows: &[(&str, Option<[f64; 6]>)]) {
    Grid::new(id)
        .num_columns(7)
        .striped(true)
        .spacing([14.0, 4.0])
        .show(ui, |ui| {
            ui.label("");
            for h in [
                "X (mm)",
                "Y (mm)",
                "Z (mm)",
                "yaw (°)",
                "pitch (°)",
                "roll (°)",
            ] {
                ui.label(RichText::new(h).color(p.muted));
            }
            ui.end_row();
            for (name, v) in rows {
                let Some(v) = v else {
                    continue;
                };
                ui.label(RichText::new(*name).strong());
                for x in v {
                    ui.label(RichText::new(num(*x, 3)).monospace().color(p.strong));
                }
                ui.end_row();
            }
        });
}

/// Three values in µm with a label: "V", "σ", "error".
pub fn um_row(ui: &mut Ui, p: &Palette, label: &str, v: &[f64; 3], decimals: usize) {
    ui.label(RichText::new(label).color(p.muted));
    for x in v {
        ui.label(RichText::new(num(*x, decimals)).monospace().color(p.strong));
    }
    ui.label(RichText::new("µm").color(p.muted));
    ui.end_row();
}

/// Every iteration: V and its σ (µm), settled or not.
pub fn iteration_grid(ui: &mut Ui, p: &Palette, id: &str, rows: &[IterationRow]) {
    Grid::new(id)
        .num_columns(8)
        .striped(true)
        .spacing([12.0, 3.0])
        .show(ui, |ui| {
            for h in ["It.", "Vx", "Vy", "Vz", "σx", "σy", "σz", ""] {
                ui.label(RichText::new(h).color(p.muted));
            }
            ui.end_row();
            for r in rows {
                ui.label(r.index.to_string());
                for x in r.v_um.iter().chain(r.sigma_um.iter()) {
                    ui.label(RichText::new(num(*x, 1)).monospace());
                }
                if r.settled {
                    ui.label(RichText::new("settled").color(p.good));
                } else {
                    ui.label(RichText::new("go on").color(p.muted));
                }
                ui.end_row();
            }
        });
    muted(ui, p, "V and σ in µm, tool axes.");
}

/// Is the robot at `target` with the `kind` tool active (within 2 mm and 2°)?
#[must_use]
pub fn at_pose(live: &LiveState, kind: ToolKind, target: Option<&Location>) -> bool {
    match (live.snapshot.as_ref(), target) {
        (Some(s), Some(t)) => {
            s.tool_kind == kind
                && s.robot.tcp.distance_mm(t) < 2.0
                && s.robot.tcp.angle_to_deg(t) < 2.0
        }
        _ => false,
    }
}

/// Move to `target` with the `kind` tool active: an operator's joint move at
/// the pendant's speed.
pub fn go_to(cx: &mut PanelContext<'_>, kind: ToolKind, target: Location, what: &str) {
    cx.move_to(
        Some(kind),
        target,
        MotionKind::Joint,
        format!("go to {what}"),
    );
}

/// The name of the cell for a calibration record: the scenario or the port.
#[must_use]
pub fn cell_name(live: &LiveState) -> String {
    live.connection()
        .map_or_else(|| "unknown".to_owned(), |c| c.mode.cell_name())
}

/// Now as RFC 3339 (UTC), from the application's clock.
#[must_use]
pub fn now_rfc3339(live: &LiveState) -> String {
    crate::files::rfc3339_from_unix(live.now().max(0.0) as u64)
}

/// A square swatch of a status colour before a label (legend rows).
pub fn swatch(ui: &mut Ui, color: Color32) {
    let (rect, _) = ui.allocate_exact_size(Vec2::splat(12.0), Sense::hover());
    ui.painter().rect(
        Rect::from_center_size(rect.center(), Vec2::splat(10.0)),
        2.0,
        color,
        Stroke::NONE,
        StrokeKind::Inside,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::procedure::ConfirmKind;
    use crate::runtime::Event;
    use crate::ui::live::TimeSource;

    #[test]
    fn a_tracker_follows_its_own_run_and_keeps_it_when_another_starts() {
        let mut live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
        // A start is only pending while a cell is open.
        live.link = crate::ui::live::Link::Connected(Box::new(crate::runtime::Connection {
            mode: crate::backend::cell::CellMode::Simulator {
                scenario: "paper".into(),
            },
            layout: crate::backend::cell::CellLayout::default(),
            tools: crate::backend::cell::CellTools {
                sensor: Location::translation(0.0, 0.0, 250.0),
                laser: Location::translation(0.0, 60.0, 300.0),
            },
            model: crate::geometry::RobotModel::rx90(),
            scenario: None,
            sim: None,
        }));
        let mut t = RunTracker::new(ProcedureKind::CalibrateTcp);
        assert!(matches!(t.phase(&live), Phase::Idle));
        // An older run of the same name is not this start's.
        live.apply(Event::Started {
            kind: ProcedureKind::CalibrateTcp,
        });
        live.apply(Event::Finished {
            kind: ProcedureKind::CalibrateTcp,
            result: Err(ProcedureError::Aborted),
        });
        t.pending = Some(live.runs);
        t.update(&live);
        assert!(matches!(t.phase(&live), Phase::Starting));
        live.apply(Event::Started {
            kind: ProcedureKind::CalibrateTcp,
        });
        live.apply(Event::AwaitingConfirmation(ConfirmRequest {
            kind: ConfirmKind::Positioned,
            message: "over the seam?".into(),
        }));
        t.update(&live);
        assert_eq!(
            t.phase(&live).key(),
            PhaseKey::Awaiting(ConfirmKind::Positioned)
        );
        live.apply(Event::Finished {
            kind: ProcedureKind::CalibrateTcp,
            result: Err(ProcedureError::Stopped),
        });
        t.update(&live);
        assert!(matches!(
            t.phase(&live),
            Phase::Failed(_, ProcedureError::Stopped)
        ));
        // Another procedure runs: the wizard still shows its own result.
        live.apply(Event::Started {
            kind: ProcedureKind::CenterOnSeam,
        });
        t.update(&live);
        assert!(matches!(
            t.phase(&live),
            Phase::Failed(_, ProcedureError::Stopped)
        ));
        t.forget();
        assert!(matches!(t.phase(&live), Phase::Idle));
    }

    #[test]
    fn a_start_that_never_ran_is_given_up_when_something_else_runs() {
        let mut live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
        live.link = crate::ui::live::Link::Connecting { what: "x".into() };
        let mut t = RunTracker::new(ProcedureKind::CalibrateFocus);
        t.pending = Some(0);
        t.update(&live);
        assert!(
            matches!(t.phase(&live), Phase::Idle),
            "no cell: the start is lost"
        );
        t.pending = Some(0);
        live.apply(Event::Started {
            kind: ProcedureKind::CenterOnSeam,
        });
        t.update(&live);
        assert!(matches!(t.phase(&live), Phase::Idle));
    }

    #[test]
    fn step_labels_name_the_step_and_its_number() {
        assert_eq!(step_label(2, "Center on seam"), "Step 2: Center on seam");
    }
}
