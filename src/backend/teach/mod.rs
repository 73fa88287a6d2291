//! Autonomous seam teaching in 6 coordinates and replay verification (paper
//! §4, SPEC §2.3).
//!
//! Teaching starts where the operator put the robot (the sensor TCP at the
//! seam's start, xs along it): after the operator confirms, *center on seam*
//! puts the TCP on the seam, then the robot follows the seam with the sensor
//! and stores 6-coordinate locations along it until the seam is lost (its end,
//! or a gap), a length limit, the operator's STOP or abort, or a location the
//! robot cannot reach. Every stored location is emitted as
//! [`ProcedureEvent::Taught`] and appended to the [`journal`] at once.
//!
//! Two methods:
//! - [`TeachMethod::Paper`] — the paper's 7 steps exactly ([`steps`]): move
//!   `loc1:trans(Δ,0,0,0,0,0)`, measure, `loc3 = loc2:trans(xs,ys,zs):rx(ρs)`,
//!   `loc4 = loc3:trans(0,Δ,0,0,0,0)`, `loc5 = frame(loc1,loc3,loc4,loc3)`,
//!   move to loc5 and store it, `loc1 = loc5`. Two robot stops per location.
//! - [`TeachMethod::Best`] ([`best`]) — one stop per location, with four
//!   improvements, each switchable ([`TeachOptions`]) and reported:
//!   curvature-aware prediction of the next seam pose ([`predict`]), adaptive
//!   Δ within bounds, averaging of several readings per stop, and smoothing
//!   of the taught path (fit and resample, [`smooth`]).
//!
//! With the simulator's truth in the cell, the report carries the taught
//! path's error against the true seam ([`accuracy`]). [`replay`] moves through
//! a path with the sensor (Fig. 6b) or the laser tool and judges it.

pub mod accuracy;
pub mod best;
pub mod fit;
pub mod journal;
pub mod manoeuvre;
pub mod moving;
pub mod pipeline;
pub mod predict;
pub mod reach;
pub mod replay;
pub mod replay_move;
pub mod session;
pub mod smooth;
pub mod steps;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use accuracy::{PathAccuracy, path_accuracy};
pub use replay::{ReplayCriterion, ReplayParams, ReplayReading, ReplayReport, replay};

use super::cell::{Cell, ToolKind};
use super::center::{CenterParams, center_on_seam};
use super::devices::SeamPoint;
use super::procedure::{
    ConfirmKind, ConfirmRequest, During, ProcedureContext, ProcedureError, ProcedureEvent,
};
use crate::files::path::{PathFile, PathMeta, PathPoint, PathTool};
use crate::geometry::Location;
pub use crate::model::seam::TeachEnd;
use session::{Finish, Session};

crate::model::named::named_enum! {
    /// Which teaching algorithm.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum TeachMethod("teaching method") {
        /// The paper's 7 steps, exactly.
        Paper = "paper",
        /// One stop per location, prediction, adaptive Δ, averaging, smoothing.
        #[default]
        Best = "best",
        /// On the move: no stops, every reading paired with the robot's pose
        /// by time (issue 14).
        Move = "move",
    }
}

impl TeachMethod {
    /// Does it take [`TeachOptions`] (prediction, averaging, smoothing)? The
    /// paper's method does not; the best and move methods do.
    #[must_use]
    pub fn has_options(self) -> bool {
        !matches!(self, TeachMethod::Paper)
    }
}

/// The improvements of [`TeachMethod::Best`], each switchable. The paper's
/// method ignores them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(clippy::struct_excessive_bools)] // each improvement is a switch, by design
pub struct TeachOptions {
    /// Predict the next seam pose from a local quadratic fit of the last
    /// locations (position, tangent, surface direction) instead of moving
    /// straight along xs.
    pub predict: bool,
    /// Fit window of the prediction, back from the last location (mm).
    pub predict_window_mm: f64,
    /// Adapt Δ within [`TeachParams::min_step_mm`, `max_step_mm`]: smaller
    /// where the seam curves, larger where it is straight; halve it and retry
    /// when the seam is lost, before taking that as the seam's end.
    pub adapt: bool,
    /// Adaptive Δ: the largest tangent turn allowed per step (deg).
    pub max_turn_deg: f64,
    /// Readings averaged per stop (1 = no averaging). Averaging removes the
    /// sensor's noise, not the robot's: every reading at a stop shares its error.
    pub samples: usize,
    /// Fit the taught points with a local quadratic (LOESS) and resample.
    pub smooth: bool,
    /// Half width of the smoothing window (mm), the widest with
    /// `local_window`; 0: one window for the whole path, chosen from the data
    /// by generalized cross-validation ([`smooth::choose_window_mm`]).
    pub smooth_window_mm: f64,
    /// Choose the window at each point of the path (Lepski's rule, the noise
    /// estimated from the data): narrower at corners, up to `smooth_window_mm`.
    pub local_window: bool,
    /// Spacing of the resampled path (mm); 0: the nominal Δ. Finer than Δ
    /// is the point: the fitted curve, not chords, between the stops.
    pub spacing_mm: f64,
    /// With smoothing: stops at each end of the path, at the end location
    /// offset by ±[`Self::end_step_mm`] across the seam in turn. The fit has
    /// points on one side only there, so without them its error at the ends
    /// would be that of a single stop. At most about h/Δ are made (the stops
    /// the missing half window would have held).
    pub end_stops: usize,
    /// Offset of the end stops across the seam (mm).
    pub end_step_mm: f64,
}

