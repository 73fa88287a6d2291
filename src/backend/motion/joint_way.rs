//! A way through joint space that the guard accepts as a whole: the direct
//! joint move where its sweep stays in the workspace and clear of the cell's
//! parts, else a seeded RRT-connect (Kuffner and `LaValle`, 2000) over the
//! joint ranges, shortened afterwards. Every edge is checked with the
//! guard's own [`Checker`] — the same workspace box, joint limits and
//! keep-outs the guard applies before it sends each piece — so a way found
//! here is not refused half way (issue 23: "the joint-space transfer leaves
//! the workspace": the direct move from the plates to the analyzer swung
//! the TCP up to z ≈ 1130 mm).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::backend::devices::{MoveOrigin, MoveRequest, RobotState};
use crate::backend::guard::{Checker, SafetyError};
use crate::geometry::{Joints, Location, RobotModel};

/// The speed the checked moves are asked at (mm/s): any speed the guard
/// takes, the way does not depend on it.
const CHECK_SPEED_MM_S: f64 = 1.0;
/// The longest edge the tree grows by at once (deg, largest joint).
const STEP_DEG: f64 = 12.0;
/// The most samples the planner draws before it gives up.
const MAX_SAMPLES: usize = 1500;
/// Shortening passes over the way found.
const SHORTCUTS: usize = 60;
/// Joint samples stay this far inside the limits (deg).
const LIMIT_MARGIN_DEG: f64 = 2.0;
/// J4 and J6 are sampled no further than this beyond the span of the two
/// ends (deg): their ±270° would otherwise let the way wind the wrist.
const WRIST_SPAN_DEG: f64 = 90.0;

/// Joint moves over a cell: where the arm is, and the guard's checks.
pub struct JointSpace<'a> {
    model: &'a RobotModel,
    checker: Checker<'a>,
    state: RobotState,
}

impl<'a> JointSpace<'a> {
    /// The joint space of `model` under `checker`, from `state` (its tool
    /// and status are those of every move planned).
    #[must_use]
    pub fn new(model: &'a RobotModel, checker: Checker<'a>, state: RobotState) -> Self {
        Self {
            model,
            checker,
            state,
        }
    }

    /// The TCP at `q`.
    #[must_use]
    pub fn tcp(&self, q: &Joints) -> Location {
        self.model.forward(q) * self.state.tool
    }

    /// The robot's state at `q`, as the guard would read it there.
    #[must_use]
    pub fn state_at(&self, q: &Joints) -> RobotState {
        let flange = self.model.forward(q);
        RobotState {
            tcp: flange * self.state.tool,
            flange,
            joints: *q,
            ..self.state.clone()
        }
    }

    /// Would the guard take the joint move from `a` to `b` (its sweep, its
    /// end, every limit but the automatic step, which the pieces keep)?
    ///
    /// # Errors
    /// The guard's refusal.
    pub fn joint_move_ok(&self, a: &Joints, b: &Joints) -> Result<(), SafetyError> {
        let mut req = MoveRequest::to_joints(self.tcp(b), *b, CHECK_SPEED_MM_S);
        req.origin = MoveOrigin::Operator;
        self.checker.check(&req, &self.state_at(a))
    }

    /// Would the guard take the request from the arm at `from`?
    ///
    /// # Errors
    /// The guard's refusal.
    pub fn check(&self, req: &MoveRequest, from: &Joints) -> Result<(), SafetyError> {
        self.checker.check(req, &self.state_at(from))
    }

    /// A way from `from` to `to`: the corners of a joint-interpolated
    /// polyline, `to` last (`from` not included). The direct move when the
    /// guard takes it; else a sampled way, seeded by `seed`.
    ///
    /// # Errors
    /// The direct move's refusal, when no sampled way is found either.
    pub fn way(&self, from: &Joints, to: &Joints, seed: u64) -> Result<Vec<Joints>, SafetyError> {
        let direct = self.joint_move_ok(from, to);
        let Err(refusal) = direct else {
            return Ok(vec![*to]);
        };
        // Both ends must be valid themselves, or no way helps.
        self.joint_move_ok(to, to)?;
        match self.rrt_connect(from, to, seed) {
            Some(way) => Ok(self.shorten(from, way, seed)),
            None => Err(refusal),
        }
    }

    /// The ranges the planner samples joint `j` in.
    fn range(&self, j: usize, from: &Joints, to: &Joints) -> (f64, f64) {
        let (mut lo, mut hi) = (
            self.model.joint_min_deg[j] + LIMIT_MARGIN_DEG,
            self.model.joint_max_deg[j] - LIMIT_MARGIN_DEG,
        );
        if j == 3 || j == 5 {
            lo = lo.max(from[j].min(to[j]) - WRIST_SPAN_DEG);
            hi = hi.min(from[j].max(to[j]) + WRIST_SPAN_DEG);
        }
        (lo, hi.max(lo))
    }

