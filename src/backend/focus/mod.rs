//! Laser-focus TCP calibration with a beam analyzer (paper §3, last part;
//! SPEC §2.2): where the laser's focus really is on the flange.
//!
//! The beam analyzer's measurement plane replaces the calibration plane S,
//! the focus is the waist of an ISO 11146 caustic fit, and the sensor
//! calibration's machinery does the rest ([`crate::backend::tcp`]: eq. 3 and
//! its equivalents, eq. 4, the iteration with its history, the
//! least-squares estimator with covariance, the Monte Carlo harness).
//!
//! * [`FocusMethod::Paper`] — caustics at 0, ±θ about yA and xA, the move
//!   method, iterate.
//! * [`FocusMethod::Best`] (default) — caustics at more orientations and one
//!   least-squares estimate from the waists and the beam centroids.
//!
//! Safety first ([`laser`]): the operator confirms the position, then arming
//! the laser at a stated power within the analyzer's rating; pulses are
//! bounded; any failure switches the laser off before anything else
//! (`procedure::run_safely`). The procedure starts where the operator put the
//! robot (assumed focus over the analyzer, beam along its normal), ends there
//! with the assumed tool active, and never changes `cell.tools`.

pub mod best;
pub mod caustic;
pub mod laser;
pub mod paper;
pub mod scan;

use serde::{Deserialize, Serialize};

use self::best::FocusEstimate;
use self::caustic::BeamNoise;
use self::laser::{LaserLimits, LaserSession};
use self::scan::{Caustic, CausticSpec, ScanCtx, ScanParams, caustic};
use crate::backend::calibration::ToolCalibration;
use crate::backend::cell::Cell;
use crate::backend::procedure::{
    Axis, ConfirmKind, ConfirmRequest, During, ProcedureContext, ProcedureError, ProcedureEvent,
    run_safely,
};
use crate::backend::tcp::components::compose;
use crate::backend::tcp::iteration::{IterationRecord, StopRule};
use crate::backend::tcp::measure::{Motion, pose_label};
use crate::backend::tcp::planner::reachable;
use crate::files::limits;
use crate::geometry::Location;

crate::model::named::named_enum! {
    /// Which focus calibration method.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum FocusMethod("method") {
        /// The paper's: caustics at 0, ±θ about yA and xA, iterated.
        Paper = "paper",
        /// Waists and centroids in one least-squares estimate.
        #[default]
        Best = "best",
    }
}

/// Everything the focus calibration can be told.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FocusParams {
    /// The method.
    pub method: FocusMethod,
    /// Laser power of every pulse (W); at most the analyzer's rating.
    pub power_w: f64,
    /// Length of every pulse (s).
    pub pulse_s: f64,
    /// The most emission time in total (s).
    pub max_laser_on_s: f64,
    /// Tilts θ about xA and yA (deg).
    pub theta_deg: [f64; 2],
    /// Best method: turns about the beam axis (deg), taken in order, each
    /// from the last (the other direction if joint 6 needs it).
    pub turns_deg: Vec<f64>,
    /// Caustic scans.
    pub scan: ScanParams,
    /// Paper method: stop when every |Vi| is below this (µm) …
    pub eps_stop_um: f64,
    /// … or below this many predicted σ.
    pub noise_floor_sigmas: f64,
    /// Paper method: the most iterations.
    pub max_iterations: usize,
    /// Robot positioning error per axis per move, 1σ (µm), for the weights.
    pub robot_um: f64,
    /// The analyzer's diameter noise per axis, 1σ (%).
    pub diameter_pct: f64,
    /// The analyzer's centroid noise, 1σ (µm).
    pub centroid_um: f64,
    /// Laser wavelength (nm), for M².
    pub wavelength_nm: f64,
    /// TCP speed of the procedure's moves (mm/s).
    pub speed_mm_s: f64,
}

impl Default for FocusParams {
    fn default() -> Self {
        Self {
            method: FocusMethod::Best,
            power_w: 100.0,
            pulse_s: 0.1,
            max_laser_on_s: 120.0,
            // 28° about yA leaves the RX90 5 mm short of the paper scenario's
            // analyzer on one side; 24° reaches both.
            theta_deg: [24.0, 24.0],
            turns_deg: vec![120.0, 240.0],
            scan: ScanParams::default(),
            eps_stop_um: 10.0,
            noise_floor_sigmas: 4.0,
            max_iterations: 6,
            robot_um: 50.0,
            diameter_pct: 1.0,
            centroid_um: 3.0,
            wavelength_nm: 1064.0,
            speed_mm_s: 50.0,
        }
    }
}