impl Default for TeachOptions {
    fn default() -> Self {
        Self {
            predict: true,
            predict_window_mm: 8.0,
            adapt: true,
            max_turn_deg: 4.0,
            samples: 4,
            smooth: true,
            smooth_window_mm: 14.0,
            local_window: true,
            spacing_mm: 1.0,
            end_stops: 8,
            end_step_mm: 0.05,
        }
    }
}

impl TeachOptions {
    /// Every improvement off: one stop per location, straight steps along xs,
    /// one reading, no smoothing (the paper's geometry without its loc5 stop).
    #[must_use]
    pub fn plain() -> Self {
        Self {
            predict: false,
            adapt: false,
            samples: 1,
            smooth: false,
            ..Self::default()
        }
    }

    /// The improvements in force, as short names (`predict`, `adapt`,
    /// `average4`, `smooth12mm`), for reports and path metadata.
    #[must_use]
    pub fn labels(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.predict {
            v.push("predict".to_owned());
        }
        if self.adapt {
            v.push("adapt".to_owned());
        }
        if self.samples > 1 {
            v.push(format!("average{}", self.samples));
        }
        if self.smooth {
            v.push(format!("smooth{}mm", self.smooth_window_mm));
            if self.end_stops > 1 {
                v.push(format!("ends{}", self.end_stops));
            }
        }
        v
    }
}

/// Parameters of [`teach`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TeachParams {
    /// The algorithm.
    pub method: TeachMethod,
    /// The step Δ along the seam (mm); for adaptive steps the nominal one.
    pub step_mm: f64,
    /// Smallest Δ of the adaptive step (mm).
    pub min_step_mm: f64,
    /// Largest Δ of the adaptive step (mm).
    pub max_step_mm: f64,
    /// The improvements of the best method.
    pub options: TeachOptions,
    /// Stop after this much seam (mm), measured along the taught locations.
    pub max_length_mm: f64,
    /// TCP speed of the teaching moves (mm/s).
    pub speed_mm_s: f64,
    /// The journal file; `None`: no journal (tests, benchmarks, Monte Carlo).
    pub journal: Option<PathBuf>,
    /// Center on seam at the start.
    pub center: CenterParams,
    /// Free text stored in the path's metadata.
    pub note: String,
    /// The sensor's clock against the controller's (`calibrate-timing`; the
    /// sensor tool file keeps it): the move method pairs readings with it.
    pub sensor_clock: crate::model::timing::SensorClock,
}

impl Default for TeachParams {
    fn default() -> Self {
        Self {
            method: TeachMethod::Best,
            step_mm: 1.0,
            min_step_mm: 0.25,
            max_step_mm: 1.0,
            options: TeachOptions::default(),
            max_length_mm: 5000.0,
            speed_mm_s: 50.0,
            journal: None,
            center: CenterParams::default(),
            note: String::new(),
            sensor_clock: crate::model::timing::SensorClock::SAME,
        }
    }
}

impl TeachParams {
    /// The paper's method at step Δ.
    #[must_use]
    pub fn paper(step_mm: f64) -> Self {
        Self {
            method: TeachMethod::Paper,
            ..Self::best(step_mm)
        }
    }

    /// The best method at nominal step Δ, default options; the adaptive step
    /// within [min(0.25 mm, Δ), Δ] (it shrinks where the seam curves).
    #[must_use]
    pub fn best(step_mm: f64) -> Self {
        let d = Self::default();
        Self {
            method: TeachMethod::Best,
            step_mm,
            min_step_mm: d.min_step_mm.min(step_mm),
            max_step_mm: step_mm,
            ..d
        }
    }

