//! Fault campaigns: many seeded runs of a short procedure over a real pty
//! against the simulated controller, one fault kind at a time, each run
//! judged on what must hold whatever the line does:
//!
//! - it ends either recovered or with a *clear* error (a typed cell error;
//!   a link error that names the port last);
//! - the robot ends stopped (no motion running on the controller);
//! - no motion command was executed twice (counted on the controller);
//! - the journal is intact: every move the PC saw succeed was executed,
//!   once, in that order, by the controller.
//!
//! The procedure stands in for the calibration and teaching procedures
//! (which run the same device calls): go to the calibration seam, center on
//! it (`center_on_seam`), then step along it reading the sensor. The tests
//! run a few seeds per kind; `seampilot sim-device --campaign N` runs many
//! and gives the numbers in `docs/reliability.md`.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{DeviceConfig, Faults, pty_cell};
use crate::backend::cell::{Cell, ToolKind};
use crate::backend::center::{CenterParams, center_on_seam};
use crate::backend::devices::{DeviceError, MoveReport, MoveRequest, Robot, RobotState};
use crate::backend::procedure::{During, ProcedureError, RecordingContext, run_safely};
use crate::geometry::{Location, RobotModel};
use crate::serial::LinkTimings;
use crate::sim::scenario::{Noise, NoisePreset};
use crate::sim::{Scenario, SimCell, TimeMode, lock};

/// The fault kinds of `--fault`, one per campaign.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// `corrupt=P`.
    Corrupt,
    /// `drop=P`.
    Drop,
    /// `delay-ms=N`.
    Delay,
    /// `disconnect-after=N` (with `outage-ms`).
    Disconnect,
    /// `estop-at-s=T`.
    EStop,
    /// `enable-off-at-s=T`.
    EnableOff,
}

impl FaultKind {
    /// Every kind.
    pub const ALL: [Self; 6] = [
        Self::Corrupt,
        Self::Drop,
        Self::Delay,
        Self::Disconnect,
        Self::EStop,
        Self::EnableOff,
    ];

    /// The `--fault` name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Corrupt => "corrupt",
            Self::Drop => "drop",
            Self::Delay => "delay-ms",
            Self::Disconnect => "disconnect-after",
            Self::EStop => "estop-at-s",
            Self::EnableOff => "enable-off-at-s",
        }
    }

    /// The faults of run `seed`, drawn from that seed, and their `--fault` spelling.
    #[must_use]
    pub fn draw(self, seed: u64) -> (Faults, String) {
        // Each kind its own streams, so `corrupt` and `drop` runs of one
        // seed do not hit the same lines.
        let seed = seed ^ ((self as u64 + 1) << 40);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xFA17);
        let mut f = Faults {
            seed,
            ..Faults::default()
        };
        let spec = match self {
            Self::Corrupt => {
                f.corrupt = 0.02;
                "corrupt=0.02".to_owned()
            }
            Self::Drop => {
                f.drop = 0.02;
                "drop=0.02".to_owned()
            }
            Self::Delay => {
                f.delay_ms = rng.random_range(0..=250);
                format!("delay-ms={}", f.delay_ms)
            }
            Self::Disconnect => {
                // The procedure sends about 40 commands (heartbeats included).
                let after = rng.random_range(5..=35);
                f.disconnect_after = Some(after);
                f.outage_ms = rng.random_range(100..=1000);
                format!("disconnect-after={after} outage-ms={}", f.outage_ms)
            }
            // The procedure takes about 0.35 s.
            Self::EStop => {
                let t = rng.random_range(0.02..0.35);
                f.estop_at_s = Some(t);
                format!("estop-at-s={t:.3}")
            }
            Self::EnableOff => {
                let t = rng.random_range(0.02..0.35);
                f.enable_off_at_s = Some(t);
                format!("enable-off-at-s={t:.3}")
            }
        };
        (f, format!("{spec} seed={seed}"))
    }
}

