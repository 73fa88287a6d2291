//! `seampilot workspace-sweep`: the procedures run at placements nobody chose.
//!
//! Two volumes ([`volume`]):
//!
//! - **The whole reach, the whole cell** (`--volume full`, the default): the
//!   calibration plates, the beam analyzer and the seam to teach each at its
//!   own seeded random placement over the RX90's reach, all in the one
//!   scenario, the paper's noise by default. Every procedure runs at every
//!   placement on a fresh simulated cell of that scenario, and so can be
//!   hindered by the other parts.
//! - **The front box** (`--volume front`, and what `--random`/`--sample`
//!   draw over): the old sweep — one part, a grid or uniform draws over the
//!   front of the table, no tilt, noise off unless asked.
//!
//! Each run is classified ([`runs`]) as ok, refused up front (before the
//! robot's first motion, counted by the simulated controller), edge of reach
//! (teaching), or failed part way; independently the placement is judged
//! comfortable or not ([`comfort`]). Every scenario a run used is the text
//! [`Scenario::to_toml`] wrote, read back; a failure's text is kept in a
//! folder with the command that reruns it ([`report`]).

mod comfort;
mod report;
mod runs;
pub mod volume;

use std::path::PathBuf;

use anyhow::{anyhow, bail};
use serde::Serialize;

pub use report::{SweepArgs, keep_failure, reproduce_commands, run};
pub use runs::{Calibrated, Outcome, RunEnd, classify};
pub use volume::{CellPlacement, FULL_VOLUME, PartPose, VolumeBounds};

use crate::sim::Scenario;
use crate::sim::scenario::{Noise, NoisePreset};

/// A procedure of the sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Procedure {
    /// Sensor TCP calibration on the plates.
    Tcp,
    /// Laser-focus calibration on the analyzer.
    Focus,
    /// The sensor clock's calibration, crossing the plates' seam on the move.
    Timing,
    /// Teaching the seam.
    Teach,
    /// Replaying what was just taught there.
    Replay,
}

/// A method of a procedure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The paper's.
    Paper,
    /// The best (least squares; teach: prediction, adaptive Δ, smoothing).
    Best,
    /// Teaching on the move; a replay on the move of what it taught.
    Move,
}

/// One procedure with one method: a column of the sweep's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Job {
    /// The procedure.
    pub procedure: Procedure,
    /// The method (the timing calibration has one: `best`).
    pub method: Method,
}

impl Job {
    /// Every job of `--procedure all`, in the table's order.
    pub const ALL: [Job; 9] = [
        Job::new(Procedure::Tcp, Method::Paper),
        Job::new(Procedure::Tcp, Method::Best),
        Job::new(Procedure::Focus, Method::Paper),
        Job::new(Procedure::Focus, Method::Best),
        Job::new(Procedure::Timing, Method::Best),
        Job::new(Procedure::Teach, Method::Best),
        Job::new(Procedure::Teach, Method::Move),
        Job::new(Procedure::Replay, Method::Best),
        Job::new(Procedure::Replay, Method::Move),
    ];

    const fn new(procedure: Procedure, method: Method) -> Self {
        Self { procedure, method }
    }

    /// The jobs of `--procedure P --method M` (`all`: every job).
    ///
    /// # Errors
    /// An unknown procedure or a method the procedure does not have.
    pub fn parse(procedure: &str, method: &str) -> anyhow::Result<Vec<Self>> {
        let p = match procedure {
            "all" => return Ok(Self::ALL.to_vec()),
            "tcp" => Procedure::Tcp,
            "focus" => Procedure::Focus,
            "timing" => Procedure::Timing,
            "teach" => Procedure::Teach,
            "replay" => Procedure::Replay,
            other => {
                bail!("--procedure must be tcp, focus, timing, teach, replay or all, not {other:?}")
            }
        };
        let m = match (p, method) {
            (Procedure::Timing, _) | (_, "best") => Method::Best,
            (_, "paper") => Method::Paper,
            (Procedure::Teach | Procedure::Replay, "move") => Method::Move,
            (_, other) => bail!("--method {other:?} does not apply to {procedure}"),
        };
        Ok(vec![Self::new(p, m)])
    }