    /// On the move at `speed_mm_s`, the path resampled every `spacing_mm`;
    /// the best method's options (its smoothing) for the dense points.
    #[must_use]
    pub fn on_the_move(speed_mm_s: f64, spacing_mm: f64) -> Self {
        Self {
            method: TeachMethod::Move,
            speed_mm_s,
            ..Self::best(spacing_mm)
        }
    }

    /// The resample spacing in force (mm).
    #[must_use]
    pub fn spacing_mm(&self) -> f64 {
        if self.options.spacing_mm > 0.0 {
            self.options.spacing_mm
        } else {
            self.step_mm
        }
    }

    /// Check the numbers.
    ///
    /// # Errors
    /// [`ProcedureError::Invalid`] naming the parameter.
    pub fn validate(&self) -> Result<(), ProcedureError> {
        let bad = |m: String| Err(ProcedureError::Invalid(m));
        if !(self.step_mm > 0.0 && self.step_mm <= 50.0) {
            return bad(format!("step Δ = {} mm: expected 0 < Δ ≤ 50", self.step_mm));
        }
        if let Err(m) = crate::files::limits::speed_mm_s("speed_mm_s", self.speed_mm_s) {
            return bad(m);
        }
        if !(self.max_length_mm > 0.0) {
            return bad(format!(
                "length limit {} mm must be positive",
                self.max_length_mm
            ));
        }
        if self.method.has_options() {
            let o = &self.options;
            if o.adapt
                && !(self.min_step_mm > 0.0
                    && self.min_step_mm <= self.step_mm
                    && self.step_mm <= self.max_step_mm
                    && self.max_step_mm <= 50.0)
            {
                return bad(format!(
                    "adaptive Δ needs 0 < min {} ≤ Δ {} ≤ max {} ≤ 50 mm",
                    self.min_step_mm, self.step_mm, self.max_step_mm
                ));
            }
            if o.adapt && !(o.max_turn_deg > 0.0 && o.max_turn_deg < 45.0) {
                return bad(format!(
                    "max_turn_deg = {}: expected 0 < θ < 45°",
                    o.max_turn_deg
                ));
            }
            if o.samples == 0 || o.samples > 200 {
                return bad(format!("samples = {}: expected 1 … 200", o.samples));
            }
            if o.predict && !(o.predict_window_mm > 0.0) {
                return bad("predict_window_mm must be positive".to_owned());
            }
            if o.smooth && !(o.smooth_window_mm >= 0.0) {
                return bad(
                    "smooth_window_mm must be zero (chosen from the data) or positive".to_owned(),
                );
            }
            if o.smooth && o.end_stops > 1 && !(o.end_step_mm > 0.0 && o.end_step_mm <= 1.0) {
                return bad(format!(
                    "end_step_mm = {}: expected 0 < ε ≤ 1 mm",
                    o.end_step_mm
                ));
            }
            // 0: the step Δ. A tiny spacing allocated a path of 10¹¹ points.
            if o.spacing_mm != 0.0
                && let Err(m) = crate::files::limits::within(
                    "spacing_mm",
                    o.spacing_mm,
                    crate::files::limits::MIN_SPACING_MM,
                    crate::files::limits::MAX_SPACING_MM,
                    "mm (or 0: the step)",
                )
            {
                return bad(m);
            }
        }
        Ok(())
    }
}

/// One location as taught (a robot stop), before any smoothing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaughtPoint {
    /// 0-based index.
    pub index: usize,
    /// The stored location: sensor TCP on the seam, xs along it, zs toward
    /// the product (world).
    pub location: Location,
    /// The (averaged) reading it was computed from.
    pub point: SeamPoint,
    /// Arc length along the taught locations (mm).
    pub arc_mm: f64,
    /// The step Δ that led here (mm); 0 for the start.
    pub step_mm: f64,
    /// The cell's clock when it was stored (s).
    pub t_s: f64,
}

