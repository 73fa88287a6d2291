//! `seampilot workspace-sweep`: a procedure run at placements nobody chose.
//!
//! The procedure's workpiece (the calibration plates for `tcp`, the beam
//! analyzer for `focus`, the seam to teach for `teach`) is put at every
//! placement of a documented grid — positions over the table and yaws about
//! the vertical — and the procedure runs there on a fresh simulated cell
//! (noise off unless asked). Each run is classified:
//!
//! - **ok**: the procedure finished;
//! - **refused**: the pre-flight check refused the placement before the
//!   procedure moved the robot;
//! - **edge of reach** (teaching only): the seam left the arm's reach — no
//!   configuration reaches the next few millimetres of it with the planner's
//!   least margin of 1° from every limit and from q5 = 0 (the simulator's
//!   truth says) — and teaching stopped there keeping what it taught: an
//!   unknown seam has no pre-flight;
//! - **failed**: it stopped part way (what the planner must never let happen).
//!
//! Independently of the run, the placement is judged *comfortable* when the
//! procedure's nominal pose set (the paper's or the best method's full tilts
//! about the centred pose; the true seam's frames every 5 mm for a teach)
//! has one arm posture with every joint ≥ 10° from its limits and |q5| ≥ 10°
//! (`motion::plan_posture`). The target: every comfortable placement is ok,
//! every other is ok or refused, none fails.

use std::fmt::Write as _;

use anyhow::{anyhow, bail};
use clap::Args;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::common::load_scenario;
use crate::backend::focus::FocusParams;
use crate::backend::motion::{Chain, plan_posture};
use crate::backend::procedure::ProcedureError;
use crate::backend::tcp::{TcpMethod, TcpParams, preflight};
use crate::backend::teach::{TeachMethod, TeachParams};
use crate::geometry::Location;
use crate::sim::monte_carlo::{SimRunError, focus_on_sim, tcp_on_sim};
use crate::sim::scenario::{Noise, NoisePreset, StartPoses};
use crate::sim::workpiece::SeamShape;
use crate::sim::{Scenario, SimCell, TimeMode};

/// Arguments of `seampilot workspace-sweep`.
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// The scenario whose cell is swept (its workpiece is moved).
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// `tcp`, `focus` or `teach`.
    #[arg(long, default_value = "tcp")]
    pub procedure: String,
    /// `paper` or `best` (tcp, focus); `paper` or `best` (teach).
    #[arg(long, default_value = "best")]
    pub method: String,
    /// Run a seeded random sample of this many placements of the grid
    /// instead of all of it.
    #[arg(long)]
    pub sample: Option<usize>,
    /// Instead of the grid: this many placements drawn uniformly (seeded)
    /// over the grid's box (x 400…850, y −350…350, z −500…−100 mm, any yaw).
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed of the sample or of the random placements.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Keep the scenario's noise (default: noise off, planning only).
    #[arg(long)]
    pub noise: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The grid: TCP positions over the table (x, y, surface height z) and yaws.
pub const GRID_X_MM: [f64; 4] = [400.0, 550.0, 700.0, 850.0];
/// y of the grid (mm).
pub const GRID_Y_MM: [f64; 3] = [-350.0, 0.0, 350.0];
/// Surface heights of the grid (mm, world z of the workpiece frame).
pub const GRID_Z_MM: [f64; 3] = [-500.0, -300.0, -100.0];
/// Yaws of the grid (deg about world z).
pub const GRID_YAW_DEG: [f64; 4] = [0.0, 90.0, 180.0, 270.0];

/// One placement and what came of it.
#[derive(Clone, Debug, Serialize)]
pub struct PlacementResult {
    /// `[x, y, z, yaw]` (mm, deg).
    pub placement: [f64; 4],
    /// Does the nominal pose set have a comfortable posture?
    pub comfortable: bool,
    /// `ok`, `refused` or `failed`.
    pub outcome: &'static str,
    /// The cause of a refusal or failure.
    pub cause: Option<String>,
}

/// The sweep's summary.
#[derive(Clone, Debug, Serialize)]
pub struct SweepSummary {
    /// The procedure and method.
    pub procedure: String,
    /// The method.
    pub method: String,
    /// Placements run.
    pub placements: usize,
    /// Finished.
    pub ok: usize,
    /// Refused by the pre-flight check before the robot moved.
    pub refused: usize,
    /// Teaching stopped where the seam leaves the arm's reach (its right end
    /// on an unknown seam: everything taught is kept).
    pub edge_of_reach: usize,
    /// Stopped part way.
    pub failed: usize,
    /// Comfortable placements, and how many of them were ok.
    pub comfortable: usize,
    /// Comfortable and ok.
    pub comfortable_ok: usize,
    /// Failures by cause (the cause's first words).
    pub failures_by_cause: Vec<(String, usize)>,
    /// Every placement.
    pub results: Vec<PlacementResult>,
}

