//! What both teaching loops share: guarded moves and readings that turn the
//! ways teaching can end into a [`Finish`], and `store`, which appends a
//! location to the path, the journal and the event stream in one go.

use super::journal::{JournalWriter, Manoeuvre};
use super::manoeuvre;
use super::{TaughtPoint, TeachEnd, TeachParams};
use crate::backend::cell::Cell;
use crate::backend::devices::{DeviceError, MoveRequest, SeamPoint, SeamReading};
use crate::backend::procedure::{ProcedureContext, ProcedureError, ProcedureEvent};
use crate::geometry::{ArmConfig, Location};

/// How a teaching loop stops.
#[derive(Debug)]
pub(crate) enum Finish {
    /// A normal end: what was taught is kept and reported.
    End {
        /// Why.
        reason: TeachEnd,
        /// In words, with the numbers.
        detail: String,
    },
    /// A cell fault: the caller halts the cell and returns the error.
    Fault(ProcedureError),
}

impl Finish {
    pub(crate) fn end(reason: TeachEnd, detail: impl Into<String>) -> Self {
        Finish::End {
            reason,
            detail: detail.into(),
        }
    }

    /// STOP and abort end teaching normally; anything else is a fault.
    fn from_procedure(e: ProcedureError) -> Self {
        match e {
            ProcedureError::Stopped => Finish::end(TeachEnd::Stopped, "STOP pressed"),
            ProcedureError::Aborted => Finish::end(TeachEnd::Aborted, "aborted by the operator"),
            e => Finish::Fault(e),
        }
    }
}

/// A teach in progress.
pub(crate) struct Session<'a> {
    pub cell: &'a mut Cell,
    pub ctx: &'a mut dyn ProcedureContext,
    pub params: &'a TeachParams,
    pub journal: Option<JournalWriter>,
    /// The stored locations so far.
    pub taught: Vec<TaughtPoint>,
    /// Robot moves (centering included).
    pub moves: usize,
    /// Sensor readings.
    pub readings: usize,
    /// Re-configurations mid-seam.
    pub manoeuvres: Vec<Manoeuvre>,
    /// What a teach on the move used (speeds, clock, reports).
    pub on_the_move: Option<super::moving::MoveSummary>,
    /// A manoeuvre was refused part way: the arm stands somewhere on its way
    /// in joint space, not at the last location, so nothing may be asked of
    /// it as a small step from there (issue 23: the best method's retry with
    /// the last orientation asked for an "automatic step of 904 mm").
    pub off_seam: bool,
}

/// A joint that moved more than this during a refused manoeuvre means the
/// arm left the seam (deg).
const MOVED_DEG: f64 = 0.01;

impl<'a> Session<'a> {
    pub(crate) fn new(
        cell: &'a mut Cell,
        ctx: &'a mut dyn ProcedureContext,
        params: &'a TeachParams,
        journal: Option<JournalWriter>,
        centering_moves: usize,
    ) -> Self {
        Self {
            cell,
            ctx,
            params,
            journal,
            taught: Vec::new(),
            moves: centering_moves,
            readings: 0,
            manoeuvres: Vec::new(),
            on_the_move: None,
            off_seam: false,
        }
    }

    /// A checkpoint between device actions.
    pub(crate) fn checkpoint(&mut self) -> Result<(), Finish> {
        self.ctx.checkpoint().map_err(Finish::from_procedure)
    }

    /// A straight move of the sensor TCP computed from `basis` (guided: the
    /// guard refuses it if the reading is not valid).
    pub(crate) fn move_to(
        &mut self,
        target: Location,
        basis: SeamReading,
        what: &str,
    ) -> Result<(), Finish> {
        self.checkpoint()?;
        let req = MoveRequest::guided(target, self.params.speed_mm_s, basis);
        match self.cell.robot.move_to(&req) {
            Ok(_) => {
                self.moves += 1;
                Ok(())
            }
            Err(e) if crate::backend::motion::is_way_refused(&e) && basis.is_valid() => {
                self.reconfigure(target, &e, what)
            }
            Err(e) if is_out_of_reach(&e) => Err(Finish::end(
                TeachEnd::Unreachable,
                format!("{what} at {target}: {e}"),
            )),
            Err(e) => Err(Finish::from_procedure(ProcedureError::device(what, e))),
        }
    }

    /// The first of `poses`, each as it is and then tilted about its TCP by
    /// a few degrees ([`super::reach::tilts`], smallest first), that the
    /// guard would take from where the arm is — checked with the guard's own
    /// checks, without moving. `None` without a guard, or where none would
    /// be taken.
    pub(crate) fn reachable_by_tilt(
        &mut self,
        poses: &[Location],
        basis: SeamReading,
    ) -> Option<Location> {
        let state = self.cell.robot.state().ok()?;
        let limits = self.cell.robot.guard_limits()?;
        let checker = crate::backend::guard::Checker::new(self.cell.robot.model(), limits);
        let speed = self.params.speed_mm_s;
        let takes = |p: &Location| {
            checker
                .check(&MoveRequest::guided(*p, speed, basis), &state)
                .is_ok()
        };
        poses.iter().copied().find(|p| takes(p)).or_else(|| {
            super::reach::tilts()
                .flat_map(|t| poses.iter().map(move |p| *p * t))
                .find(|p| takes(p))
        })
    }