/// What [`teach`] returns.
#[derive(Clone, Debug, Serialize)]
pub struct TeachReport {
    /// The method.
    pub method: TeachMethod,
    /// The options in force (best method).
    pub options: Option<TeachOptions>,
    /// The taught path (smoothed and resampled when smoothing is on).
    pub path: PathFile,
    /// The locations as taught, one per stop.
    pub raw: Vec<TaughtPoint>,
    /// Robot moves made, centering included (each ends in a stop).
    pub moves: usize,
    /// Sensor readings taken.
    pub readings: usize,
    /// Length of the taught path (mm).
    pub length_mm: f64,
    /// Cell time from the start to the end (s).
    pub robot_time_s: f64,
    /// Why it ended.
    pub ended: TeachEnd,
    /// The end, in words, with its numbers.
    pub end_message: String,
    /// Smallest, mean and largest Δ used (mm).
    pub step_stats_mm: [f64; 3],
    /// The final path against the true seam (simulator only).
    pub accuracy: Option<PathAccuracy>,
    /// The raw locations against the true seam (simulator only).
    pub raw_accuracy: Option<PathAccuracy>,
    /// The journal written, if any.
    pub journal: Option<PathBuf>,
    /// On the move: the speed profile, the sensor clock, the reports.
    pub on_the_move: Option<moving::MoveSummary>,
}

impl TeachReport {
    /// The path's locations.
    #[must_use]
    pub fn locations(&self) -> Vec<Location> {
        self.path
            .points
            .iter()
            .map(|p| Location::from_array(p.location))
            .collect()
    }
}

/// A name for the cell in reports and files.
#[must_use]
pub fn cell_name(cell: &Cell) -> String {
    cell.mode.cell_name()
}

/// Teach the seam under the sensor: center on it, then follow it with the
/// chosen method, storing and journalling every location (see the module
/// documentation).
///
/// Ends normally (with a report) at seam lost, the length limit, STOP, abort,
/// an unreachable next location, or a journal failure; the robot is stopped
/// in every case. A cell fault (E-stop, enable released, link lost) after
/// teaching began is returned as an error once the cell is halted; the
/// journal then holds everything taught.
///
/// # Errors
/// Invalid parameters, declined confirmation, center on seam failing, a
/// journal that cannot be created, a cell fault.
pub fn teach(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &TeachParams,
) -> Result<TeachReport, ProcedureError> {
    p.validate()?;
    let t0 = cell.now_s();
    ctx.emit(ProcedureEvent::Step {
        index: 1,
        total: 3,
        name: "center on seam".into(),
    });
    cell.use_tool(ToolKind::Sensor)
        .during("selecting the sensor tool")?;
    ctx.confirm(ConfirmRequest {
        kind: ConfirmKind::Positioned,
        message: "Put the sensor TCP at the start of the seam: xs along it (the direction of travel), zs toward the product. The robot will center on the seam and follow it.".into(),
    })?;
    // The journal first: if it cannot be written, nothing moves.
    let tool = cell.tools.sensor;
    let date = crate::files::now_rfc3339();
    let header = journal::JournalHeader::new(&cell_name(cell), &date, &tool, p);
    let writer = match &p.journal {
        Some(path) => Some(
            journal::JournalWriter::create(path, &header)
                .map_err(|e| ProcedureError::Failed(format!("cannot start the journal: {e}")))?,
        ),
        None => None,
    };
    let centered = match center_on_seam(cell, ctx, &p.center) {
        Ok(c) => c,
        Err(e) => {
            // Nothing was taught: the journal holds only its header.
            if let Some(w) = writer {
                let path = w.path().to_owned();
                drop(w);
                let _ = std::fs::remove_file(path);
            }
            return Err(halted(cell, ctx, e));
        }
    };
    ctx.emit(ProcedureEvent::Step {
        index: 2,
        total: 3,
        name: format!("teach along the seam ({} method)", p.method.name()),
    });
    let mut s = Session::new(cell, ctx, p, writer, centered.moves);
    let finish = match p.method {
        TeachMethod::Paper => steps::run(&mut s, &centered),
        TeachMethod::Best => best::run(&mut s, &centered),
        TeachMethod::Move => moving::run(&mut s, &centered),
    };
    let (ended, end_message) = match finish {
        Finish::End { reason, detail } => (reason, detail),
        Finish::Fault(e) => {
            s.close_journal(None);
            let Session { cell, ctx, .. } = s;
            return Err(halted(cell, ctx, e));
        }
    };
    s.close_journal(Some((ended, &end_message)));
    // The robot stands still after every move; tell it so explicitly, as the
    // contract says (and a real controller flushes its queue).
    if let Err(e) = s.cell.robot.stop() {
        s.ctx.emit(ProcedureEvent::Log {
            message: format!("stopping the robot at the end of teaching: {e}"),
        });
    }
    let Session {
        cell,
        ctx,
        taught,
        moves,
        readings,
        on_the_move,
        ..
    } = s;
    if p.method.has_options() && p.options.smooth {
        ctx.emit(ProcedureEvent::Step {
            index: 3,
            total: 3,
            name: "smooth and resample".into(),
        });
    }
    let mut path = build_path(&taught, p, &cell_name(cell), &date, &tool, Some(ended));
    // Smoothing moves the locations: the path's own must be reachable too.
    let dropped = reach_path(cell.robot.model(), &tool, &mut path);
    if dropped > 0 {
        ctx.emit(ProcedureEvent::Log {
            message: format!(
                "{dropped} smoothed location(s) beyond the arm's reach even tilted by {}°: left out of the path",
                reach::MAX_TILT_DEG
            ),
        });
    }
    ctx.emit(ProcedureEvent::Log {
        message: format!(
            "teaching ended: {} — {} locations taught, {} in the path, {:.1} mm",
            ended.describe(),
            taught.len(),
            path.points.len(),
            path.points.last().map_or(0.0, |q| q.arc_mm)
        ),
    });
    let (accuracy, raw_accuracy) = match cell.truth.as_deref() {
        Some(truth) => {
            let final_locs: Vec<Location> = path
                .points
                .iter()
                .map(|q| Location::from_array(q.location))
                .collect();
            let raw_locs: Vec<Location> = taught.iter().map(|t| t.location).collect();
            (
                path_accuracy(truth, &final_locs),
                path_accuracy(truth, &raw_locs),
            )
        }
        None => (None, None),
    };
    let steps_used: Vec<f64> = taught.iter().skip(1).map(|t| t.step_mm).collect();
    let step_stats_mm = if steps_used.is_empty() {
        [0.0; 3]
    } else {
        [
            steps_used.iter().copied().fold(f64::INFINITY, f64::min),
            steps_used.iter().sum::<f64>() / steps_used.len() as f64,
            steps_used.iter().copied().fold(0.0, f64::max),
        ]
    };
    Ok(TeachReport {
        method: p.method,
        options: p.method.has_options().then(|| p.options.clone()),
        length_mm: path.points.last().map_or(0.0, |q| q.arc_mm),
        path,
        raw: taught,
        moves,
        readings,
        robot_time_s: cell.now_s() - t0,
        ended,
        end_message,
        step_stats_mm,
        accuracy,
        raw_accuracy,
        journal: p.journal.clone(),
        on_the_move,
    })
}

