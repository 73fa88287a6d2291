//! Robot kinematics as data: a 6R arm with a spherical wrist (SPEC §1).
//!
//! The chain, with θi = qi + `offset_i` (joint angles in degrees at every interface):
//!
//! `flange = base · Rz(θ1) · Tz(h) · Tx(a1) · Ty(d) · Ry(θ2) · Tz(L1) · Ry(θ3) · Tx(a3)
//!           · Rz(θ4) · Tz(L2) · Ry(θ5) · Rz(θ6) · Tz(Lf)`
//!
//! With h = a1 = d = a3 = 0, L1 = L2 = 450, Lf = 85 and offsets (0, 90, −90, 0, 0, 0)
//! this is exactly the Stäubli RX90 model of SPEC §1:
//! `Rz(q1)·Ry(q2+90)·Tz(450)·Ry(q3−90)·Rz(q4)·Tz(450)·Ry(q5)·Rz(q6)·Tz(85)`.
//! The shoulder/elbow offsets let another anthropomorphic robot be described by a
//! file, without code. Inverse kinematics is analytic: shoulder (front/back) ×
//! elbow (up/down) × wrist (flip/no flip), each joint also at ±360° where its range
//! allows.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::location::{Location, Pose6, rot_y, rot_z};

/// Joint angles in degrees, joint 1 first.
pub type Joints = [f64; 6];

/// Below this `sin θ5` the wrist is singular: θ4 + θ6 (or θ4 − θ6) is all that is defined.
const WRIST_SINGULAR_SIN: f64 = 1e-9;
/// Below this radial distance (mm) of the wrist centre from the joint-1 axis the
/// shoulder is singular and θ1 is taken from the reference joints.
const SHOULDER_SINGULAR_MM: f64 = 1e-9;
/// Solutions closer than this (deg, every joint) are the same configuration.
const SAME_SOLUTION_DEG: f64 = 1e-7;

/// The kinematic description of a 6R robot with a spherical wrist. Serde-loadable
/// (TOML or JSON), so a different robot is a file, not code.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotModel {
    /// Human-readable name, e.g. "Stäubli RX90".
    pub name: String,
    /// World → joint-1 base, as `trans` values (mm, deg). V+ puts the RX90's world at the shoulder.
    #[serde(default = "zero6")]
    pub base: [f64; 6],
    /// h: shoulder height above the base, along the joint-1 axis (mm).
    #[serde(default)]
    pub shoulder_height_mm: f64,
    /// a1: shoulder offset forward from the joint-1 axis (mm).
    #[serde(default)]
    pub shoulder_forward_mm: f64,
    /// d: shoulder offset sideways, along y after joint 1 (mm).
    #[serde(default)]
    pub shoulder_lateral_mm: f64,
    /// L1: upper-arm length, joint 2 to joint 3 (mm).
    pub upper_arm_mm: f64,
    /// a3: elbow offset perpendicular to the forearm (mm).
    #[serde(default)]
    pub elbow_offset_mm: f64,
    /// L2: forearm length, joint 3 to the wrist centre (mm).
    pub forearm_mm: f64,
    /// Lf: wrist centre to the flange (face plate) (mm).
    pub flange_mm: f64,
    /// Added to each joint angle before the chain is evaluated (deg).
    pub joint_offset_deg: [f64; 6],
    /// Lower joint limits (deg).
    pub joint_min_deg: [f64; 6],
    /// Upper joint limits (deg).
    pub joint_max_deg: [f64; 6],
    /// Maximum joint speeds (deg/s).
    pub max_speed_deg_s: [f64; 6],
}

fn zero6() -> [f64; 6] {
    [0.0; 6]
}

