//! Continuous motion (issue 14): the simulated controller moves the TCP
//! along a chain of linear segments without stopping at their ends, as V+
//! does with `MOVES` and continuous-path blending. The corners are rounded
//! over a blend length; the speed follows an online profile — it rises and
//! falls at the Cartesian acceleration, slows for the corners ahead (the
//! centripetal acceleration of the blend), for the reorientation rate, and
//! for the end of the chain, and takes a new commanded speed as it comes.
//! The chain may be extended while the robot moves: teaching on the move
//! keeps a short look-ahead queued and appends as the readings come.

use crate::geometry::Location;

/// The motion limits of a continuous path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathLimits {
    /// The commanded TCP speed (mm/s).
    pub speed_mm_s: f64,
    /// Cartesian acceleration, along the path and across it in a blend (mm/s²).
    pub accel_mm_s2: f64,
    /// The fastest reorientation (deg/s).
    pub rot_speed_deg_s: f64,
    /// Half the length of a corner's blend, at most (mm); less where a
    /// segment is shorter than twice it.
    pub blend_mm: f64,
}

/// The integration step of the profile (s).
const STEP_S: f64 = 0.5e-3;
/// The sharpest turn a blend rounds (deg); beyond it the robot stops at the
/// waypoint and turns there (a reversal cannot be blended).
const MAX_BLENDED_TURN_DEG: f64 = 150.0;

/// A chain of segments the TCP follows without stopping, and where on it the
/// robot is now.
#[derive(Clone, Debug)]
pub struct Trajectory {
    waypoints: Vec<Location>,
    /// Arc length of the polyline at each waypoint (mm).
    cum_mm: Vec<f64>,
    limits: PathLimits,
    /// Travelled along the polyline (mm).
    s_mm: f64,
    /// Speed along it (mm/s).
    v_mm_s: f64,
}

impl Trajectory {
    /// At rest at `start`, nothing to follow yet.
    #[must_use]
    pub fn new(start: Location, limits: PathLimits) -> Self {
        Self {
            waypoints: vec![start],
            cum_mm: vec![0.0],
            limits,
            s_mm: 0.0,
            v_mm_s: 0.0,
        }
    }

    /// Append waypoints to the chain.
    pub fn extend(&mut self, waypoints: &[Location]) {
        for w in waypoints {
            let last = self.waypoints[self.waypoints.len() - 1];
            let l = last.distance_mm(w);
            if l < 1e-9 {
                continue;
            }
            self.cum_mm.push(self.cum_mm[self.cum_mm.len() - 1] + l);
            self.waypoints.push(*w);
        }
    }

    /// A new commanded speed (the profile reaches it at the acceleration).
    pub fn set_speed(&mut self, speed_mm_s: f64) {
        self.limits.speed_mm_s = speed_mm_s.max(0.0);
    }

    /// The limits in force.
    #[must_use]
    pub fn limits(&self) -> PathLimits {
        self.limits
    }

    /// The chain's length (mm).
    #[must_use]
    pub fn length_mm(&self) -> f64 {
        self.cum_mm[self.cum_mm.len() - 1]
    }

    /// Travelled so far (mm).
    #[must_use]
    pub fn travelled_mm(&self) -> f64 {
        self.s_mm
    }

    /// The speed now (mm/s).
    #[must_use]
    pub fn speed_mm_s(&self) -> f64 {
        self.v_mm_s
    }

    /// At the end of the chain and at rest?
    #[must_use]
    pub fn at_rest_at_end(&self) -> bool {
        self.v_mm_s == 0.0 && self.length_mm() - self.s_mm < 1e-9
    }

    /// The segment the robot is on: (from, to) waypoint indices.
    fn segment(&self) -> (usize, usize) {
        let i = self.cum_mm.partition_point(|&c| c <= self.s_mm);
        let to = i.min(self.waypoints.len() - 1);
        (to.saturating_sub(1), to)
    }

    /// The turn of the path at waypoint `k` (an inner waypoint), in radians.
    fn turn_at(&self, k: usize) -> f64 {
        let a = self.waypoints[k - 1].position();
        let w = self.waypoints[k].position();
        let c = self.waypoints[k + 1].position();
        let (d1, d2) = ((w - a).normalize(), (c - w).normalize());
        d1.dot(&d2).clamp(-1.0, 1.0).acos()
    }

