//! The device side of the calibration: moving the assumed TCP to a rotation
//! of itself, reading the sensor, and getting L0, L+, L− by the **move
//! method** (a search along world z — across the seam for zA — until the
//! sensor reads zero within a tolerance) or the **measure method** (eq. 5,
//! eq. 6 with the xs term off the plate).
//!
//! Both methods record an [`Observation`]: the commanded pose of the final
//! reading, the travel from the rotated pose, and the reading. The distance
//! is `L = travel·e + distance(reading)`, with e the measured direction of the
//! unrotated frame; for the move method the reading is (nearly) zero, so L
//! is the travel — the paper's definition — and the residual below the
//! search tolerance is not thrown away.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::components::{
    LMethod, distance_from_reading, move_sensitivity, move_signal, v_from_distances,
};
use crate::backend::cell::Cell;
use crate::backend::devices::{DeviceError, MoveRequest, SeamPoint};
use crate::backend::guard::{SafetyError, interpolate};
use crate::backend::procedure::{Axis, During, ProcedureContext, ProcedureError, ProcedureEvent};
use crate::geometry::{ArmConfig, Joints, Location};

/// Largest reorientation of one automatic move (deg); larger ones are split.
/// Below the safety guard's 45° default.
pub const MAX_ROTATION_STEP_DEG: f64 = 40.0;
/// Longest translation of one automatic move (mm); below the guard's 60 mm.
pub const MAX_TRANSLATION_STEP_MM: f64 = 50.0;

/// Moves and readings of a procedure, counted, with events and checkpoints.
#[derive(Clone, Debug)]
pub struct Motion {
    /// Where the active tool's TCP was last commanded (world).
    pub at: Location,
    /// TCP speed of the procedure's moves (mm/s).
    pub speed_mm_s: f64,
    /// Moves made.
    pub moves: usize,
    /// Sensor readings taken (each averaged reading counts its samples).
    pub readings: usize,
    /// The posture the motion planner chose for the procedure's poses (its
    /// configuration and the joints at the centred pose), once adopted:
    /// moves the straight line cannot make go through joint space to it.
    pub posture: Option<(ArmConfig, Joints)>,
    /// Moves through joint space (back off, re-configure, come back).
    pub transfers: usize,
}

impl Motion {
    /// Start at the robot's current TCP.
    ///
    /// # Errors
    /// The robot cannot report where it is.
    pub fn start(cell: &mut Cell, speed_mm_s: f64) -> Result<Self, ProcedureError> {
        let at = cell
            .robot
            .state()
            .during("reading the robot's location")?
            .tcp;
        Ok(Self {
            at,
            speed_mm_s,
            moves: 0,
            readings: 0,
            posture: None,
            transfers: 0,
        })
    }

    /// Re-read where the robot is (after another routine moved it).
    ///
    /// # Errors
    /// The robot cannot report where it is.
    pub fn resync(&mut self, cell: &mut Cell) -> Result<(), ProcedureError> {
        self.at = cell
            .robot
            .state()
            .during("reading the robot's location")?
            .tcp;
        Ok(())
    }

