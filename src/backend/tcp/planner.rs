//! The pose planner of the best method: from a grid of candidate poses —
//! rotations of the centred TCP within θx ≤ 28°, θy ≤ 28°, θz ≤ 35°, at a few
//! stations along the seam — it keeps those the robot accepts
//! (`Robot::check_move`: reach, joint limits, the workspace, collisions the
//! cell knows of) without a change of arm configuration, then picks the set
//! that minimises the largest predicted σ of V (a Fedorov exchange on the
//! Fisher information of [`super::model`]), and orders it for short moves.

use nalgebra::{DMatrix, Matrix2, SMatrix};
use serde::{Deserialize, Serialize};

use super::measure::{MAX_ROTATION_STEP_DEG, pose_impossible};
use super::model::{
    SeamLine, displacement_sensitivity, pose_covariance, predict_reading, real_sensor,
};
use crate::backend::cell::Cell;
use crate::backend::devices::{DeviceError, MotionKind, MoveRequest};
use crate::backend::guard::interpolate;
use crate::backend::motion::MIN_MARGIN_DEG;
use crate::backend::procedure::{During, ProcedureError};
use crate::geometry::{ArmConfig, Joints, Location, Margin, RobotModel};

/// The unknowns of the best method: V (3) and the seam line (y0, z0, a, b).
pub const UNKNOWNS: usize = 7;

type Info = SMatrix<f64, UNKNOWNS, UNKNOWNS>;

/// Settings of the planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlanParams {
    /// Largest rotation about x, y, z of the centred TCP (deg).
    pub limits_deg: [f64; 3],
    /// Angle levels per axis, spread evenly over ±limit (odd, so 0 is one).
    pub levels: usize,
    /// Stations along the seam (mm from the centred pose).
    pub stations_mm: Vec<f64>,
    /// Poses to pick.
    pub poses: usize,
    /// Largest joint change from the start before a candidate counts as a
    /// change of configuration (deg).
    pub max_joint_change_deg: f64,
    /// The laser sheet must cross the seam: |seam direction · sheet normal|
    /// at least this (0.35: the seam at least 20° out of the sheet).
    pub min_crossing: f64,
    /// Largest angle between the sensor's zs and the plate normal (deg).
    pub max_tilt_deg: f64,
}

impl Default for PlanParams {
    fn default() -> Self {
        Self {
            limits_deg: [28.0, 28.0, 35.0],
            levels: 5,
            stations_mm: vec![-20.0, 0.0, 20.0],
            poses: 27,
            max_joint_change_deg: 90.0,
            min_crossing: 0.35,
            max_tilt_deg: 50.0,
        }
    }
}

/// What the noise model says about the readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseModel {
    /// Robot positioning error per axis per move, 1σ (µm).
    pub robot_um: f64,
    /// Sensor error on ys and zs, 1σ (µm).
    pub sensor_um: f64,
    /// Readings averaged per pose.
    pub samples: usize,
    /// Sensor triangulation angle (deg).
    pub alpha_deg: f64,
}

/// A candidate pose: the rotation angles and the station.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedPose {
    /// Rotations about x, y, z of the centred TCP (deg), applied as `rz : ry : rx`.
    pub angles_deg: [f64; 3],
    /// Offset along the seam (mm).
    pub station_mm: f64,
    /// The commanded assumed TCP (world).
    pub pose: Location,
    /// Read the sensor here (`false`: a via point on the way, for a
    /// reorientation the guard would refuse in one move).
    pub measure: bool,
}

/// The planner's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plan {
    /// The poses in the order to visit them.
    pub poses: Vec<PlannedPose>,
    /// Candidates considered and accepted by the robot.
    pub candidates: usize,
    /// Candidates the robot accepted.
    pub reachable: usize,
    /// The predicted 1σ of V with these poses (µm).
    pub predicted_sigma_um: [f64; 3],
}