/// Every placement of the grid, in order.
#[must_use]
pub fn grid() -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    for &x in &GRID_X_MM {
        for &y in &GRID_Y_MM {
            for &z in &GRID_Z_MM {
                for &yaw in &GRID_YAW_DEG {
                    out.push([x, y, z, yaw]);
                }
            }
        }
    }
    out
}

/// `n` placements drawn uniformly over the grid's box, seeded.
#[must_use]
pub fn random_placements(n: usize, seed: u64) -> Vec<[f64; 4]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let span = |rng: &mut rand_chacha::ChaCha8Rng, a: &[f64]| {
        let (lo, hi) = (a[0], a[a.len() - 1]);
        lo + (hi - lo) * rng.random::<f64>()
    };
    (0..n)
        .map(|_| {
            [
                span(&mut rng, &GRID_X_MM),
                span(&mut rng, &GRID_Y_MM),
                span(&mut rng, &GRID_Z_MM),
                360.0 * rng.random::<f64>(),
            ]
        })
        .collect()
}

/// The index of the workpiece the procedure works on.
fn target_workpiece(sc: &Scenario, procedure: &str) -> Option<usize> {
    match procedure {
        "tcp" => sc
            .workpieces
            .iter()
            .position(|w| matches!(w.shape, SeamShape::CalibrationPlates { .. })),
        "teach" => sc.start.teach_workpiece.or_else(|| {
            sc.workpieces
                .iter()
                .position(|w| !matches!(w.shape, SeamShape::CalibrationPlates { .. }))
        }),
        _ => None,
    }
}

/// The scenario with the procedure's part at `placement` (and every other
/// workpiece out of the way, so collisions are the part's own).
///
/// # Errors
/// The scenario has no such part.
pub fn placed(sc: &Scenario, procedure: &str, placement: [f64; 4]) -> anyhow::Result<Scenario> {
    let [x, y, z, yaw] = placement;
    let mut s = sc.clone();
    s.start = StartPoses::default();
    let frame = Location::trans(x, y, z, yaw, 0.0, 0.0);
    if procedure == "focus" {
        let a = s
            .analyzer
            .as_mut()
            .ok_or_else(|| anyhow!("the scenario has no beam analyzer"))?;
        a.frame = frame;
        // The analyzer alone on the table: collisions are its own.
        s.workpieces.clear();
        return Ok(s);
    }
    let k = target_workpiece(&s, procedure)
        .ok_or_else(|| anyhow!("the scenario has no workpiece for {procedure}"))?;
    let mut w = s.workpieces[k].clone();
    // Keep the part's own tilt (pitch, roll), place its origin and yaw.
    let own = w.frame.decompose();
    w.frame = frame * Location::trans(0.0, 0.0, 0.0, 0.0, own.pitch, own.roll);
    s.workpieces = vec![w];
    s.start.teach_workpiece = (procedure == "teach").then_some(0);
    Ok(s)
}

/// Is the procedure's nominal pose set comfortable at this placement?
fn comfortable(sc: &Scenario, procedure: &str, method: &str) -> bool {
    let layout = crate::sim::layout_of(sc);
    let model = &sc.robot.model;
    let reference = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
    let poses = match procedure {
        "tcp" => {
            let Some(base) = layout.calibration_start else {
                return false;
            };
            let angles = if method == "paper" {
                TcpParams::default().theta_deg
            } else {
                TcpParams::default().plan.limits_deg
            };
            (preflight::pose_set(&base, angles), sc.sensor_tool.assumed)
        }
        "focus" => {
            let Some(base) = layout.focus_start else {
                return false;
            };
            let t = FocusParams::default().theta_deg;
            (
                preflight::pose_set(&base, [t[0], t[1], 0.0]),
                sc.laser_tool.assumed,
            )
        }
        _ => {
            let Some(w) = layout_workpiece(sc) else {
                return false;
            };
            let (u0, u1) = w.u_range();
            let n = ((u1 - u0) / 5.0).ceil().max(1.0) as usize;
            let frames = (0..=n)
                .map(|i| {
                    let c = w.eval_world(u0 + (u1 - u0) * i as f64 / n as f64);
                    crate::sim::seam_frame(&c.p, &c.t, &c.n)
                })
                .collect();
            (frames, sc.sensor_tool.assumed)
        }
    };
    let chain = if procedure == "teach" {
        Chain::Sequence
    } else {
        Chain::Star
    };
    plan_posture(model, &poses.1, &poses.0, &reference, chain).is_ok_and(|p| p.comfortable())
}