/// The most laser emission one focus calibration may ask for (s).
pub const MAX_LASER_ON_S: f64 = 600.0;

impl FocusParams {
    fn validate(&self) -> Result<(), ProcedureError> {
        let bad = |m: String| Err(ProcedureError::Invalid(m));
        for (i, t) in self.theta_deg.iter().enumerate() {
            if !(*t > 1.0 && *t <= 40.0) {
                return bad(format!("theta_deg[{i}] = {t}: expected 1° < θ ≤ 40°"));
            }
        }
        if self.scan.planes < 10 {
            return bad(format!(
                "scan.planes = {}: ISO 11146 asks for at least 10",
                self.scan.planes
            ));
        }
        if !(self.scan.range_rayleigh >= 1.5) {
            return bad(format!(
                "scan.range_rayleigh = {}: the scan must reach past 1.5 zR on both sides",
                self.scan.range_rayleigh
            ));
        }
        if self.scan.coarse_planes < 5 || !(self.scan.coarse_range_mm > 0.0) {
            return bad("the coarse search needs ≥ 5 planes over a positive range".into());
        }
        if !(self.speed_mm_s > 0.0) || self.max_iterations == 0 {
            return bad("speed_mm_s must be positive and max_iterations ≥ 1".into());
        }
        // Bounds of a real calibration, so a typo cannot run for days.
        if self.scan.planes > 1000 || self.scan.coarse_planes > 1000 || self.max_iterations > 100 {
            return bad(
                "scan.planes and scan.coarse_planes are at most 1000, max_iterations at most 100"
                    .into(),
            );
        }
        // Every number in its range (issue 26: 1e300 was taken, and a huge
        // range_rayleigh panicked). The total emission time above all has a
        // hard ceiling: ten minutes of laser on an analyzer.
        for (name, v, lo, hi, unit) in [
            ("power_w", self.power_w, 0.001, 100_000.0, "W"),
            ("pulse_s", self.pulse_s, 0.001, 10.0, "s"),
            (
                "max_laser_on_s",
                self.max_laser_on_s,
                0.001,
                MAX_LASER_ON_S,
                "s",
            ),
            (
                "scan.range_rayleigh",
                self.scan.range_rayleigh,
                1.5,
                10.0,
                "zR",
            ),
            (
                "scan.coarse_range_mm",
                self.scan.coarse_range_mm,
                0.01,
                200.0,
                "mm",
            ),
            ("eps_stop_um", self.eps_stop_um, 0.0, 10_000.0, "µm"),
            (
                "noise_floor_sigmas",
                self.noise_floor_sigmas,
                0.0,
                100.0,
                "",
            ),
            ("robot_um", self.robot_um, 0.0, 10_000.0, "µm"),
            ("diameter_pct", self.diameter_pct, 0.0, 100.0, "%"),
            ("centroid_um", self.centroid_um, 0.0, 10_000.0, "µm"),
            ("wavelength_nm", self.wavelength_nm, 100.0, 20_000.0, "nm"),
        ] {
            limits::within(name, v, lo, hi, unit).map_err(ProcedureError::Invalid)?;
        }
        limits::speed_mm_s("speed_mm_s", self.speed_mm_s).map_err(ProcedureError::Invalid)?;
        if self.turns_deg.len() > 16 {
            return bad(format!(
                "turns_deg: {} turns, at most 16",
                self.turns_deg.len()
            ));
        }
        for (i, t) in self.turns_deg.iter().enumerate() {
            limits::within(&format!("turns_deg[{i}]"), *t, -360.0, 360.0, "°")
                .map_err(ProcedureError::Invalid)?;
        }
        for (name, n, max) in [
            (
                "scan.coarse_extensions",
                self.scan.coarse_extensions.max(1),
                100,
            ),
            ("scan.max_rescans", self.scan.max_rescans.max(1), 100),
        ] {
            limits::count(name, n, max).map_err(ProcedureError::Invalid)?;
        }
        Ok(())
    }
}