/// The pose `base : trans(station, 0, 0) : rz : ry : rx`.
#[must_use]
pub fn candidate_pose(base: &Location, station_mm: f64, angles_deg: [f64; 3]) -> Location {
    *base
        * Location::translation(station_mm, 0.0, 0.0)
        * Location::rz(angles_deg[2])
        * Location::ry(angles_deg[1])
        * Location::rx(angles_deg[0])
}

/// The model's (ys, zs) at `pose` for parameters `p` = [V, y0, z0, a, b] of
/// the seam line in `base`.
#[must_use]
pub fn predict(base: &Location, pose: &Location, p: &[f64], alpha_deg: f64) -> [f64; 2] {
    let line = SeamLine::in_frame(base, p[3], p[4], p[5], p[6]);
    let s = real_sensor(pose, &[p[0], p[1], p[2]], &nalgebra::Vector3::zeros());
    predict_reading(&s, &line, alpha_deg).map_or([f64::NAN; 2], |r| [r.y, r.z])
}

/// The covariance of (ys, zs) at `pose` under the noise model, at the nominal geometry.
#[must_use]
pub fn reading_covariance(
    base: &Location,
    pose: &Location,
    p: &[f64],
    n: &NoiseModel,
) -> Matrix2<f64> {
    let line = SeamLine::in_frame(base, p[3], p[4], p[5], p[6]);
    let s = real_sensor(pose, &[p[0], p[1], p[2]], &nalgebra::Vector3::zeros());
    let g = displacement_sensitivity(&s, &line, n.alpha_deg);
    pose_covariance(&g, n.robot_um, n.sensor_um, n.samples)
}

/// The Fisher information of one pose at the nominal geometry (V = 0, the
/// seam along the base's x axis).
fn pose_information(base: &Location, pose: &Location, n: &NoiseModel) -> Option<Info> {
    let p0 = [0.0; UNKNOWNS];
    let h = [1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-5, 1e-5];
    let mut j = SMatrix::<f64, 2, UNKNOWNS>::zeros();
    for c in 0..UNKNOWNS {
        let mut pp = p0;
        let mut pm = p0;
        pp[c] += h[c];
        pm[c] -= h[c];
        let (a, b) = (
            predict(base, pose, &pp, n.alpha_deg),
            predict(base, pose, &pm, n.alpha_deg),
        );
        for r in 0..2 {
            j[(r, c)] = (a[r] - b[r]) / (2.0 * h[c]);
        }
    }
    if j.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let c_inv = reading_covariance(base, pose, &p0, n).try_inverse()?;
    Some(j.transpose() * c_inv * j)
}

/// Largest variance of V, plus a little of their sum to break ties (mm²),
/// plus a small weight on the seam's slopes so that a set which cannot
/// determine them (every pose at one station) is never chosen.
fn criterion(info: &Info) -> f64 {
    match info.try_inverse() {
        Some(cov) => {
            let v = [cov[(0, 0)], cov[(1, 1)], cov[(2, 2)]];
            if v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return f64::INFINITY;
            }
            let slopes = cov[(5, 5)].max(0.0) + cov[(6, 6)].max(0.0);
            v.iter().copied().fold(0.0, f64::max) + 1e-3 * v.iter().sum::<f64>() + 1e-6 * slopes
        }
        None => f64::INFINITY,
    }
}

/// The predicted σ of V (µm) for a set of informations.
fn sigma_um(info: &Info) -> [f64; 3] {
    info.try_inverse().map_or([f64::INFINITY; 3], |c| {
        [0, 1, 2].map(|i| c[(i, i)].max(0.0).sqrt() * 1e3)
    })
}

/// The predicted σ of V (µm) that a set of poses gives (the Cramér–Rao bound
/// of the model at the nominal geometry).
#[must_use]
pub fn predicted_sigma_um(base: &Location, poses: &[Location], n: &NoiseModel) -> [f64; 3] {
    let mut info = Info::zeros();
    for p in poses {
        if let Some(i) = pose_information(base, p, n) {
            info += i;
        }
    }
    sigma_um(&info)
}

