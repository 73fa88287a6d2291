//! The teach panel (paper §4): put the sensor at the seam's start (a joint
//! move to the cell layout's teach start, after the operator confirms), choose
//! the method and Δ, start — the procedure centers on the seam after the
//! *positioned* confirmation and follows it — and watch it live: the taught
//! seam's world coordinates as XY, XZ and YZ projections (Fig. 6a) and the
//! 3-D view of the cell with the taught path, the current reading, the count
//! and the length. Pause holds it after the current move (Resume goes on);
//! STOP (or Abort) ends it with everything taught kept. At
//! the end: the report (why it ended, moves, length, robot time, and on the
//! simulator the accuracy against the true seam) and saving the path.
//!
//! Every stored location is journalled next to the saved paths
//! ([`crate::ui::prefs::Preferences::paths_folder`]); a journal left by a
//! teach that was never saved (the program died, or the operator moved on)
//! is offered for recovery when the panel shows.

use std::path::{Path, PathBuf};

/// The pause button's label while teaching, and while paused.
pub const PAUSE_LABELS: [&str; 2] = ["Pause", "Resume"];

use egui::{Button, DragValue, RichText, Vec2};
use nalgebra::Vector3;

use super::PanelContext;
use super::path_plots::{Projection, ProjectionData, facts, projection};
use crate::backend::cell::ToolKind;
use crate::backend::devices::{MotionKind, SeamPoint};
use crate::backend::procedure::{ConfirmKind, ProcedureEvent};
use crate::backend::teach::{
    TaughtPoint, TeachMethod, TeachParams, TeachReport, build_path, journal,
};
use crate::files::path::PathFile;
use crate::geometry::Location;
use crate::runtime::{Command, Level, ProcedureKind, ProcedureOutcome, ProcedureRequest};
use crate::ui::actions::Action;
use crate::ui::dialogs::{DialogKind, DialogSpec};
use crate::ui::run::RunTracker;
use crate::ui::theme::{Palette, Status};
use crate::ui::view3d::{Camera, Scene, View3d};
use crate::ui::widgets::{card_sized, muted, num, pill, stop_button};

/// The backend's name of the teach procedure.
pub const TEACH_NAME: ProcedureKind = ProcedureKind::Teach;
/// The dialog purpose of "Save as…".
pub const SAVE_DIALOG: &str = "teach.save";
/// The button that moves the sensor to the teach start (asks first).
pub const MOVE_TO_START_LABEL: &str = "Move to the teach start";
/// The button that confirms that move.
pub const MOVE_NOW_LABEL: &str = "Move now";
/// The button that starts teaching.
pub const START_LABEL: &str = "Start teaching";
/// The button that answers the procedure's *positioned* question.
pub const CONFIRM_LABEL: &str = "Confirm: center and teach";
/// The button that saves the path into the paths folder.
pub const SAVE_LABEL: &str = "Save path";
/// The button that recovers an interrupted teach's journal.
pub const RECOVER_LABEL: &str = "Recover";
/// Teach steps offered by the Δ field (mm).
pub const STEP_RANGE_MM: std::ops::RangeInclusive<f64> = 0.25..=10.0;

/// One line on each method.
#[must_use]
pub fn method_hint(m: TeachMethod) -> &'static str {
    match m {
        TeachMethod::Paper => {
            "The paper's 7 steps exactly: move Δ along xs, measure, frame(loc1, loc3, loc4, loc3); two stops a location."
        }
        TeachMethod::Best => {
            "One stop a location: predicts the curve, adapts Δ, averages 4 readings, smooths the path (about 3× more accurate)."
        }
    }
}

/// A path the panel holds: just taught, or recovered from a journal.
#[derive(Clone, Debug)]
pub struct TaughtPath {
    /// The path file.
    pub file: PathFile,
    /// Where it came from, in words.
    pub origin: String,
    /// The journal that holds the same locations (deleted once the path is saved).
    pub journal: Option<PathBuf>,
    /// Where it was saved last.
    pub saved: Option<PathBuf>,
}