    /// Half the blend at waypoint `k` (an inner waypoint), in mm; none where
    /// the path turns back on itself (more than [`MAX_BLENDED_TURN_DEG`]):
    /// the robot stops there and goes back.
    fn blend_at(&self, k: usize) -> f64 {
        if self.turn_at(k) > MAX_BLENDED_TURN_DEG.to_radians() {
            return 0.0;
        }
        let before = self.cum_mm[k] - self.cum_mm[k - 1];
        let after = self.cum_mm[k + 1] - self.cum_mm[k];
        self.limits.blend_mm.min(0.5 * before).min(0.5 * after)
    }

    /// The fastest the robot may go through the corner at waypoint `k`
    /// (mm/s): the blend's radius `R ≈ b / tan(φ/2)` at the acceleration,
    /// `v = √(a·R)`; zero at an unblended corner (a stop).
    fn corner_speed(&self, k: usize) -> f64 {
        let phi = self.turn_at(k);
        if phi < 1e-9 {
            return f64::INFINITY;
        }
        let b = self.blend_at(k);
        let radius = b / (0.5 * phi).tan();
        (self.limits.accel_mm_s2 * radius).sqrt()
    }

    /// The fastest the robot may go on segment `k−1 → k` for the
    /// reorientation rate (mm/s).
    fn rotation_speed(&self, k: usize) -> f64 {
        let l = self.cum_mm[k] - self.cum_mm[k - 1];
        let turn = self.waypoints[k - 1].angle_to_deg(&self.waypoints[k]);
        if turn < 1e-9 {
            f64::INFINITY
        } else {
            self.limits.rot_speed_deg_s * l / turn
        }
    }

    /// The highest speed now from which every limit ahead can still be met
    /// braking at the acceleration: the end, every corner, every segment's
    /// reorientation rate.
    fn speed_limit(&self) -> f64 {
        let a = self.limits.accel_mm_s2;
        // The speed from which braking at `a` in steps of STEP_S reaches
        // `v_there` within `d`: the continuous √(v² + 2ad), less half a step's
        // speed change, so the last step to rest is no harder than the others.
        let half = 0.5 * a * STEP_S;
        let reach =
            |v_there: f64, d: f64| ((v_there + half).powi(2) + 2.0 * a * d.max(0.0)).sqrt() - half;
        let mut v = self
            .limits
            .speed_mm_s
            .min(reach(0.0, self.length_mm() - self.s_mm));
        let (_, to) = self.segment();
        let n = self.waypoints.len();
        for k in to.max(1)..n {
            let start_of_segment = self.cum_mm[k - 1];
            v = v.min(reach(self.rotation_speed(k), start_of_segment - self.s_mm));
            if k + 1 < n {
                let corner_entry = self.cum_mm[k] - self.blend_at(k);
                v = v.min(reach(self.corner_speed(k), corner_entry - self.s_mm));
            }
            // Far enough ahead: nothing there can lower the speed now.
            if self.cum_mm[k] - self.s_mm > v * v / (2.0 * a) + 1.0 {
                break;
            }
        }
        v
    }

    /// Let `dt_s` seconds pass.
    pub fn advance(&mut self, dt_s: f64) {
        let mut left = dt_s;
        while left > 0.0 {
            let dt = left.min(STEP_S);
            left -= dt;
            let target = self.speed_limit();
            let dv = self.limits.accel_mm_s2 * dt;
            self.v_mm_s = (self.v_mm_s + (target - self.v_mm_s).clamp(-dv, dv)).max(0.0);
            self.s_mm += self.v_mm_s * dt;
            if self.s_mm >= self.length_mm() {
                self.s_mm = self.length_mm();
                if self.v_mm_s <= dv {
                    self.v_mm_s = 0.0;
                }
            }
        }
    }

    /// The TCP now.
    #[must_use]
    pub fn pose(&self) -> Location {
        self.pose_at_mm(self.s_mm)
    }

