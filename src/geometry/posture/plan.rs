//! Choosing one posture for a whole plan: every pose solved in every
//! configuration, each family followed from pose to pose by continuity, the
//! one whose worst pose keeps the largest margin wins.

use serde::{Deserialize, Serialize};

use super::{ArmConfig, Margin};
use crate::geometry::kinematics::{Joints, KinematicsError, RobotModel};
use crate::geometry::location::Location;

/// A posture at least this far from every limit and |q5| is comfortable
/// (the workspace issue's bar: all joints ≥ 10° from their limits, |q5| ≥ 10°).
pub const COMFORT_DEG: f64 = 10.0;

/// Below this margin (deg) a pose is not planned at all: the guard's path
/// samples and the robot's own errors need some room.
pub const MIN_MARGIN_DEG: f64 = 1.0;

/// How the poses of a plan follow each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chain {
    /// Every pose is visited from the first one (a calibration's tilts about
    /// one centred pose): each solution is the one nearest the first's.
    Star,
    /// The poses follow each other (a seam): each solution is the one nearest
    /// the previous pose's.
    Sequence,
}

/// The posture chosen for a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PosturePlan {
    /// The arm configuration, held over the whole plan.
    pub config: ArmConfig,
    /// The joints at every pose, in order.
    pub joints: Vec<Joints>,
    /// The worst margin over the plan.
    pub margin: Margin,
    /// The pose (0-based) where that worst margin is.
    pub worst_pose: usize,
}

impl PosturePlan {
    /// Is every pose comfortably inside the limits (≥ [`COMFORT_DEG`])?
    #[must_use]
    pub fn comfortable(&self) -> bool {
        self.margin.score_deg() >= COMFORT_DEG
    }
}

/// Why no posture reaches a plan.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PostureError {
    /// A pose no configuration reaches at all.
    #[error("pose {index} is unreachable in every configuration: {reason}")]
    Unreachable {
        /// The pose (0-based).
        index: usize,
        /// The kinematics' reason, with its numbers.
        reason: KinematicsError,
    },
    /// Each pose is reachable, but no single configuration reaches them all.
    #[error(
        "no arm configuration reaches every pose: the best ({config}) fails at pose {index}, where {detail}"
    )]
    NoCommonConfiguration {
        /// The configuration that went furthest.
        config: ArmConfig,
        /// The first pose it cannot reach (0-based).
        index: usize,
        /// What stops it there (the joint and its value, or the wrist).
        detail: String,
    },
    /// A pose the arm reaches, but where a tool body enters a part.
    #[error("pose {index} collides: {detail}")]
    Collision {
        /// The pose (0-based).
        index: usize,
        /// Which body, which part, how deep.
        detail: String,
    },
    /// A pose the arm reaches, but outside the cell's workspace box.
    #[error(
        "pose {index} puts the TCP at {axis} = {value_mm:.1} mm, outside the workspace [{min_mm:.1}, {max_mm:.1}] mm"
    )]
    OutsideWorkspace {
        /// The pose (0-based).
        index: usize,
        /// "x", "y" or "z".
        axis: &'static str,
        /// The TCP's coordinate.
        value_mm: f64,
        /// Lower bound.
        min_mm: f64,
        /// Upper bound.
        max_mm: f64,
    },
}

impl PostureError {
    /// The same error said of pose `index` (a planner's expanded pose list
    /// names the pose its copy stands for).
    #[must_use]
    pub fn with_index(mut self, to: usize) -> Self {
        match &mut self {
            Self::Unreachable { index, .. }
            | Self::NoCommonConfiguration { index, .. }
            | Self::Collision { index, .. }
            | Self::OutsideWorkspace { index, .. } => *index = to,
        }
        self
    }

    /// The pose (0-based) the error is about.
    #[must_use]
    pub fn pose_index(&self) -> usize {
        match self {
            Self::Unreachable { index, .. }
            | Self::NoCommonConfiguration { index, .. }
            | Self::Collision { index, .. }
            | Self::OutsideWorkspace { index, .. } => *index,
        }
    }
}

/// The solution of `flange` in configuration `config` nearest to `near`
/// (sum of squared joint differences), if any is within the limits.
#[must_use]
pub fn solution_in(
    model: &RobotModel,
    flange: &Location,
    config: ArmConfig,
    near: &Joints,
) -> Option<Joints> {
    let all = model.inverse_all(flange, near).ok()?;
    all.into_iter()
        .filter(|q| ArmConfig::of(model, q) == config)
        .min_by(|a, b| distance2(a, near).total_cmp(&distance2(b, near)))
}