/// The beam, as the final 0° caustic shows it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BeamSummary {
    /// Waist diameter (D4σ, µm).
    pub d0_um: f64,
    /// Rayleigh length (mm).
    pub rayleigh_mm: f64,
    /// Beam quality M².
    pub m2: f64,
    /// Full divergence angle (mrad).
    pub theta_mrad: f64,
    /// World z of the assumed focus when the waist is in the plane (mm).
    pub z0_mm: f64,
    /// Its 1σ (µm).
    pub z0_sigma_um: f64,
}

/// Everything the wizard shows, and what `calibrate-focus --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FocusReport {
    /// The method, the tool before and after, the correction and its σ
    /// (flattened: the JSON keeps them as the report's own fields).
    #[serde(flatten)]
    pub calibration: ToolCalibration<FocusMethod>,
    /// The beam.
    pub caustic: BeamSummary,
    /// Every caustic: planes and fit per orientation.
    pub caustics: Vec<Caustic>,
    /// Every iteration (the best method has one).
    pub iterations: Vec<IterationRecord<()>>,
    /// The best method's estimate.
    pub best: Option<FocusEstimate>,
    /// Orientations left out because the robot cannot take them.
    pub skipped: Vec<String>,
    /// The sensor tool the transform is taken from (the cell's table).
    pub sensor_tool: [f64; 6],
    /// Where the calibrated focus lies in the sensor frame:
    /// `inverse(sensor tool) : laser tool` as `[x, y, z, yaw, pitch, roll]`.
    pub sensor_to_laser: [f64; 6],
    /// The same from the simulator's true tools.
    pub true_sensor_to_laser: Option<[f64; 6]>,
    /// Moves.
    pub moves: usize,
    /// Cell time (s).
    pub robot_time_s: f64,
    /// Laser emission time (s).
    pub laser_on_s: f64,
    /// Laser pulses.
    pub pulses: usize,
    /// The parameters it ran with.
    pub params: FocusParams,
}

/// Calibrate the laser focus, starting where the robot is.
///
/// # Errors
/// Invalid parameters, no analyzer or laser, the operator declining, STOP or
/// abort, a laser or analyzer failure, no waist, an unreachable pose, no
/// convergence; the laser is switched off and the robot stopped first.
pub fn calibrate_focus(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &FocusParams,
) -> Result<FocusReport, ProcedureError> {
    p.validate()?;
    run_safely(cell, ctx, |cell, ctx| body(cell, ctx, p))
}

const STEPS: usize = 5;

/// How far a later iteration's scans may reach beyond the first's (mm),
/// for the workspace check before the laser is armed.
const FLOOR_DRIFT_MM: f64 = 3.0;

fn step(ctx: &mut dyn ProcedureContext, index: usize, name: &str) {
    ctx.emit(ProcedureEvent::Step {
        index,
        total: STEPS,
        name: name.to_owned(),
    });
}