    /// Move the TCP to `target` in straight automatic moves, split so that no
    /// move reorients more than [`MAX_ROTATION_STEP_DEG`] or travels more
    /// than [`MAX_TRANSLATION_STEP_MM`]. A checkpoint precedes every move.
    ///
    /// # Errors
    /// STOP, abort, or a refused or failed move (`what` says where to).
    pub fn move_to(
        &mut self,
        cell: &mut Cell,
        ctx: &mut dyn ProcedureContext,
        target: &Location,
        what: &str,
    ) -> Result<(), ProcedureError> {
        let from = self.at;
        if from.approx_eq(target, 1e-9, 1e-12) {
            return Ok(());
        }
        let n = ((from.angle_to_deg(target) / MAX_ROTATION_STEP_DEG)
            .max(from.distance_mm(target) / MAX_TRANSLATION_STEP_MM)
            .ceil() as usize)
            .max(1);
        let steps: Vec<Location> = (1..=n)
            .map(|i| {
                if i == n {
                    *target
                } else {
                    interpolate(&from, target, i as f64 / n as f64)
                }
            })
            .collect();
        // The straight way, if the guard takes its first step and the model
        // follows the rest without a configuration change; otherwise through
        // joint space to the planned posture's joints at the target.
        if let Some((config, seed)) = self.posture
            && !self.straight_way_exists(cell, &steps)?
        {
            let model = cell.robot.model().clone();
            let tool = cell.robot.state().during("reading the tool")?.tool;
            let flange = *target * tool.inverse();
            // The planned configuration; where a later iteration's pose has
            // drifted out of it (re-centred, the tool corrected), the one
            // with the most room there: each pose of a rotation set is a
            // measurement of its own, its posture does not matter to it.
            let q = crate::backend::motion::solution_in(&model, &flange, config, &seed)
                .or_else(|| {
                    let q = crate::backend::motion::best_solution(&model, &flange, &seed)?;
                    ctx.emit(ProcedureEvent::Log {
                        message: format!(
                            "{what}: out of the planned configuration {config}, taken in {}",
                            ArmConfig::of(&model, &q)
                        ),
                    });
                    Some(q)
                })
                .ok_or_else(|| {
                    let during = format!(
                        "{what} is not reachable in the planned configuration {config}, nor in any other"
                    );
                    match model.inverse_all(&flange, &seed) {
                        Err(k) => ProcedureError::Device {
                            during,
                            source: DeviceError::Unreachable(k),
                        },
                        Ok(_) => ProcedureError::Failed(during),
                    }
                })?;
            let r = crate::backend::motion::transfer(
                cell,
                ctx,
                target,
                &q,
                &crate::backend::motion::TransferParams::automatic(self.speed_mm_s),
                what,
            )?;
            self.moves += r.moves;
            self.transfers += 1;
            self.at = *target;
            return Ok(());
        }
        for step in steps {
            ctx.checkpoint()?;
            cell.robot
                .move_to(&MoveRequest::linear(step, self.speed_mm_s))
                .during(&format!("moving to {what}"))?;
            self.moves += 1;
            self.at = step;
        }
        Ok(())
    }

    /// Does the straight way through `steps` exist from where the robot is:
    /// the guard accepts the first step, and the model follows every step
    /// without leaving the limits or jumping configuration?
    fn straight_way_exists(
        &self,
        cell: &mut Cell,
        steps: &[Location],
    ) -> Result<bool, ProcedureError> {
        let Some(first) = steps.first() else {
            return Ok(true);
        };
        match cell
            .robot
            .check_move(&MoveRequest::linear(*first, self.speed_mm_s))
        {
            Ok(()) => {}
            Err(e) if crate::backend::motion::is_way_refused(&e) => return Ok(false),
            Err(e) => return Err(ProcedureError::device("checking the way", e)),
        }
        let state = cell.robot.state().during("reading the robot's joints")?;
        let model = cell.robot.model();
        let tool_inv = state.tool.inverse();
        let mut q = state.joints;
        let mut at = state.tcp;
        for step in steps {
            let n = ((at.distance_mm(step) / 5.0)
                .max(at.angle_to_deg(step) / 2.0)
                .ceil() as usize)
                .clamp(1, 10_000);
            for i in 1..=n {
                let tcp = interpolate(&at, step, i as f64 / n as f64);
                let Ok(next) = model.inverse_nearest(&(tcp * tool_inv), &q) else {
                    return Ok(false);
                };
                if (0..6).any(|j| (next[j] - q[j]).abs() > 30.0)
                    || crate::geometry::Margin::of(model, &next).joint_deg < 0.5
                {
                    return Ok(false);
                }
                q = next;
            }
            at = *step;
        }
        Ok(true)
    }