fn distance2(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|j| (a[j] - b[j]).powi(2)).sum()
}

/// Follow the posture seeded by `seed` (the solution at pose 0) over every
/// pose: the joints, or the first pose it cannot reach with [`MIN_MARGIN_DEG`].
fn follow(
    model: &RobotModel,
    flanges: &[Location],
    seed: &Joints,
    chain: Chain,
) -> Result<(Vec<Joints>, Margin, usize), (usize, String)> {
    let config = ArmConfig::of(model, seed);
    let mut joints = Vec::with_capacity(flanges.len());
    let mut margin = Margin::unbounded();
    let mut worst = 0;
    let mut prev = *seed;
    for (i, f) in flanges.iter().enumerate() {
        let near = match chain {
            Chain::Star => *seed,
            Chain::Sequence => prev,
        };
        let q = if i == 0 {
            *seed
        } else {
            solution_in(model, f, config, &near).ok_or_else(|| {
                (
                    i,
                    match model.inverse_all(f, &near) {
                        Err(e) => e.to_string(),
                        Ok(_) => format!("only other configurations than {config} reach it"),
                    },
                )
            })?
        };
        // Within one family the J4/J6 turn must not jump (a wrist flip through
        // q5 = 0 shows as a half-turn of J4 and J6).
        if chain == Chain::Sequence && i > 0 {
            for j in [3, 5] {
                if (q[j] - prev[j]).abs() > 90.0 {
                    return Err((
                        i,
                        format!(
                            "J{} would turn {:.0}° between two neighbouring poses",
                            j + 1,
                            (q[j] - prev[j]).abs()
                        ),
                    ));
                }
            }
        }
        let m = Margin::of(model, &q);
        if m.score_deg() < MIN_MARGIN_DEG {
            return Err((i, format!("{m} in {config}")));
        }
        if m.score_deg() < margin.score_deg() {
            worst = i;
        }
        margin = margin.min(m);
        joints.push(q);
        prev = q;
    }
    Ok((joints, margin, worst))
}

/// The posture that reaches every TCP pose of `poses` (with `tool` on the
/// flange) with the largest worst-case margin. Ties go to the posture nearest
/// `reference` (the robot's joints now).
///
/// # Errors
/// [`PostureError`] naming the pose no posture reaches, and why.
pub fn plan_posture(
    model: &RobotModel,
    tool: &Location,
    poses: &[Location],
    reference: &Joints,
    chain: Chain,
) -> Result<PosturePlan, PostureError> {
    let tool_inv = tool.inverse();
    let flanges: Vec<Location> = poses.iter().map(|p| *p * tool_inv).collect();
    let Some(first) = flanges.first() else {
        return Err(PostureError::Unreachable {
            index: 0,
            reason: KinematicsError::NonFinite,
        });
    };
    // Every pose must be reachable on its own; the first failure is the reason.
    for (index, f) in flanges.iter().enumerate() {
        if let Err(reason) = model.inverse_all(f, reference) {
            return Err(PostureError::Unreachable { index, reason });
        }
    }
    let seeds = model
        .inverse_all(first, reference)
        .map_err(|reason| PostureError::Unreachable { index: 0, reason })?;
    let mut best: Option<(PosturePlan, f64)> = None;
    let mut furthest: Option<(ArmConfig, usize, String)> = None;
    for seed in &seeds {
        match follow(model, &flanges, seed, chain) {
            Ok((joints, margin, worst_pose)) => {
                let travel = distance2(seed, reference);
                let better = best.as_ref().is_none_or(|(b, t)| {
                    let (s, bs) = (margin.score_deg(), b.margin.score_deg());
                    s > bs + 1e-9 || ((s - bs).abs() <= 1e-9 && travel < *t)
                });
                if better {
                    best = Some((
                        PosturePlan {
                            config: ArmConfig::of(model, seed),
                            joints,
                            margin,
                            worst_pose,
                        },
                        travel,
                    ));
                }
            }
            Err((index, detail)) => {
                if furthest.as_ref().is_none_or(|f| index > f.1) {
                    furthest = Some((ArmConfig::of(model, seed), index, detail));
                }
            }
        }
    }
    if let Some((plan, _)) = best {
        return Ok(plan);
    }
    let (config, index, detail) =
        furthest.unwrap_or((ArmConfig::of(model, reference), 0, String::new()));
    Err(PostureError::NoCommonConfiguration {
        config,
        index,
        detail,
    })
}