    /// `tcp`, `focus`, …
    #[must_use]
    pub fn procedure_name(&self) -> &'static str {
        match self.procedure {
            Procedure::Tcp => "tcp",
            Procedure::Focus => "focus",
            Procedure::Timing => "timing",
            Procedure::Teach => "teach",
            Procedure::Replay => "replay",
        }
    }

    /// `paper`, `best`, `move` (`clock` for the timing calibration).
    #[must_use]
    pub fn method_name(&self) -> &'static str {
        match (self.procedure, self.method) {
            (Procedure::Timing, _) => "clock",
            (_, Method::Paper) => "paper",
            (_, Method::Best) => "best",
            (_, Method::Move) => "move",
        }
    }
}

/// The noise the runs see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum NoiseChoice {
    /// Exact geometry: planning only.
    None,
    /// The paper's error model (robot 50 µm, sensor 40 µm, ρ 3°).
    Paper,
    /// Whatever the scenario file says.
    Scenario,
}

/// Where the placements come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Placements {
    /// The whole reach, the whole cell: this many seeded draws.
    Full(usize),
    /// The front grid (144 placements), or a seeded sample of this many of it.
    FrontGrid(Option<usize>),
    /// This many seeded uniform draws over the front box.
    FrontRandom(usize),
}

/// What to sweep.
#[derive(Clone, Debug)]
pub struct SweepConfig {
    /// The placements.
    pub placements: Placements,
    /// The procedures and methods run at each.
    pub jobs: Vec<Job>,
    /// The noise.
    pub noise: NoiseChoice,
    /// Seed of the placements (and of each placement's scenario seed).
    pub seed: u64,
    /// Run only placement K (0-based) of the same seeded sweep.
    pub only: Option<usize>,
    /// Write each failure's scenario (and a replay's path) here.
    pub keep: Option<PathBuf>,
    /// A line on stderr per placement.
    pub progress: bool,
}

/// A placement, as the JSON shows it.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum PlacementInfo {
    /// The front box: `[x, y, z, yaw]` of the one part (mm, deg).
    Front([f64; 4]),
    /// The whole cell.
    Cell(CellPlacement),
}

/// One run and what came of it.
#[derive(Clone, Debug, Serialize)]
pub struct PlacementResult {
    /// The placement's number in the sweep (0-based; `--only K` reruns it).
    pub run: usize,
    /// Where the parts were.
    pub placement: PlacementInfo,
    /// Is the placement comfortable for this procedure?
    pub comfortable: bool,
    /// `ok`, `refused`, `edge of reach`, `failed` or `no path`.
    pub outcome: &'static str,
    /// Refused by the operator's positioning, not by the procedure.
    pub refused_at_start: bool,
    /// The cause of a refusal or failure.
    pub cause: Option<String>,
    /// Robot moves during the procedure.
    pub moves: usize,
    /// A replay that visited every location: did its verdict pass?
    pub verdict_pass: Option<bool>,
    /// A failure: the commands that rerun it from the kept files.
    pub reproduce: Option<Vec<String>>,
}

/// One job's summary over the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepSummary {
    /// The procedure.
    pub procedure: String,
    /// The method.
    pub method: String,
    /// Placements run.
    pub placements: usize,
    /// Finished.
    pub ok: usize,
    /// Refused before the robot's first motion (both kinds).
    pub refused: usize,
    /// Of them: the operator could not put the tool at the start pose.
    pub refused_at_start: usize,
    /// Teaching stopped where the seam leaves the arm's reach.
    pub edge_of_reach: usize,
    /// Stopped part way.
    pub failed: usize,
    /// Replays with nothing to replay.
    pub no_path: usize,
    /// Comfortable placements.
    pub comfortable: usize,
    /// Comfortable and ok.
    pub comfortable_ok: usize,
    /// Replays that visited every location with a failing verdict.
    pub verdict_failed: usize,
    /// Failures by cause (the cause's first words).
    pub failures_by_cause: Vec<(String, usize)>,
    /// Every run.
    pub results: Vec<PlacementResult>,
}