    /// The TCP at arc length `s_mm` of the chain: along the segments, rounded
    /// in the blends (a quadratic Bézier through the corner), the orientation
    /// turned proportionally along each segment.
    #[must_use]
    pub fn pose_at_mm(&self, s_mm: f64) -> Location {
        let n = self.waypoints.len();
        if n == 1 {
            return self.waypoints[0];
        }
        let s = s_mm.clamp(0.0, self.length_mm());
        let i = self.cum_mm.partition_point(|&c| c <= s).clamp(1, n - 1);
        let rotation = self.rotation_on(i, s);
        // In a blend around waypoint i (near its end) or i−1 (near its start)?
        for k in [i - 1, i] {
            if k == 0 || k + 1 >= n {
                continue;
            }
            let b = self.blend_at(k);
            let (s0, s1) = (self.cum_mm[k] - b, self.cum_mm[k] + b);
            if b > 0.0 && (s0..=s1).contains(&s) {
                let p0 = self.point_on(k, s0);
                let p2 = self.point_on(k + 1, s1);
                let p1 = self.waypoints[k].position();
                let u = (s - s0) / (s1 - s0);
                let p = p0 * (1.0 - u) * (1.0 - u) + p1 * 2.0 * u * (1.0 - u) + p2 * u * u;
                return Location::from_parts(p, rotation);
            }
        }
        Location::from_parts(self.point_on(i, s), rotation)
    }

    /// The point at arc length `s` on segment `i−1 → i` (unblended).
    fn point_on(&self, i: usize, s: f64) -> nalgebra::Vector3<f64> {
        let (a, b) = (
            self.waypoints[i - 1].position(),
            self.waypoints[i].position(),
        );
        let l = self.cum_mm[i] - self.cum_mm[i - 1];
        let f = ((s - self.cum_mm[i - 1]) / l).clamp(0.0, 1.0);
        a + (b - a) * f
    }

