//! Sensor TCP calibration (paper §3, SPEC §2.1): where the seam sensor's TCP
//! really is on the flange.
//!
//! Two methods over the same measurements and formulas:
//! * [`TcpMethod::Paper`] — the paper's procedure: rotations of the assumed
//!   TCP about xA, yA, zA, L0/L+/L− by the move or measure method, eq. 3 and
//!   its equivalents, the choice per component by eq. 7, compose (eq. 4),
//!   iterate;
//! * [`TcpMethod::Best`] (default) — one least-squares estimate from a
//!   planned pose set, with the seam's line as nuisance unknowns and the
//!   covariance of V.
//!
//! Both start where the operator put the robot (assumed TCP over the
//! calibration seam, xs along it), ask for the operator's confirmation, end
//! with the Fig. 4 verification, and return the robot to where it started
//! with the assumed tool active. `cell.tools` is never changed: the caller
//! applies the result once the operator accepts it.

pub mod best;
pub mod components;
pub mod error_table;
pub mod iteration;
pub mod lsq;
pub mod measure;
pub mod model;
pub mod monte_carlo;
pub mod paper;
pub mod planner;
pub mod preflight;
pub mod verify;

use serde::{Deserialize, Serialize};

pub use error_table::{ErrorModel, ErrorRow, ErrorTableParams, error_table};

use self::best::BestEstimate;
use self::components::compose;
use self::iteration::{IterationRecord, StopRule};
use self::measure::{MeasureSettings, Motion, Observation, RotationSet};
use self::paper::{ComponentChoice, PaperSettings};
use self::planner::{NoiseModel, Plan, PlanParams};
use self::verify::{Verification, VerifyParams};
use crate::backend::calibration::ToolCalibration;
use crate::backend::cell::Cell;
use crate::backend::center::{CenterParams, center_on_seam};
use crate::backend::procedure::{
    ConfirmKind, ConfirmRequest, During, ProcedureContext, ProcedureError, ProcedureEvent,
    run_safely,
};
use crate::files::limits;
use crate::geometry::Location;

crate::model::named::named_enum! {
    /// Which calibration method.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum TcpMethod("method") {
        /// The paper's iterative procedure.
        Paper = "paper",
        /// Least squares over a planned pose set.
        #[default]
        Best = "best",
    }
}

/// Everything the calibration can be told.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TcpParams {
    /// The method.
    pub method: TcpMethod,
    /// Paper method: θ about xA, yA, zA (deg). Default: Table 1's 18°, 28°, 35°.
    pub theta_deg: [f64; 3],
    /// Paper method: stop when every |Vi| is below this (µm).
    pub eps_stop_um: f64,
    /// Paper method: … or below this many predicted σ (0: the paper's rule only).
    pub noise_floor_sigmas: f64,
    /// Paper method: the most iterations.
    pub max_iterations: usize,
    /// Readings averaged per pose; `None`: 1 for the paper method (its
    /// single shot), 10 for the best method.
    pub samples_per_pose: Option<usize>,
    /// Robot positioning error per axis per move, 1σ (µm): for the choice,
    /// the predictions and the weights.
    pub robot_um: f64,
    /// Sensor error on ys and zs per reading, 1σ (µm).
    pub sensor_um: f64,
    /// Eq. 6 with the xs term (exact off the plate).
    pub xs_term: bool,
    /// Move method: accept when the signal is below this (mm).
    pub search_tol_mm: f64,
    /// Move method: the most corrections per search.
    pub search_max_steps: usize,
    /// Best method: the pose planner.
    pub plan: PlanParams,
    /// Best method: flag a pose whose χ² (2 dof) exceeds this.
    pub reject_chi2: f64,
    /// Center on seam.
    pub center: CenterParams,
    /// TCP speed of the procedure's moves (mm/s).
    pub speed_mm_s: f64,
    /// Run the Fig. 4 verification at the end.
    pub verify: bool,
    /// Verification: angles per axis.
    pub verify_steps: usize,
    /// Verification: readings averaged per angle.
    pub verify_samples: usize,
    /// Verification band ±ε (µm); `None`: 3.5·√(2·Δr² + tol²/3 + Δs²/samples),
    /// tol being center on seam's tolerance.
    pub verify_band_um: Option<f64>,
    /// Before the pre-flight, turn xs along the seam and centre there
    /// (`center::align_with_seam`): for a start an operator jogged to, whose
    /// yaw about zs may be off by tens of degrees (`--from-here`).
    pub align_to_seam: bool,
}

