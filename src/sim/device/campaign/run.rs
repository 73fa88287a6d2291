//! One seeded run of the stand-in procedure under a fault: the PC's journal
//! recorder, the procedure, and the run judged on what must hold.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::judge::{classify, classify_device, journal_intact};
use super::{CampaignRun, FaultKind, RunOutcome, campaign_timings};
use crate::backend::cell::{Cell, ToolKind};
use crate::backend::center::{CenterParams, center_on_seam};
use crate::backend::devices::{DeviceError, MoveReport, MoveRequest, Robot, RobotState};
use crate::backend::procedure::{During, ProcedureError, RecordingContext, run_safely};
use crate::geometry::{Location, RobotModel};
use crate::sim::device::{DeviceConfig, pty_cell};
use crate::sim::scenario::{Noise, NoisePreset};
use crate::sim::{Scenario, SimCell, TimeMode, lock};

/// Records the target of every move that succeeded: the PC's journal.
pub(super) struct Journaled {
    pub(super) inner: Box<dyn Robot>,
    pub(super) done: Arc<Mutex<Vec<Location>>>,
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
    fn guard_limits(&self) -> Option<&crate::model::cell::SafetyLimits> {
        self.inner.guard_limits()
    }
    fn line_delay_s(&self) -> f64 {
        self.inner.line_delay_s()
    }
    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError> {
        self.inner.set_tool(tool)
    }
    fn stop(&mut self) -> Result<(), DeviceError> {
        self.inner.stop()
    }
}

/// `cell` with its robot journaled: each move that succeeds is added to `done`.
pub(super) fn journaled(cell: Cell, done: &Arc<Mutex<Vec<Location>>>) -> Cell {
    Cell {
        robot: Box::new(Journaled {
            inner: cell.robot,
            done: Arc::clone(done),
        }),
        ..cell
    }
}

/// A run's outcome from its procedure's result.
pub(super) fn outcome_of(result: Result<(), ProcedureError>, port: &str) -> RunOutcome {
    match result {
        Ok(()) => RunOutcome::Recovered,
        Err(e) => match classify(&e, port) {
            Some(c) => RunOutcome::ClearError {
                category: c.to_owned(),
                message: e.to_string(),
            },
            None => RunOutcome::UnclearError {
                message: e.to_string(),
            },
        },
    }
}

/// The stand-in procedure: to the calibration seam, center on it, step along it.
pub(super) fn procedure(cell: &mut Cell) -> Result<(), ProcedureError> {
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
    let mut run = CampaignRun::start(kind, seed, spec);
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
    pc.cell = journaled(pc.cell, &done);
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
    run.outcome = outcome_of(result, &port);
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
