//! The seam-teach campaign: one seeded teach over a pty under a fault, and
//! the journal it left judged against the true seam.

use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::judge::{classify, classify_device};
use super::{FaultKind, RunOutcome, campaign_timings};
use crate::backend::cell::ToolKind;
use crate::backend::procedure::{During, ProcedureError, RecordingContext, run_safely};
use crate::sim::device::{DeviceConfig, pty_cell};
use crate::sim::scenario::{Noise, NoisePreset};
use crate::sim::{Scenario, SimCell, TimeMode};

/// One seeded seam teach under a fault, judged on the taught journal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeachRun {
    /// The fault kind.
    pub kind: FaultKind,
    /// The run's seed.
    pub seed: u64,
    /// The faults as `--fault` items.
    pub faults: String,
    /// How it ended.
    pub outcome: RunOutcome,
    /// No motion running on the controller at the end.
    pub robot_stopped: bool,
    /// The most executions of one motion command on the controller.
    pub max_executions: u32,
    /// Locations in the journal on disk.
    pub journalled: usize,
    /// The journal is intact (see [`run_teach_one`]); otherwise why not.
    pub journal_problem: Option<String>,
    /// Wall time of the run (s).
    pub duration_s: f64,
}

impl TeachRun {
    /// Did everything that must hold, hold?
    #[must_use]
    pub fn holds(&self) -> bool {
        !matches!(self.outcome, RunOutcome::UnclearError { .. })
            && self.robot_stopped
            && self.max_executions <= 1
            && self.journal_problem.is_none()
    }
}

/// How far a taught location may lie from the true seam, without noise and
/// with the true sensor tool (mm): the wire's quantization and the
/// centering's tolerance, well below a reading gone wrong.
const ON_SEAM_MM: f64 = 0.05;

/// Judge the journal a teach left at `path` against what the teach
/// returned: it reads back without a warning (every line whole, every CRC
/// right); it ends with an end record exactly when the teach ended normally,
/// and then holds exactly the locations the report has; every location in it
/// lies on the true seam (none was computed from a reading corrupted on the
/// line, nor stored for a move that failed).
fn judge_journal(
    path: &std::path::Path,
    result: &Result<crate::backend::teach::TeachReport, ProcedureError>,
    truth: &dyn crate::backend::cell::GroundTruth,
) -> (usize, Option<String>) {
    use crate::backend::teach::journal;
    if !path.exists() {
        // Removed by the teach when nothing was taught (centering failed).
        return match result {
            Err(_) => (0, None),
            Ok(_) => (0, Some("a completed teach left no journal".into())),
        };
    }
    let rec = match journal::recover(path) {
        Ok(r) => r,
        Err(e) => return (0, Some(format!("unreadable: {e}"))),
    };
    let n = rec.points.len();
    if !rec.warnings.is_empty() {
        return (n, Some(format!("warnings: {:?}", rec.warnings)));
    }
    for (i, p) in rec.points.iter().enumerate() {
        if p.index != i {
            return (n, Some(format!("location {i} has index {}", p.index)));
        }
        let d = truth
            .nearest_seam(&p.location.position())
            .map_or(f64::INFINITY, |s| s.distance_mm);
        if !(d < ON_SEAM_MM) {
            return (n, Some(format!("location {i} is {d:.3} mm off the seam")));
        }
    }
    match (result, &rec.end) {
        (Ok(r), Some(_)) => {
            let same = r.raw.len() == n
                && r.raw
                    .iter()
                    .zip(&rec.points)
                    .all(|(a, b)| a.location.approx_eq(&b.location, 1e-9, 1e-12));
            (
                n,
                (!same).then(|| format!("{n} journalled, {} taught", r.raw.len())),
            )
        }
        (Ok(_), None) => (n, Some("a completed teach left no end record".into())),
        (Err(_), Some(e)) => (
            n,
            Some(format!(
                "a failed teach wrote an end record ({:?})",
                e.reason
            )),
        ),
        (Err(_), None) => (n, None),
    }
}

/// One seeded seam teach (best method, Δ = 1 mm, 6 mm of the paper
/// scenario's seam, the true sensor tool, no noise) over a pty under `kind`,
/// with its journal at `journal`: the robot stopped, no motion executed
/// twice, a clear error or a completed teach, and the journal intact
/// ([`judge_journal`]).
#[must_use]
pub fn run_teach_one(
    scenario: &Scenario,
    kind: FaultKind,
    seed: u64,
    journal: &std::path::Path,
) -> TeachRun {
    use crate::backend::teach::{TeachParams, teach};
    let mut sc = scenario.clone();
    sc.noise = Noise::preset(NoisePreset::None);
    sc.seed = seed;
    let (faults, spec) = kind.draw(seed);
    let sim = SimCell::new(sc, TimeMode::Real { speed: 10.0 });
    let truth = crate::sim::SimTruth {
        world: Arc::clone(&sim.world),
    };
    let cfg = DeviceConfig {
        faults,
        ..DeviceConfig::default()
    };
    let mut run = TeachRun {
        kind,
        seed,
        faults: spec,
        outcome: RunOutcome::Recovered,
        robot_stopped: false,
        max_executions: 0,
        journalled: 0,
        journal_problem: None,
        duration_s: 0.0,
    };
    let t0 = Instant::now();
    let _ = std::fs::remove_file(journal);
    let mut pc = match pty_cell(sim.clone(), cfg, campaign_timings()) {
        Ok(pc) => pc,
        Err(e) => {
            let message = e.to_string();
            run.outcome = match classify_device(&e, "") {
                Some(category) if message.contains("/dev/") => RunOutcome::ClearError {
                    category: format!("{category} (handshake)"),
                    message,
                },
                _ => RunOutcome::UnclearError { message },
            };
            run.robot_stopped = !sim.world().status.moving;
            run.journal_problem = journal
                .exists()
                .then(|| "a journal before anything was taught".to_owned());
            return run;
        }
    };
    let port = pc.device.port.clone();
    pc.cell.tools.sensor = crate::backend::cell::GroundTruth::true_sensor_tool(&truth);
    let p = TeachParams {
        max_length_mm: 6.0,
        journal: Some(journal.to_owned()),
        ..TeachParams::best(1.0)
    };
    let mut ctx = RecordingContext::quiet(pc.cell.stop.clone());
    let result = run_safely(&mut pc.cell, &mut ctx, |cell, ctx| {
        let start = cell
            .layout
            .teach_start
            .ok_or_else(|| ProcedureError::Invalid("the scenario has no teach start".into()))?;
        crate::backend::motion::position_tool(cell, ToolKind::Sensor, start)
            .during("moving the sensor to the teach start")?;
        teach(cell, ctx, &p)
    });
    run.outcome = match &result {
        Ok(_) => RunOutcome::Recovered,
        Err(e) => match classify(e, &port) {
            Some(c) => RunOutcome::ClearError {
                category: c.to_owned(),
                message: e.to_string(),
            },
            None => RunOutcome::UnclearError {
                message: e.to_string(),
            },
        },
    };
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        let c = pc.device.counters();
        let idle =
            c.motions_started == c.motions_done + c.motions_failed && !pc.sim.world().status.moving;
        if idle || Instant::now() > deadline {
            run.robot_stopped = idle;
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    run.max_executions = pc.device.counters().max_executions_per_motion;
    let (n, problem) = judge_journal(journal, &result, &truth);
    run.journalled = n;
    run.journal_problem = problem;
    run.duration_s = t0.elapsed().as_secs_f64();
    run
}