/// Can the sensor see the seam (along the base's x axis) from `pose`: does
/// its sheet cross the seam steeply enough, and is it tilted within limits?
#[must_use]
pub fn sensor_sees_seam(base: &Location, pose: &Location, alpha_deg: f64, p: &PlanParams) -> bool {
    let a = alpha_deg.to_radians();
    let n = pose.transform_vector(&nalgebra::Vector3::new(a.sin(), 0.0, -a.cos()));
    let crossing = n.dot(&base.x_axis()).abs();
    let tilt = pose
        .z_axis()
        .dot(&base.z_axis())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    crossing >= p.min_crossing && tilt <= p.max_tilt_deg
}

/// Is `pose` acceptable to the robot from where it is now, in the same arm
/// configuration? `Err` when the cell itself is not ready (not enabled,
/// E-stop, a fault, the link) — that is no property of the pose.
///
/// # Errors
/// The device error of a cell that cannot move at all.
pub fn reachable(
    cell: &mut Cell,
    pose: &Location,
    max_joint_change_deg: f64,
) -> Result<bool, DeviceError> {
    let req = MoveRequest::operator(*pose, 50.0, MotionKind::Joint);
    match cell.robot.check_move(&req) {
        Ok(()) => {}
        Err(e) if pose_impossible(&e) => return Ok(false),
        Err(e) => return Err(e),
    }
    let state = cell.robot.state()?;
    let flange = *pose * state.tool.inverse();
    Ok(
        match cell.robot.model().inverse_nearest(&flange, &state.joints) {
            // The planned posture holds (the robot adopted it before the
            // plan): the same configuration, away from the limits and the
            // wrist singularity.
            Ok(q) => {
                let model = cell.robot.model();
                (0..6).all(|j| (q[j] - state.joints[j]).abs() <= max_joint_change_deg)
                    && ArmConfig::of(model, &q) == ArmConfig::of(model, &state.joints)
                    && Margin::of(model, &q).score_deg() >= MIN_MARGIN_DEG
            }
            Err(_) => false,
        },
    )
}