    /// Adopt the planned posture: remember it, and if the robot is not in it
    /// at the centred pose `base`, go there through joint space.
    ///
    /// # Errors
    /// STOP, abort, or a transfer the cell refuses.
    pub fn adopt(
        &mut self,
        cell: &mut Cell,
        ctx: &mut dyn ProcedureContext,
        base: &Location,
        plan: &crate::backend::motion::PosturePlan,
        poses: &[Location],
    ) -> Result<(), ProcedureError> {
        let Some(q0) = plan.joints.first().copied() else {
            return Ok(());
        };
        self.posture = Some((plan.config, q0));
        let state = cell.robot.state().during("reading the robot's joints")?;
        let there = state.tcp.approx_eq(base, 1e-3, 1e-5);
        let same = (0..6).all(|j| (state.joints[j] - q0[j]).abs() < 1.0);
        if there && same {
            return Ok(());
        }
        if !there && ArmConfig::of(cell.robot.model(), &state.joints) == plan.config {
            // In the planned configuration already: the ordinary way.
            return self.move_to(cell, ctx, base, "the centred pose");
        }
        match crate::backend::motion::transfer(
            cell,
            ctx,
            base,
            &q0,
            &crate::backend::motion::TransferParams::automatic(self.speed_mm_s),
            "the planned posture",
        ) {
            Ok(r) => {
                self.moves += r.moves;
                self.transfers += 1;
                self.at = *base;
                Ok(())
            }
            // The way into the better posture is refused (its joint sweep
            // leaves the workspace, say): hold the plan in the configuration
            // the arm is in, if that one reaches every pose.
            Err(ProcedureError::Device { source, during })
                if crate::backend::motion::is_way_refused(&source) =>
            {
                let here = crate::backend::motion::plan_posture_in_place(
                    cell.robot.model(),
                    &state.tool,
                    poses,
                    &state.joints,
                    crate::backend::motion::Chain::Star,
                )
                .map_err(|_| ProcedureError::Device { source, during })?;
                ctx.emit(ProcedureEvent::Log {
                    message: format!(
                        "kept {}: the way into {} is refused",
                        here.config, plan.config
                    ),
                });
                self.posture = here.joints.first().map(|q| (here.config, *q));
                self.resync(cell)?;
                self.move_to(cell, ctx, base, "the centred pose")
            }
            Err(e) => Err(e),
        }
    }

    /// One averaged reading at the current pose, emitted as an event;
    /// *seam lost* is an error naming `label`.
    ///
    /// # Errors
    /// STOP, abort, a sensor failure, or seam lost.
    pub fn read(
        &mut self,
        cell: &mut Cell,
        ctx: &mut dyn ProcedureContext,
        samples: usize,
        label: &str,
    ) -> Result<SeamPoint, ProcedureError> {
        ctx.checkpoint()?;
        let reading = cell
            .sensor
            .read_averaged(samples.max(1))
            .during(&format!("reading the sensor at {label}"))?;
        self.readings += samples.max(1);
        ctx.emit(ProcedureEvent::Reading {
            label: label.to_owned(),
            tcp: self.at,
            reading,
        });
        reading
            .point
            .filter(SeamPoint::is_finite)
            .ok_or_else(|| ProcedureError::SeamLost {
                during: format!("at {label}"),
            })
    }
}

/// Does this refusal mean the pose itself is impossible (reach, joint
/// limits, the workspace, a collision) rather than the cell not being ready?
#[must_use]
pub fn pose_impossible(e: &DeviceError) -> bool {
    // The motion planner's "the way is refused", plus the step and turn
    // limits of automatic motion (a planned pose too far for one move).
    crate::backend::motion::is_way_refused(e)
        || matches!(
            e,
            DeviceError::Refused(
                SafetyError::StepTooLarge { .. } | SafetyError::RotationTooLarge { .. }
            )
        )
}

/// Was this a pose of the set that the arm cannot reach (out of reach,
/// past a joint limit, or a way the guard refuses as impossible)?
#[must_use]
pub fn pose_out_of_reach(e: &ProcedureError) -> bool {
    matches!(e, ProcedureError::Device { source, .. }
        if matches!(source, DeviceError::Unreachable(_)) || pose_impossible(source))
}