/// A journal found in the paths folder.
#[derive(Clone, Debug)]
struct FoundJournal {
    path: PathBuf,
    /// Locations, and whether teaching ended normally; or why it does not read.
    summary: Result<(usize, Option<String>), String>,
}

/// The teach panel's state.
#[derive(Debug, Default)]
#[allow(clippy::struct_excessive_bools)] // independent switches of the panel
pub struct TeachPanel {
    /// The run this panel started.
    follow: RunTracker,
    /// The locations as taught, in order.
    stops: Vec<TaughtPoint>,
    /// The latest sensor reading of the run.
    reading: Option<(SeamPoint, bool)>,
    report: Option<Box<TeachReport>>,
    error: Option<String>,
    /// The operator ended it (declined, STOP or abort before it began).
    by_operator: bool,
    path: Option<TaughtPath>,
    /// The journal of the run this panel started.
    journal: Option<PathBuf>,
    /// The journal of a run that failed (offered for recovery).
    failed_journal: Option<PathBuf>,
    confirm_move: bool,
    message: Option<(Status, String)>,
    scanned: Option<PathBuf>,
    found: Vec<FoundJournal>,
    dismissed: bool,
    view: View3d,
    big_view: bool,
    fitted: bool,
    seam_key: usize,
    seam: Vec<[f64; 3]>,
    /// Where the procedure last put the sensor TCP (the backend sends no
    /// state snapshots while a procedure runs), and the robot's pose for it.
    robot_tcp: Option<Location>,
    robot_pose: Option<(Location, crate::geometry::Joints)>,
}

impl TeachPanel {
    /// The path the panel holds (just taught or recovered), for the replay panel.
    #[must_use]
    pub fn path(&self) -> Option<&TaughtPath> {
        self.path.as_ref()
    }

    /// The last teach's report.
    #[must_use]
    pub fn report(&self) -> Option<&TeachReport> {
        self.report.as_deref()
    }

    /// The locations taught so far in the current (or last) run.
    #[must_use]
    pub fn stops(&self) -> &[TaughtPoint] {
        &self.stops
    }

    /// The 3-D view as its own large area (screenshots).
    pub fn set_big_view(&mut self, big: bool) {
        self.big_view = big;
    }

    /// Why the last teach failed, if it did.
    #[must_use]
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Take the events of the run this panel started.
    fn follow(&mut self, cx: &mut PanelContext<'_>) {
        let Some((events, result)) = self.follow.take(cx.live) else {
            return;
        };
        for e in events {
            match e {
                ProcedureEvent::Taught {
                    index,
                    location,
                    point,
                    arc_mm,
                } => {
                    self.stops.push(TaughtPoint {
                        index: *index,
                        location: *location,
                        point: *point,
                        arc_mm: *arc_mm,
                        step_mm: 0.0,
                        t_s: 0.0,
                    });
                    self.reading = Some((*point, true));
                    self.robot_tcp = Some(*location);
                }
                ProcedureEvent::Reading { reading, tcp, .. } => {
                    self.reading = reading.point.map(|q| (q, reading.is_valid()));
                    self.robot_tcp = Some(*tcp);
                }
                _ => {}
            }
        }
        let Some(result) = result else {
            return;
        };
        self.scanned = None;
        match result {
            Ok(outcome) => {
                if let ProcedureOutcome::Teach(r) = outcome.as_ref() {
                    self.path = Some(TaughtPath {
                        file: r.path.clone(),
                        origin: format!(
                            "taught on {} ({} method, Δ = {} mm)",
                            r.path.meta.cell,
                            r.method.name(),
                            r.path.meta.step_mm
                        ),
                        journal: self.journal.clone(),
                        saved: None,
                    });
                    self.report = Some(r.clone());
                }
            }
            Err(e) => {
                self.by_operator = is_operator(e);
                self.error = Some(e.to_string());
                // A cell fault mid-teach: what was taught is in the journal,
                // which the recovery card now offers (no path holds it).
                self.failed_journal = self.journal.take().filter(|j| j.exists());
                self.scanned = None;
            }
        }
    }