/// Plan the pose set around `base` (the robot is at `base`).
///
/// # Errors
/// Too few reachable candidates to determine V, or a cell that cannot move.
pub fn plan(
    cell: &mut Cell,
    base: &Location,
    p: &PlanParams,
    noise: &NoiseModel,
) -> Result<Plan, ProcedureError> {
    let levels = p.levels.max(3) | 1;
    let level =
        |axis: usize, i: usize| p.limits_deg[axis] * (2.0 * i as f64 / (levels - 1) as f64 - 1.0);
    let mut cands: Vec<(PlannedPose, Info)> = Vec::new();
    let mut considered = 0;
    for &station in &p.stations_mm {
        for ix in 0..levels {
            for iy in 0..levels {
                for iz in 0..levels {
                    let angles = [level(0, ix), level(1, iy), level(2, iz)];
                    let pose = candidate_pose(base, station, angles);
                    considered += 1;
                    // The centred pose itself would be read without a fresh move.
                    let middle = (levels - 1) / 2;
                    if station.abs() < 1e-9 && ix == middle && iy == middle && iz == middle {
                        continue;
                    }
                    if !sensor_sees_seam(base, &pose, noise.alpha_deg, p) {
                        continue;
                    }
                    if !reachable(cell, &pose, p.max_joint_change_deg)
                        .during("checking the planned poses")?
                    {
                        continue;
                    }
                    if let Some(info) = pose_information(base, &pose, noise) {
                        cands.push((
                            PlannedPose {
                                angles_deg: angles,
                                station_mm: station,
                                pose,
                                measure: true,
                            },
                            info,
                        ));
                    }
                }
            }
        }
    }
    let reachable_count = cands.len();
    let n = p.poses.min(cands.len());
    if n < 4 {
        return Err(ProcedureError::Failed(format!(
            "only {} of {considered} candidate poses are reachable from the centred pose: cannot determine V (out of reach, at a joint limit or colliding)",
            cands.len()
        )));
    }
    // Greedy forward selection from a tiny prior, then exchange passes.
    let prior = Info::identity() * 1e-9;
    let mut chosen: Vec<usize> = Vec::with_capacity(n);
    let mut info = prior;
    for _ in 0..n {
        let best = (0..cands.len())
            .filter(|i| !chosen.contains(i))
            .map(|i| (i, criterion(&(info + cands[i].1))))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = best {
            chosen.push(i);
            info += cands[i].1;
        }
    }
    for _pass in 0..6 {
        let mut improved = false;
        for slot in 0..chosen.len() {
            let current = criterion(&info);
            let without = info - cands[chosen[slot]].1;
            let mut best: Option<(usize, f64)> = None;
            for j in 0..cands.len() {
                if chosen.contains(&j) {
                    continue;
                }
                let c = criterion(&(without + cands[j].1));
                if c < current * (1.0 - 1e-9) && best.is_none_or(|b| c < b.1) {
                    best = Some((j, c));
                }
            }
            if let Some((j, _)) = best {
                info = without + cands[j].1;
                chosen[slot] = j;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    let tour = order(base, chosen.iter().map(|&i| cands[i].0).collect());
    let poses = with_vias(cell, base, tour, p.max_joint_change_deg)?;
    let measured: Vec<Location> = poses.iter().filter(|p| p.measure).map(|p| p.pose).collect();
    Ok(Plan {
        predicted_sigma_um: predicted_sigma_um(base, &measured, noise),
        poses,
        candidates: considered,
        reachable: reachable_count,
    })
}

/// A short tour from `base` through the poses (nearest neighbour on a rough
/// move time: reorientation at ~40°, travel at ~20 mm per unit).
fn order(base: &Location, mut left: Vec<PlannedPose>) -> Vec<PlannedPose> {
    let cost = |a: &Location, b: &Location| a.angle_to_deg(b) / 40.0 + a.distance_mm(b) / 20.0;
    let mut out = Vec::with_capacity(left.len());
    let mut at = *base;
    while !left.is_empty() {
        let (k, _) = left
            .iter()
            .enumerate()
            .map(|(k, c)| (k, cost(&at, &c.pose)))
            .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
        let next = left.swap_remove(k);
        at = next.pose;
        out.push(next);
    }
    out
}

/// Margin kept from every joint limit along a planned path (deg).
const JOINT_MARGIN_DEG: f64 = 1.0;
/// Largest joint change between two path samples (deg), as the guard allows.
const MAX_JOINT_JUMP_DEG: f64 = 30.0;

/// The joints at the end of a straight TCP move from `from` (joints
/// `from_q`) to `to`, sampling it more finely than the safety guard does, or
/// `None` if it leaves the joint limits (less a margin) or jumps
/// configuration on the way.
fn follow(
    model: &RobotModel,
    tool_inv: &Location,
    from_q: &Joints,
    from: &Location,
    to: &Location,
) -> Option<Joints> {
    let n = ((from.distance_mm(to) / 2.0)
        .max(from.angle_to_deg(to))
        .ceil() as usize)
        .clamp(1, 10_000);
    let mut q = *from_q;
    for i in 1..=n {
        let tcp = interpolate(from, to, i as f64 / n as f64);
        let next = model.inverse_nearest(&(tcp * *tool_inv), &q).ok()?;
        let inside = (0..6).all(|j| {
            next[j] >= model.joint_min_deg[j] + JOINT_MARGIN_DEG
                && next[j] <= model.joint_max_deg[j] - JOINT_MARGIN_DEG
                && (next[j] - q[j]).abs() <= MAX_JOINT_JUMP_DEG
        });
        if !inside {
            return None;
        }
        q = next;
    }
    Some(q)
}

/// The way from `from` to `to` in hops of at most [`MAX_ROTATION_STEP_DEG`]
/// (slerp points), each followed through the joints; `None` if any hop fails
/// or a via point is refused by the robot.
fn route(
    cell: &mut Cell,
    ctx: &RouteCtx,
    q: &Joints,
    from: &Location,
    to: &Location,
) -> Result<Option<(Vec<Location>, Joints)>, ProcedureError> {
    let k = (from.angle_to_deg(to) / MAX_ROTATION_STEP_DEG)
        .ceil()
        .max(1.0) as usize;
    let mut points = Vec::with_capacity(k);
    let mut q = *q;
    let mut at = *from;
    for i in 1..=k {
        let p = if i == k {
            *to
        } else {
            interpolate(from, to, i as f64 / k as f64)
        };
        if i < k && !reachable(cell, &p, ctx.max_joint_change_deg).during("checking a via pose")? {
            return Ok(None);
        }
        let Some(next) = follow(&ctx.model, &ctx.tool_inv, &q, &at, &p) else {
            return Ok(None);
        };
        q = next;
        at = p;
        points.push(p);
    }
    Ok(Some((points, q)))
}

struct RouteCtx {
    model: RobotModel,
    tool_inv: Location,
    max_joint_change_deg: f64,
}

/// Walk the tour from `base` and back through the arm's joints: every hop
/// goes straight (split into ≤ 40° moves) or, where that leaves the joint
/// limits, through the station's unrotated pose; a pose with no way to it
/// is dropped.
fn with_vias(
    cell: &mut Cell,
    base: &Location,
    tour: Vec<PlannedPose>,
    max_joint_change_deg: f64,
) -> Result<Vec<PlannedPose>, ProcedureError> {
    let state = cell.robot.state().during("reading the robot's joints")?;
    let rc = RouteCtx {
        model: cell.robot.model().clone(),
        tool_inv: state.tool.inverse(),
        max_joint_change_deg,
    };
    let mut out: Vec<PlannedPose> = Vec::with_capacity(tour.len() * 2);
    let mut q = state.joints;
    let mut at = *base;
    let via = |pose: Location, station_mm: f64| PlannedPose {
        angles_deg: [f64::NAN; 3],
        station_mm,
        pose,
        measure: false,
    };
    let home = PlannedPose {
        angles_deg: [0.0; 3],
        station_mm: 0.0,
        pose: *base,
        measure: false,
    };
    for next in tour.into_iter().chain(std::iter::once(home)) {
        let mut found = route(cell, &rc, &q, &at, &next.pose)?;
        if found.is_none() {
            let hub = candidate_pose(base, next.station_mm, [0.0; 3]);
            if let Some((mut a, qa)) = route(cell, &rc, &q, &at, &hub)?
                && let Some((b, qb)) = route(cell, &rc, &qa, &hub, &next.pose)?
            {
                a.extend(b);
                found = Some((a, qb));
            }
        }
        match found {
            Some((points, q_end)) => {
                let last = points.len().saturating_sub(1);
                for (i, p) in points.into_iter().enumerate() {
                    if i < last {
                        out.push(via(p, next.station_mm));
                    }
                }
                if next.measure {
                    out.push(next);
                }
                q = q_end;
                at = next.pose;
            }
            None if next.measure => {}
            None => {
                return Err(ProcedureError::Failed(
                    "the planned tour has no way back to the centred pose within the joint limits"
                        .into(),
                ));
            }
        }
    }
    Ok(out)
}

/// The Fisher information as a dense matrix (for reports and tests).
#[must_use]
pub fn information_matrix(base: &Location, poses: &[Location], n: &NoiseModel) -> DMatrix<f64> {
    let mut info = Info::zeros();
    for p in poses {
        if let Some(i) = pose_information(base, p, n) {
            info += i;
        }
    }
    DMatrix::from_iterator(UNKNOWNS, UNKNOWNS, info.iter().copied())
}