/// How one run ended.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    /// The procedure completed despite the fault.
    Recovered,
    /// It ended with a clear error (its category and message).
    ClearError {
        /// A short category (`timeout`, `disconnected`, `e-stop`, …).
        category: String,
        /// The message.
        message: String,
    },
    /// It ended with an error that does not say clearly what failed.
    UnclearError {
        /// The message.
        message: String,
    },
}

/// One seeded run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignRun {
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
    /// Every move the PC saw succeed was executed once, in order.
    pub journal_intact: bool,
    /// Moves the PC saw succeed.
    pub moves_ok: usize,
    /// Motions the controller started.
    pub motions_started: usize,
    /// Did the fault strike before the procedure ended (a line corrupted,
    /// dropped or delayed, the outage begun, the E-stop pressed, the enable
    /// released)?
    pub struck: bool,
    /// Wall time of the procedure (s).
    pub duration_s: f64,
}

/// The runs of one fault kind, counted.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CampaignSummary {
    /// The fault kind's `--fault` name.
    pub kind: String,
    /// Runs.
    pub runs: usize,
    /// Runs in which the fault struck before the procedure ended.
    pub struck: usize,
    /// Completed despite the fault.
    pub recovered: usize,
    /// Ended with a clear error.
    pub clear_errors: usize,
    /// Ended with an unclear error (must be 0).
    pub unclear_errors: usize,
    /// Robot stopped at the end (must equal `runs`).
    pub robot_stopped: usize,
    /// Runs in which some motion was executed twice (must be 0).
    pub executed_twice: usize,
    /// Runs with the journal intact (must equal `runs`).
    pub journal_intact: usize,
    /// Clear errors by category.
    pub errors: BTreeMap<String, usize>,
}

impl CampaignSummary {
    /// Count `runs` (all of one kind).
    #[must_use]
    pub fn of(kind: FaultKind, runs: &[CampaignRun]) -> Self {
        let mut s = Self {
            kind: kind.name().to_owned(),
            runs: runs.len(),
            ..Self::default()
        };
        for r in runs {
            match &r.outcome {
                RunOutcome::Recovered => s.recovered += 1,
                RunOutcome::ClearError { category, .. } => {
                    s.clear_errors += 1;
                    *s.errors.entry(category.clone()).or_insert(0) += 1;
                }
                RunOutcome::UnclearError { .. } => s.unclear_errors += 1,
            }
            s.struck += usize::from(r.struck);
            s.robot_stopped += usize::from(r.robot_stopped);
            s.executed_twice += usize::from(r.max_executions > 1);
            s.journal_intact += usize::from(r.journal_intact);
        }
        s
    }

    /// Did every run satisfy what must hold?
    #[must_use]
    pub fn all_hold(&self) -> bool {
        self.unclear_errors == 0
            && self.robot_stopped == self.runs
            && self.executed_twice == 0
            && self.journal_intact == self.runs
    }
}

/// Records the target of every move that succeeded: the PC's journal.
struct Journaled {
    inner: Box<dyn Robot>,
    done: Arc<Mutex<Vec<Location>>>,
}

impl Robot for Journaled {
    fn model(&self) -> &RobotModel {
        self.inner.model()
    }
    fn move_to(&mut self, req: &MoveRequest) -> Result<MoveReport, DeviceError> {
        let r = self.inner.move_to(req)?;
        lock(&self.done).push(req.target);
        Ok(r)
    }
    fn check_move(&mut self, req: &MoveRequest) -> Result<(), DeviceError> {
        self.inner.check_move(req)
    }
    fn state(&mut self) -> Result<RobotState, DeviceError> {
        self.inner.state()
    }
    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError> {
        self.inner.set_tool(tool)
    }
    fn stop(&mut self) -> Result<(), DeviceError> {
        self.inner.stop()
    }
}