#[allow(clippy::type_complexity)]
fn body(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &FocusParams,
) -> Result<FocusReport, ProcedureError> {
    step(ctx, 1, "confirm the start position");
    ctx.confirm(ConfirmRequest {
        kind: ConfirmKind::Positioned,
        message: "Put the assumed laser focus over the centre of the beam analyzer, the beam \
                  along its normal, within a few millimetres of its measurement plane."
            .into(),
    })?;
    let plane = cell.layout.analyzer_plane.ok_or_else(|| {
        ProcedureError::Invalid(
            "the cell's layout does not say where the beam analyzer's plane is".into(),
        )
    })?;
    let assumed = cell.tools.laser;
    cell.robot
        .set_tool(&assumed)
        .during("setting the assumed laser tool")?;
    let t0 = cell.now_s();
    let mut motion = Motion::start(cell, p.speed_mm_s)?;
    let start = motion.at;
    // Pre-flight: the start and its tilts about xA and yA in one posture
    // (the tilts reduced symmetrically where the placement asks, and said),
    // before the laser is armed or anything moves.
    let reference = cell
        .robot
        .state()
        .during("reading the robot's joints")?
        .joints;
    let (used, pre) = crate::backend::tcp::preflight::fit_clear(
        cell.robot.model(),
        &assumed,
        &start,
        &reference,
        [p.theta_deg[0], p.theta_deg[1], 0.0],
        crate::backend::tcp::TcpMethod::Best,
        &crate::backend::tcp::preflight::Slack::scans(p.scan.coarse_range_mm),
        cell.robot.guard_limits(),
    )
    .map_err(|mut e| {
        // The check is the TCP calibration's: say whose pose set it is.
        e.what = e.what.replace("(best method)", "(laser focus)");
        ProcedureError::NotPossibleHere(e)
    })?;
    for message in std::iter::once(pre.summary()).chain(pre.adaptations.iter().cloned()) {
        ctx.emit(ProcedureEvent::Progress {
            fraction: 0.0,
            message,
        });
    }
    let mut adapted = p.clone();
    adapted.theta_deg = [used[0], used[1]];
    let p = &adapted;
    let poses = crate::backend::tcp::preflight::pose_set(&start, used);
    // Every scan's two ends inside the workspace (the floor under the
    // analyzer), before the laser is armed.
    if let Some(limits) = cell.robot.guard_limits() {
        // The scan's range, and the drift of a later iteration's poses
        // (the paper method re-centres on its estimate) on top.
        let d = p.scan.coarse_range_mm + FLOOR_DRIFT_MM;
        let ends: Vec<Location> = poses
            .iter()
            .flat_map(|q| [q.shift(0.0, 0.0, -d), q.shift(0.0, 0.0, d)])
            .collect();
        crate::backend::motion::inside_workspace(limits, &ends, &|i| {
            format!(
                "the {} end of the scan at {} (laser focus)",
                if i % 2 == 0 { "lower" } else { "upper" },
                crate::backend::tcp::preflight::pose_name(i / 2, used)
            )
        })
        .map_err(ProcedureError::NotPossibleHere)?;
    }
    motion.adopt(cell, ctx, &start, &pre.plan, &poses)?;

    step(ctx, 2, "arm the laser");
    let mut laser = LaserSession::arm(
        cell,
        ctx,
        LaserLimits {
            power_w: p.power_w,
            pulse_s: p.pulse_s,
            max_on_s: p.max_laser_on_s,
        },
    )?;
    let noise = BeamNoise {
        robot_um: p.robot_um,
        diameter_pct: p.diameter_pct,
        centroid_um: p.centroid_um,
    };

    step(ctx, 3, &format!("caustics ({} method)", p.method.name()));
    let mut sc = ScanCtx {
        motion: &mut motion,
        laser: &mut laser,
        plane,
        noise,
        wavelength_nm: p.wavelength_nm,
        params: p.scan,
    };
    let (calibrated, iterations, caustics, cov, best, skipped): (
        Location,
        Vec<IterationRecord<()>>,
        Vec<Caustic>,
        [[f64; 3]; 3],
        Option<FocusEstimate>,
        Vec<String>,
    ) = match p.method {
        FocusMethod::Paper => {
            let stop = StopRule {
                eps_stop_um: p.eps_stop_um,
                noise_floor_sigmas: p.noise_floor_sigmas,
                max_iterations: p.max_iterations,
            };
            let it = paper::run(cell, ctx, &mut sc, &start, &assumed, p.theta_deg, &stop)?;
            let sigma = it.history.last().map_or([0.0; 3], |h| h.sigma_um);
            let cov = std::array::from_fn(|i| {
                std::array::from_fn(|j| if i == j { sigma[i] * sigma[i] } else { 0.0 })
            });
            let mut caustics = Vec::new();
            let mut records = Vec::new();
            for h in it.history {
                caustics.extend(h.detail);
                records.push(IterationRecord {
                    index: h.index,
                    tool: h.tool,
                    v_um: h.v_um,
                    sigma_um: h.sigma_um,
                    settled: h.settled,
                    detail: (),
                });
            }
            (it.tool, records, caustics, cov, None, Vec::new())
        }
        FocusMethod::Best => {
            let (caustics, skipped) = best_caustics(cell, ctx, &mut sc, &start, p)?;
            step(ctx, 4, "least-squares estimate");
            let est = best::estimate(&caustics, &plane)
                .map_err(|e| ProcedureError::Failed(format!("least-squares estimate: {e}")))?;
            ctx.emit(ProcedureEvent::Iteration {
                index: 1,
                v_um: est.v_mm.map(|v| v * 1e3),
            });
            let record = IterationRecord {
                index: 1,
                tool: assumed.to_array(),
                v_um: est.v_mm.map(|v| v * 1e3),
                sigma_um: est.sigma_um,
                settled: true,
                detail: (),
            };
            let tool = compose(&assumed, est.v_mm);
            let cov = est.cov_v_um2;
            (tool, vec![record], caustics, cov, Some(est), skipped)
        }
    };
    let robot_time_s = cell.now_s() - t0;
    let laser_on_s = laser.on_s;
    let pulses = laser.pulses;

    step(ctx, 5, "laser off, return to the start");
    cell.laser()
        .during("switching the laser off")?
        .off()
        .during("switching the laser off")?;
    cell.robot
        .set_tool(&assumed)
        .during("restoring the assumed laser tool")?;
    motion.resync(cell)?;
    motion.move_to(cell, ctx, &start, "the start position")?;

    let last0 = caustics
        .iter()
        .rev()
        .find(|c| c.angles_deg.iter().all(|a| a.abs() < 1e-9))
        .or(caustics.first())
        .ok_or_else(|| ProcedureError::Failed("no caustic was measured".into()))?;
    let beam = BeamSummary {
        d0_um: last0.fit.d0_um,
        rayleigh_mm: last0.fit.rayleigh_mm,
        m2: last0.fit.m2,
        theta_mrad: last0.fit.theta_mrad,
        z0_mm: last0.fit.z0_mm,
        z0_sigma_um: last0.fit.s0_sigma_um,
    };
    let truth = cell
        .truth
        .as_ref()
        .map(|t| (t.true_laser_tool(), t.true_sensor_tool()));
    let sensor = cell.tools.sensor;
    Ok(FocusReport {
        calibration: ToolCalibration::new(
            p.method,
            &assumed,
            &calibrated,
            truth.as_ref().map(|t| &t.0),
            cov,
        ),
        caustic: beam,
        caustics,
        iterations,
        best,
        skipped,
        sensor_tool: sensor.to_array(),
        sensor_to_laser: (sensor.inverse() * calibrated).to_array(),
        true_sensor_to_laser: truth.map(|(l, s)| (s.inverse() * l).to_array()),
        moves: motion.moves,
        robot_time_s,
        laser_on_s,
        pulses,
        params: p.clone(),
    })
}