/// Halt the cell (best effort, logged) and pass the error on.
fn halted(cell: &mut Cell, ctx: &mut dyn ProcedureContext, e: ProcedureError) -> ProcedureError {
    if let Err(h) = cell.halt() {
        ctx.emit(ProcedureEvent::Log {
            message: format!("while stopping the cell after an error: {h}"),
        });
    }
    e
}

/// Make every location of `path` one the arm reaches with `tool`
/// ([`reach::reachable`]: as it is, or tilted by a few degrees about its
/// point); the few that no tilt brings in reach — smoothing can move an end
/// location a little past the edge — are left out. Returns how many.
fn reach_path(model: &crate::geometry::RobotModel, tool: &Location, path: &mut PathFile) -> usize {
    let before = path.points.len();
    path.points.retain_mut(|q| {
        match reach::reachable(model, tool, &Location::from_array(q.location)) {
            Some(l) => {
                q.location = l.to_array();
                true
            }
            None => false,
        }
    });
    before - path.points.len()
}

/// The taught points that do not go back along the seam: each past the
/// last one kept in arc length by [`MIN_ADVANCE_MM`] (a step is measured
/// along the last location's xs and is never negative), or, at the same
/// arc length, no more than [`MAX_BACK_MM`] behind it along its xs (the best
/// method's end stops lie across the seam at one arc length). Where the
/// arm went back — a teach on the move stored five locations at one arc
/// length while the TCP came back 1.2 mm (issue 23, run 0 of the whole-reach
/// sweep) — the smoother's fit, whose parameter is the arc length, got
/// several positions at one parameter, and its tangent there turned the
/// path's frame by 112°. The smoother gets these; the raw locations, and a
/// path of the stops as taught (no smoothing), keep them all.
fn advancing(taught: &[TaughtPoint]) -> Vec<TaughtPoint> {
    let mut kept: Vec<TaughtPoint> = Vec::with_capacity(taught.len());
    for t in taught {
        let goes_on = kept.last().is_none_or(|k| {
            let along_mm =
                (t.location.position() - k.location.position()).dot(&k.location.x_axis());
            t.arc_mm >= k.arc_mm + MIN_ADVANCE_MM || along_mm > -MAX_BACK_MM
        });
        if goes_on {
            kept.push(*t);
        }
    }
    kept
}

