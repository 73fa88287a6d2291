//! Replay verification (paper Fig. 6b): move through a taught path and judge
//! it — with the sensor tool by what the sensor reads at each location, with
//! the laser tool (simulator) by the true distance of the focus to the seam.
//!
//! # The pass criterion
//! A replay reading carries the robot's error at that stop (σr, fresh at
//! every move) and the sensor's (σs/√n for n averaged readings) on top of
//! the path's own error, so a per-reading band of ±ε = √(Δr² + Δs²) (the
//! paper's ±64 µm) would fail a perfect path at a third of its readings.
//! With σm = √(σr² + σs²/n), per axis (ys and zs):
//! - every reading: |v| ≤ E + k·σm (E = [`ReplayCriterion::tolerance_um`], the
//!   path error allowed at one location; k = 4: a perfect path trips it at
//!   one reading in 16 000);
//! - all readings: RMS(v) ≤ √(T² + σm²·(1 + z·√(2/N))) — the noise's
//!   mean square σm² at its one-sided z = 3.09 (99.9 %) bound for N readings,
//!   plus the allowed mean-square path error T² (T the
//!   [`ReplayCriterion::rms_tolerance_um`]);
//! - ρs likewise with σρ and its tolerance;
//! - every reading valid and every location reached.
//!
//! With the paper's noise (σm = 64 µm) over 200 locations the RMS bound is
//! 101 µm: a path 0.2 mm off reads an RMS of √(200² + 64²) = 210 µm and fails
//! whatever the seed; a path within the paper's ±70 µm passes.

use serde::{Deserialize, Serialize};

use crate::backend::cell::{Cell, ToolKind};
use crate::backend::devices::{DeviceError, MoveRequest, SeamPoint};
use crate::backend::procedure::{
    ConfirmKind, ConfirmRequest, During, ProcedureContext, ProcedureError, ProcedureEvent,
    halt_reporting,
};
use crate::files::path::PathFile;
use crate::geometry::Location;

/// The noise model and tolerances a replay is judged by.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReplayCriterion {
    /// Robot positioning error per axis per move, 1σ (µm); the paper's Δr.
    pub robot_sigma_um: f64,
    /// Sensor ys/zs noise per reading, 1σ (µm); the paper's Δs.
    pub sensor_sigma_um: f64,
    /// Sensor ρs noise per reading, 1σ (deg).
    pub rho_sigma_deg: f64,
    /// Path error allowed at any one location (µm): the weld's 100 µm.
    pub tolerance_um: f64,
    /// RMS path error allowed (µm): the paper's ±70 µm.
    pub rms_tolerance_um: f64,
    /// Orientation error about xs allowed (deg): the sensor's ρ accuracy.
    pub rho_tolerance_deg: f64,
    /// Width of the per-reading noise band (σ).
    pub k_sigma: f64,
    /// One-sided normal quantile of the RMS bound (3.09: 99.9 %).
    pub confidence_z: f64,
}

impl Default for ReplayCriterion {
    fn default() -> Self {
        Self {
            robot_sigma_um: 50.0,
            sensor_sigma_um: 40.0,
            rho_sigma_deg: 3.0,
            tolerance_um: 100.0,
            rms_tolerance_um: 70.0,
            rho_tolerance_deg: 3.0,
            k_sigma: 4.0,
            confidence_z: 3.09,
        }
    }
}

/// The bounds in force for one replay.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplayBounds {
    /// σm: the noise of one (averaged) reading per axis (µm).
    pub sigma_um: f64,
    /// Per-reading bound on |ys| and |zs| (µm).
    pub reading_um: f64,
    /// Bound on the RMS of ys and of zs (µm).
    pub rms_um: f64,
    /// Per-reading bound on |ρs| (deg).
    pub reading_rho_deg: f64,
    /// Bound on the RMS of ρs (deg).
    pub rms_rho_deg: f64,
}