/// Why a location cannot be reached.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The wrist centre is outside the arm's annulus of reach.
    #[error("target {target} is out of reach by {by_mm:.3} mm")]
    OutOfReach {
        /// The flange target.
        target: Pose6,
        /// How far the wrist centre lies outside the reachable shell (mm).
        by_mm: f64,
    },
    /// Every configuration that reaches the target breaks a joint limit.
    #[error(
        "target {target} needs joint {joint} at {value_deg:.3}° (limits {min_deg:.1}° … {max_deg:.1}°)"
    )]
    JointLimit {
        /// The flange target.
        target: Pose6,
        /// Joint number, 1-based.
        joint: usize,
        /// The value the nearest configuration would need.
        value_deg: f64,
        /// The lower limit.
        min_deg: f64,
        /// The upper limit.
        max_deg: f64,
    },
    /// The target or the joints contain NaN or infinity.
    #[error("non-finite numbers in a kinematics request")]
    NonFinite,
}

/// Why a robot model file cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelFileError {
    /// The file could not be read.
    #[error("cannot read robot model: {source}: {path}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a valid model.
    #[error("invalid robot model: {message}: {path}")]
    Parse {
        /// The file.
        path: String,
        /// What is wrong, with the line and key where known.
        message: String,
    },
}

impl Default for RobotModel {
    fn default() -> Self {
        Self::rx90()
    }
}

impl RobotModel {
    /// The Stäubli RX90 of the paper (SPEC §1).
    #[must_use]
    pub fn rx90() -> Self {
        Self {
            name: "Stäubli RX90".to_owned(),
            base: [0.0; 6],
            shoulder_height_mm: 0.0,
            shoulder_forward_mm: 0.0,
            shoulder_lateral_mm: 0.0,
            upper_arm_mm: 450.0,
            elbow_offset_mm: 0.0,
            forearm_mm: 450.0,
            flange_mm: 85.0,
            joint_offset_deg: [0.0, 90.0, -90.0, 0.0, 0.0, 0.0],
            // SPEC §1: the datasheet's J2 ±137.5° and J3 ±142.5° are about the
            // straight-up arm, READY = (0, −90, 90, 0, 0, 0) in this convention.
            joint_min_deg: [-160.0, -227.5, -52.5, -270.0, -105.0, -270.0],
            joint_max_deg: [160.0, 47.5, 232.5, 270.0, 120.0, 270.0],
            max_speed_deg_s: [356.0, 356.0, 296.0, 409.0, 480.0, 1125.0],
        }
    }

