//! Calibrating the sensor's clock against the controller's (issue 14,
//! `seampilot calibrate-timing`). With the sensor over the calibration seam
//! (xs along it), the robot crosses the seam back and forth along ys on the
//! move at two or more speeds. Every reading is paired with the TCP at the
//! controller time the *assumed* clock gives; an error Δ in that clock puts
//! the seam `v·Δ` further along the motion — one way going out, the other
//! coming back — so [`fit_timing`] over all crossings separates Δ (and the
//! drift, the crossings being spread over the run) from the seam's position.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::cell::Cell;
use super::devices::{PathRequest, SeamReading};
use super::procedure::{During, ProcedureContext, ProcedureError, ProcedureEvent, run_safely};
use super::timing::{CrossingSample, PoseTrack, TimingFit, fit_timing};
use crate::geometry::Location;
use crate::model::timing::SensorClock;

/// What the timing calibration can be told.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimingParams {
    /// The crossing speeds (mm/s); at least two different ones.
    pub speeds_mm_s: Vec<f64>,
    /// Crossings (one way each) per speed; even, so each speed goes both ways.
    pub crossings_per_speed: usize,
    /// How far either side of the seam each crossing goes, along ys (mm).
    pub half_width_mm: f64,
    /// The clock assumed before (the sensor tool's, if it has one).
    pub assumed: SensorClock,
    /// Fit the drift as well as the offset.
    pub fit_drift: bool,
}

impl Default for TimingParams {
    fn default() -> Self {
        Self {
            speeds_mm_s: vec![20.0, 50.0],
            crossings_per_speed: 6,
            half_width_mm: 6.0,
            assumed: SensorClock::SAME,
            fit_drift: true,
        }
    }
}

/// What the timing calibration found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingReport {
    /// The sensor's clock as measured, its offset at the crossings' middle
    /// (`clock.epoch_s`).
    pub clock: SensorClock,
    /// 1σ of the offset at the epoch (ms).
    pub sigma_ms: f64,
    /// 1σ of the drift (ppm; 0 when the drift was not fitted).
    pub drift_sigma_ppm: f64,
    /// RMS of the seam's scatter once the timing is right (µm).
    pub rms_um: f64,
    /// Readings used.
    pub readings: usize,
    /// The offset from each speed's crossings alone, at the same epoch
    /// (ms): they agree when nothing but the clocks makes the seam move
    /// with the direction.
    pub offset_by_speed_ms: Vec<(f64, f64)>,
    /// Robot time of the crossings (s).
    pub robot_time_s: f64,
}

impl TimingParams {
    fn validate(&self) -> Result<(), ProcedureError> {
        let bad = |m: String| Err(ProcedureError::Invalid(m));
        if self.speeds_mm_s.len() < 2 {
            return bad("the timing calibration needs at least two speeds".into());
        }
        for v in &self.speeds_mm_s {
            if let Err(m) = crate::files::limits::speed_mm_s("speed", *v) {
                return bad(m);
            }
        }
        if self.crossings_per_speed < 2 || self.crossings_per_speed % 2 == 1 {
            return bad(format!(
                "crossings_per_speed = {}: an even number ≥ 2 (each speed both ways)",
                self.crossings_per_speed
            ));
        }
        if !(self.half_width_mm.is_finite() && self.half_width_mm > 0.5) {
            return bad(format!(
                "half_width_mm = {}: more than 0.5 mm",
                self.half_width_mm
            ));
        }
        if !self.assumed.is_finite() {
            return bad("the assumed clock is not finite".into());
        }
        Ok(())
    }
}

/// One speed's readings and the controller's reports while they were taken.
struct Run {
    speed_mm_s: f64,
    readings: Vec<SeamReading>,
    track: PoseTrack,
}

/// Cross the seam at one speed, reading the sensor all the way.
fn cross(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    start: &Location,
    speed_mm_s: f64,
    p: &TimingParams,
) -> Result<Run, ProcedureError> {
    // Out to one side first from the middle, then side to side, back to the middle.
    let side = |s: f64| *start * Location::translation(0.0, s * p.half_width_mm, 0.0);
    let mut waypoints = vec![side(1.0)];
    for k in 1..p.crossings_per_speed {
        waypoints.push(side(if k % 2 == 1 { -1.0 } else { 1.0 }));
    }
    waypoints.push(*start);
    let what = format!("crossing the seam at {speed_mm_s:.0} mm/s");
    cell.robot
        .path(&PathRequest {
            waypoints,
            speed_mm_s,
            blend_mm: 1.0,
            basis: None,
        })
        .during(&what)?;
    let mut run = Run {
        speed_mm_s,
        readings: Vec::new(),
        track: PoseTrack::new(),
    };
    // Until the motion has ended and its last reports are in.
    let mut quiet = 0;
    while quiet < 20 {
        ctx.checkpoint()?;
        run.readings.push(cell.sensor.read().during(&what)?);
        let reports = cell.robot.path_reports().during(&what)?;
        for pose in reports.poses {
            run.track.push(pose);
        }
        if reports.progress.moving {
            quiet = 0;
        } else {
            quiet += 1;
        }
    }
    Ok(run)
}

