//! One run of one procedure at one placement, and what came of it.
//!
//! Every run starts on a fresh simulated cell of the placed scenario, as an
//! operator would start it (a joint move of the right tool to the layout's
//! start pose), and the simulated controller counts the robot's motion
//! during the procedure. The outcome ([`classify`]):
//!
//! - **ok**: the procedure finished (a teach: where the seam does; a replay:
//!   every location visited, whatever its verdict);
//! - **refused up front**: the pre-flight check refused before the robot's
//!   first motion, or the operator could not put the tool at the start pose
//!   at all; a refusal after the robot moved is a failure part way;
//! - **edge of reach** (teaching only): the seam left every configuration's
//!   reach and teaching stopped there keeping what it taught;
//! - **failed part way**: anything else;
//! - **no path** (replay only): the teach before it left nothing to replay.
//!
//! The procedures run in the order an integrator runs them, each on what the
//! ones before it gave ([`Calibrated`]): teaching and replay with the sensor
//! tool the TCP calibration measured at that placement and the clock the
//! timing calibration measured with it. Taught with the nominal tool (1–2 mm
//! off) and an unmeasured clock (7 ms), a path taught on the move was one the
//! replay could not verify at 467 of 468 placements: the tool's error turns
//! with the flange, and a path taught in other orientations than it is
//! replayed in keeps it.

use super::comfort::{beyond_reach, teach_workpiece};
use super::{Job, Method, Procedure};
use crate::backend::ToolKind;
use crate::backend::focus::{FocusParams, calibrate_focus};
use crate::backend::procedure::ProcedureError;
use crate::backend::tcp::{TcpMethod, TcpParams, calibrate_tcp};
use crate::backend::teach::{
    ReplayParams, TeachEnd, TeachMethod, TeachParams, TeachReport, replay, teach,
};
use crate::files::path::PathFile;
use crate::files::tool::{TimingRecord, ToolFile};
use crate::geometry::Location;
use crate::model::timing::SensorClock;
use crate::sim::Scenario;
use crate::sim::monte_carlo::{ProcedureMotion, SimRunError, counted_on_sim, timing_on_sim};

/// The step Δ of the sweep's teaches (mm): `teach --step-mm 2`.
pub const TEACH_STEP_MM: f64 = 2.0;
/// The speed of a replay on the move (mm/s): `replay --on-the-move 50`.
pub const REPLAY_SPEED_MM_S: f64 = 50.0;

/// How a run ended, by kind.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Finished.
    Ok,
    /// Refused before the procedure moved the robot: by its pre-flight check
    /// (`at_start` false) or because the operator could not put the tool at
    /// the start pose (`at_start` true).
    Refused {
        /// The operator's positioning, not the procedure, was refused.
        at_start: bool,
        /// Why.
        cause: String,
    },
    /// A teach stopped where the seam leaves the arm's reach.
    EdgeOfReach(String),
    /// Stopped part way.
    Failed(String),
    /// A replay with nothing to replay (the teach before it gave no path).
    NoPath(String),
}

impl Outcome {
    /// The outcome's name in tables and JSON.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Refused { .. } => "refused",
            Self::EdgeOfReach(_) => "edge of reach",
            Self::Failed(_) => "failed",
            Self::NoPath(_) => "no path",
        }
    }

    /// The cause, where there is one.
    #[must_use]
    pub fn cause(&self) -> Option<&str> {
        match self {
            Self::Ok => None,
            Self::Refused { cause, .. }
            | Self::EdgeOfReach(cause)
            | Self::Failed(cause)
            | Self::NoPath(cause) => Some(cause),
        }
    }
}

/// The outcome of a run that ended in an error, by its kind and by whether
/// the robot moved during the procedure: the pre-flight refusal counts as
/// refused up front only where nothing moved.
#[must_use]
pub fn classify(e: &SimRunError, motion: ProcedureMotion) -> Outcome {
    match e {
        SimRunError::Positioning { .. } | SimRunError::NoStart(_) => Outcome::Refused {
            at_start: true,
            cause: format!("the operator's positioning move: {e}"),
        },
        SimRunError::Procedure(ProcedureError::NotPossibleHere(_)) if !motion.moved() => {
            Outcome::Refused {
                at_start: false,
                cause: e.to_string(),
            }
        }
        SimRunError::Procedure(ProcedureError::NotPossibleHere(_)) => Outcome::Failed(format!(
            "refused after the robot had moved ({} moves): {e}",
            motion.moves
        )),
        _ if !motion.moved() => Outcome::Failed(format!("before any motion: {e}")),
        _ => Outcome::Failed(e.to_string()),
    }
}