    /// RRT-connect: a tree from each end, each grown toward random joint
    /// samples and then toward the other tree's newest node, until the two
    /// meet. Returns the way's nodes after `from`, ending at `to`.
    fn rrt_connect(&self, from: &Joints, to: &Joints, seed: u64) -> Option<Vec<Joints>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Nodes and their parents' indices.
        let mut trees: [Vec<(Joints, usize)>; 2] = [vec![(*from, 0)], vec![(*to, 0)]];
        for k in 0..MAX_SAMPLES {
            let (grow, other) = if k % 2 == 0 { (0, 1) } else { (1, 0) };
            let sample: Joints = std::array::from_fn(|j| {
                let (lo, hi) = self.range(j, from, to);
                lo + (hi - lo) * rng.random::<f64>()
            });
            let Some(new) = self.extend(&mut trees[grow], &sample) else {
                continue;
            };
            let target = trees[grow][new].0;
            // Greedily connect the other tree to the new node.
            while let Some(n) = self.extend(&mut trees[other], &target) {
                if max_diff(&trees[other][n].0, &target) < 1e-9 {
                    let (a, b) = if grow == 0 {
                        (chain(&trees[0], new), chain(&trees[1], n))
                    } else {
                        (chain(&trees[0], n), chain(&trees[1], new))
                    };
                    return Some(join(a, b));
                }
            }
        }
        None
    }

    /// Grow `tree` one step toward `q` from its nearest node, when the
    /// guard takes the step. Returns the new node's index.
    fn extend(&self, tree: &mut Vec<(Joints, usize)>, q: &Joints) -> Option<usize> {
        let (near, qn) = tree
            .iter()
            .enumerate()
            .map(|(i, (n, _))| (i, *n))
            .min_by(|a, b| max_diff(&a.1, q).total_cmp(&max_diff(&b.1, q)))?;
        let d = max_diff(&qn, q);
        if d < 1e-9 {
            return None;
        }
        let f = (STEP_DEG / d).min(1.0);
        let next: Joints = std::array::from_fn(|j| qn[j] + (q[j] - qn[j]) * f);
        self.joint_move_ok(&qn, &next).ok()?;
        tree.push((next, near));
        Some(tree.len() - 1)
    }

    /// Cut corners of the way where the guard takes the shortcut (seeded).
    fn shorten(&self, from: &Joints, way: Vec<Joints>, seed: u64) -> Vec<Joints> {
        let mut pts = Vec::with_capacity(way.len() + 1);
        pts.push(*from);
        pts.extend(way);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5A5A);
        for _ in 0..SHORTCUTS {
            if pts.len() < 3 {
                break;
            }
            let i = rng.random_range(0..pts.len() - 2);
            let k = rng.random_range(i + 2..pts.len());
            if self.joint_move_ok(&pts[i], &pts[k]).is_ok() {
                pts.drain(i + 1..k);
            }
        }
        pts.remove(0);
        pts
    }
}

/// The nodes from the root to `i`, in order (the root first).
fn chain(tree: &[(Joints, usize)], mut i: usize) -> Vec<Joints> {
    let mut out = vec![tree[i].0];
    while i != 0 {
        i = tree[i].1;
        out.push(tree[i].0);
    }
    out.reverse();
    out
}

/// The way from the first tree's root to the second's: `a` from `from` to
/// the meeting node, `b` from `to` to it. Returns the nodes after `from`.
fn join(a: Vec<Joints>, mut b: Vec<Joints>) -> Vec<Joints> {
    b.reverse();
    a.into_iter().skip(1).chain(b.into_iter().skip(1)).collect()
}

/// The largest joint difference (deg).
fn max_diff(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::devices::RobotStatus;
    use crate::model::SafetyLimits;

    fn state(model: &RobotModel, q: &Joints, tool: &Location) -> RobotState {
        let flange = model.forward(q);
        RobotState {
            tcp: flange * *tool,
            flange,
            joints: *q,
            tool: *tool,
            status: RobotStatus {
                enabled: true,
                ..RobotStatus::default()
            },
        }
    }

    #[test]
    fn a_joint_move_over_the_ceiling_is_replaced_by_one_under_it_that_the_guard_takes() {
        let model = RobotModel::rx90();
        let tool = Location::translation(0.0, 0.0, 250.0);
        let limits = SafetyLimits::default();
        // From 500 mm in front of the robot to 500 mm behind it, 600 mm
        // below the shoulder: the direct joint move swings the arm through
        // straight up (z = 1235 mm, the ceiling is at 1100).
        let from = [0.0, -10.0, 160.0, 0.0, 60.0, 0.0];
        let to = [0.0, -170.0, 20.0, 0.0, -60.0, 0.0];
        let checker = Checker::new(&model, &limits);
        let space = JointSpace::new(&model, checker, state(&model, &from, &tool));
        assert!(
            matches!(
                space.joint_move_ok(&from, &to),
                Err(SafetyError::SweepOutsideWorkspace { .. })
            ),
            "the direct move must leave the box for this test to mean anything"
        );
        let way = space.way(&from, &to, 7).expect("a way under the ceiling");
        assert_eq!(way.last(), Some(&to));
        let mut at = from;
        for q in &way {
            space.joint_move_ok(&at, q).expect("every edge inside");
            at = *q;
        }
        // Independently: the TCP sampled finely along the whole way stays
        // under the ceiling.
        let mut at = from;
        for q in &way {
            for i in 0..=200 {
                let f = f64::from(i) / 200.0;
                let qi: Joints = std::array::from_fn(|j| at[j] + (q[j] - at[j]) * f);
                let z = space.tcp(&qi).position().z;
                assert!(z <= 1100.0 + 0.5, "z {z:.1} on the way");
            }
            at = *q;
        }
    }
}