impl ReplayCriterion {
    /// The bounds for `n_readings` readings of `samples` averaged each.
    #[must_use]
    pub fn bounds(&self, samples: usize, n_readings: usize) -> ReplayBounds {
        let n = samples.max(1) as f64;
        let sigma = self.robot_sigma_um.hypot(self.sensor_sigma_um / n.sqrt());
        let sigma_rho = self.rho_sigma_deg / n.sqrt();
        let q = 1.0 + self.confidence_z * (2.0 / n_readings.max(1) as f64).sqrt();
        ReplayBounds {
            sigma_um: sigma,
            reading_um: self.tolerance_um + self.k_sigma * sigma,
            rms_um: (self.rms_tolerance_um.powi(2) + sigma * sigma * q).sqrt(),
            reading_rho_deg: self.rho_tolerance_deg + self.k_sigma * sigma_rho,
            rms_rho_deg: (self.rho_tolerance_deg.powi(2) + sigma_rho * sigma_rho * q).sqrt(),
        }
    }
}

/// Parameters of [`replay`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReplayParams {
    /// The locations to visit, in order (TCP of `tool`, world).
    pub locations: Vec<Location>,
    /// Arc length of each location (mm); computed from the locations if empty.
    pub arcs_mm: Vec<f64>,
    /// Which tool's TCP goes to the locations.
    pub tool: ToolKind,
    /// TCP speed (mm/s).
    pub speed_mm_s: f64,
    /// Readings averaged at each location (sensor tool).
    pub samples: usize,
    /// How the readings are judged.
    pub criterion: ReplayCriterion,
    /// The first location is approached from this far back along its zs (mm).
    pub approach_mm: f64,
    /// Laser tool with the simulator's truth: the RMS focus-to-seam distance allowed (µm).
    pub focus_tolerance_um: f64,
    /// Sensor tool: follow the path without stopping at `speed_mm_s`, every
    /// 200 Hz reading judged where the robot was (issue 14).
    pub on_the_move: bool,
    /// The sensor's clock against the controller's, for `on_the_move`.
    pub sensor_clock: crate::model::timing::SensorClock,
}

impl Default for ReplayParams {
    fn default() -> Self {
        Self {
            locations: Vec::new(),
            arcs_mm: Vec::new(),
            tool: ToolKind::Sensor,
            speed_mm_s: 50.0,
            samples: 1,
            criterion: ReplayCriterion::default(),
            approach_mm: 10.0,
            focus_tolerance_um: 100.0,
            on_the_move: false,
            sensor_clock: crate::model::timing::SensorClock::SAME,
        }
    }
}

impl ReplayParams {
    /// Replay a path file with `tool`.
    #[must_use]
    pub fn for_path(path: &PathFile, tool: ToolKind) -> Self {
        Self {
            locations: path
                .points
                .iter()
                .map(|p| Location::from_array(p.location))
                .collect(),
            arcs_mm: path.points.iter().map(|p| p.arc_mm).collect(),
            tool,
            ..Self::default()
        }
    }
}

/// One replay reading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplayReading {
    /// 0-based location index.
    pub index: usize,
    /// Arc length of the location (mm).
    pub arc_mm: f64,
    /// The sensor saw the seam.
    pub valid: bool,
    /// xs (µm).
    pub xs_um: Option<f64>,
    /// ys (µm).
    pub ys_um: Option<f64>,
    /// zs (µm).
    pub zs_um: Option<f64>,
    /// ρs (deg).
    pub rho_deg: Option<f64>,
    /// Within the per-reading bounds.
    pub pass: bool,
}

impl ReplayReading {
    /// The reading at location `index` (arc length `arc_mm`) judged against
    /// the per-reading bounds: a valid seam point with |ys|, |zs| and |ρs|
    /// within them passes.
    #[must_use]
    pub fn judged(
        index: usize,
        arc_mm: f64,
        reading: &crate::backend::devices::SeamReading,
        bounds: &ReplayBounds,
    ) -> Self {
        let point = reading.point.filter(SeamPoint::is_finite);
        let pass = point.is_some_and(|q| {
            q.ys_mm.abs() * 1e3 <= bounds.reading_um
                && q.zs_mm.abs() * 1e3 <= bounds.reading_um
                && q.rho_deg.abs() <= bounds.reading_rho_deg
        });
        Self {
            index,
            arc_mm,
            valid: point.is_some(),
            xs_um: point.map(|q| q.xs_mm * 1e3),
            ys_um: point.map(|q| q.ys_mm * 1e3),
            zs_um: point.map(|q| q.zs_mm * 1e3),
            rho_deg: point.map(|q| q.rho_deg),
            pass,
        }
    }
}