impl Default for TcpParams {
    fn default() -> Self {
        Self {
            method: TcpMethod::Best,
            theta_deg: [18.0, 28.0, 35.0],
            eps_stop_um: 50.0,
            noise_floor_sigmas: 4.0,
            max_iterations: 6,
            samples_per_pose: None,
            robot_um: 50.0,
            sensor_um: 40.0,
            xs_term: true,
            search_tol_mm: 0.1,
            // With the paper's noise one correction leaves the signal
            // within ±0.1 mm about half the time (its error is 0.1–0.2 mm
            // there, seed 134 of the Monte Carlo): 8 steps failed 1 run in
            // 400, 16 leave about 1 in 10⁴ and cost nothing where it settles.
            search_max_steps: 16,
            plan: PlanParams::default(),
            reject_chi2: best::DEFAULT_REJECT_CHI2,
            center: CenterParams::default(),
            speed_mm_s: 50.0,
            verify: true,
            verify_steps: 7,
            verify_samples: 8,
            verify_band_um: None,
            align_to_seam: false,
        }
    }
}

impl TcpParams {
    /// Readings per pose for the method.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.samples_per_pose
            .unwrap_or(match self.method {
                TcpMethod::Paper => 1,
                TcpMethod::Best => 10,
            })
            .max(1)
    }

    /// The verification band (µm).
    #[must_use]
    pub fn band_um(&self) -> f64 {
        // The centred pose carries one robot error and the offset center on
        // seam accepted (up to its tolerance, ≈ uniform), every rotated pose
        // another robot error: 2·Δr² + tol²/3 + Δs²/n. 3.5σ keeps a correct
        // TCP passing all 21 samples about 98 % of the time.
        self.verify_band_um.unwrap_or_else(|| {
            let s2 = self.sensor_um.powi(2) / self.verify_samples.max(1) as f64;
            let tol2 = (self.center.tol_mm * 1e3).powi(2) / 3.0;
            3.5 * (2.0 * self.robot_um.powi(2) + tol2 + s2).sqrt()
        })
    }

    fn validate(&self) -> Result<(), ProcedureError> {
        let bad = |m: String| Err(ProcedureError::Invalid(m));
        for (i, t) in self.theta_deg.iter().enumerate() {
            if !(*t > 1.0 && *t <= 45.0) {
                return bad(format!(
                    "theta_deg[{i}] = {t}: the rotations need 1° < θ ≤ 45°"
                ));
            }
        }
        for (i, t) in self.plan.limits_deg.iter().enumerate() {
            if !(*t > 1.0 && *t <= 45.0) {
                return bad(format!("plan.limits_deg[{i}] = {t}: expected 1° < θ ≤ 45°"));
            }
        }
        if !(self.robot_um >= 0.0 && self.sensor_um >= 0.0) {
            return bad("robot_um and sensor_um must be ≥ 0".into());
        }
        if !(self.speed_mm_s > 0.0) {
            return bad(format!(
                "speed_mm_s = {}: must be positive",
                self.speed_mm_s
            ));
        }
        if !(self.search_tol_mm > 0.0) {
            return bad(format!(
                "search_tol_mm = {}: must be positive",
                self.search_tol_mm
            ));
        }
        if self.max_iterations == 0 {
            return bad("max_iterations must be at least 1".into());
        }
        // Bounds of a real calibration, so a typo cannot run for days.
        if self.max_iterations > 100 {
            return bad(format!(
                "max_iterations = {}: at most 100",
                self.max_iterations
            ));
        }
        for (name, n) in [
            ("samples_per_pose", self.samples()),
            ("verify_samples", self.verify_samples),
        ] {
            if n > 200 {
                return bad(format!("{name} = {n}: expected 1 … 200"));
            }
        }
        // Every other number in its range (issue 26: 1e300 was taken).
        let c = &self.center;
        for (name, v, lo, hi, unit) in [
            ("eps_stop_um", self.eps_stop_um, 0.0, 10_000.0, "µm"),
            (
                "noise_floor_sigmas",
                self.noise_floor_sigmas,
                0.0,
                100.0,
                "",
            ),
            ("robot_um", self.robot_um, 0.0, 10_000.0, "µm"),
            ("sensor_um", self.sensor_um, 0.0, 10_000.0, "µm"),
            ("search_tol_mm", self.search_tol_mm, 0.001, 10.0, "mm"),
            ("plan.max_tilt_deg", self.plan.max_tilt_deg, 1.0, 60.0, "°"),
            (
                "plan.max_joint_change_deg",
                self.plan.max_joint_change_deg,
                1.0,
                360.0,
                "°",
            ),
            ("plan.min_crossing", self.plan.min_crossing, 0.0, 1.0, ""),
            ("reject_chi2", self.reject_chi2, 1.0, 1000.0, ""),
            ("center.tol_mm", c.tol_mm, 0.001, 5.0, "mm"),
            ("center.tol_rho_deg", c.tol_rho_deg, 0.01, 10.0, "°"),
            (
                "verify_band_um",
                self.verify_band_um.unwrap_or(100.0),
                1.0,
                10_000.0,
                "µm",
            ),
        ] {
            limits::within(name, v, lo, hi, unit).map_err(ProcedureError::Invalid)?;
        }
        limits::speed_mm_s("speed_mm_s", self.speed_mm_s).map_err(ProcedureError::Invalid)?;
        limits::speed_mm_s("center.speed_mm_s", c.speed_mm_s).map_err(ProcedureError::Invalid)?;
        for (name, n, max) in [
            ("search_max_steps", self.search_max_steps, 100),
            ("plan.levels", self.plan.levels, 101),
            ("plan.poses", self.plan.poses, 1000),
            ("plan.stations_mm", self.plan.stations_mm.len().max(1), 100),
            ("verify_steps", self.verify_steps.max(1), 1000),
            ("center.samples", c.samples, 200),
            ("center.max_steps", c.max_steps.max(1), 100),
        ] {
            limits::count(name, n, max).map_err(ProcedureError::Invalid)?;
        }
        if let Some(x) = self.plan.stations_mm.iter().find(|x| !(x.abs() <= 500.0)) {
            return bad(format!("plan.stations_mm: {x} mm: expected −500 … 500"));
        }
        Ok(())
    }

    fn noise(&self, alpha_deg: f64) -> NoiseModel {
        NoiseModel {
            robot_um: self.robot_um,
            // A floor so that a noise-free model still has finite weights.
            sensor_um: self.sensor_um.max(0.1),
            samples: self.samples(),
            alpha_deg,
        }
    }
}