    /// The straight way to `target` was refused (a joint runs out of range,
    /// or the line passes the wrist singularity): back off along −zs, move in
    /// joint space into the configuration [`manoeuvre::candidates`] prefers —
    /// room at the target and over the seam predicted beyond it, then the
    /// shortest way — and come back, recorded in the journal so replay does
    /// the same here. Where the cell refuses a configuration's way before
    /// anything moved, the next is tried. Teaching ends *Unreachable* where
    /// no configuration reaches the target, or where a way was refused part
    /// way ([`Self::off_seam`] then says the arm is no longer where teaching
    /// left it).
    pub(crate) fn reconfigure(
        &mut self,
        target: Location,
        refusal: &DeviceError,
        what: &str,
    ) -> Result<(), Finish> {
        let state =
            self.cell.robot.state().map_err(|e| {
                Finish::from_procedure(ProcedureError::device("reading the joints", e))
            })?;
        let model = self.cell.robot.model().clone();
        let tool_inv = state.tool.inverse();
        let ahead: Vec<Location> = self
            .seam_beyond(&target)
            .iter()
            .map(|l| *l * tool_inv)
            .collect();
        let choices = manoeuvre::candidates(&model, &(target * tool_inv), &ahead, &state.joints);
        if choices.is_empty() {
            return Err(Finish::end(
                TeachEnd::Unreachable,
                format!("{what} at {target}: no arm configuration reaches it ({refusal})"),
            ));
        }
        let params = crate::backend::motion::TransferParams::automatic(self.params.speed_mm_s);
        let mut refused = Vec::new();
        for c in &choices {
            match crate::backend::motion::transfer(
                self.cell, self.ctx, &target, &c.joints, &params, what,
            ) {
                Ok(r) => return self.journal_manoeuvre(&state.joints, r, refusal),
                Err(e @ (ProcedureError::Stopped | ProcedureError::Aborted)) => {
                    return Err(Finish::from_procedure(e));
                }
                Err(e) => {
                    let moved = self.cell.robot.state().map_or(true, |now| {
                        (0..6).any(|j| (now.joints[j] - state.joints[j]).abs() > MOVED_DEG)
                    });
                    refused.push(format!("{}: {e}", c.config));
                    if moved {
                        self.off_seam = true;
                        break;
                    }
                }
            }
        }
        Err(Finish::end(
            TeachEnd::Unreachable,
            format!(
                "{what} at {target}: {refusal}; re-configuring failed: {}",
                refused.join("; ")
            ),
        ))
    }

    /// The seam predicted 2, 4, 6 and 8 mm beyond `target` (from the
    /// locations taught): what a new configuration must be able to go on to.
    fn seam_beyond(&self, target: &Location) -> Vec<Location> {
        let Some(last) = self.taught.last() else {
            return Vec::new();
        };
        let d0 = super::predict::step_along(&last.location, target);
        let window = self.params.options.predict_window_mm;
        [2.0, 4.0, 6.0, 8.0]
            .iter()
            .filter_map(|d| super::predict::predict_next(&self.taught, d0 + d, window))
            .collect()
    }

    /// A manoeuvre done: logged, journalled, counted.
    fn journal_manoeuvre(
        &mut self,
        before: &crate::geometry::Joints,
        r: crate::backend::motion::TransferReport,
        refusal: &DeviceError,
    ) -> Result<(), Finish> {
        let model = self.cell.robot.model();
        let from = ArmConfig::of(model, before);
        let to = ArmConfig::of(model, &r.joints);
        self.moves += r.moves;
        let m = Manoeuvre {
            before_location: self.taught.len(),
            from_config: from.to_string(),
            to_config: to.to_string(),
            joints: r.joints,
            clearance_mm: r.clearance_mm,
            reason: refusal.to_string(),
        };
        self.ctx.emit(ProcedureEvent::Log {
            message: format!(
                "re-configured before location {}: {from} → {to}, backed off {:.0} mm ({refusal})",
                m.before_location, m.clearance_mm
            ),
        });
        if let Some(j) = self.journal.as_mut()
            && let Err(e) = j.manoeuvre(&m)
        {
            return Err(Finish::end(
                TeachEnd::JournalFailed,
                format!("the re-configuration could not be journalled: {e}"),
            ));
        }
        self.manoeuvres.push(m);
        Ok(())
    }

    /// `samples` readings averaged; emitted with the commanded TCP.
    pub(crate) fn read(&mut self, samples: usize, tcp: &Location) -> Result<SeamReading, Finish> {
        self.checkpoint()?;
        let reading =
            self.cell.sensor.read_averaged(samples).map_err(|e| {
                Finish::from_procedure(ProcedureError::device("reading the sensor", e))
            })?;
        self.readings += samples.max(1);
        self.ctx.emit(ProcedureEvent::Reading {
            label: "teach".into(),
            tcp: *tcp,
            reading,
        });
        Ok(reading)
    }