/// `start` turned by `angle` about `axis` through the point `pivot` of its frame.
fn turned(start: &Location, pivot: &Location, axis: Axis, angle_deg: f64) -> Location {
    *start * *pivot * axis.rotation(angle_deg) * pivot.inverse()
}

/// The best method's caustics: 0°, the turns about the beam (each reached
/// from the last, all in the direction the robot's joint 6 allows, and back
/// the same way), the tilts; orientations the robot refuses are left out
/// (and named).
fn best_caustics(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    sc: &mut ScanCtx<'_>,
    start: &Location,
    p: &FocusParams,
) -> Result<(Vec<Caustic>, Vec<String>), ProcedureError> {
    let mut caustics: Vec<Caustic> = Vec::new();
    let mut skipped = Vec::new();
    let total = 1 + p.turns_deg.len() + 4;
    let reach = p.scan.coarse_range_mm;
    // Can the scan at `base` be taken from where the robot is now?
    // With the planned posture: every scan end has a solution in it with room
    // (the motion planner gets there through joint space where it must).
    let posture = sc.motion.posture;
    let takes = |cell: &mut Cell, base: &Location, turn_deg: f64| -> Result<bool, ProcedureError> {
        if let Some((config, seed)) = posture {
            let model = cell.robot.model().clone();
            let tool_inv = cell
                .robot
                .state()
                .during("reading the tool")?
                .tool
                .inverse();
            return Ok([-reach, 0.0, reach].iter().all(|dz| {
                crate::backend::motion::solution_in(
                    &model,
                    &(base.shift(0.0, 0.0, *dz) * tool_inv),
                    config,
                    &seed,
                )
                .is_some_and(|q| {
                    crate::geometry::Margin::of(&model, &q).score_deg()
                        >= crate::backend::motion::MIN_MARGIN_DEG
                })
            }));
        }
        for dz in [-reach, 0.0, reach] {
            if !reachable(cell, &base.shift(0.0, 0.0, dz), turn_deg.abs() + 60.0)
                .during("checking the caustic poses")?
            {
                return Ok(false);
            }
        }
        Ok(true)
    };
    // Every orientation turns about the focus as the 0° caustic found it
    // (`pivot`, in the start's tool frame), not about the assumed focus: a
    // focus far from where it was assumed then stays over the analyzer.
    let mut pivot = Location::identity();
    let measure = |cell: &mut Cell,
                   ctx: &mut dyn ProcedureContext,
                   sc: &mut ScanCtx<'_>,
                   caustics: &mut Vec<Caustic>,
                   pivot: &Location,
                   axis: Axis,
                   angle: f64|
     -> Result<(), ProcedureError> {
        let label = if angle == 0.0 {
            "0°".to_owned()
        } else {
            pose_label(axis, angle)
        };
        ctx.emit(ProcedureEvent::Progress {
            fraction: caustics.len() as f64 / total as f64,
            message: format!("caustic at {label}"),
        });
        let mut angles = [0.0; 3];
        angles[axis.index()] = angle;
        let spec = CausticSpec {
            base: turned(start, pivot, axis, angle),
            orientation: label,
            angles_deg: angles,
            iteration: 1,
            expect: caustics.first().map(|c| (c.fit.s0_mm, c.fit.rayleigh_mm)),
        };
        caustics.push(caustic(cell, ctx, sc, &spec)?);
        Ok(())
    };
    measure(cell, ctx, sc, &mut caustics, &pivot, Axis::Z, 0.0)?;
    if let Some(c0) = caustics.first() {
        // Where the waist crossed the plane, in the tool frame of the assumed
        // focus at that moment: a first estimate of V.
        let q = sc.plane.transform_point(&nalgebra::Vector3::new(
            c0.centroid_mm[0],
            c0.centroid_mm[1],
            0.0,
        ));
        let v0 = start
            .shift(0.0, 0.0, c0.fit.s0_mm)
            .inverse_transform_point(&q);
        pivot = Location::translation(v0.x, v0.y, v0.z);
    }

    // Turns about the beam axis.
    sc.motion.move_to(cell, ctx, start, "the start pose")?;
    let first = p.turns_deg.first().copied().unwrap_or(0.0);
    let sign = if first == 0.0 || takes(cell, &turned(start, &pivot, Axis::Z, first), first)? {
        1.0
    } else {
        -1.0
    };
    let mut visited = vec![0.0];
    for &t in &p.turns_deg {
        let turn = sign * t;
        let last = visited.last().copied().unwrap_or(0.0);
        let base = turned(start, &pivot, Axis::Z, turn);
        if !takes(cell, &base, turn - last)? {
            skipped.push(pose_label(Axis::Z, turn));
            ctx.emit(ProcedureEvent::Log {
                message: format!(
                    "caustic at {} left out: the robot cannot take it",
                    pose_label(Axis::Z, turn)
                ),
            });
            break;
        }
        measure(cell, ctx, sc, &mut caustics, &pivot, Axis::Z, turn)?;
        sc.motion.move_to(cell, ctx, &base, "the turned pose")?;
        visited.push(turn);
    }
    for &back in visited.iter().rev().skip(1) {
        let way = turned(start, &pivot, Axis::Z, back);
        sc.motion.move_to(cell, ctx, &way, "the way back")?;
    }

    // Tilts about yA and xA.
    for (axis, theta) in [(Axis::Y, p.theta_deg[1]), (Axis::X, p.theta_deg[0])] {
        for angle in [theta, -theta] {
            sc.motion.move_to(cell, ctx, start, "the start pose")?;
            if !takes(cell, &turned(start, &pivot, axis, angle), 0.0)? {
                skipped.push(pose_label(axis, angle));
                ctx.emit(ProcedureEvent::Log {
                    message: format!(
                        "caustic at {} left out: the robot cannot take it",
                        pose_label(axis, angle)
                    ),
                });
                continue;
            }
            measure(cell, ctx, sc, &mut caustics, &pivot, axis, angle)?;
        }
    }
    sc.motion.move_to(cell, ctx, start, "the start pose")?;
    if caustics.len() < 4 {
        return Err(ProcedureError::Failed(format!(
            "only {} caustic orientations are reachable: the estimate needs at least 4",
            caustics.len()
        )));
    }
    Ok((caustics, skipped))
}