/// What the best method did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BestDetails {
    /// The planned poses.
    pub plan: Plan,
    /// The observations (one per pose).
    pub observations: Vec<Observation>,
    /// The estimate.
    pub estimate: BestEstimate,
}

/// What the paper method did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperDetails {
    /// Which rotation and method gave each component.
    pub choice: [ComponentChoice; 3],
}

/// Everything the wizard shows, and what `calibrate-tcp --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TcpReport {
    /// The method, the tool before and after, the correction and its σ
    /// (flattened: the JSON keeps them as the report's own fields).
    #[serde(flatten)]
    pub calibration: ToolCalibration<TcpMethod>,
    /// Every iteration (the best method has one).
    pub iterations: Vec<IterationRecord<Vec<RotationSet>>>,
    /// Table 1 (eq. 7) for the paper's angles and the stated errors.
    pub error_table: Vec<ErrorRow>,
    /// Paper method details.
    pub paper: Option<PaperDetails>,
    /// Best method details.
    pub best: Option<BestDetails>,
    /// The Fig. 4 verification, when run.
    pub verification: Option<Verification>,
    /// Moves of the calibration (verification excluded).
    pub moves: usize,
    /// Sensor readings of the calibration.
    pub readings: usize,
    /// Cell time of the calibration, verification excluded (s).
    pub robot_time_s: f64,
    /// The parameters it ran with (the angles as the pre-flight check fitted them).
    pub params: TcpParams,
    /// The pre-flight check: the posture held, and what was adapted to the placement.
    pub preflight: Option<crate::backend::motion::Preflight>,
}