/// [`plan_posture`], but keeping the arm in the configuration it is in
/// (`reference`'s) when that configuration holds the whole plan comfortably
/// (≥ [`COMFORT_DEG`]): a change of configuration swings the arm through the
/// cell, and is only worth it when the present one is tight or cannot do it.
///
/// # Errors
/// As [`plan_posture`].
pub fn plan_posture_keeping(
    model: &RobotModel,
    tool: &Location,
    poses: &[Location],
    reference: &Joints,
    chain: Chain,
) -> Result<PosturePlan, PostureError> {
    let best = plan_posture(model, tool, poses, reference, chain)?;
    let here = ArmConfig::of(model, reference);
    if best.config == here {
        return Ok(best);
    }
    let tool_inv = tool.inverse();
    let Some(first) = poses.first() else {
        return Ok(best);
    };
    let Some(seed) = solution_in(model, &(*first * tool_inv), here, reference) else {
        return Ok(best);
    };
    let flanges: Vec<Location> = poses.iter().map(|p| *p * tool_inv).collect();
    match follow(model, &flanges, &seed, chain) {
        Ok((joints, margin, worst_pose)) if margin.score_deg() >= COMFORT_DEG => Ok(PosturePlan {
            config: here,
            joints,
            margin,
            worst_pose,
        }),
        _ => Ok(best),
    }
}

/// [`plan_posture`] restricted to the configuration the arm is in
/// (`reference`'s): the fallback when the way into a better one is refused
/// (a joint-space sweep out of the workspace, say).
///
/// # Errors
/// As [`plan_posture`], when the present configuration cannot hold the plan.
pub fn plan_posture_in_place(
    model: &RobotModel,
    tool: &Location,
    poses: &[Location],
    reference: &Joints,
    chain: Chain,
) -> Result<PosturePlan, PostureError> {
    let here = ArmConfig::of(model, reference);
    let tool_inv = tool.inverse();
    let flanges: Vec<Location> = poses.iter().map(|p| *p * tool_inv).collect();
    let first = flanges.first().ok_or(PostureError::Unreachable {
        index: 0,
        reason: KinematicsError::NonFinite,
    })?;
    let seed = solution_in(model, first, here, reference).ok_or_else(|| {
        PostureError::NoCommonConfiguration {
            config: here,
            index: 0,
            detail: format!("the first pose is not reachable in {here}"),
        }
    })?;
    follow(model, &flanges, &seed, chain)
        .map(|(joints, margin, worst_pose)| PosturePlan {
            config: here,
            joints,
            margin,
            worst_pose,
        })
        .map_err(|(index, detail)| PostureError::NoCommonConfiguration {
            config: here,
            index,
            detail,
        })
}

/// The best single solution for one pose: the configuration with the largest
/// margin, ties to the one nearest `reference`. Margins within
/// [`MARGIN_TIE_DEG`] are a tie: at a wrist singularity two configurations
/// can have the same |q5| but for rounding, and the rounding must not pick a
/// 180° swing of J1 over a turn of the wrist (issue 23's helix cell: RIGHTY
/// beat LEFTY FLIP by 1e-15°).
#[must_use]
pub fn best_solution(model: &RobotModel, flange: &Location, reference: &Joints) -> Option<Joints> {
    let all = model.inverse_all(flange, reference).ok()?;
    all.into_iter().max_by(|a, b| {
        let (ma, mb) = (
            Margin::of(model, a).score_deg(),
            Margin::of(model, b).score_deg(),
        );
        if (ma - mb).abs() <= MARGIN_TIE_DEG {
            distance2(b, reference).total_cmp(&distance2(a, reference))
        } else {
            ma.total_cmp(&mb)
        }
    })
}

/// Margins closer than this are equal when a solution is chosen (deg).
pub const MARGIN_TIE_DEG: f64 = 1e-6;