    /// Draw the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        self.follow(cx);
        let folder = cx.prefs.paths_folder();
        if self.scanned.as_ref() != Some(&folder) && !cx.live.busy() {
            self.found = scan(&folder, &self.exclusions());
            self.scanned = Some(folder.clone());
        }
        if let Some(dest) = cx.dialogs.take(SAVE_DIALOG) {
            self.save(&dest, cx);
        }
        self.update_seam(cx);
        let p = cx.palette;
        let total = ui.available_width();
        let h = ui.available_height();
        let gap = ui.spacing().item_spacing.x;
        let w_left = 330.0;
        let w_right = (total - w_left - gap).max(400.0);
        ui.horizontal_top(|ui| {
            ui.allocate_ui_with_layout(
                Vec2::new(w_left, h),
                egui::Layout::top_down(egui::Align::Min),
                |ui| {
                    egui::ScrollArea::vertical()
                        .id_salt("teach-left")
                        .show(ui, |ui| {
                            self.recovery_card(ui, cx, &folder, w_left - 8.0);
                            self.control_card(ui, cx, &folder, w_left - 8.0);
                            self.live_card(ui, cx, w_left - 8.0);
                            self.result_card(ui, cx, w_left - 8.0);
                        });
                },
            );
            ui.allocate_ui_with_layout(
                Vec2::new(w_right, h),
                egui::Layout::top_down(egui::Align::Min),
                |ui| self.plots(ui, cx, &p, Vec2::new(w_right, h)),
            );
        });
    }

    fn exclusions(&self) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = self.journal.iter().cloned().collect();
        if let Some(j) = self.path.as_ref().and_then(|p| p.journal.clone()) {
            v.push(j);
        }
        v
    }

    fn update_seam(&mut self, cx: &PanelContext<'_>) {
        let Some(sc) = cx.live.scenario() else {
            self.seam.clear();
            self.seam_key = 0;
            return;
        };
        let key = std::ptr::from_ref(sc.as_ref()) as usize;
        if key == self.seam_key {
            return;
        }
        self.seam_key = key;
        self.fitted = false;
        let start = cx
            .live
            .connection()
            .and_then(|c| c.layout.teach_start)
            .map(|l| l.position());
        // The workpiece whose seam passes nearest the teach start.
        let best = sc
            .workpieces
            .iter()
            .map(|wp| wp.world_polyline(2.0))
            .min_by(|a, b| {
                let d = |pl: &Vec<Vector3<f64>>| {
                    start.map_or(0.0, |s| {
                        pl.iter()
                            .map(|q| (q - s).norm())
                            .fold(f64::INFINITY, f64::min)
                    })
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap_or_default();
        self.seam = best.iter().map(|q| [q.x, q.y, q.z]).collect();
        if !self.fitted && !self.seam.is_empty() {
            // Looking at the seam to teach, close enough to see the path grow.
            let n = self.seam.len() as f64;
            let c = self.seam.iter().fold([0.0; 3], |a, q| {
                [a[0] + q[0] / n, a[1] + q[1] / n, a[2] + q[2] / n]
            });
            self.view.camera = Camera {
                target: [c[0], c[1], c[2] + 60.0],
                distance_mm: 420.0,
                pitch_deg: 35.0,
                ..Camera::default()
            };
            self.fitted = true;
        }
    }

    fn recovery_card(
        &mut self,
        ui: &mut egui::Ui,
        cx: &mut PanelContext<'_>,
        folder: &Path,
        w: f32,
    ) {
        if self.found.is_empty() || self.dismissed || cx.live.busy() {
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
            for f in &self.found {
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
                self.dismissed = true;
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
                self.report = None;
                self.error = None;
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
                self.scanned = None;
            }
            Err(e) => {
                self.message = Some((Status::Fault, format!("Cannot recover: {e}")));
                cx.act(Action::Note(Level::Error, format!("cannot recover: {e}")));
            }
        }
    }

    fn control_card(
        &mut self,
        ui: &mut egui::Ui,
        cx: &mut PanelContext<'_>,
        folder: &Path,
        w: f32,
    ) {
        let p = cx.palette;
        let live = cx.live;
        let running = self.follow.running(live);
        let start = live.connection().and_then(|c| c.layout.teach_start);
        card_sized(ui, &p, "Teach the seam", Vec2::new(w, 0.0), |ui| {
            ui.add_enabled_ui(!running, |ui| {
                egui::Grid::new("teach-settings")
                    .num_columns(2)
                    .spacing([8.0, 6.0])
                    .show(ui, |ui| {
                        muted(ui, &p, "Method");
                        ui.horizontal(|ui| {
                            ui.selectable_value(
                                &mut cx.prefs.teach_method,
                                TeachMethod::Best,
                                "Best",
                            );
                            ui.selectable_value(
                                &mut cx.prefs.teach_method,
                                TeachMethod::Paper,
                                "Paper",
                            );
                        });
                        ui.end_row();
                        let label = muted(ui, &p, "Step Δ");
                        ui.add(
                            DragValue::new(&mut cx.prefs.teach_step_mm)
                                .range(STEP_RANGE_MM)
                                .speed(0.05)
                                .fixed_decimals(2)
                                .suffix(" mm"),
                        )
                        .labelled_by(label.id)
                        .on_hover_text(
                            "The step along the seam; the best method shrinks it in curves",
                        );
                        ui.end_row();
                    });
                ui.label(
                    RichText::new(method_hint(cx.prefs.teach_method))
                        .small()
                        .color(p.muted),
                );
            });
            ui.add_space(6.0);
            // Step 1: the sensor at the seam's start.
            let can_move = live.can_jog().is_ok() && start.is_some();
            let away_mm = match (start, live.snapshot.as_ref()) {
                (Some(s), Some(snap)) => Some(snap.robot.tcp.distance_mm(&s)),
                _ => None,
            };
            ui.horizontal(|ui| {
                ui.label(RichText::new("1").strong().color(p.info));
                if ui
                    .add_enabled(can_move && !self.confirm_move, Button::new(MOVE_TO_START_LABEL))
                    .on_hover_text("Joint move of the sensor TCP to the seam's start that the cell's layout gives")
                    .clicked()
                {
                    self.confirm_move = true;
                }
                if let Some(d) = away_mm.filter(|_| !running) {
                    if d < 0.5 {
                        pill(ui, &p, Status::Good, "there");
                    } else {
                        muted(ui, &p, format!("{} mm away", num(d, 0)));
                    }
                }
            });
            if start.is_none() && live.connection().is_some() {
                muted(
                    ui,
                    &p,
                    "This cell gives no teach start: jog the sensor over the seam's start on the pendant.",
                );
            }
            if self.confirm_move
                && let Some(target) = start
            {
                ui.label(
                    RichText::new(format!(
                        "The robot makes a joint move at {:.0} mm/s to put the sensor TCP 2 mm into the seam, xs along it. Keep clear of the cell.",
                        cx.prefs.speed_mm_s
                    ))
                    .color(p.attention),
                );
                ui.horizontal(|ui| {
                    if ui
                        .add_enabled(can_move, Button::new(MOVE_NOW_LABEL))
                        .clicked()
                    {
                        cx.move_to(
                            Some(ToolKind::Sensor),
                            target,
                            MotionKind::Joint,
                            "move to the teach start",
                        );
                        self.confirm_move = false;
                    }
                    if ui.button("Cancel").clicked() {
                        self.confirm_move = false;
                    }
                });
            }
            // Step 2: teach.
            ui.horizontal(|ui| {
                ui.label(RichText::new("2").strong().color(p.info));
                let can = live.can_jog().is_ok() && !self.follow.waiting();
                if ui
                    .add_enabled(can, Button::new(RichText::new(START_LABEL).strong()))
                    .on_hover_text("Center on the seam, then follow it and store every location")
                    .clicked()
                {
                    self.start(cx, folder);
                }
            });
            let awaiting = live
                .procedure
                .as_ref()
                .filter(|_| running)
                .and_then(|pr| pr.awaiting.as_ref());
            if let Some(req) = awaiting {
                ui.label(RichText::new(req.message.as_str()).color(p.attention));
                ui.horizontal(|ui| {
                    let text = if req.kind == ConfirmKind::Positioned {
                        CONFIRM_LABEL
                    } else {
                        "Confirm"
                    };
                    if ui.button(RichText::new(text).strong()).clicked() {
                        cx.act(Action::Send(Command::Confirm(true)));
                    }
                    if ui.button("Cancel").clicked() {
                        cx.act(Action::Send(Command::Confirm(false)));
                    }
                });
            }
            if running {
                let paused = live.procedure.as_ref().is_some_and(|pr| pr.paused);
                ui.add_space(4.0);
                ui.horizontal(|ui| {
                    if stop_button(ui, &p, Vec2::new(120.0, 36.0)).clicked() {
                        cx.act(Action::Stop);
                    }
                    let (text, hover, cmd) = if paused {
                        (
                            PAUSE_LABELS[1],
                            "Go on teaching from where it is held",
                            Command::Resume,
                        )
                    } else {
                        (
                            PAUSE_LABELS[0],
                            "Hold the teach after the current move (the robot at rest); STOP still works",
                            Command::Pause,
                        )
                    };
                    if ui
                        .add(Button::new(text).min_size(Vec2::new(80.0, 36.0)))
                        .on_hover_text(hover)
                        .clicked()
                    {
                        cx.act(Action::Send(cmd));
                    }
                    if ui
                        .add(Button::new("Abort").min_size(Vec2::new(80.0, 36.0)))
                        .on_hover_text("End the teach at its next step; what was taught is kept")
                        .clicked()
                    {
                        cx.act(Action::Send(Command::Abort));
                    }
                });
                if paused {
                    ui.label(
                        RichText::new("Paused: the robot holds at the last stop.")
                            .color(p.attention),
                    );
                }
                muted(
                    ui,
                    &p,
                    "STOP halts the robot at once and ends the teach; every location taught is kept.",
                );
            }
            if let Err(why) = live.can_jog()
                && !running
            {
                ui.label(RichText::new(format!("Cannot teach now: {why}")).color(p.attention));
            }
        });
    }

    fn start(&mut self, cx: &mut PanelContext<'_>, folder: &Path) {
        if let Err(e) = std::fs::create_dir_all(folder) {
            self.message = Some((
                Status::Fault,
                format!("Cannot create the paths folder {}: {e}", folder.display()),
            ));
            return;
        }
        let cell = cx.live.connection().map_or_else(
            || "cell".to_owned(),
            |c| match &c.mode {
                crate::backend::cell::CellMode::Simulator { scenario } => scenario.clone(),
                crate::backend::cell::CellMode::Hardware { .. } => "cell".to_owned(),
            },
        );
        let journal = free_name(
            folder,
            &format!("teach-{}", file_safe(&cell)),
            ".journal.jsonl",
        );
        let step = cx
            .prefs
            .teach_step_mm
            .clamp(*STEP_RANGE_MM.start(), *STEP_RANGE_MM.end());
        let mut params = match cx.prefs.teach_method {
            TeachMethod::Paper => TeachParams::paper(step),
            TeachMethod::Best => TeachParams::best(step),
        };
        params.journal = Some(journal.clone());
        "taught in the seampilot GUI".clone_into(&mut params.note);
        cx.act(Action::Note(
            Level::Info,
            format!(
                "teach: {} method, Δ = {step} mm, journal {}",
                params.method.name(),
                journal.display()
            ),
        ));
        cx.act(Action::Send(Command::Start(ProcedureRequest::Teach(
            Box::new(params),
        ))));
        self.follow.request(cx.live, TEACH_NAME);
        self.stops.clear();
        self.reading = None;
        self.report = None;
        self.error = None;
        self.message = None;
        self.journal = Some(journal);
        self.failed_journal = None;
        self.robot_tcp = None;
        self.robot_pose = None;
    }

    fn live_card(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>, w: f32) {
        let p = cx.palette;
        let live = cx.live;
        let running = self.follow.running(live);
        if !running && (self.report.is_some() || self.path.is_some()) {
            // The result card says it all (and needs the room).
            return;
        }
        card_sized(ui, &p, "Live", Vec2::new(w, 0.0), |ui| {
            if running
                && let Some((i, n, name)) = live.procedure.as_ref().and_then(|pr| pr.step.as_ref())
            {
                ui.label(RichText::new(format!("Step {i}/{n}: {name}")).color(p.info));
            }
            let length = self.stops.last().map_or(0.0, |s| s.arc_mm);
            let r = self.reading;
            let v = |f: fn(&SeamPoint) -> f64, k: f64, d: usize, unit: &str| {
                r.map_or_else(
                    || "—".to_owned(),
                    |(q, _)| format!("{} {unit}", num(f(&q) * k, d)),
                )
            };
            facts(
                ui,
                &p,
                "teach-live",
                &[
                    ("Locations", self.stops.len().to_string()),
                    ("Length", format!("{} mm", num(length, 1))),
                    ("ys", v(|q| q.ys_mm, 1e3, 0, "µm")),
                    ("zs", v(|q| q.zs_mm, 1e3, 0, "µm")),
                    ("ρs", v(|q| q.rho_deg, 1.0, 2, "°")),
                ],
            );
            if let Some(last) = self.stops.last() {
                ui.label(
                    RichText::new(format!("Last: {}", last.location))
                        .small()
                        .color(p.muted),
                );
            }
        });
    }

    fn result_card(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>, w: f32) {
        let p = cx.palette;
        if self.report.is_none()
            && self.error.is_none()
            && self.path.is_none()
            && self.message.is_none()
        {
            return;
        }
        let mut save_quick = false;
        let mut save_as = false;
        card_sized(ui, &p, "Result", Vec2::new(w, 0.0), |ui| {
            if let Some(e) = &self.error {
                if self.by_operator {
                    pill(ui, &p, Status::Attention, "Teach not run");
                } else {
                    pill(ui, &p, Status::Fault, "Teach failed");
                }
                ui.label(RichText::new(e).color(p.fault));
                if let Some(j) = self.failed_journal.as_ref().filter(|j| j.exists()) {
                    muted(
                        ui,
                        &p,
                        format!(
                            "What was taught is in the journal {}: recover it above.",
                            j.display()
                        ),
                    );
                }
            }
            if let Some(r) = &self.report {
                let status = match r.ended {
                    crate::backend::teach::TeachEnd::SeamLost
                    | crate::backend::teach::TeachEnd::LengthLimit => Status::Good,
                    _ => Status::Attention,
                };
                pill(ui, &p, status, &format!("Ended: {}", r.ended.describe()));
                ui.label(RichText::new(&r.end_message).small().color(p.muted));
                let mut items = vec![
                    ("Stops", r.raw.len().to_string()),
                    ("In the path", r.path.points.len().to_string()),
                    ("Moves", r.moves.to_string()),
                    ("Length", format!("{} mm", num(r.length_mm, 1))),
                    ("Robot time", format!("{} s", num(r.robot_time_s, 1))),
                ];
                if let Some(a) = &r.accuracy {
                    items.push(("Error RMS", format!("{} µm", num(a.rms_um, 0))));
                    items.push(("Error max", format!("{} µm", num(a.max_um, 0))));
                }
                facts(ui, &p, "teach-report", &items);
                if r.accuracy.is_some() {
                    muted(ui, &p, "Error: the path against the simulator's true seam.");
                }
            }
            if let Some(tp) = &self.path {
                ui.add_space(4.0);
                muted(
                    ui,
                    &p,
                    format!("Path: {} locations, {}", tp.file.points.len(), tp.origin),
                );
                ui.horizontal(|ui| {
                    save_quick = ui
                        .add(Button::new(RichText::new(SAVE_LABEL).strong()))
                        .on_hover_text(format!(
                            "Save into {} (the journal is then removed)",
                            cx.prefs.paths_folder().display()
                        ))
                        .clicked();
                    save_as = ui.button("Save as…").clicked();
                    if ui.button("Replay it").clicked() {
                        cx.act(Action::Show(super::Panel::Replay));
                    }
                });
                if let Some(s) = &tp.saved {
                    muted(ui, &p, format!("Saved: {}", s.display()));
                }
            }
            if let Some((s, m)) = &self.message {
                ui.label(RichText::new(m).color(p.status(*s)));
            }
        });
        if save_quick && let Some(tp) = &self.path {
            let folder = cx.prefs.paths_folder();
            let dest = free_name(&folder, &default_stem(&tp.file), ".path.json");
            self.save(&dest, cx);
        }
        if save_as && let Some(tp) = &self.path {
            let file_name = format!("{}.path.json", default_stem(&tp.file));
            cx.dialogs.request(
                ui.ctx(),
                SAVE_DIALOG,
                DialogSpec {
                    title: "Save the taught path".into(),
                    kind: DialogKind::Save { file_name },
                    filters: vec![("seampilot path".into(), vec!["json".into()])],
                },
            );
        }
    }

    /// Save the held path to `dest`; once saved, its journal is removed.
    fn save(&mut self, dest: &Path, cx: &mut PanelContext<'_>) {
        let Some(tp) = &mut self.path else {
            return;
        };
        if let Some(dir) = dest.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::create_dir_all(dir);
        }
        match tp.file.save(dest) {
            Ok(()) => {
                tp.saved = Some(dest.to_owned());
                cx.act(Action::Note(
                    Level::Info,
                    format!(
                        "path saved: {} ({} locations)",
                        dest.display(),
                        tp.file.points.len()
                    ),
                ));
                if let Some(j) = tp.journal.take() {
                    match std::fs::remove_file(&j) {
                        Ok(()) => {}
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                        Err(e) => cx.act(Action::Note(
                            Level::Warning,
                            format!("the journal {} was not removed: {e}", j.display()),
                        )),
                    }
                }
                self.message = Some((Status::Good, format!("Saved to {}", dest.display())));
                self.scanned = None;
            }
            Err(e) => {
                self.message = Some((Status::Fault, format!("Not saved: {e}")));
                cx.act(Action::Note(Level::Error, format!("saving the path: {e}")));
            }
        }
    }

    fn plots(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>, p: &Palette, size: Vec2) {
        let stops: Vec<[f64; 3]> = self
            .stops
            .iter()
            .map(|s| {
                let q = s.location.position();
                [q.x, q.y, q.z]
            })
            .collect();
        let path: Vec<[f64; 3]> = self
            .path
            .as_ref()
            .filter(|_| !self.follow.started() || self.follow.finished())
            .map(|tp| {
                tp.file
                    .points
                    .iter()
                    .map(|q| [q.location[0], q.location[1], q.location[2]])
                    .collect()
            })
            .unwrap_or_default();
        let seam = std::mem::take(&mut self.seam);
        let data = ProjectionData {
            stops: &stops,
            path: &path,
            seam: &seam,
        };
        let gap = 8.0;
        let head = 22.0;
        ui.horizontal(|ui| {
            ui.label(
                RichText::new("Taught seam, world coordinates (Fig. 6a)")
                    .strong()
                    .color(p.strong),
            );
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                let text = if self.big_view {
                    "Show the plots"
                } else {
                    "Large 3-D view"
                };
                if ui.small_button(text).clicked() {
                    self.big_view = !self.big_view;
                }
            });
        });
        let avail = Vec2::new(size.x, ui.available_height());
        if self.big_view {
            self.view_3d(ui, cx, p, Vec2::new(avail.x, avail.y - 4.0));
            self.seam = seam;
            return;
        }
        let cw = ((avail.x - gap) / 2.0).floor();
        let ch = ((avail.y - 2.0 * head - gap) / 2.0).floor().max(120.0);
        let cells = [
            Some(Projection::Xy),
            Some(Projection::Xz),
            Some(Projection::Yz),
            None,
        ];
        for row in cells.chunks(2) {
            ui.horizontal_top(|ui| {
                for c in row {
                    ui.allocate_ui_with_layout(
                        Vec2::new(cw, ch + head),
                        egui::Layout::top_down(egui::Align::Min),
                        |ui| {
                            if let Some(which) = c {
                                muted(ui, p, which.title());
                                projection(
                                    ui,
                                    &format!("teach-{which:?}"),
                                    p,
                                    *which,
                                    &data,
                                    Vec2::new(cw, ch),
                                );
                            } else {
                                muted(ui, p, "3-D view — drag: orbit · wheel: zoom");
                                self.view_3d(ui, cx, p, Vec2::new(cw, ch));
                            }
                        },
                    );
                }
            });
        }
        self.seam = seam;
    }

    fn view_3d(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>, p: &Palette, size: Vec2) {
        let live = cx.live;
        let model = live.model();
        let snap = live.snapshot.as_deref();
        let running = self.follow.running(live);
        // While teaching, the robot is drawn where the procedure put the
        // sensor: flange = TCP : TOOL⁻¹, joints by inverse kinematics.
        if running
            && let (Some(tcp), Some(s)) = (self.robot_tcp, snap)
            && self.robot_pose.as_ref().is_none_or(|(t, _)| *t != tcp)
        {
            let flange = tcp * s.tools.sensor.inverse();
            let from = self.robot_pose.as_ref().map_or(s.robot.joints, |(_, q)| *q);
            if let Ok(q) = model.inverse_nearest(&flange, &from) {
                self.robot_pose = Some((tcp, q));
            }
        }
        if !running {
            self.robot_pose = None;
        }
        let pose = self.robot_pose.as_ref().map(|(tcp, q)| {
            (
                *tcp * snap.map_or_else(Location::identity, |s| s.tools.sensor.inverse()),
                *q,
            )
        });
        let locs: Vec<Location> = if self.stops.is_empty() {
            self.path
                .as_ref()
                .map(|tp| tp.file.locations())
                .unwrap_or_default()
        } else {
            self.stops.iter().map(|s| s.location).collect()
        };
        let scene = Scene {
            scenario: live.scenario().map(AsRef::as_ref),
            model: &model,
            joints: pose
                .as_ref()
                .map(|(_, q)| q)
                .or(snap.map(|s| &s.robot.joints)),
            flange: pose.map(|(f, _)| f).or(snap.map(|s| s.robot.flange)),
            tools: snap.map(|s| s.tools),
            active: snap.map_or(ToolKind::Sensor, |s| s.tool_kind),
            path: &locs,
            placement: None,
        };
        self.view.show(ui, &scene, p, size);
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

/// `folder/STEM.EXT`, or `STEM-2.EXT`, … — the first that does not exist.
fn free_name(folder: &Path, stem: &str, ext: &str) -> PathBuf {
    let first = folder.join(format!("{stem}{ext}"));
    if !first.exists() {
        return first;
    }
    (2..10_000)
        .map(|i| folder.join(format!("{stem}-{i}{ext}")))
        .find(|p| !p.exists())
        .unwrap_or(first)
}

/// Letters, digits, `-` and `_` only.
fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `CELL-YYYYMMDD-HHMMSS` from the path's metadata.
fn default_stem(f: &PathFile) -> String {
    let date: String = f.meta.date.chars().filter(char::is_ascii_digit).collect();
    let stamp = if date.len() >= 14 {
        format!("{}-{}", &date[..8], &date[8..14])
    } else {
        date
    };
    file_safe(&format!("{}-{stamp}", f.meta.cell))
}

/// Did the operator end it (declined, STOP, abort)?
fn is_operator(e: &crate::backend::procedure::ProcedureError) -> bool {
    use crate::backend::procedure::ProcedureError as E;
    matches!(e, E::Declined(_) | E::Stopped | E::Aborted)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_names_do_not_overwrite_and_stems_are_file_safe() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = free_name(dir.path(), "teach-sine", ".journal.jsonl");
        assert_eq!(a, dir.path().join("teach-sine.journal.jsonl"));
        std::fs::write(&a, "x").expect("write");
        let b = free_name(dir.path(), "teach-sine", ".journal.jsonl");
        assert_eq!(b, dir.path().join("teach-sine-2.journal.jsonl"));
        assert_eq!(file_safe("paper.toml sine/1"), "paper_toml_sine_1");
    }
}