/// Calibrate the seam sensor's TCP, starting where the robot is.
///
/// # Errors
/// Invalid parameters, the operator declining, STOP or abort, seam lost,
/// an unreachable pose, no convergence; the cell is halted first.
pub fn calibrate_tcp(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &TcpParams,
) -> Result<TcpReport, ProcedureError> {
    p.validate()?;
    run_safely(cell, ctx, |cell, ctx| body(cell, ctx, p))
}

const STEPS: usize = 5;

fn step(ctx: &mut dyn ProcedureContext, index: usize, name: &str) {
    ctx.emit(ProcedureEvent::Step {
        index,
        total: STEPS,
        name: name.to_owned(),
    });
}

fn body(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &TcpParams,
) -> Result<TcpReport, ProcedureError> {
    step(ctx, 1, "confirm the start position");
    ctx.confirm(ConfirmRequest {
        kind: ConfirmKind::Positioned,
        message: "Put the assumed sensor TCP over the butt seam of the calibration plates, \
                  xs along the seam, the seam in view."
            .into(),
    })?;
    let assumed = cell.tools.sensor;
    cell.robot
        .set_tool(&assumed)
        .during("setting the assumed sensor tool")?;
    let alpha = cell.sensor.info().alpha_deg;
    let t0 = cell.now_s();
    let mut motion = Motion::start(cell, p.speed_mm_s)?;
    if p.align_to_seam {
        let a = crate::backend::center::align_with_seam(cell, ctx, &p.center)?;
        motion.moves += a.moves;
        motion.resync(cell)?;
        ctx.emit(ProcedureEvent::Log {
            message: format!(
                "xs turned {:+.1}° about zs to run along the seam ({} moves)",
                a.yaw_deg, a.moves
            ),
        });
    }
    let start = motion.at;
    // Where the centring will take the start, by its first reading: the
    // pose sets of every iteration sit there (a seam not in view is the
    // centring's to report).
    let slack = if p.center.correct_rho {
        match motion.read(cell, ctx, p.center.samples, "the start") {
            Ok(point) => preflight::Slack::centring(&point, p.center.tol_rho_deg),
            Err(ProcedureError::SeamLost { .. }) => preflight::Slack::default(),
            Err(e) => return Err(e),
        }
    } else {
        preflight::Slack::default()
    };
    // Pre-flight: the whole pose set in one posture before the first move
    // (angles reduced symmetrically where the placement asks, and said).
    let reference = cell
        .robot
        .state()
        .during("reading the robot's joints")?
        .joints;
    let angles = match p.method {
        TcpMethod::Paper => p.theta_deg,
        TcpMethod::Best => p.plan.limits_deg,
    };
    // The paper method's tilts kept clear of the cell's parts too (a tilt
    // that would drive the nozzle into the plates is reduced up front); the
    // best method's planner leaves out the candidates the guard refuses.
    let keep_out = match p.method {
        TcpMethod::Paper => cell.robot.guard_limits(),
        TcpMethod::Best => None,
    };
    let (used, pre) = preflight::fit_clear(
        cell.robot.model(),
        &assumed,
        &start,
        &reference,
        angles,
        p.method,
        &slack,
        keep_out,
    )
    .map_err(ProcedureError::NotPossibleHere)?;
    ctx.emit(ProcedureEvent::Progress {
        fraction: 0.0,
        message: pre.summary(),
    });
    let mut pre = pre;
    if p.method == TcpMethod::Best && !pre.adaptations.is_empty() {
        pre.adaptations = vec![format!(
            "the posture was chosen for tilts up to ±{:.0}°/±{:.0}°/±{:.0}° about xA/yA/zA; the pose planner keeps the candidates it reaches",
            used[0], used[1], used[2]
        )];
    }
    for a in &pre.adaptations {
        ctx.emit(ProcedureEvent::Progress {
            fraction: 0.0,
            message: a.clone(),
        });
    }
    // The paper's equations take the fitted angles; the best method keeps
    // its candidate grid and its planner drops what the posture cannot reach.
    let mut adapted = p.clone();
    if p.method == TcpMethod::Paper {
        adapted.theta_deg = used;
    }
    let p = &adapted;
    let poses = preflight::pose_set(&start, used);
    motion.adopt(cell, ctx, &start, &pre.plan, &poses)?;
    let settings = MeasureSettings {
        alpha_deg: alpha,
        samples: p.samples(),
        xs_term: p.xs_term,
        search_tol_mm: p.search_tol_mm,
        search_max_steps: p.search_max_steps,
    };
    let table = error_table(&ErrorTableParams {
        alpha_deg: alpha,
        theta_deg: p.theta_deg,
        robot_um: p.robot_um,
        sensor_um: p.sensor_um,
        ..ErrorTableParams::default()
    });

    step(ctx, 2, &format!("measure ({} method)", p.method.name()));
    let (calibrated, iterations, cov_um2, paper, best) = match p.method {
        TcpMethod::Paper => {
            let s = PaperSettings {
                theta_deg: p.theta_deg,
                robot_um: p.robot_um,
                sensor_um: p.sensor_um,
                measure: settings,
                center: p.center,
                stop: StopRule {
                    eps_stop_um: p.eps_stop_um,
                    noise_floor_sigmas: p.noise_floor_sigmas,
                    max_iterations: p.max_iterations,
                },
            };
            let (it, choice) = paper::run(cell, ctx, &mut motion, &assumed, &s)?;
            let sigma = it.history.last().map_or([0.0; 3], |h| h.sigma_um);
            let cov: [[f64; 3]; 3] = std::array::from_fn(|i| {
                std::array::from_fn(|j| if i == j { sigma[i] * sigma[i] } else { 0.0 })
            });
            (
                it.tool,
                it.history,
                cov,
                Some(PaperDetails { choice }),
                None,
            )
        }
        TcpMethod::Best => {
            let (tool, details) = run_best(cell, ctx, &mut motion, &assumed, p, &settings)?;
            let record = IterationRecord {
                index: 1,
                tool: assumed.to_array(),
                v_um: details.estimate.v_mm.map(|v| v * 1e3),
                sigma_um: details.estimate.sigma_um,
                settled: true,
                detail: Vec::new(),
            };
            let cov = details.estimate.cov_v_um2;
            (tool, vec![record], cov, None, Some(details))
        }
    };
    let moves = motion.moves;
    let readings = motion.readings;
    let robot_time_s = cell.now_s() - t0;

    let verification = if p.verify {
        step(ctx, 4, "verify (Fig. 4)");
        cell.robot
            .set_tool(&calibrated)
            .during("setting the calibrated tool")?;
        motion.resync(cell)?;
        let vp = VerifyParams {
            limits_deg: p.plan.limits_deg,
            steps: p.verify_steps,
            samples: p.verify_samples,
            band_um: p.band_um(),
        };
        Some(verify::verify(cell, ctx, &mut motion, &p.center, &vp)?)
    } else {
        None
    };

    step(ctx, 5, "return to the start");
    cell.robot
        .set_tool(&assumed)
        .during("restoring the assumed sensor tool")?;
    motion.resync(cell)?;
    motion.move_to(cell, ctx, &start, "the start position")?;

    let truth = cell.truth.as_ref().map(|t| t.true_sensor_tool());
    Ok(TcpReport {
        calibration: ToolCalibration::new(p.method, &assumed, &calibrated, truth.as_ref(), cov_um2),
        iterations,
        error_table: table,
        paper,
        best,
        verification,
        moves,
        readings,
        robot_time_s,
        params: p.clone(),
        preflight: Some(pre),
    })
}