/// The true focus at one location (laser tool, simulator).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FocusError {
    /// 0-based location index.
    pub index: usize,
    /// Distance of the true focus from the true seam (µm).
    pub distance_um: f64,
    /// Its part across the seam, in the surface (µm).
    pub lateral_um: f64,
    /// Its part along the surface normal — the focus height error (µm).
    pub height_um: f64,
}

/// The laser replay's end-to-end accuracy (simulator).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FocusReport {
    /// Every location.
    pub per_location: Vec<FocusError>,
    /// RMS distance (µm).
    pub rms_um: f64,
    /// Largest distance (µm).
    pub max_um: f64,
    /// RMS across the seam (µm).
    pub lateral_rms_um: f64,
    /// RMS along the normal (µm).
    pub height_rms_um: f64,
}

/// What [`replay`] returns.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayReport {
    /// The tool replayed with.
    pub tool: ToolKind,
    /// Sensor readings (sensor tool; empty for the laser tool).
    pub readings: Vec<ReplayReading>,
    /// Largest |ys| over the valid readings (µm).
    pub max_abs_ys_um: f64,
    /// Largest |zs| (µm).
    pub max_abs_zs_um: f64,
    /// Largest |ρs| (deg).
    pub max_abs_rho_deg: f64,
    /// RMS of ys (µm).
    pub rms_ys_um: f64,
    /// RMS of zs (µm).
    pub rms_zs_um: f64,
    /// RMS of ρs (deg).
    pub rms_rho_deg: f64,
    /// The bounds the readings were judged by.
    pub bounds: ReplayBounds,
    /// The verdict.
    pub pass: bool,
    /// Why it passed or failed, in words.
    pub verdict: String,
    /// Every location was visited.
    pub completed: bool,
    /// Locations visited.
    pub visited: usize,
    /// Robot moves.
    pub moves: usize,
    /// Cell time (s).
    pub robot_time_s: f64,
    /// The true focus (laser tool, simulator only).
    pub focus: Option<FocusReport>,
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// Replay a path: approach its first location from above, visit every
/// location with `p.tool`'s TCP, read the sensor there (sensor tool) or
/// measure the true focus (laser tool, simulator), and judge it. STOP, abort
/// or an unreachable location end the replay early with a failing report.
///
/// # Errors
/// No locations, declined confirmation, the approach refused (the robot is
/// too far from the path's start), a cell fault.
pub fn replay(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &ReplayParams,
) -> Result<ReplayReport, ProcedureError> {
    if p.locations.is_empty() {
        return Err(ProcedureError::Invalid("the path has no locations".into()));
    }
    crate::files::limits::speed_mm_s("speed_mm_s", p.speed_mm_s)
        .map_err(ProcedureError::Invalid)?;
    // As teaching's bound: more readings per stop only takes longer.
    if p.samples == 0 || p.samples > 200 {
        return Err(ProcedureError::Invalid(format!(
            "samples = {}: expected 1 … 200",
            p.samples
        )));
    }
    if p.on_the_move && p.tool != ToolKind::Sensor {
        return Err(ProcedureError::Invalid(
            "replay on the move reads the seam sensor: replay the sensor tool".into(),
        ));
    }
    let t0 = cell.now_s();
    let arcs: Vec<f64> = if p.arcs_mm.len() == p.locations.len() {
        p.arcs_mm.clone()
    } else {
        let mut a = vec![0.0];
        for w in p.locations.windows(2) {
            a.push(a[a.len() - 1] + w[0].distance_mm(&w[1]));
        }
        a
    };
    ctx.emit(ProcedureEvent::Step {
        index: 1,
        total: 2,
        name: "approach the path's start".into(),
    });
    cell.use_tool(p.tool).during("selecting the tool")?;
    ctx.confirm(ConfirmRequest {
        kind: ConfirmKind::Positioned,
        message: format!(
            "The {} TCP will approach the path's first location from {} mm above it and visit its {} locations.",
            match p.tool {
                ToolKind::Sensor => "sensor",
                ToolKind::Laser => "laser",
            },
            p.approach_mm,
            p.locations.len()
        ),
    })?;
    let above = p.locations[0] * Location::translation(0.0, 0.0, -p.approach_mm);
    let mut moves = 0usize;
    // The posture for the path (or for as much of it as one posture holds:
    // where teaching re-configured, replay does too), taken above the start.
    let state = cell.robot.state().during("reading the robot's joints")?;
    let model = cell.robot.model().clone();
    let start_q = {
        let plan = |n: usize| {
            crate::backend::motion::plan_posture(
                &model,
                &state.tool,
                &p.locations[..n],
                &state.joints,
                crate::backend::motion::Chain::Sequence,
            )
        };
        match plan(p.locations.len()) {
            Ok(pl) => Some(pl.joints[0]),
            Err(e) if e.pose_index() > 0 => plan(e.pose_index()).ok().map(|pl| pl.joints[0]),
            Err(_) => None,
        }
    };
    let above_q = start_q.and_then(|q0| {
        crate::backend::motion::solution_in(
            &model,
            &(above * state.tool.inverse()),
            crate::geometry::ArmConfig::of(&model, &q0),
            &q0,
        )
    });
    if let Some(q) = above_q
        && crate::geometry::ArmConfig::of(&model, &q)
            != crate::geometry::ArmConfig::of(&model, &state.joints)
    {
        ctx.checkpoint()?;
        let mut tp = crate::backend::motion::TransferParams::automatic(p.speed_mm_s);
        tp.origin = crate::backend::devices::MoveOrigin::Operator;
        match crate::backend::motion::transfer(cell, ctx, &above, &q, &tp, "above the path's start")
        {
            Ok(r) => moves += r.moves,
            Err(e) => {
                halt_reporting(cell, ctx);
                return Err(e);
            }
        }
    }
    for (target, what) in [
        (above, "approaching above the path's start"),
        (p.locations[0], "approaching the path's start"),
    ] {
        ctx.checkpoint()?;
        if let Err(e) = cell
            .robot
            .move_to(&MoveRequest::linear(target, p.speed_mm_s))
        {
            halt_reporting(cell, ctx);
            return Err(ProcedureError::device(what, e));
        }
        moves += 1;
    }
    ctx.emit(ProcedureEvent::Step {
        index: 2,
        total: 2,
        name: "replay".into(),
    });
    let workpiece = cell
        .truth
        .as_deref()
        .and_then(|t| t.nearest_seam(&p.locations[0].position()))
        .map(|n| n.workpiece);
    let mut readings = Vec::new();
    let mut focus = Vec::new();
    let mut early: Option<String> = None;
    let provisional = p.criterion.bounds(p.samples, p.locations.len());
    if p.on_the_move {
        let (r, e) = super::replay_move::follow(cell, ctx, p, &arcs, &provisional)?;
        readings = r;
        early = e;
        moves += 1;
    }
    let stops = if p.on_the_move {
        &[][..]
    } else {
        &p.locations[..]
    };
    for (i, loc) in stops.iter().enumerate() {
        if let Err(e) = ctx.checkpoint() {
            early = Some(format!("{e} before location {i}"));
            break;
        }
        if i > 0 {
            match cell.robot.move_to(&MoveRequest::linear(*loc, p.speed_mm_s)) {
                Ok(_) => moves += 1,
                // Where the straight way is refused, as teaching did there:
                // back off, re-configure in joint space, come back.
                Err(e) if crate::backend::motion::is_way_refused(&e) => {
                    match reconfigure_to(cell, ctx, loc, p.speed_mm_s) {
                        Ok(n) => {
                            moves += n;
                            ctx.emit(ProcedureEvent::Log {
                                message: format!("re-configured before location {i} ({e})"),
                            });
                        }
                        Err(ProcedureError::Stopped) => {
                            early = Some(format!("stopped on the way to location {i}"));
                            break;
                        }
                        Err(r) => {
                            early = Some(format!(
                                "location {i} ({loc}) cannot be reached: {e}; re-configuring failed: {r}"
                            ));
                            break;
                        }
                    }
                }
                Err(e) if super::session::is_out_of_reach(&e) => {
                    early = Some(format!("location {i} ({loc}) cannot be reached: {e}"));
                    break;
                }
                Err(DeviceError::Stopped) => {
                    early = Some(format!("stopped on the way to location {i}"));
                    break;
                }
                Err(e) => {
                    halt_reporting(cell, ctx);
                    return Err(ProcedureError::device(format!("moving to location {i}"), e));
                }
            }
        }
        match p.tool {
            ToolKind::Sensor => {
                if let Err(e) = ctx.checkpoint() {
                    early = Some(format!("{e} at location {i}"));
                    break;
                }
                let reading = cell
                    .sensor
                    .read_averaged(p.samples)
                    .during("reading the sensor")?;
                let judged = ReplayReading::judged(i, arcs[i], &reading, &provisional);
                readings.push(judged);
                ctx.emit(ProcedureEvent::Replay {
                    index: i,
                    arc_mm: arcs[i],
                    reading,
                    pass: judged.pass,
                });
            }
            ToolKind::Laser => {
                let f = cell.truth.as_deref().and_then(|t| {
                    let tcp = t.true_flange() * t.true_laser_tool();
                    let near = t.nearest_seam_on(workpiece?, &tcp.position())?;
                    let d = tcp.position() - near.point;
                    Some(FocusError {
                        index: i,
                        distance_um: d.norm() * 1e3,
                        lateral_um: d.dot(&near.tangent.cross(&near.normal)) * 1e3,
                        height_um: d.dot(&near.normal) * 1e3,
                    })
                });
                ctx.emit(ProcedureEvent::Progress {
                    fraction: (i + 1) as f64 / p.locations.len() as f64,
                    message: match f {
                        Some(f) => {
                            format!("location {i}: focus {:.0} µm from the seam", f.distance_um)
                        }
                        None => format!("location {i} reached"),
                    },
                });
                focus.extend(f);
            }
        }
    }
    if early.is_some()
        && let Err(e) = cell.robot.stop()
    {
        ctx.emit(ProcedureEvent::Log {
            message: format!("stopping the robot after the replay ended early: {e}"),
        });
    }
    let visited = if p.on_the_move {
        // Every reading on the move, but the locations passed are what was visited.
        readings.last().map_or(0, |r| r.index + 1)
    } else {
        readings.len().max(focus.len())
    };
    let completed = early.is_none();
    let valid: Vec<&ReplayReading> = readings.iter().filter(|r| r.valid).collect();
    let bounds = p.criterion.bounds(p.samples, valid.len());
    let col = |f: fn(&ReplayReading) -> Option<f64>| valid.iter().filter_map(move |r| f(r));
    let max_abs = |f: fn(&ReplayReading) -> Option<f64>| col(f).map(f64::abs).fold(0.0, f64::max);
    let report_focus = (p.tool == ToolKind::Laser && !focus.is_empty()).then(|| FocusReport {
        rms_um: rms(focus.iter().map(|f| f.distance_um)),
        max_um: focus.iter().map(|f| f.distance_um).fold(0.0, f64::max),
        lateral_rms_um: rms(focus.iter().map(|f| f.lateral_um)),
        height_rms_um: rms(focus.iter().map(|f| f.height_um)),
        per_location: focus,
    });
    let mut r = ReplayReport {
        tool: p.tool,
        max_abs_ys_um: max_abs(|r| r.ys_um),
        max_abs_zs_um: max_abs(|r| r.zs_um),
        max_abs_rho_deg: max_abs(|r| r.rho_deg),
        rms_ys_um: rms(col(|r| r.ys_um)),
        rms_zs_um: rms(col(|r| r.zs_um)),
        rms_rho_deg: rms(col(|r| r.rho_deg)),
        bounds,
        pass: false,
        verdict: String::new(),
        completed,
        visited,
        moves,
        robot_time_s: cell.now_s() - t0,
        focus: report_focus,
        readings,
    };
    let (pass, verdict) = judge(&r, p, early.as_deref());
    r.pass = pass;
    r.verdict = verdict;
    ctx.emit(ProcedureEvent::Log {
        message: format!("replay: {}", r.verdict),
    });
    Ok(r)
}