/// The whole sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepReport {
    /// `full` or `front`.
    pub volume: &'static str,
    /// The noise.
    pub noise: NoiseChoice,
    /// The seed.
    pub seed: u64,
    /// The volume's bounds (the whole reach).
    pub bounds: Option<VolumeBounds>,
    /// Where the failures' files are.
    pub keep: Option<String>,
    /// Per job.
    pub sweeps: Vec<SweepSummary>,
}

/// The base scenario with the noise asked for.
fn with_noise(sc: &Scenario, noise: NoiseChoice) -> Scenario {
    let mut s = sc.clone();
    match noise {
        NoiseChoice::None => s.noise = Noise::preset(NoisePreset::None),
        NoiseChoice::Paper => s.noise = Noise::preset(NoisePreset::Paper),
        NoiseChoice::Scenario => {}
    }
    s
}

/// The scenario a run uses: `placed` written as scenario text and read
/// back, with the text (what a kept file holds, to the last digit).
///
/// # Errors
/// The scenario cannot be written, or its text is refused on reading (a
/// placement the scenario's checks refuse).
pub fn as_written(placed: &Scenario) -> anyhow::Result<(Scenario, String)> {
    let text = placed.to_toml()?;
    let sc = Scenario::from_str_at(&text, "workspace-sweep placement", None)?;
    Ok((sc, text))
}

/// The placements of the sweep, in order, for every job alike.
fn placements(base: &Scenario, cfg: &SweepConfig) -> anyhow::Result<Vec<PlacementInfo>> {
    use rand::{Rng, SeedableRng};
    let n_needed = |n: usize| cfg.only.map_or(n, |k| (k + 1).min(n));
    Ok(match cfg.placements {
        Placements::Full(n) => volume::draw_cell(base, &FULL_VOLUME, n_needed(n), cfg.seed)?
            .into_iter()
            .map(PlacementInfo::Cell)
            .collect(),
        Placements::FrontRandom(n) => volume::random_placements(n, cfg.seed)
            .into_iter()
            .map(PlacementInfo::Front)
            .collect(),
        Placements::FrontGrid(sample) => {
            let mut g = volume::grid();
            if let Some(n) = sample {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(cfg.seed);
                // A seeded partial shuffle: the first n of a random order.
                for i in 0..n.min(g.len()) {
                    let j = rng.random_range(i..g.len());
                    g.swap(i, j);
                }
                g.truncate(n);
            }
            g.into_iter().map(PlacementInfo::Front).collect()
        }
    })
}

/// The placed scenario of one job at one placement.
fn placed(base: &Scenario, at: &PlacementInfo, job: Job) -> anyhow::Result<Scenario> {
    use volume::FrontPart;
    match at {
        PlacementInfo::Cell(p) => volume::placed_cell(base, p),
        PlacementInfo::Front(p) => {
            let part = match job.procedure {
                Procedure::Tcp | Procedure::Timing => FrontPart::Plates,
                Procedure::Focus => FrontPart::Analyzer,
                Procedure::Teach | Procedure::Replay => FrontPart::Seam,
            };
            volume::placed_front(base, part, *p)
        }
    }
}