fn run_best(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    motion: &mut Motion,
    assumed: &Location,
    p: &TcpParams,
    s: &MeasureSettings,
) -> Result<(Location, BestDetails), ProcedureError> {
    ctx.emit(ProcedureEvent::Progress {
        fraction: 0.0,
        message: "center on seam".into(),
    });
    let c = center_on_seam(cell, ctx, &p.center)?;
    motion.moves += c.moves;
    motion.readings += (c.steps + 1) * p.center.samples;
    motion.at = c.location;
    let base = c.location;
    let noise = p.noise(s.alpha_deg);
    let plan = planner::plan(cell, &base, &p.plan, &noise)?;
    ctx.emit(ProcedureEvent::Log {
        message: format!(
            "planned {} poses ({} of {} candidates reachable), predicted σ = ({:.1}, {:.1}, {:.1}) µm",
            plan.poses.len(),
            plan.reachable,
            plan.candidates,
            plan.predicted_sigma_um[0],
            plan.predicted_sigma_um[1],
            plan.predicted_sigma_um[2]
        ),
    });
    let mut observations = Vec::with_capacity(plan.poses.len());
    let n = plan.poses.iter().filter(|p| p.measure).count();
    let mut k = 0_usize;
    for pp in &plan.poses {
        if !pp.measure {
            motion.move_to(cell, ctx, &pp.pose, "a via pose")?;
            continue;
        }
        k += 1;
        let label = format!(
            "pose {k}/{n} (x {:+.0} mm, rx {:+.0}°, ry {:+.0}°, rz {:+.0}°)",
            pp.station_mm, pp.angles_deg[0], pp.angles_deg[1], pp.angles_deg[2]
        );
        ctx.emit(ProcedureEvent::Progress {
            fraction: (k - 1) as f64 / n as f64,
            message: label.clone(),
        });
        // A pose the planner accepted whose way the cell still refuses (the
        // back-off of a joint-space transfer out of reach, a collision on the
        // sweep) is left out, as the planner leaves out what it cannot reach:
        // the robot is where the refusal left it, at rest, and goes on from there.
        match motion.move_to(cell, ctx, &pp.pose, &label) {
            Ok(()) => {}
            Err(ProcedureError::Device { source, .. })
                if crate::backend::motion::is_way_refused(&source) =>
            {
                ctx.emit(ProcedureEvent::Log {
                    message: format!("{label} left out: {source}"),
                });
                motion.resync(cell)?;
                continue;
            }
            Err(e) => return Err(e),
        }
        let point = motion.read(cell, ctx, s.samples, &label)?;
        observations.push(Observation {
            pose: pp.pose,
            travel_mm: [0.0; 3],
            point,
        });
    }
    motion.move_to(cell, ctx, &base, "the centred pose")?;
    step(ctx, 3, "least-squares estimate");
    let estimate = best::estimate(&base, &observations, &noise, p.reject_chi2)
        .map_err(|e| ProcedureError::Failed(format!("least-squares estimate: {e}")))?;
    for f in &estimate.flagged {
        ctx.emit(ProcedureEvent::Log {
            message: format!(
                "pose {} left out as a bad measurement: χ² = {:.1} (residual ys {:.0} µm, zs {:.0} µm)",
                f.index + 1,
                f.chi2,
                f.residual_um[0],
                f.residual_um[1]
            ),
        });
    }
    ctx.emit(ProcedureEvent::Iteration {
        index: 1,
        v_um: estimate.v_mm.map(|v| v * 1e3),
    });
    let tool = compose(assumed, estimate.v_mm);
    Ok((
        tool,
        BestDetails {
            plan,
            observations,
            estimate,
        },
    ))
}