/// A reading and where it was taken.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// The commanded assumed TCP at the reading (world).
    pub pose: Location,
    /// Travel from the rotated pose to `pose` (world, mm); zero for the measure method.
    pub travel_mm: [f64; 3],
    /// The reading.
    pub point: SeamPoint,
}

/// L0, L+, L− from rotations of ±θ about one axis, and the components they give.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RotationSet {
    /// The axis rotated about.
    pub axis: Axis,
    /// Move or measure method.
    pub method: LMethod,
    /// θ (deg).
    pub theta_deg: f64,
    /// The unrotated pose (world).
    pub base: Location,
    /// The observations at 0, +θ, −θ.
    pub observations: [Observation; 3],
    /// L0, L+, L− (mm).
    pub l_mm: [f64; 3],
    /// The components of V this set gives (mm); `None` for the one it cannot see.
    pub v_mm: [Option<f64>; 3],
}

/// Which rotation set: the axis rotated about, the method, θ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetSpec {
    /// The axis rotated about.
    pub axis: Axis,
    /// Move or measure method.
    pub method: LMethod,
    /// θ (deg).
    pub theta_deg: f64,
}

/// The settings of the measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasureSettings {
    /// Sensor triangulation angle α (deg).
    pub alpha_deg: f64,
    /// Readings averaged per pose.
    pub samples: usize,
    /// Eq. 6 with the xs term.
    pub xs_term: bool,
    /// Move method: accept when |zs| (|ys| about zA) is below this (mm).
    pub search_tol_mm: f64,
    /// Move method: the most corrections per search.
    pub search_max_steps: usize,
}

/// The measured direction e of the unrotated frame, in world axes.
fn direction(base: &Location, axis: Axis) -> Vector3<f64> {
    match super::components::geometry(axis).along {
        Axis::X => base.x_axis(),
        Axis::Y => base.y_axis(),
        Axis::Z => base.z_axis(),
    }
}

/// The travel direction of the move method in world axes: world z for the
/// tilts over the plate (paper §3 (i)), across the seam for zA; pointing
/// toward plane S.
fn travel_direction(base: &Location, axis: Axis) -> Vector3<f64> {
    match axis {
        Axis::X | Axis::Y => {
            let down = -Vector3::z();
            if down.dot(&base.z_axis()) >= 0.0 {
                down
            } else {
                -down
            }
        }
        Axis::Z => base.y_axis(),
    }
}

/// L of an observation after a rotation of `angle_deg` about `axis` of `base`.
#[must_use]
pub fn distance_of(
    base: &Location,
    axis: Axis,
    angle_deg: f64,
    obs: &Observation,
    s: &MeasureSettings,
) -> f64 {
    let e = direction(base, axis);
    let t = Vector3::from(obs.travel_mm);
    t.dot(&e)
        + distance_from_reading(
            axis,
            obs.point.ys_mm,
            obs.point.zs_mm,
            angle_deg,
            s.alpha_deg,
            s.xs_term,
        )
}

/// The label of a pose, e.g. "yA +28°".
#[must_use]
pub fn pose_label(axis: Axis, angle_deg: f64) -> String {
    if angle_deg == 0.0 {
        "0°".to_owned()
    } else {
        format!("{}A {angle_deg:+.0}°", axis.name())
    }
}