/// Run every job of `cfg` at every placement of `base` (see the module's
/// words).
///
/// # Errors
/// A scenario without the parts, a placement that cannot be written or read
/// back, `--only` beyond the sweep, a failure's file that cannot be written.
pub fn sweep(base: &Scenario, cfg: &SweepConfig) -> anyhow::Result<SweepReport> {
    if cfg.jobs.is_empty() {
        bail!("nothing to sweep: no procedure");
    }
    let base = with_noise(base, cfg.noise);
    let all = placements(&base, cfg)?;
    let chosen: Vec<(usize, &PlacementInfo)> = match cfg.only {
        Some(k) => vec![(
            k,
            all.get(k)
                .ok_or_else(|| anyhow!("--only {k}: the sweep has {} placements", all.len()))?,
        )],
        None => all.iter().enumerate().collect(),
    };
    let whole_reach = matches!(cfg.placements, Placements::Full(_));
    // Where a placement's own calibrations are refused (its plates out of
    // reach), the tool and the clock are still the cell's: calibrated where
    // the scenario itself puts the plates, once.
    let mut elsewhere: Option<Calibrated> = None;
    let mut results: Vec<Vec<PlacementResult>> = vec![Vec::new(); cfg.jobs.len()];
    for (k, at) in chosen {
        let mut taught: Vec<(Method, Option<crate::backend::teach::TeachReport>)> = Vec::new();
        let mut cal = Calibrated::default();
        for (j, &job) in cfg.jobs.iter().enumerate() {
            let raw = placed(&base, at, job)?;
            let (sc, text) = match as_written(&raw) {
                Ok(written) => written,
                // The front box's grid reaches where the scenario file's
                // checks refuse a part (the old sweep placed it regardless):
                // no cell can be set up there, so nothing runs.
                Err(e) if !whole_reach => {
                    results[j].push(PlacementResult {
                        run: k,
                        placement: at.clone(),
                        comfortable: comfort::comfortable(&raw, job, whole_reach),
                        outcome: "refused",
                        refused_at_start: true,
                        cause: Some(format!("the scenario's placement check: {e}")),
                        moves: 0,
                        verdict_pass: None,
                        reproduce: None,
                    });
                    continue;
                }
                Err(e) => return Err(e),
            };
            let comfortable = comfort::comfortable(&sc, job, whole_reach);
            if matches!(job.procedure, Procedure::Teach | Procedure::Replay) {
                cal = calibrations_before(&sc, &cfg.jobs, cal);
                if cal.sensor_tool.is_none() || cal.clock.is_none() {
                    let there = *elsewhere.get_or_insert_with(|| {
                        calibrations_before(&base, &[], Calibrated::default())
                    });
                    cal = there.and(cal);
                }
            }
            let end = run_job(&sc, job, &mut taught, &cal);
            cal = chain(cal, job, &end);
            // A replay that visited every location but failed its verdict
            // is kept as well: the path is the finding.
            let kept = matches!(end.outcome, Outcome::Failed(_)) || end.verdict_pass == Some(false);
            let reproduce = match &cfg.keep {
                Some(dir) if kept => {
                    // One file per placement of the whole cell (every job
                    // ran on it); one per job in the front box.
                    let stem = if whole_reach {
                        format!("seed{}-run{k:03}", cfg.seed)
                    } else {
                        format!("seed{}-run{k:03}-{}", cfg.seed, job.procedure_name())
                    };
                    let tool = match job.procedure {
                        Procedure::Teach | Procedure::Replay => cal.tool_file(&sc),
                        _ => None,
                    };
                    Some(report::keep_failure(
                        dir,
                        &stem,
                        job,
                        &text,
                        end.path.as_deref(),
                        tool.as_ref(),
                    )?)
                }
                _ => None,
            };
            results[j].push(PlacementResult {
                run: k,
                placement: at.clone(),
                comfortable,
                outcome: end.outcome.name(),
                refused_at_start: matches!(end.outcome, Outcome::Refused { at_start: true, .. }),
                cause: end.outcome.cause().map(str::to_owned),
                moves: end.moves,
                verdict_pass: end.verdict_pass,
                reproduce,
            });
        }
        if cfg.progress {
            report::progress_line(k, &cfg.jobs, &results);
        }
    }
    Ok(SweepReport {
        volume: if whole_reach { "full" } else { "front" },
        noise: cfg.noise,
        seed: cfg.seed,
        bounds: whole_reach.then_some(FULL_VOLUME),
        keep: cfg.keep.as_ref().map(|d| d.display().to_string()),
        sweeps: cfg
            .jobs
            .iter()
            .zip(results)
            .map(|(job, r)| summarise(*job, r))
            .collect(),
    })
}