    /// Load a model from a TOML (`.toml`) or JSON file.
    ///
    /// # Errors
    /// Unreadable file, bad syntax, missing or unknown keys, inconsistent limits.
    pub fn from_file(path: &Path) -> Result<Self, ModelFileError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
            path: shown.clone(),
            source,
        })?;
        let model: Self = if path.extension().is_some_and(|e| e == "json") {
            serde_json::from_str(&text).map_err(|e| ModelFileError::Parse {
                path: shown.clone(),
                message: e.to_string(),
            })?
        } else {
            toml::from_str(&text).map_err(|e| ModelFileError::Parse {
                path: shown.clone(),
                message: e.to_string().trim().replace('\n', " "),
            })?
        };
        model.validate().map_err(|message| ModelFileError::Parse {
            path: shown,
            message,
        })?;
        Ok(model)
    }

    /// Check the numbers for consistency.
    ///
    /// # Errors
    /// A message naming the field at fault.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("upper_arm_mm", self.upper_arm_mm),
            ("forearm_mm", self.forearm_mm),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("{name} must be a positive length, got {v}"));
            }
        }
        if !(self.flange_mm >= 0.0 && self.flange_mm.is_finite()) {
            return Err(format!(
                "flange_mm must be zero or positive, got {}",
                self.flange_mm
            ));
        }
        for j in 0..6 {
            if !(self.joint_min_deg[j] < self.joint_max_deg[j]) {
                return Err(format!(
                    "joint {}: joint_min_deg ({}) must be below joint_max_deg ({})",
                    j + 1,
                    self.joint_min_deg[j],
                    self.joint_max_deg[j]
                ));
            }
            if !(self.max_speed_deg_s[j] > 0.0) {
                return Err(format!(
                    "joint {}: max_speed_deg_s must be positive, got {}",
                    j + 1,
                    self.max_speed_deg_s[j]
                ));
            }
        }
        Ok(())
    }

    fn base_is_identity(&self) -> bool {
        self.base.iter().all(|v| *v == 0.0)
    }

    pub(crate) fn base_location(&self) -> Location {
        // Most robots (the RX90 in V+) have the world at the base: skip the trigonometry.
        if self.base_is_identity() {
            Location::identity()
        } else {
            Location::from_array(self.base)
        }
    }

    /// Forward kinematics: the flange location in the world for joints `q` (deg).
    #[must_use]
    pub fn forward(&self, q: &Joints) -> Location {
        let t: [f64; 6] = std::array::from_fn(|i| (q[i] + self.joint_offset_deg[i]).to_radians());
        let r1 = rot_z(t[0]);
        let r2 = r1 * rot_y(t[1]);
        let r3 = r2 * rot_y(t[2]);
        let r4 = r3 * rot_z(t[3]);
        let r5 = r4 * rot_y(t[4]);
        let r6 = r5 * rot_z(t[5]);
        let p =
            r1 * Vector3::new(
                self.shoulder_forward_mm,
                self.shoulder_lateral_mm,
                self.shoulder_height_mm,
            ) + r2 * Vector3::new(0.0, 0.0, self.upper_arm_mm)
                + r3 * Vector3::new(self.elbow_offset_mm, 0.0, 0.0)
                + r4 * Vector3::new(0.0, 0.0, self.forearm_mm)
                + r6 * Vector3::new(0.0, 0.0, self.flange_mm);
        self.base_location() * Location::from_parts(p, r6)
    }

    /// The position of every joint frame origin, for drawing the arm: base,
    /// shoulder, elbow, wrist centre, flange (world, mm).
    #[must_use]
    pub fn link_points(&self, q: &Joints) -> [Vector3<f64>; 5] {
        let t: [f64; 6] = std::array::from_fn(|i| (q[i] + self.joint_offset_deg[i]).to_radians());
        let r1 = rot_z(t[0]);
        let r2 = r1 * rot_y(t[1]);
        let r3 = r2 * rot_y(t[2]);
        let r6 = r3 * rot_z(t[3]) * rot_y(t[4]) * rot_z(t[5]);
        let shoulder = r1
            * Vector3::new(
                self.shoulder_forward_mm,
                self.shoulder_lateral_mm,
                self.shoulder_height_mm,
            );
        let elbow = shoulder + r2 * Vector3::new(0.0, 0.0, self.upper_arm_mm);
        let wrist = elbow + r3 * Vector3::new(self.elbow_offset_mm, 0.0, self.forearm_mm);
        let flange = wrist + r6 * Vector3::new(0.0, 0.0, self.flange_mm);
        let b = self.base_location();
        [
            b.position(),
            b.transform_point(&shoulder),
            b.transform_point(&elbow),
            b.transform_point(&wrist),
            b.transform_point(&flange),
        ]
    }

    /// Is every joint inside its limits?
    #[must_use]
    pub fn within_limits(&self, q: &Joints) -> bool {
        (0..6).all(|j| q[j] >= self.joint_min_deg[j] && q[j] <= self.joint_max_deg[j])
    }

    /// Every configuration within the joint limits that puts the flange at
    /// `target`. Where the shoulder or the wrist is singular, the free angle is
    /// taken from `reference` (the current joints), so the arm does not spin.
    ///
    /// # Errors
    /// [`KinematicsError::OutOfReach`] with the distance, or
    /// [`KinematicsError::JointLimit`] for the configuration nearest to its limits.
    pub fn inverse_all(
        &self,
        target: &Location,
        reference: &Joints,
    ) -> Result<Vec<Joints>, KinematicsError> {
        if !target.is_finite() || reference.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::NonFinite);
        }
        let raw = self.geometric_solutions(target, reference)?;
        let mut out: Vec<Joints> = Vec::with_capacity(16);
        for q in &raw {
            self.push_periodic_variants(q, &mut out);
        }
        if out.is_empty() {
            return Err(self.nearest_limit_violation(target, &raw));
        }
        Ok(out)
    }

    /// The configuration reaching `target` that is quickest to reach from
    /// `current` (the largest joint travel over its speed), ties broken by the
    /// sum of squared joint travels.
    ///
    /// # Errors
    /// As [`RobotModel::inverse_all`].
    pub fn inverse_nearest(
        &self,
        target: &Location,
        current: &Joints,
    ) -> Result<Joints, KinematicsError> {
        let all = self.inverse_all(target, current)?;
        let cost = |q: &Joints| {
            let mut t = 0.0_f64;
            let mut s = 0.0;
            for j in 0..6 {
                let d = q[j] - current[j];
                t = t.max(d.abs() / self.max_speed_deg_s[j]);
                s += d * d;
            }
            (t, s)
        };
        let mut best = all[0];
        let mut best_cost = cost(&best);
        for q in &all[1..] {
            let c = cost(q);
            if c.0 < best_cost.0 - 1e-12
                || ((c.0 - best_cost.0).abs() <= 1e-12 && c.1 < best_cost.1)
            {
                best = *q;
                best_cost = c;
            }
        }
        Ok(best)
    }

    /// The largest distance from the joint-2 axis the wrist centre can reach (mm).
    #[must_use]
    pub fn max_reach_mm(&self) -> f64 {
        self.upper_arm_mm + self.elbow_offset_mm.hypot(self.forearm_mm)
    }

    /// How far inside the arm's shell of reach the wrist centre of the
    /// flange pose `target` lies (mm; negative outside): the larger over the
    /// two shoulder solutions of the distance to the outer and the inner
    /// sphere of the upper arm and forearm, as [`Self::inverse_all`] judges
    /// reach (joint limits aside).
    #[must_use]
    pub fn reach_slack_mm(&self, target: &Location) -> f64 {
        let local = if self.base_is_identity() {
            *target
        } else {
            self.base_location().inverse() * *target
        };
        let w = local.position() - self.flange_mm * local.rotation().column(2);
        let rho = w.x.hypot(w.y);
        let d = self.shoulder_lateral_mm;
        if rho < d.abs() {
            return rho - d.abs();
        }
        let l1 = self.upper_arm_mm;
        let l2 = self.elbow_offset_mm.hypot(self.forearm_mm);
        let phi = w.y.atan2(w.x);
        let s = if rho > 0.0 { (d / rho).asin() } else { 0.0 };
        [phi - s, phi - (std::f64::consts::PI - s)]
            .iter()
            .map(|&t1| {
                let (s1, c1) = t1.sin_cos();
                let xp = c1 * w.x + s1 * w.y - self.shoulder_forward_mm;
                let zp = w.z - self.shoulder_height_mm;
                let dist = xp.hypot(zp);
                ((l1 + l2) - dist).min(dist - (l1 - l2).abs())
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Solutions of the geometry, ignoring limits, each joint in (−180, 180].
    fn geometric_solutions(
        &self,
        target: &Location,
        reference: &Joints,
    ) -> Result<Vec<Joints>, KinematicsError> {
        let local = if self.base_is_identity() {
            *target
        } else {
            self.base_location().inverse() * *target
        };
        let r = *local.rotation();
        let w = local.position() - self.flange_mm * r.column(2);
        let off = self.joint_offset_deg.map(f64::to_radians);
        let theta_ref: [f64; 6] = std::array::from_fn(|i| reference[i].to_radians() + off[i]);

        // Joint 1: the lateral offset d must equal the wrist's y in the arm plane:
        // −sin θ1·wx + cos θ1·wy = d.
        let rho = (w.x * w.x + w.y * w.y).sqrt();
        let d = self.shoulder_lateral_mm;
        let theta1s: [f64; 2] = if rho < SHOULDER_SINGULAR_MM && d.abs() < SHOULDER_SINGULAR_MM {
            [theta_ref[0], theta_ref[0] + std::f64::consts::PI]
        } else if rho < d.abs() {
            return Err(KinematicsError::OutOfReach {
                target: target.decompose(),
                by_mm: d.abs() - rho,
            });
        } else {
            let phi = w.y.atan2(w.x);
            let s = (d / rho).asin();
            [phi - s, phi - (std::f64::consts::PI - s)]
        };

        let l1 = self.upper_arm_mm;
        let l2 = (self.elbow_offset_mm * self.elbow_offset_mm + self.forearm_mm * self.forearm_mm)
            .sqrt();
        // β: the forearm's angle offset caused by the elbow offset a3.
        let beta = self.elbow_offset_mm.atan2(self.forearm_mm);
        let mut sols = Vec::with_capacity(8);
        let mut worst_reach: Option<f64> = None;
        for &t1 in &theta1s {
            let (s1, c1) = t1.sin_cos();
            let xp = c1 * w.x + s1 * w.y - self.shoulder_forward_mm;
            let zp = w.z - self.shoulder_height_mm;
            let dist = (xp * xp + zp * zp).sqrt();
            let cos_delta = (dist * dist - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
            if cos_delta.abs() > 1.0 + 1e-12 {
                let by = if cos_delta > 0.0 {
                    dist - (l1 + l2)
                } else {
                    (l1 - l2).abs() - dist
                };
                worst_reach = Some(worst_reach.map_or(by, |b: f64| b.min(by)));
                continue;
            }
            let delta0 = cos_delta.clamp(-1.0, 1.0).acos();
            let gamma = xp.atan2(zp);
            let deltas: &[f64] = if delta0.abs() < 1e-12 {
                &[0.0]
            } else {
                &[delta0, -delta0]
            };
            for &delta in deltas {
                let t2 = gamma - (l2 * delta.sin()).atan2(l1 + l2 * delta.cos());
                let t3 = delta - beta;
                let r_arm = rot_z(t1) * rot_y(t2 + t3);
                let rw = r_arm.transpose() * r;
                let (wrists, n_wrist) = wrist_solutions(&rw, theta_ref[3]);
                for &(t4, t5, t6) in &wrists[..n_wrist] {
                    let theta = [t1, t2, t3, t4, t5, t6];
                    let q: Joints = std::array::from_fn(|i| {
                        super::location::normalize_deg((theta[i] - off[i]).to_degrees())
                    });
                    if !sols.iter().any(|s: &Joints| same_joints(s, &q)) {
                        sols.push(q);
                    }
                }
            }
        }
        if sols.is_empty() {
            return Err(KinematicsError::OutOfReach {
                target: target.decompose(),
                by_mm: worst_reach.unwrap_or(0.0),
            });
        }
        Ok(sols)
    }

    /// Push `q` and its ±360° variants (per joint, where the range allows) that
    /// are within every limit.
    fn push_periodic_variants(&self, q: &Joints, out: &mut Vec<Joints>) {
        // Up to three admissible values per joint (q − 360, q, q + 360).
        let mut values = [[0.0_f64; 3]; 6];
        let mut counts = [0usize; 6];
        for j in 0..6 {
            let (lo, hi) = (self.joint_min_deg[j], self.joint_max_deg[j]);
            for k in [-1.0, 0.0, 1.0] {
                let v = q[j] + 360.0 * k;
                if v >= lo - 1e-9 && v <= hi + 1e-9 {
                    values[j][counts[j]] = v.clamp(lo, hi);
                    counts[j] += 1;
                }
            }
            if counts[j] == 0 {
                return;
            }
        }
        // Odometer over the cartesian product of the admissible values.
        let mut idx = [0usize; 6];
        loop {
            // Distinct geometric solutions (normalised to (−180, 180]) give
            // distinct variants: no need to search for duplicates here.
            out.push(std::array::from_fn(|j| values[j][idx[j]]));
            let mut j = 0;
            loop {
                idx[j] += 1;
                if idx[j] < counts[j] {
                    break;
                }
                idx[j] = 0;
                j += 1;
                if j == 6 {
                    return;
                }
            }
        }
    }

    fn nearest_limit_violation(&self, target: &Location, raw: &[Joints]) -> KinematicsError {
        // For each configuration, its worst violation (deg past a limit, taking
        // the ±360° variant of each joint that is nearest to its range).
        let mut best: Option<(f64, usize, f64)> = None;
        for q in raw {
            let mut worst = (0.0_f64, 0usize, q[0]);
            for j in 0..6 {
                let (lo, hi) = (self.joint_min_deg[j], self.joint_max_deg[j]);
                let mut nearest = (f64::INFINITY, q[j]);
                for k in [-1.0, 0.0, 1.0] {
                    let v = q[j] + 360.0 * k;
                    let past = (lo - v).max(v - hi).max(0.0);
                    if past < nearest.0 {
                        nearest = (past, v);
                    }
                }
                if nearest.0 > worst.0 {
                    worst = (nearest.0, j, nearest.1);
                }
            }
            if best.is_none_or(|b| worst.0 < b.0) {
                best = Some(worst);
            }
        }
        let (_, j, v) = best.unwrap_or((0.0, 0, 0.0));
        KinematicsError::JointLimit {
            target: target.decompose(),
            joint: j + 1,
            value_deg: v,
            min_deg: self.joint_min_deg[j],
            max_deg: self.joint_max_deg[j],
        }
    }
}

/// Z-Y-Z wrist angles (radians) of `rw = Rz(θ4)·Ry(θ5)·Rz(θ6)`: the two
/// solutions (θ5 and −θ5), or one family at the singularity with θ4 = `theta4_ref`.
fn wrist_solutions(rw: &Matrix3<f64>, theta4_ref: f64) -> ([(f64, f64, f64); 2], usize) {
    let s5 = (rw[(0, 2)] * rw[(0, 2)] + rw[(1, 2)] * rw[(1, 2)]).sqrt();
    let c5 = rw[(2, 2)];
    if s5 < WRIST_SINGULAR_SIN {
        if c5 > 0.0 {
            let sum = rw[(1, 0)].atan2(rw[(0, 0)]);
            ([(theta4_ref, 0.0, sum - theta4_ref); 2], 1)
        } else {
            // Rz(a)·Ry(π)·Rz(c) = Rz(a − c)·diag(−1, 1, −1).
            let diff = (-rw[(0, 1)]).atan2(rw[(1, 1)]);
            (
                [(theta4_ref, std::f64::consts::PI, theta4_ref - diff); 2],
                1,
            )
        }
    } else {
        let t5 = s5.atan2(c5);
        let t4 = rw[(1, 2)].atan2(rw[(0, 2)]);
        let t6 = rw[(2, 1)].atan2(-rw[(2, 0)]);
        let pi = std::f64::consts::PI;
        ([(t4, t5, t6), (t4 + pi, -t5, t6 + pi)], 2)
    }
}

fn same_joints(a: &Joints, b: &Joints) -> bool {
    (0..6).all(|j| (a[j] - b[j]).abs() < SAME_SOLUTION_DEG)
}

/// Format joints as `q1 … q6` with three decimals (deg).
#[must_use]
pub fn format_joints(q: &Joints) -> String {
    q.iter()
        .map(|v| format!("{:.3}", if v.abs() < 0.0005 { 0.0 } else { *v }))
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_slack_says_what_inverse_kinematics_says_and_measures_the_distance() {
        let m = RobotModel::rx90();
        let down = Location::rx(180.0);
        // Along the arm's reach at shoulder height: the slack falls by the
        // distance moved outward, and changes sign where IK gives up.
        let base = Location::translation(500.0, 0.0, m.shoulder_height_mm) * down;
        let s0 = m.reach_slack_mm(&base);
        for step_mm in [1.0, 10.0, 50.0] {
            let out = Location::translation(step_mm, 0.0, 0.0) * base;
            let s1 = m.reach_slack_mm(&out);
            assert!(
                (s0 - s1 - step_mm).abs() < 0.1 * step_mm,
                "{s0} {s1} {step_mm}"
            );
        }
        for x_mm in (0..120).map(|i| 300.0 + 6.0 * f64::from(i)) {
            for z_mm in [-600.0, -200.0, 100.0, 400.0] {
                let t = Location::translation(x_mm, 40.0, z_mm) * down;
                let slack = m.reach_slack_mm(&t);
                let ik = m.geometric_solutions(&t, &[0.0; 6]);
                if slack > 1e-6 {
                    assert!(ik.is_ok(), "{x_mm} {z_mm}: slack {slack}");
                } else if slack < -1e-6 {
                    match ik {
                        Err(KinematicsError::OutOfReach { by_mm, .. }) => {
                            assert!((by_mm + slack).abs() < 1e-6, "{by_mm} vs {slack}");
                        }
                        other => panic!("{x_mm} {z_mm}: slack {slack}, {other:?}"),
                    }
                }
            }
        }
    }

    #[test]
    fn controller_readout() {
        let m = RobotModel::rx90();
        let q = [0.0, -74.145, 143.465, 53.879, 54.867, -0.005];
        let p = m.forward(&q).decompose();
        let want = [604.187, 56.152, 570.727, 42.991, 104.348, 51.261];
        let got = p.to_array();
        for i in 0..6 {
            assert!((got[i] - want[i]).abs() < 0.01, "{i}: {got:?} vs {want:?}");
        }
    }

    #[test]
    fn readout_joints_are_inside_the_v_plus_ranges() {
        // The controller readout of SPEC §1 (q3 = 143.465°) is a posture the
        // real RX90 took, so it must be inside the model's limits, and inverse
        // kinematics must offer it among its configurations.
        let m = RobotModel::rx90();
        let q = [0.0, -74.145, 143.465, 53.879, 54.867, -0.005];
        assert!(m.within_limits(&q));
        let target = m.forward(&q);
        let all = m
            .inverse_all(&target, &q)
            .expect("the readout is reachable");
        assert!(
            all.iter()
                .any(|s| (0..6).all(|j| (s[j] - q[j]).abs() < 1e-6)),
            "{all:?}"
        );
        for s in &all {
            assert!(m.within_limits(s));
            assert!(m.forward(s).approx_eq(&target, 1e-9, 1e-12));
        }
        // READY, the arm straight up, is inside too, and the datasheet's
        // ±137.5° / ±142.5° about it are the limits of J2 and J3.
        let ready = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
        assert!(m.within_limits(&ready));
        assert!((m.joint_max_deg[1] - (ready[1] + 137.5)).abs() < 1e-12);
        assert!((m.joint_min_deg[1] - (ready[1] - 137.5)).abs() < 1e-12);
        assert!((m.joint_max_deg[2] - (ready[2] + 142.5)).abs() < 1e-12);
        assert!((m.joint_min_deg[2] - (ready[2] - 142.5)).abs() < 1e-12);
    }

    #[test]
    fn ik_nearest_returns_the_configuration_it_came_from() {
        let m = RobotModel::rx90();
        let q = [12.0, -60.0, 120.0, 40.0, 50.0, -30.0];
        let target = m.forward(&q);
        let near = [15.0, -65.0, 115.0, 45.0, 45.0, -25.0];
        let got = m.inverse_nearest(&target, &near).expect("reachable");
        for j in 0..6 {
            assert!((got[j] - q[j]).abs() < 1e-9, "{got:?}");
        }
        // shoulder front/back × elbow × wrist flip, some with ±360° on q4/q6.
        let all = m.inverse_all(&target, &q).expect("reachable");
        assert!(all.len() >= 4, "{}", all.len());
        for s in &all {
            assert!(m.forward(s).approx_eq(&target, 1e-9, 1e-12));
        }
    }

    #[test]
    fn out_of_reach_says_by_how_much() {
        let m = RobotModel::rx90();
        let target = Location::trans(0.0, 0.0, 1000.0 + 85.0 + 10.0, 0.0, 0.0, 0.0);
        match m.inverse_all(&target, &[0.0; 6]) {
            Err(KinematicsError::OutOfReach { by_mm, .. }) => {
                assert!((by_mm - 110.0).abs() < 1e-9, "{by_mm}");
            }
            other => panic!("{other:?}"),
        }
    }
}