/// The verdict, and why.
fn judge(r: &ReplayReport, p: &ReplayParams, early: Option<&str>) -> (bool, String) {
    if let Some(why) = early {
        return (false, format!("incomplete: {why}"));
    }
    if p.tool == ToolKind::Laser {
        return match &r.focus {
            Some(f) if f.rms_um > p.focus_tolerance_um => (
                false,
                format!(
                    "the true focus is {:.0} µm RMS from the seam (max {:.0} µm), above {:.0} µm",
                    f.rms_um, f.max_um, p.focus_tolerance_um
                ),
            ),
            Some(f) => (
                true,
                format!(
                    "the true focus is {:.0} µm RMS from the seam (max {:.0} µm), within {:.0} µm",
                    f.rms_um, f.max_um, p.focus_tolerance_um
                ),
            ),
            None => (true, "every location reached".to_owned()),
        };
    }
    let b = &r.bounds;
    let lost = r.readings.iter().filter(|x| !x.valid).count();
    if lost > 0 {
        return (
            false,
            format!("seam lost at {lost} of {} locations", r.readings.len()),
        );
    }
    let outside: Vec<usize> = r
        .readings
        .iter()
        .filter(|x| !x.pass)
        .map(|x| x.index)
        .collect();
    let mut why = Vec::new();
    if !outside.is_empty() {
        why.push(format!(
            "{} readings outside ±{:.0} µm / ±{:.1}° (first at location {})",
            outside.len(),
            b.reading_um,
            b.reading_rho_deg,
            outside[0]
        ));
    }
    for (name, v) in [("ys", r.rms_ys_um), ("zs", r.rms_zs_um)] {
        if v > b.rms_um {
            why.push(format!("RMS {name} {v:.0} µm above {:.0} µm", b.rms_um));
        }
    }
    if r.rms_rho_deg > b.rms_rho_deg {
        why.push(format!(
            "RMS ρs {:.2}° above {:.2}°",
            r.rms_rho_deg, b.rms_rho_deg
        ));
    }
    if why.is_empty() {
        (
            true,
            format!(
                "pass: RMS ys {:.0} µm, zs {:.0} µm (bound {:.0}), max |ys| {:.0}, |zs| {:.0} µm (bound {:.0}), RMS ρs {:.2}°",
                r.rms_ys_um,
                r.rms_zs_um,
                b.rms_um,
                r.max_abs_ys_um,
                r.max_abs_zs_um,
                b.reading_um,
                r.rms_rho_deg
            ),
        )
    } else {
        (false, format!("fail: {}", why.join("; ")))
    }
}

/// Go to `loc` in the configuration with the most room there, through joint
/// space (the manoeuvre teaching journals where it re-configured).
pub(super) fn reconfigure_to(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    loc: &Location,
    speed_mm_s: f64,
) -> Result<usize, ProcedureError> {
    let state = cell.robot.state().during("reading the robot's joints")?;
    let model = cell.robot.model().clone();
    let q = crate::backend::motion::best_solution(
        &model,
        &(*loc * state.tool.inverse()),
        &state.joints,
    )
    .ok_or_else(|| ProcedureError::Failed("no arm configuration reaches it".into()))?;
    let params = crate::backend::motion::TransferParams::automatic(speed_mm_s);
    crate::backend::motion::transfer(cell, ctx, loc, &q, &params, "the next location")
        .map(|r| r.moves)
}