/// The crossings' poses (the start and both sides) in one posture, inside
/// the workspace, before the first motion: refused up front with a way out
/// (issue 23: a crossing went out of reach by 2 mm after the clock
/// calibration had started).
fn preflight_crossing(
    cell: &mut Cell,
    start: &Location,
    p: &TimingParams,
) -> Result<(), ProcedureError> {
    let state = cell.robot.state().during("reading the robot's joints")?;
    let sides = [1.0, -1.0].map(|s| *start * Location::translation(0.0, s * p.half_width_mm, 0.0));
    let poses = [*start, sides[0], sides[1]];
    let label = |i: usize| match i {
        0 => "the crossing's start".to_owned(),
        1 => format!("the crossing's +{:.0} mm side", p.half_width_mm),
        _ => format!("the crossing's -{:.0} mm side", p.half_width_mm),
    };
    crate::backend::motion::preflight(
        cell.robot.model(),
        &state.tool,
        &poses,
        &state.joints,
        crate::backend::motion::Chain::Sequence,
        &label,
    )
    .map_err(ProcedureError::NotPossibleHere)?;
    if let Some(limits) = cell.robot.guard_limits() {
        crate::backend::motion::inside_workspace(limits, &poses, &label)
            .map_err(ProcedureError::NotPossibleHere)?;
    }
    Ok(())
}

/// The crossing samples of a run, paired with `clock`: the seam's world
/// position and the TCP's velocity, both along `across` (world).
fn samples(run: &Run, clock: &SensorClock, across: &Vector3<f64>) -> Vec<CrossingSample> {
    run.readings
        .iter()
        .filter_map(|r| {
            let point = r.point.filter(crate::model::SeamPoint::is_finite)?;
            let t_s = clock.controller_time_s(r.stamp_s?);
            let pose = run.track.pose_at(t_s).ok()?;
            let v = run.track.velocity_at(t_s).ok()?;
            let seam = pose * point.as_location();
            Some(CrossingSample {
                t_s,
                v_mm_s: v.dot(across),
                across_mm: seam.position().dot(across),
            })
        })
        .collect()
}

/// Calibrate the sensor's clock (see the module's words). The sensor TCP must
/// be over the calibration seam, xs along it, the seam in view.
///
/// # Errors
/// Bad parameters, the seam not in view at the start, a cell without
/// continuous motion or without stamped readings, a device failure, STOP.
pub fn calibrate_timing(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    p: &TimingParams,
) -> Result<TimingReport, ProcedureError> {
    p.validate()?;
    run_safely(cell, ctx, |cell, ctx| {
        let start = cell.robot.state().during("reading the start pose")?.tcp;
        let first = cell
            .sensor
            .read()
            .during("reading the sensor at the start")?;
        if !first.is_valid() {
            return Err(ProcedureError::SeamLost {
                during: "at the start: put the sensor over the calibration seam".into(),
            });
        }
        if first.stamp_s.is_none() {
            return Err(ProcedureError::Invalid(
                "the sensor does not stamp its readings: its clock cannot be calibrated".into(),
            ));
        }
        preflight_crossing(cell, &start, p)?;
        let across = start.rotation().column(1).into_owned();
        let t0 = cell.now_s();
        let mut runs = Vec::new();
        for (i, &v) in p.speeds_mm_s.iter().enumerate() {
            ctx.emit(ProcedureEvent::Progress {
                fraction: i as f64 / p.speeds_mm_s.len() as f64,
                message: format!("crossing the seam at {v:.0} mm/s"),
            });
            runs.push(cross(cell, ctx, &start, v, p)?);
        }
        let robot_time_s = cell.now_s() - t0;
        let all: Vec<CrossingSample> = runs
            .iter()
            .flat_map(|r| samples(r, &p.assumed, &across))
            .collect();
        let fit: TimingFit = fit_timing(p.assumed, &all, p.fit_drift)
            .map_err(|e| ProcedureError::Invalid(e.to_string()))?;
        let offset_by_speed_ms = runs
            .iter()
            .filter_map(|r| {
                let s = samples(r, &fit.clock, &across);
                fit_timing(fit.clock, &s, false)
                    .ok()
                    .map(|f| (r.speed_mm_s, f.clock.at_epoch(fit.clock.epoch_s).offset_ms))
            })
            .collect();
        ctx.emit(ProcedureEvent::Log {
            message: format!(
                "sensor clock: offset {:.3} ms ± {:.3} ms at controller time {:.1} s, drift {:.1} ppm, seam scatter {:.1} µm RMS",
                fit.clock.offset_ms, fit.sigma_ms, fit.clock.epoch_s, fit.clock.drift_ppm, fit.rms_um
            ),
        });
        Ok(TimingReport {
            clock: fit.clock,
            sigma_ms: fit.sigma_ms,
            drift_sigma_ppm: fit.drift_sigma_ppm,
            rms_um: fit.rms_um,
            readings: fit.samples,
            offset_by_speed_ms,
            robot_time_s,
        })
    })
}