/// The least step along the seam that counts as going on (mm).
pub const MIN_ADVANCE_MM: f64 = 0.01;
/// How far behind the last location, along its xs, a taught point at the
/// same arc length may lie and still be part of the path (mm).
pub const MAX_BACK_MM: f64 = 0.05;

/// The path file for taught points: smoothed and resampled when the best
/// method's smoothing is on, else the stops as taught. `recover` uses it too.
#[must_use]
pub fn build_path(
    taught: &[TaughtPoint],
    p: &TeachParams,
    cell: &str,
    date: &str,
    tool: &Location,
    ended: Option<TeachEnd>,
) -> PathFile {
    let smoothing = p.method.has_options() && p.options.smooth && taught.len() >= 2;
    let points: Vec<PathPoint> = if smoothing {
        smooth::smooth_and_resample(
            &advancing(taught),
            p.options.smooth_window_mm,
            p.options.local_window,
            p.spacing_mm(),
        )
        .into_iter()
        .map(|(loc, arc_mm)| PathPoint {
            location: loc.to_array(),
            reading: None,
            arc_mm,
        })
        .collect()
    } else {
        taught
            .iter()
            .map(|t| PathPoint {
                location: t.location.to_array(),
                reading: Some(t.point),
                arc_mm: t.arc_mm,
            })
            .collect()
    };
    let raw = if smoothing {
        taught
            .iter()
            .map(|t| PathPoint {
                location: t.location.to_array(),
                reading: Some(t.point),
                arc_mm: t.arc_mm,
            })
            .collect()
    } else {
        Vec::new()
    };
    PathFile {
        schema: crate::files::path::PATH_SCHEMA.to_owned(),
        version: crate::files::path::PATH_VERSION,
        tool: PathTool {
            name: "sensor".to_owned(),
            trans: tool.to_array(),
        },
        meta: PathMeta {
            cell: cell.to_owned(),
            date: date.to_owned(),
            method: p.method.name().to_owned(),
            step_mm: p.step_mm,
            note: p.note.clone(),
            options: if p.method.has_options() {
                p.options.labels()
            } else {
                Vec::new()
            },
            spacing_mm: smoothing.then(|| p.spacing_mm()),
            ended,
            stops: Some(taught.len()),
        },
        points,
        raw,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(index: usize, x_mm: f64, yaw_deg: f64) -> TaughtPoint {
        TaughtPoint {
            index,
            location: Location::translation(x_mm, 0.0, -400.0)
                * Location::rz(yaw_deg)
                * Location::rx(180.0),
            point: SeamPoint {
                xs_mm: 0.0,
                ys_mm: 0.0,
                zs_mm: 0.0,
                rho_deg: 0.0,
            },
            arc_mm: x_mm.max(0.0),
            step_mm: 0.5,
            t_s: 0.0,
        }
    }

    #[test]
    fn locations_where_the_arm_went_back_are_left_out_of_the_path_and_kept_raw() {
        // 0.5 mm apart along x, then five at the same arc coming back by
        // 1.2 mm (issue 23, run 0 of the whole-reach sweep), then on.
        let mut taught: Vec<TaughtPoint> = (0..20).map(|i| at(i, 0.5 * i as f64, 0.0)).collect();
        for (k, back) in [0.1, 0.4, 0.7, 1.0, 1.2].iter().enumerate() {
            taught.push(at(20 + k, 9.5 - back, 3.0 * k as f64));
        }
        taught.extend((0..20).map(|i| at(25 + i, 10.0 + 0.5 * i as f64, 0.0)));
        let kept = advancing(&taught);
        assert_eq!(kept.len(), 40, "every point going on, none going back");
        assert!(kept.iter().all(|t| t.index < 20 || t.index >= 25));
        let p = TeachParams::default();
        let path = build_path(&taught, &p, "test", "now", &Location::identity(), None);
        assert_eq!(path.raw.len(), 45, "the raw locations keep them all");
        assert_eq!(path.meta.stops, Some(45));
        // The smoothed path's frames follow the straight seam: no turn.
        for w in path.points.windows(2) {
            let a = Location::from_array(w[0].location);
            let b = Location::from_array(w[1].location);
            assert!(a.angle_to_deg(&b) < 1.0, "{a} → {b}");
        }
    }
}
