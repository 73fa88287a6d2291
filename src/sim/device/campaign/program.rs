//! One run of the campaign's stand-in procedure against the controller
//! program itself (`assets/controller/seampilot.v2` in the V+ interpreter,
//! `crate::sim::vplus`) instead of the Rust emulator, judged the same way.
//!
//! The program runs in real time (the emulator's campaign runs 10× faster:
//! the scheduled faults come 10× later here). Lines lost and corrupted are
//! applied on the pty (`crate::sim::vplus_line`), the E-stop and the
//! enabling device through the simulator's inputs the program reads
//! (`SIG 1001`, `SIG 1002`). Delays and disconnects are not simulated over
//! the program: a run of those kinds is refused with the reason.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::judge::journal_intact;
use super::run::{journaled, outcome_of, procedure};
use super::{CampaignRun, FaultKind, RunOutcome, campaign_timings};
use crate::backend::procedure::{RecordingContext, run_safely};
use crate::geometry::Location;
use crate::sim::scenario::{Noise, NoisePreset};
use crate::sim::vplus::{VplusDeviceConfig, shipped_program, vplus_pty_cell};
use crate::sim::vplus_line::LineFaults;
use crate::sim::{Scenario, SimCell, TimeMode, lock};

/// The emulator's campaign runs its controller this much faster than real
/// time; its fault times are scaled by it here.
const EMULATOR_SPEED: f64 = 10.0;

/// [`super::run_one`] against the controller program.
///
/// # Errors
/// A fault kind not simulated over the program (delays, disconnects).
pub fn run_one_over_program(
    scenario: &Scenario,
    kind: FaultKind,
    seed: u64,
) -> Result<CampaignRun, String> {
    let (faults, spec) = kind.draw(seed);
    if matches!(kind, FaultKind::Delay | FaultKind::Disconnect) {
        return Err(format!(
            "{spec}: delays and disconnects are not simulated over the controller program"
        ));
    }
    let mut sc = scenario.clone();
    sc.noise = Noise::preset(NoisePreset::None);
    sc.seed = seed;
    let sim = SimCell::new(sc, TimeMode::Virtual);
    let cfg = VplusDeviceConfig {
        line_faults: LineFaults {
            corrupt: faults.corrupt,
            drop: faults.drop,
            seed: faults.seed,
        },
        ..VplusDeviceConfig::default()
    };
    let mut run = CampaignRun::start(kind, seed, spec);
    let mut pc = match vplus_pty_cell(sim.clone(), &shipped_program(), &cfg, campaign_timings()) {
        Ok(pc) => pc,
        Err(e) => {
            // The handshake failed: nothing moved.
            run.outcome = RunOutcome::ClearError {
                category: "handshake".into(),
                message: e.to_string(),
            };
            run.robot_stopped = !sim.world().status.moving;
            run.journal_intact = true;
            run.struck = true;
            return Ok(run);
        }
    };
    let port = pc.device.port.clone();
    let done = Arc::new(Mutex::new(Vec::<Location>::new()));
    pc.cell = journaled(pc.cell, &done);
    // The scheduled faults, on the simulator's inputs.
    let t0 = Instant::now();
    let at = |s: Option<f64>| s.map(|s| t0 + Duration::from_secs_f64(s * EMULATOR_SPEED));
    let (estop_at, enable_off_at) = (at(faults.estop_at_s), at(faults.enable_off_at_s));
    let scheduler = {
        let sim = sim.clone();
        let stop = pc.cell.stop.clone();
        std::thread::spawn(move || {
            let mut pending = (estop_at, enable_off_at);
            while pending.0.is_some() || pending.1.is_some() {
                let now = Instant::now();
                if pending.0.is_some_and(|t| now >= t) {
                    sim.set_estop(true);
                    pending.0 = None;
                }
                if pending.1.is_some_and(|t| now >= t) {
                    sim.set_enabled(false);
                    pending.1 = None;
                }
                if stop.is_raised() || now > t0 + Duration::from_mins(1) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
        })
    };
    let mut ctx = RecordingContext::quiet(pc.cell.stop.clone());
    let result = run_safely(&mut pc.cell, &mut ctx, |cell, _| procedure(cell));
    run.duration_s = t0.elapsed().as_secs_f64();
    let _ = scheduler.join();
    run.struck = {
        let (corrupted, dropped) = pc.device.line_faults.struck();
        let st = sim.world().status.clone();
        match kind {
            FaultKind::Corrupt => corrupted > 0,
            FaultKind::Drop => dropped > 0,
            FaultKind::EStop => st.estop,
            FaultKind::EnableOff => !st.enabled,
            FaultKind::Delay | FaultKind::Disconnect => false,
        }
    };
    run.outcome = outcome_of(result, &port);
    // The arm must come to rest by itself (STOP, or the program's watchdog
    // when the line is dead) within the watchdog time and a margin.
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        let idle =
            !sim.world().status.moving && lock(&pc.device.motions).iter().all(|r| r.done.is_some());
        if idle || Instant::now() > deadline {
            run.robot_stopped = idle;
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let log = lock(&pc.device.motions).clone();
    let pc_done = lock(&done).clone();
    // A motion started twice is the same target started again: the
    // procedure's moves all go somewhere new.
    run.max_executions = log
        .iter()
        .map(|r| {
            log.iter()
                .filter(|o| {
                    Location::from_array(o.target).approx_eq(
                        &Location::from_array(r.target),
                        1e-3,
                        1e-5,
                    )
                })
                .count()
        })
        .max()
        .map_or(0, |n| u32::try_from(n).unwrap_or(u32::MAX));
    run.journal_intact = journal_intact(&pc_done, &log);
    run.moves_ok = pc_done.len();
    run.motions_started = log.len();
    Ok(run)
}