    /// The orientation at arc length `s` on segment `i−1 → i`.
    fn rotation_on(&self, i: usize, s: f64) -> nalgebra::Matrix3<f64> {
        let l = self.cum_mm[i] - self.cum_mm[i - 1];
        let f = ((s - self.cum_mm[i - 1]) / l).clamp(0.0, 1.0);
        if f >= 1.0 {
            return *self.waypoints[i].rotation();
        }
        let qa = self.waypoints[i - 1].quaternion();
        let qb = self.waypoints[i].quaternion();
        qa.slerp(&qb, f).to_rotation_matrix().into_inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> PathLimits {
        PathLimits {
            speed_mm_s: 50.0,
            accel_mm_s2: 1000.0,
            rot_speed_deg_s: 90.0,
            blend_mm: 2.0,
        }
    }

    /// Run to the end, recording (t, s, v, pose) every millisecond.
    fn run(tr: &mut Trajectory) -> Vec<(f64, f64, f64, Location)> {
        let mut out = vec![(0.0, 0.0, 0.0, tr.pose())];
        let mut t = 0.0;
        while !tr.at_rest_at_end() && t < 60.0 {
            tr.advance(1e-3);
            t += 1e-3;
            out.push((t, tr.travelled_mm(), tr.speed_mm_s(), tr.pose()));
        }
        out
    }

    #[test]
    fn a_straight_chain_is_a_trapezoid_that_never_stops_at_its_waypoints() {
        let start = Location::translation(500.0, 0.0, 0.0);
        let mut tr = Trajectory::new(start, limits());
        let pts: Vec<Location> = (1..=20)
            .map(|k| Location::translation(500.0 + 5.0 * f64::from(k), 0.0, 0.0))
            .collect();
        tr.extend(&pts);
        let rec = run(&mut tr);
        let (t_end, s_end, _, end) = rec[rec.len() - 1];
        assert!((s_end - 100.0).abs() < 1e-9);
        assert!(end.distance_mm(&pts[19]) < 1e-9);
        // Trapezoid: 100 mm at 50 mm/s with 1000 mm/s² takes 2.05 s.
        assert!((t_end - 2.05).abs() < 0.01, "{t_end}");
        // Cruising through every intermediate waypoint at full speed.
        let cruising = rec
            .iter()
            .filter(|r| r.1 > 5.0 && r.1 < 95.0)
            .map(|r| r.2)
            .fold(f64::INFINITY, f64::min);
        assert!((cruising - 50.0).abs() < 1e-6, "{cruising}");
        // Never above the speed or the acceleration (to the profile's
        // 0.5 ms step: the last step to rest may take one step's worth more).
        for w in rec.windows(2) {
            assert!(w[1].2 <= 50.0 + 1e-9);
            let accel = ((w[1].2 - w[0].2) / 1e-3).abs();
            assert!(accel <= 1000.0 * 1.01, "{accel} mm/s² at t = {}", w[1].0);
        }
    }

    #[test]
    fn a_corner_is_rounded_and_taken_at_the_centripetal_limit() {
        let start = Location::translation(0.0, 0.0, 0.0);
        let mut tr = Trajectory::new(start, limits());
        tr.extend(&[
            Location::translation(50.0, 0.0, 0.0),
            Location::translation(50.0, 50.0, 0.0),
        ]);
        // A 90° corner with a 2 mm blend: R = 2 mm, v = √(1000·2) = 44.7 mm/s.
        let v_corner = (1000.0_f64 * 2.0).sqrt();
        let rec = run(&mut tr);
        let at_corner = rec
            .iter()
            .min_by(|a, b| (a.1 - 50.0).abs().total_cmp(&(b.1 - 50.0).abs()))
            .expect("samples");
        assert!(at_corner.2 <= v_corner + 1e-6, "{}", at_corner.2);
        assert!(
            at_corner.2 > 0.9 * v_corner,
            "slowed too much: {}",
            at_corner.2
        );
        // The path does not pass through the corner: it is cut by the blend.
        let p = tr.pose_at_mm(50.0).position();
        let cut = (p - nalgebra::Vector3::new(50.0, 0.0, 0.0)).norm();
        assert!(cut > 0.5 && cut < 2.0, "{cut}");
        // Positions are continuous: no jump between milliseconds.
        for w in rec.windows(2) {
            assert!(w[0].3.distance_mm(&w[1].3) < 0.06);
        }
    }

    #[test]
    fn a_reversal_stops_at_its_waypoint_and_goes_back() {
        let start = Location::translation(0.0, 0.0, 0.0);
        let mut tr = Trajectory::new(start, limits());
        tr.extend(&[
            Location::translation(0.0, 5.0, 0.0),
            Location::translation(0.0, -5.0, 0.0),
            start,
        ]);
        let rec = run(&mut tr);
        assert!(tr.at_rest_at_end(), "stuck at {} mm", tr.travelled_mm());
        assert!(tr.pose().distance_mm(&start) < 1e-9);
        // It reached y = 5 and y = −5 (no blend cut the reversals short).
        let y = |r: &(f64, f64, f64, Location)| r.3.position().y;
        let top = rec.iter().map(y).fold(f64::MIN, f64::max);
        let bottom = rec.iter().map(y).fold(f64::MAX, f64::min);
        assert!(
            (top - 5.0).abs() < 1e-3 && (bottom + 5.0).abs() < 1e-3,
            "{top} {bottom}"
        );
        // At rest (or nearly) at each reversal.
        let at_top = rec
            .iter()
            .min_by(|a, b| (y(a) - 5.0).abs().total_cmp(&(y(b) - 5.0).abs()))
            .expect("samples");
        assert!(at_top.2 < 1.5, "{} mm/s at the reversal", at_top.2);
    }

    #[test]
    fn reorientation_slows_the_robot() {
        let start = Location::translation(0.0, 0.0, 0.0);
        let mut tr = Trajectory::new(start, limits());
        // 10 mm with a 45° turn at 90°/s: 0.5 s at least, i.e. ≤ 20 mm/s.
        tr.extend(&[Location::translation(10.0, 0.0, 0.0) * Location::rx(45.0)]);
        let rec = run(&mut tr);
        let v_max = rec.iter().map(|r| r.2).fold(0.0, f64::max);
        assert!(v_max <= 20.0 + 1e-6, "{v_max}");
        assert!(
            tr.pose()
                .angle_to_deg(&(Location::translation(10.0, 0.0, 0.0) * Location::rx(45.0)))
                < 1e-6
        );
    }
}