/// The arm configuration of every location of a path, as the planner takes
/// them: one posture for as long a stretch as one posture holds (the largest
/// margin, started from READY), then the next stretch from where the last
/// ended — where teaching and replay re-configure. `None` for a location no
/// configuration reaches. For the V+ and VAL3 exports, so the controller
/// replays the path in the same posture.
#[must_use]
pub fn path_configurations(
    model: &RobotModel,
    tool: &Location,
    points: &[Location],
) -> Vec<Option<ArmConfig>> {
    let mut out = Vec::with_capacity(points.len());
    let mut reference: Joints = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
    let mut k = 0;
    while k < points.len() {
        let rest = &points[k..];
        let plan = match plan_posture(model, tool, rest, &reference, Chain::Sequence) {
            Ok(p) => Ok(p),
            Err(e) if e.pose_index() > 0 => plan_posture(
                model,
                tool,
                &rest[..e.pose_index()],
                &reference,
                Chain::Sequence,
            ),
            Err(e) => Err(e),
        };
        if let Ok(p) = plan {
            out.extend(std::iter::repeat_n(Some(p.config), p.joints.len()));
            k += p.joints.len().max(1);
            if let Some(q) = p.joints.last() {
                reference = *q;
            }
        } else {
            out.push(None);
            k += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tilts(base: &Location, theta: f64) -> Vec<Location> {
        let mut v = vec![*base];
        for a in [theta, -theta] {
            v.push(*base * Location::rx(a));
            v.push(*base * Location::ry(a));
            v.push(*base * Location::rz(a));
        }
        v
    }

    #[test]
    fn the_chosen_posture_reaches_every_pose_with_the_largest_margin() {
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        // The shipped layout's calibration seam, along the robot's tangent.
        let base = Location::trans(600.0, 0.0, -200.0, 90.0, 180.0, 0.0);
        let poses = tilts(&base, 28.0);
        let plan = plan_posture(&model, &tool, &poses, &[0.0; 6], Chain::Star).expect("reachable");
        assert_eq!(plan.joints.len(), poses.len());
        for (q, p) in plan.joints.iter().zip(&poses) {
            assert!((model.forward(q) * tool).approx_eq(p, 1e-6, 1e-9));
            assert_eq!(ArmConfig::of(&model, q), plan.config);
        }
        // Independent check: no seed of any other configuration does better
        // on this pose set, worked out by brute force over every solution.
        let tool_inv = tool.inverse();
        for seed in model
            .inverse_all(&(base * tool_inv), &[0.0; 6])
            .expect("ok")
        {
            let c = ArmConfig::of(&model, &seed);
            let mut worst = f64::INFINITY;
            for p in &poses {
                let q = solution_in(&model, &(*p * tool_inv), c, &seed);
                worst =
                    worst.min(q.map_or(f64::NEG_INFINITY, |q| Margin::of(&model, &q).score_deg()));
            }
            assert!(worst <= plan.margin.score_deg() + 1e-9, "{c}: {worst}");
        }
        assert!(plan.comfortable(), "{:?}", plan.margin);
    }

    #[test]
    fn an_unreachable_pose_is_named() {
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        let near = Location::trans(650.0, 0.0, -300.0, 0.0, 180.0, 0.0);
        let far = Location::trans(1400.0, 0.0, -300.0, 0.0, 180.0, 0.0);
        match plan_posture(&model, &tool, &[near, far], &[0.0; 6], Chain::Sequence) {
            Err(PostureError::Unreachable { index: 1, reason }) => {
                assert!(matches!(reason, KinematicsError::OutOfReach { .. }));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn every_location_of_a_path_gets_a_configuration_that_reaches_it() {
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        // An arc about the base, 600 mm out, 100° of it: one posture holds it.
        let points: Vec<Location> = (0..=20)
            .map(|i| {
                let a = -50.0 + 5.0 * f64::from(i);
                let (s, c) = a.to_radians().sin_cos();
                Location::trans(600.0 * c, 600.0 * s, -200.0, a + 90.0, 180.0, 0.0)
            })
            .collect();
        let configs = path_configurations(&model, &tool, &points);
        assert_eq!(configs.len(), points.len());
        for (c, p) in configs.iter().zip(&points) {
            let c = c.expect("reachable");
            let q = solution_in(
                &model,
                &(*p * tool.inverse()),
                c,
                &[0.0, -90.0, 90.0, 0.0, 0.0, 0.0],
            )
            .expect("the configuration reaches the location");
            assert!((model.forward(&q) * tool).approx_eq(p, 1e-6, 1e-9));
        }
        assert!(configs.windows(2).all(|w| w[0] == w[1]), "{configs:?}");
        // A location out of reach gets none, the others theirs.
        let mut with_far = points.clone();
        with_far.insert(5, Location::trans(1500.0, 0.0, 0.0, 0.0, 180.0, 0.0));
        let configs = path_configurations(&model, &tool, &with_far);
        assert_eq!(configs.len(), with_far.len());
        assert!(configs[5].is_none());
        assert!(
            configs
                .iter()
                .enumerate()
                .all(|(i, c)| i == 5 || c.is_some())
        );
    }
}