/// Run one job at a placed scenario; a replay reuses (or makes) the teach
/// of its method at the same placement.
fn run_job(
    sc: &Scenario,
    job: Job,
    taught: &mut Vec<(Method, Option<crate::backend::teach::TeachReport>)>,
    cal: &Calibrated,
) -> RunEnd {
    match job.procedure {
        Procedure::Teach => {
            let (r, end) = runs::run_teach(sc, job.method, cal);
            taught.push((job.method, r));
            end
        }
        Procedure::Replay => {
            if !taught.iter().any(|(m, _)| *m == job.method) {
                let (r, _) = runs::run_teach(sc, job.method, cal);
                taught.push((job.method, r));
            }
            let r = taught
                .iter()
                .find(|(m, _)| *m == job.method)
                .and_then(|(_, r)| r.as_ref());
            runs::run_replay(sc, job.method, r, cal)
        }
        _ => runs::run_calibration(sc, job, cal),
    }
}

/// What `end` of `job` adds to the placement's calibrations: the best TCP
/// method's tool over the paper's, the clock.
fn chain(cal: Calibrated, job: Job, end: &RunEnd) -> Calibrated {
    let mut got = end.calibrated;
    if job.procedure == Procedure::Tcp && job.method != Method::Best && cal.sensor_tool.is_some() {
        got.sensor_tool = None;
    }
    cal.and(got)
}

/// A teach or replay swept without the calibrations before it: run them
/// first, uncounted, as an integrator would (the TCP by the best method,
/// then the clock with that tool), once per placement.
fn calibrations_before(sc: &Scenario, jobs: &[Job], cal: Calibrated) -> Calibrated {
    let has = |p: Procedure| jobs.iter().any(|j| j.procedure == p);
    let mut cal = cal;
    if !has(Procedure::Tcp) && cal.sensor_tool.is_none() {
        let job = Job {
            procedure: Procedure::Tcp,
            method: Method::Best,
        };
        cal = chain(cal, job, &runs::run_calibration(sc, job, &cal));
    }
    if !has(Procedure::Timing) && cal.clock.is_none() {
        let job = Job {
            procedure: Procedure::Timing,
            method: Method::Best,
        };
        cal = chain(cal, job, &runs::run_calibration(sc, job, &cal));
    }
    cal
}

/// Count one job's runs.
fn summarise(job: Job, results: Vec<PlacementResult>) -> SweepSummary {
    let count = |f: &dyn Fn(&PlacementResult) -> bool| results.iter().filter(|r| f(r)).count();
    let mut by_cause: Vec<(String, usize)> = Vec::new();
    for r in results.iter().filter(|r| r.outcome == "failed") {
        let key = report::cause_key(r.cause.as_deref().unwrap_or(""));
        match by_cause.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => by_cause.push((key, 1)),
        }
    }
    by_cause.sort_by_key(|c| std::cmp::Reverse(c.1));
    SweepSummary {
        procedure: job.procedure_name().to_owned(),
        method: job.method_name().to_owned(),
        placements: results.len(),
        ok: count(&|r| r.outcome == "ok"),
        refused: count(&|r| r.outcome == "refused"),
        refused_at_start: count(&|r| r.refused_at_start),
        edge_of_reach: count(&|r| r.outcome == "edge of reach"),
        failed: count(&|r| r.outcome == "failed"),
        no_path: count(&|r| r.outcome == "no path"),
        comfortable: count(&|r| r.comfortable),
        comfortable_ok: count(&|r| r.comfortable && r.outcome == "ok"),
        verdict_failed: count(&|r| r.verdict_pass == Some(false)),
        failures_by_cause: by_cause,
        results,
    }
}