/// What one run gives back.
#[derive(Clone, Debug)]
pub struct RunEnd {
    /// How it ended.
    pub outcome: Outcome,
    /// Robot moves during the procedure.
    pub moves: usize,
    /// A replay's verdict (`Some(pass)`), when it visited every location.
    pub verdict_pass: Option<bool>,
    /// A replay: the text of the path file it replayed (`replay --path`
    /// reads these very numbers back).
    pub path: Option<String>,
    /// What a calibration gave the procedures after it.
    pub calibrated: Calibrated,
}

/// What the calibrations at one placement gave the procedures after them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Calibrated {
    /// The sensor tool a TCP calibration measured.
    pub sensor_tool: Option<Location>,
    /// The sensor's clock the timing calibration measured.
    pub clock: Option<SensorClock>,
}

impl Calibrated {
    /// Both, `later` where it has one.
    #[must_use]
    pub fn and(self, later: Self) -> Self {
        Self {
            sensor_tool: later.sensor_tool.or(self.sensor_tool),
            clock: later.clock.or(self.clock),
        }
    }

    /// `sc` with the calibrated sensor tool as the one the cell assumes.
    #[must_use]
    pub fn apply(&self, sc: &Scenario) -> Scenario {
        let mut sc = sc.clone();
        if let Some(tool) = self.sensor_tool {
            sc.sensor_tool.assumed = tool;
        }
        sc
    }

    /// The clock teaching and replay on the move pair readings with.
    #[must_use]
    pub fn sensor_clock(&self) -> SensorClock {
        self.clock.unwrap_or(SensorClock::SAME)
    }

    /// The tool file a rerun gives as `--sensor-tool` (the assumed tool of
    /// `sc` where none was calibrated), `None` where nothing was.
    #[must_use]
    pub fn tool_file(&self, sc: &Scenario) -> Option<ToolFile> {
        if self.sensor_tool.is_none() && self.clock.is_none() {
            return None;
        }
        let tool = self.sensor_tool.unwrap_or(sc.sensor_tool.assumed);
        let mut f = ToolFile::new(
            "sensor (calibrated by the sweep)",
            Some(ToolKind::Sensor),
            &tool,
        );
        f.timing = self.clock.map(|c| TimingRecord {
            offset_ms: c.offset_ms,
            drift_ppm: c.drift_ppm,
            epoch_s: c.epoch_s,
            sigma_ms: 0.0,
            date: crate::files::now_rfc3339(),
            cell: "workspace-sweep".into(),
        });
        Some(f)
    }
}

impl RunEnd {
    fn of<T>(
        (result, motion): (Result<T, SimRunError>, ProcedureMotion),
        judge: impl FnOnce(T) -> Outcome,
    ) -> Self {
        Self {
            outcome: result.map_or_else(|e| classify(&e, motion), judge),
            moves: motion.moves,
            verdict_pass: None,
            path: None,
            calibrated: Calibrated::default(),
        }
    }
}

/// The teach's parameters for `method` (`teach --method M --step-mm 2`).
#[must_use]
pub fn teach_params(method: Method) -> TeachParams {
    TeachParams {
        method: match method {
            Method::Paper => TeachMethod::Paper,
            Method::Best => TeachMethod::Best,
            Method::Move => TeachMethod::Move,
        },
        ..TeachParams::best(TEACH_STEP_MM)
    }
}

/// A teach of `sc`'s seam on a fresh cell: the report (if it ran) and the
/// outcome.
pub fn run_teach(sc: &Scenario, method: Method, cal: &Calibrated) -> (Option<TeachReport>, RunEnd) {
    let mut p = teach_params(method);
    p.sensor_clock = cal.sensor_clock();
    let seam_mm = teach_workpiece(sc).map_or(0.0, |w| w.arc_at(w.u_range().1));
    let (result, motion) = counted_on_sim(
        cal.apply(sc),
        ToolKind::Sensor,
        |l| l.teach_start,
        "teach start",
        |cell, ctx| teach(cell, ctx, &p),
    );
    let report = result.as_ref().ok().cloned();
    let end = RunEnd::of((result, motion), |r| match r.ended {
        TeachEnd::SeamLost | TeachEnd::LengthLimit
            if r.length_mm + 10.0 >= seam_mm.min(p.max_length_mm) =>
        {
            Outcome::Ok
        }
        TeachEnd::SeamLost | TeachEnd::LengthLimit => Outcome::Failed(format!(
            "ended {:.0} mm into a {seam_mm:.0} mm seam: {}",
            r.length_mm, r.end_message
        )),
        TeachEnd::Unreachable if beyond_reach(sc, &r) => Outcome::EdgeOfReach(format!(
            "the seam leaves the arm's reach {:.0} mm into {seam_mm:.0} mm (no configuration reaches it)",
            r.length_mm
        )),
        other => Outcome::Failed(format!(
            "ended {other:?} after {:.0} mm of {seam_mm:.0} mm: {}",
            r.length_mm, r.end_message
        )),
    });
    (report, end)
}