/// The link timings of the campaigns (shorter than the defaults, so a run
/// takes well under a second).
#[must_use]
pub fn campaign_timings() -> LinkTimings {
    LinkTimings {
        reply_timeout_s: 0.15,
        retries: 2,
        motion_poll_s: 0.3,
        stop_timeout_s: 1.0,
        sample_timeout_s: 0.2,
        stream_rate_hz: Some(1000.0),
        ..LinkTimings::default()
    }
}

/// The stand-in procedure: to the calibration seam, center on it, step along it.
fn procedure(cell: &mut Cell) -> Result<(), ProcedureError> {
    let start = cell
        .layout
        .calibration_start
        .ok_or_else(|| ProcedureError::Invalid("the scenario has no calibration seam".into()))?;
    let off = start * Location::translation(2.0, 1.5, -3.0) * Location::rx(5.0);
    crate::backend::motion::position_tool(cell, ToolKind::Sensor, off)
        .during("moving the sensor over the calibration seam")?;
    let stop = cell.stop.clone();
    let mut ctx = RecordingContext::quiet(stop);
    let params = CenterParams {
        samples: 4,
        ..CenterParams::default()
    };
    let c = center_on_seam(cell, &mut ctx, &params)?;
    let mut loc = c.location;
    for k in 0..6 {
        loc = loc * Location::translation(5.0, 0.0, 0.0);
        cell.robot
            .move_to(&MoveRequest::linear(loc, 50.0))
            .during(&format!("stepping along the seam ({k})"))?;
        let r = cell.sensor.read_averaged(4).during("reading the sensor")?;
        if !r.is_valid() {
            return Err(ProcedureError::SeamLost {
                during: format!("at step {k}"),
            });
        }
    }
    Ok(())
}

/// Sort a procedure's error into a clear category, or `None` if it is not clear.
fn classify(e: &ProcedureError, port: &str) -> Option<&'static str> {
    match e {
        ProcedureError::Device { source, .. } => classify_device(source, port),
        ProcedureError::Stopped => Some("stopped"),
        ProcedureError::SeamLost { .. } => Some("seam lost"),
        _ => None,
    }
}

/// A device error is clear when it is a typed cell state (E-stop, not
/// enabled, fault, stopped) or a link error whose message ends with the port.
fn classify_device(e: &DeviceError, port: &str) -> Option<&'static str> {
    let names_port = e.to_string().ends_with(port);
    match e {
        DeviceError::Timeout { .. } if names_port => Some("timeout"),
        DeviceError::Disconnected { .. } if names_port => Some("disconnected"),
        DeviceError::Unavailable { .. } if names_port => Some("unavailable"),
        DeviceError::Protocol(_) if names_port => Some("protocol"),
        DeviceError::EStop => Some("e-stop"),
        DeviceError::NotEnabled => Some("not enabled"),
        DeviceError::Refused(crate::backend::guard::SafetyError::NotEnabled {
            estop: true,
            ..
        }) => Some("refused: e-stop"),
        DeviceError::Refused(crate::backend::guard::SafetyError::NotEnabled { .. }) => {
            Some("refused: not enabled")
        }
        DeviceError::Stopped => Some("stopped"),
        DeviceError::Fault(_) => Some("fault"),
        _ => None,
    }
}

/// Is `pc` (targets of the moves the PC saw succeed) a subsequence of the
/// motions the controller completed, each executed once?
fn journal_intact(pc: &[Location], device: &[super::MotionRecord]) -> bool {
    let mut it = device.iter().filter(|r| r.done == Some(true));
    pc.iter().all(|t| {
        // The controller got the target with four decimals.
        it.by_ref()
            .any(|r| Location::from_array(r.target).approx_eq(t, 1e-3, 1e-5))
    })
}