fn layout_workpiece(sc: &Scenario) -> Option<&crate::sim::workpiece::Workpiece> {
    sc.start
        .teach_workpiece
        .and_then(|i| sc.workpieces.get(i))
        .or_else(|| sc.workpieces.first())
}

/// How a run at one placement ended, by kind.
#[derive(Debug)]
enum Outcome {
    /// The procedure finished (a teach: where the seam does).
    Ok,
    /// Refused before anything moved: the pre-flight check, or the
    /// operator's positioning move to the start pose.
    Refused(String),
    /// A teach that stopped where the seam leaves the arm's reach.
    EdgeOfReach(String),
    /// Anything else: a failure part way, the one kind a sweep must not show.
    Failed(String),
}

impl From<SimRunError> for Outcome {
    fn from(e: SimRunError) -> Self {
        match &e {
            SimRunError::Positioning { .. } | SimRunError::NoStart(_) => {
                Outcome::Refused(format!("the operator's positioning move: {e}"))
            }
            SimRunError::Procedure(ProcedureError::NotPossibleHere(_)) => {
                Outcome::Refused(e.to_string())
            }
            _ => Outcome::Failed(e.to_string()),
        }
    }
}

/// Run the procedure at one placement and classify the outcome.
fn run_one(sc: Scenario, procedure: &str, method: &str) -> (&'static str, Option<String>) {
    let outcome = match procedure {
        "tcp" => {
            let p = TcpParams {
                method: method.parse().unwrap_or(TcpMethod::Best),
                verify: false,
                ..TcpParams::default()
            };
            tcp_on_sim(sc, 1, &p).map_or_else(Outcome::from, |_| Outcome::Ok)
        }
        "focus" => {
            let p = FocusParams {
                method: method.parse().unwrap_or_default(),
                ..FocusParams::default()
            };
            focus_on_sim(sc, 1, &p).map_or_else(Outcome::from, |_| Outcome::Ok)
        }
        _ => teach_on_sim(sc, method),
    };
    match outcome {
        Outcome::Ok => ("ok", None),
        Outcome::Refused(e) => ("refused", Some(e)),
        Outcome::EdgeOfReach(e) => ("edge of reach", Some(e)),
        Outcome::Failed(e) => ("failed", Some(e)),
    }
}