/// The taught path as a path file's text and as `replay --path` reads that
/// text back: the replay runs on the numbers a kept file holds (reading a
/// number may move its last bit, so the text is what is kept).
fn path_as_saved(r: &TeachReport) -> Result<(PathFile, String), String> {
    let text = serde_json::to_string_pretty(&r.path).map_err(|e| e.to_string())?;
    let path = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    Ok((path, text))
}

/// A replay of what the teach `taught` at `sc` (none: it gave no path).
pub fn run_replay(
    sc: &Scenario,
    method: Method,
    taught: Option<&TeachReport>,
    cal: &Calibrated,
) -> RunEnd {
    let no_path = |why: String| RunEnd {
        outcome: Outcome::NoPath(why),
        moves: 0,
        verdict_pass: None,
        path: None,
        calibrated: Calibrated::default(),
    };
    let Some(r) = taught else {
        return no_path("the teach before it did not run to a path".into());
    };
    if r.path.points.len() < 2 {
        return no_path(format!(
            "the teach stored {} location(s)",
            r.path.points.len()
        ));
    }
    let (path, text) = match path_as_saved(r) {
        Ok(p) => p,
        Err(e) => return no_path(format!("the taught path does not read back: {e}")),
    };
    let mut p = ReplayParams::for_path(&path, ToolKind::Sensor);
    p.sensor_clock = cal.sensor_clock();
    if method == Method::Move {
        p.on_the_move = true;
        p.speed_mm_s = REPLAY_SPEED_MM_S;
    }
    let approach = p
        .locations
        .first()
        .map(|first| *first * Location::translation(0.0, 0.0, -p.approach_mm));
    let planned = p.locations.len();
    let counted = counted_on_sim(
        cal.apply(sc),
        ToolKind::Sensor,
        |_| approach,
        "approach of the path's first location",
        |cell, ctx| replay(cell, ctx, &p),
    );
    let verdict = counted.0.as_ref().ok().map(|r| (r.completed, r.pass));
    let mut end = RunEnd::of(counted, |r| {
        if r.completed {
            Outcome::Ok
        } else {
            Outcome::Failed(format!(
                "ended after {} of {planned} locations: {}",
                r.visited, r.verdict
            ))
        }
    });
    end.verdict_pass = verdict.and_then(|(done, pass)| done.then_some(pass));
    end.path = Some(text);
    end
}

/// Run a calibration `job` (tcp, focus, timing) at `sc`.
pub fn run_calibration(sc: &Scenario, job: Job, cal: &Calibrated) -> RunEnd {
    match job.procedure {
        Procedure::Tcp => {
            let p = TcpParams {
                method: if job.method == Method::Paper {
                    TcpMethod::Paper
                } else {
                    TcpMethod::Best
                },
                verify: false,
                ..TcpParams::default()
            };
            let counted = counted_on_sim(
                sc.clone(),
                ToolKind::Sensor,
                |l| l.calibration_start,
                "calibration start pose",
                |cell, ctx| calibrate_tcp(cell, ctx, &p),
            );
            let tool = counted
                .0
                .as_ref()
                .ok()
                .map(|r| Location::from_array(r.calibration.calibrated_tool));
            let mut end = RunEnd::of(counted, |_| Outcome::Ok);
            end.calibrated.sensor_tool = tool;
            end
        }
        Procedure::Focus => {
            let p = FocusParams {
                method: if job.method == Method::Paper {
                    crate::backend::focus::FocusMethod::Paper
                } else {
                    crate::backend::focus::FocusMethod::Best
                },
                ..FocusParams::default()
            };
            RunEnd::of(
                counted_on_sim(
                    sc.clone(),
                    ToolKind::Laser,
                    |l| l.focus_start,
                    "focus start pose",
                    |cell, ctx| calibrate_focus(cell, ctx, &p),
                ),
                |_| Outcome::Ok,
            )
        }
        _ => {
            // With the tool the TCP calibration gave, as `calibrate-timing
            // --sensor-tool` runs.
            let counted = timing_on_sim(
                cal.apply(sc),
                &crate::backend::timing_cal::TimingParams::default(),
            );
            let clock = counted.0.as_ref().ok().map(|r| r.clock);
            let mut end = RunEnd::of(counted, |_| Outcome::Ok);
            end.calibrated.clock = clock;
            end
        }
    }
}
