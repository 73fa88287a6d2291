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
//!
//! This module holds the fault kinds, what a run and a campaign report, and
//! the campaign's loop; `run` is one run of the stand-in procedure, `teach`
//! one seam teach, and `judge` what both are judged by.

mod judge;
mod program;
mod run;
mod teach;

pub use program::run_one_over_program;
pub use run::run_one;
pub use teach::{TeachRun, run_teach_one};

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::serial::LinkTimings;
use crate::sim::Scenario;
use crate::sim::device::Faults;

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

impl CampaignRun {
    /// A run of `kind` with `seed` and its faults `spec`, before anything
    /// happened: recovered until judged otherwise.
    pub(super) fn start(kind: FaultKind, seed: u64, faults: String) -> Self {
        Self {
            kind,
            seed,
            faults,
            outcome: RunOutcome::Recovered,
            robot_stopped: false,
            max_executions: 0,
            journal_intact: false,
            moves_ok: 0,
            motions_started: 0,
            struck: false,
            duration_s: 0.0,
        }
    }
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