/// Measure L0, L+, L− by rotating ±θ about `axis` of `base` (paper figs.
/// 3b–d). The poses are visited +θ, 0, −θ: the 0° reading then comes from a
/// fresh approach (the midpoint of the swing), so its robot error is not the
/// one center-on-seam accepted — that one is correlated with the stop rule.
///
/// # Errors
/// STOP, abort, seam lost, a refused move, or a search that does not settle.
pub fn rotation_set(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    motion: &mut Motion,
    base: &Location,
    spec: SetSpec,
    s: &MeasureSettings,
) -> Result<RotationSet, ProcedureError> {
    let SetSpec {
        axis,
        method,
        theta_deg,
    } = spec;
    let angles = [0.0, theta_deg, -theta_deg];
    let mut obs: [Option<Observation>; 3] = [None; 3];
    for j in [1, 0, 2] {
        let angle = angles[j];
        let pose = *base * axis.rotation(angle);
        let label = pose_label(axis, angle);
        motion.move_to(cell, ctx, &pose, &label)?;
        let first = motion.read(cell, ctx, s.samples, &label)?;
        obs[j] = Some(match method {
            LMethod::Measure => Observation {
                pose,
                travel_mm: [0.0; 3],
                point: first,
            },
            LMethod::Move => search(
                cell,
                ctx,
                motion,
                &Searching {
                    base,
                    axis,
                    angle_deg: angle,
                    label: &label,
                },
                first,
                s,
            )?,
        });
    }
    let observations: [Observation; 3] = std::array::from_fn(|j| {
        obs[j].unwrap_or(Observation {
            pose: *base,
            travel_mm: [0.0; 3],
            point: SeamPoint {
                xs_mm: f64::NAN,
                ys_mm: f64::NAN,
                zs_mm: f64::NAN,
                rho_deg: f64::NAN,
            },
        })
    });
    let l_mm: [f64; 3] =
        std::array::from_fn(|j| distance_of(base, axis, angles[j], &observations[j], s));
    Ok(RotationSet {
        axis,
        method,
        theta_deg,
        base: *base,
        observations,
        l_mm,
        v_mm: v_from_distances(axis, theta_deg, l_mm),
    })
}

/// Where a move-method search runs.
#[derive(Clone, Copy)]
struct Searching<'a> {
    base: &'a Location,
    axis: Axis,
    angle_deg: f64,
    label: &'a str,
}

/// The move method at one orientation: travel toward plane S until the
/// signal (zs, or ys about zA) is within the tolerance, then one step more.
/// Each correction is the signal over its sensitivity (exact for a flat
/// plate), so the search converges in one step without noise and in a few
/// with it; L is the travel plus the residual of the last reading.
fn search(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    motion: &mut Motion,
    at: &Searching<'_>,
    first: SeamPoint,
    s: &MeasureSettings,
) -> Result<Observation, ProcedureError> {
    let Searching {
        base,
        axis,
        angle_deg,
        label,
    } = *at;
    let start = motion.at;
    let dir = travel_direction(base, axis);
    let e = direction(base, axis);
    // Per mm along `dir`, the TCP approaches S by dir·e.
    let g = move_sensitivity(axis, angle_deg, s.alpha_deg) * dir.dot(&e);
    let mut point = first;
    for step in 0..=s.search_max_steps {
        let signal = move_signal(axis, point.ys_mm, point.zs_mm);
        let settled = signal.abs() <= s.search_tol_mm;
        if settled || step < s.search_max_steps {
            // One step more after the tolerance is met: the reading that
            // gives L then comes from a move the stop rule did not select
            // (its robot error is fresh), so L carries no selection bias.
            let d = signal / g;
            let target = motion.at.shift(dir.x * d, dir.y * d, dir.z * d);
            let what = format!("{label} (move method, step {})", step + 1);
            if !motion.at.approx_eq(&target, 1e-9, 1e-12) {
                motion.move_to(cell, ctx, &target, &what)?;
                point = motion.read(cell, ctx, s.samples, &what)?;
            }
        }
        if settled {
            let t = motion.at.position() - start.position();
            return Ok(Observation {
                pose: motion.at,
                travel_mm: [t.x, t.y, t.z],
                point,
            });
        }
    }
    Err(ProcedureError::Failed(format!(
        "move method at {label}: the sensor did not read zero within ±{:.3} mm after {} steps (last {:.3} mm): the readings are noisier than the tolerance",
        s.search_tol_mm,
        s.search_max_steps,
        move_signal(axis, point.ys_mm, point.zs_mm)
    )))
}