/// One seeded run of `kind` on `scenario` (its noise switched off, so every
/// failure is the fault's), the simulator on real time ten times faster than
/// the wall clock so that motions take long enough to be interrupted.
#[must_use]
pub fn run_one(scenario: &Scenario, kind: FaultKind, seed: u64) -> CampaignRun {
    let mut sc = scenario.clone();
    sc.noise = Noise::preset(NoisePreset::None);
    sc.seed = seed;
    let (faults, spec) = kind.draw(seed);
    let sim = SimCell::new(sc, TimeMode::Real { speed: 10.0 });
    let cfg = DeviceConfig {
        faults,
        ..DeviceConfig::default()
    };
    let done = Arc::new(Mutex::new(Vec::new()));
    let mut run = CampaignRun {
        kind,
        seed,
        faults: spec,
        outcome: RunOutcome::Recovered,
        robot_stopped: false,
        max_executions: 0,
        journal_intact: false,
        moves_ok: 0,
        motions_started: 0,
        struck: false,
        duration_s: 0.0,
    };
    let port_hint = "/dev/";
    let mut pc = match pty_cell(sim.clone(), cfg, campaign_timings()) {
        Ok(pc) => pc,
        Err(e) => {
            // The handshake failed: nothing moved.
            let message = e.to_string();
            run.outcome = match classify_device(&e, "") {
                Some(category) if message.contains(port_hint) => RunOutcome::ClearError {
                    category: format!("{category} (handshake)"),
                    message,
                },
                _ => RunOutcome::UnclearError { message },
            };
            run.robot_stopped = !sim.world().status.moving;
            run.journal_intact = true;
            run.struck = true;
            return run;
        }
    };
    let port = pc.device.port.clone();
    let Cell {
        robot,
        sensor,
        analyzer,
        laser,
        clock,
        stop,
        truth,
        layout,
        tools,
        mode,
    } = pc.cell;
    pc.cell = Cell {
        robot: Box::new(Journaled {
            inner: robot,
            done: Arc::clone(&done),
        }),
        sensor,
        analyzer,
        laser,
        clock,
        stop,
        truth,
        layout,
        tools,
        mode,
    };
    let mut ctx = RecordingContext::quiet(pc.cell.stop.clone());
    let t0 = Instant::now();
    let result = run_safely(&mut pc.cell, &mut ctx, |cell, _| procedure(cell));
    run.duration_s = t0.elapsed().as_secs_f64();
    run.struck = {
        let c = pc.device.counters();
        let st = pc.sim.world().status.clone();
        match kind {
            FaultKind::Corrupt => c.corrupted_in + c.corrupted_out > 0,
            FaultKind::Drop => c.dropped_in + c.dropped_out > 0,
            FaultKind::Delay => true,
            FaultKind::Disconnect => c.disconnects > 0,
            FaultKind::EStop => st.estop,
            FaultKind::EnableOff => !st.enabled,
        }
    };
    run.outcome = match result {
        Ok(()) => RunOutcome::Recovered,
        Err(e) => match classify(&e, &port) {
            Some(c) => RunOutcome::ClearError {
                category: c.to_owned(),
                message: e.to_string(),
            },
            None => RunOutcome::UnclearError {
                message: e.to_string(),
            },
        },
    };
    // The robot must come to rest by itself (STOP, or the controller's
    // watchdog when the line is dead) within the watchdog time and a margin.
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
    let c = pc.device.counters();
    let log = pc.device.motion_log();
    let pc_done = lock(&done).clone();
    run.max_executions = c.max_executions_per_motion;
    run.journal_intact = journal_intact(&pc_done, &log);
    run.moves_ok = pc_done.len();
    run.motions_started = log.len();
    run
}

/// `runs` seeded runs of each kind, seeds `seed0 ..`.
#[must_use]
pub fn campaign(
    scenario: &Scenario,
    kinds: &[FaultKind],
    runs: usize,
    seed0: u64,
) -> Vec<(CampaignSummary, Vec<CampaignRun>)> {
    kinds
        .iter()
        .map(|&kind| {
            let all: Vec<CampaignRun> = (0..runs as u64)
                .map(|i| run_one(scenario, kind, seed0 + i))
                .collect();
            (CampaignSummary::of(kind, &all), all)
        })
        .collect()
}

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