/// A teach on the simulator from the seam's start; a teach that ends
/// *Unreachable* before the seam does, or stops on a fault, failed.
fn teach_on_sim(sc: Scenario, method: &str) -> Outcome {
    let seam_mm = layout_workpiece(&sc).map_or(0.0, |w| w.arc_at(w.u_range().1));
    let sim = SimCell::new(sc, TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = cell.layout.teach_start;
    if let Err(e) = crate::sim::monte_carlo::operator_to(
        &mut cell,
        crate::backend::ToolKind::Sensor,
        start,
        "teach start",
    ) {
        return e.into();
    }
    let p = TeachParams {
        method: method.parse().unwrap_or(TeachMethod::Best),
        ..TeachParams::best(2.0)
    };
    let mut ctx = crate::backend::procedure::RecordingContext::quiet(cell.stop.clone());
    let r = match crate::backend::teach::teach(&mut cell, &mut ctx, &p) {
        Ok(r) => r,
        Err(e) => return SimRunError::Procedure(e).into(),
    };
    match r.ended {
        crate::backend::teach::TeachEnd::SeamLost
        | crate::backend::teach::TeachEnd::LengthLimit => {
            // Ended where the seam does (within the last few steps)?
            if r.length_mm + 10.0 >= seam_mm.min(p.max_length_mm) {
                Outcome::Ok
            } else {
                Outcome::Failed(format!(
                    "ended {:.0} mm into a {seam_mm:.0} mm seam: {}",
                    r.length_mm, r.end_message
                ))
            }
        }
        crate::backend::teach::TeachEnd::Unreachable if beyond_reach(&sim, &r) => {
            Outcome::EdgeOfReach(format!(
                "the seam leaves the arm's reach {:.0} mm into {seam_mm:.0} mm (no configuration reaches it)",
                r.length_mm
            ))
        }
        other => Outcome::Failed(format!(
            "ended {other:?} after {:.0} mm of {seam_mm:.0} mm: {}",
            r.length_mm, r.end_message
        )),
    }
}

/// Does the true seam, a few millimetres past the last taught location,
/// lie where no configuration of the arm reaches it (the simulator's truth)?
fn beyond_reach(sim: &SimCell, r: &crate::backend::teach::TeachReport) -> bool {
    let sc = sim.scenario();
    let (Some(w), Some(last)) = (layout_workpiece(&sc), r.raw.last()) else {
        return false;
    };
    let Some(u_last) = w.nearest_u(&last.location.position()) else {
        return false;
    };
    let (u0, u1) = w.u_range();
    let per_mm = (u1 - u0) / w.seam_length_mm().max(1e-9);
    let model = &sc.robot.model;
    let tool_inv = sc.sensor_tool.assumed.inverse();
    // Any of the next 2…6 mm of seam out of every configuration's reach.
    [2.0, 4.0, 6.0].iter().any(|d| {
        let u = (u_last + d * per_mm).min(u1);
        let c = w.eval_world(u);
        let frame = crate::sim::seam_frame(&c.p, &c.t, &c.n);
        // With room: at least the planner's least margin from every limit
        // and from the wrist singularity (a seam through q5 = 0 cannot be
        // followed there in any configuration).
        crate::backend::motion::best_solution(
            model,
            &(frame * tool_inv),
            &[0.0, -90.0, 90.0, 0.0, 0.0, 0.0],
        )
        .is_none_or(|q| {
            crate::geometry::Margin::of(model, &q).score_deg()
                < crate::backend::motion::MIN_MARGIN_DEG
        })
    })
}

/// Sweep `placements` of `sc` with the procedure.
///
/// # Errors
/// An unknown procedure, or a scenario without the part.
pub fn sweep(
    sc: &Scenario,
    procedure: &str,
    method: &str,
    placements: &[[f64; 4]],
    noise: bool,
) -> anyhow::Result<SweepSummary> {
    if !matches!(procedure, "tcp" | "focus" | "teach") {
        bail!("--procedure must be tcp, focus or teach, not {procedure:?}");
    }
    let mut base = sc.clone();
    if !noise {
        base.noise = Noise::preset(NoisePreset::None);
    }
    let mut results = Vec::with_capacity(placements.len());
    for &pl in placements {
        let s = placed(&base, procedure, pl)?;
        let comfortable = comfortable(&s, procedure, method);
        let (outcome, cause) = run_one(s, procedure, method);
        results.push(PlacementResult {
            placement: pl,
            comfortable,
            outcome,
            cause,
        });
    }
    let count = |f: &dyn Fn(&PlacementResult) -> bool| results.iter().filter(|r| f(r)).count();
    let mut by_cause: Vec<(String, usize)> = Vec::new();
    for r in results.iter().filter(|r| r.outcome == "failed") {
        let key: String = r
            .cause
            .as_deref()
            .unwrap_or("")
            .split(':')
            .next()
            .unwrap_or("")
            .chars()
            .take(80)
            .collect();
        match by_cause.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => by_cause.push((key, 1)),
        }
    }
    Ok(SweepSummary {
        procedure: procedure.to_owned(),
        method: method.to_owned(),
        placements: results.len(),
        ok: count(&|r| r.outcome == "ok"),
        refused: count(&|r| r.outcome == "refused"),
        edge_of_reach: count(&|r| r.outcome == "edge of reach"),
        failed: count(&|r| r.outcome == "failed"),
        comfortable: count(&|r| r.comfortable),
        comfortable_ok: count(&|r| r.comfortable && r.outcome == "ok"),
        failures_by_cause: by_cause,
        results,
    })
}

/// Run `seampilot workspace-sweep`.
pub fn run(a: &SweepArgs) -> anyhow::Result<()> {
    let sc = load_scenario(&a.scenario)?;
    let mut placements = grid();
    if let Some(n) = a.random {
        placements = random_placements(n, a.seed);
    } else if let Some(n) = a.sample {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed);
        // A seeded partial shuffle: the first n of a random order.
        for i in 0..n.min(placements.len()) {
            let j = rng.random_range(i..placements.len());
            placements.swap(i, j);
        }
        placements.truncate(n);
    }
    let s = sweep(&sc, &a.procedure, &a.method, &placements, a.noise)?;
    if a.json {
        outln!("{}", serde_json::to_string(&s)?)?;
        return Ok(());
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "workspace sweep: {} ({} method), {} placements: {} ok, {} refused up front, {} stopped at the edge of reach, {} failed part way",
        s.procedure, s.method, s.placements, s.ok, s.refused, s.edge_of_reach, s.failed
    );
    let _ = writeln!(
        out,
        "comfortable placements (one posture, joints ≥ 10° from limits, |q5| ≥ 10°): {}, of which ok: {}",
        s.comfortable, s.comfortable_ok
    );
    for (cause, n) in &s.failures_by_cause {
        let _ = writeln!(out, "  failed ×{n}: {cause}");
    }
    for r in &s.results {
        let [x, y, z, yaw] = r.placement;
        let _ = writeln!(
            out,
            "  x {x:>5.0} y {y:>5.0} z {z:>5.0} yaw {yaw:>4.0}  {}{:<8} {}",
            if r.comfortable {
                "comfortable "
            } else {
                "tight       "
            },
            r.outcome,
            r.cause.as_deref().unwrap_or("")
        );
    }
    out!("{out}")?;
    Ok(())
}