    /// Arc length of the taught path so far (mm).
    pub(crate) fn arc_mm(&self) -> f64 {
        self.taught.last().map_or(0.0, |t| t.arc_mm)
    }

    /// Store a location: the path, the journal (flushed and synced), the
    /// events. A journal failure ends teaching.
    pub(crate) fn store(
        &mut self,
        location: Location,
        point: SeamPoint,
        step_mm: f64,
    ) -> Result<(), Finish> {
        let location = self.reachable(location)?;
        let arc_mm = self.taught.last().map_or(0.0, |t| {
            t.arc_mm + super::predict::step_along(&t.location, &location)
        });
        let tp = TaughtPoint {
            index: self.taught.len(),
            location,
            point,
            arc_mm,
            step_mm,
            t_s: self.cell.now_s(),
        };
        self.taught.push(tp);
        if let Some(j) = self.journal.as_mut()
            && let Err(e) = j.append(&tp)
        {
            return Err(Finish::end(
                TeachEnd::JournalFailed,
                format!("location {} could not be journalled: {e}", tp.index),
            ));
        }
        self.ctx.emit(ProcedureEvent::Taught {
            index: tp.index,
            location,
            point,
            arc_mm,
        });
        let limit = self.params.max_length_mm;
        self.ctx.emit(ProcedureEvent::Progress {
            fraction: (arc_mm / limit).clamp(0.0, 1.0),
            message: format!("{} locations, {arc_mm:.1} mm taught", tp.index + 1),
        });
        Ok(())
    }

    /// `location` as it can be stored: a taught path is what the arm will be
    /// sent along (replayed, exported), so every location on it must be one
    /// the arm reaches with the sensor tool — within its joint limits, the
    /// guard's [`crate::backend::guard::PATH_REACH_MARGIN_MM`] inside its reach, inside the
    /// workspace box. A location is the measured seam point with the
    /// orientation the sensor had; at the edge of reach the point can lie a
    /// few millimetres beyond where the arm takes that orientation (over 500
    /// placements, 55 replays on the move were refused for a location 0.1–4
    /// mm out of reach), so the orientation is tilted about the point by a
    /// few degrees ([`super::reach::tilts`]) where that reaches it. Where
    /// nothing does, teaching ends *Unreachable* there, the location not
    /// stored.
    fn reachable(&self, location: Location) -> Result<Location, Finish> {
        let model = self.cell.robot.model();
        let p = location.position();
        if let Some(l) = self.cell.robot.guard_limits()
            && (0..3).any(|k| p[k] < l.workspace_min_mm[k] || p[k] > l.workspace_max_mm[k])
        {
            return Err(Finish::end(
                TeachEnd::Unreachable,
                format!(
                    "the seam at {:.3} {:.3} {:.3} leaves the workspace box: not stored",
                    p.x, p.y, p.z
                ),
            ));
        }
        super::reach::reachable(model, &self.cell.tools.sensor, &location).ok_or_else(|| {
                Finish::end(
                    TeachEnd::Unreachable,
                    format!(
                        "the seam at {:.3} {:.3} {:.3} is beyond the arm's reach with the sensor tilted up to {}°: not stored",
                        p.x,
                        p.y,
                        p.z,
                        super::reach::MAX_TILT_DEG
                    ),
                )
            })
    }

    /// Write the end record (if any) and close the journal; a failure is logged.
    pub(crate) fn close_journal(&mut self, end: Option<(TeachEnd, &str)>) {
        if let Some(mut j) = self.journal.take() {
            let result = match end {
                Some((reason, detail)) => j.finish(reason, detail),
                None => Ok(()),
            };
            if let Err(e) = result {
                self.ctx.emit(ProcedureEvent::Log {
                    message: format!("closing the journal: {e}"),
                });
            }
        }
    }

    /// Has the length limit been reached?
    pub(crate) fn length_reached(&self) -> Option<Finish> {
        let arc = self.arc_mm();
        (arc >= self.params.max_length_mm).then(|| {
            Finish::end(
                TeachEnd::LengthLimit,
                format!(
                    "{arc:.1} mm taught, limit {:.1} mm",
                    self.params.max_length_mm
                ),
            )
        })
    }
}

/// Is this refusal about where the target is (out of reach, a joint limit,
/// the workspace, a configuration change on the way, a step or turn beyond
/// the limits of automatic motion) — the seam going where the robot cannot
/// follow it — rather than about the cell's state (E-stop, enable)?
#[must_use]
pub fn is_out_of_reach(e: &DeviceError) -> bool {
    use crate::backend::guard::SafetyError;
    matches!(
        e,
        DeviceError::Unreachable(_)
            | DeviceError::Refused(
                SafetyError::PathUnreachable { .. }
                    | SafetyError::NearReach { .. }
                    | SafetyError::NearJointLimit { .. }
                    | SafetyError::ConfigurationChange { .. }
                    | SafetyError::OutsideWorkspace { .. }
                    | SafetyError::StepTooLarge { .. }
                    | SafetyError::RotationTooLarge { .. }
            )
    )
}
