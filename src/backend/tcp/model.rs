//! The measurement model the least-squares method, the pose planner and the
//! noise predictions share: what the seam sensor reads at a pose, given the
//! tool error V and the seam's line.
//!
//! The sensor sees where its laser sheet (the plane through its origin that
//! contains ys, `xs·sin α − zs·cos α = 0`) cuts the seam. Over the
//! calibration plates the seam is a straight line, so four numbers fix it
//! (two offsets, two directions); the plates' surface never enters ys and
//! zs. The real sensor frame is the commanded assumed TCP `A` moved by
//! `A·V` (the tool's orientation is taken as known, paper §3), plus the
//! robot's positioning error δ in world axes.

use nalgebra::{Matrix2, Matrix2x3, Vector3};

use crate::geometry::Location;

/// A straight seam in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeamLine {
    /// A point on it (world, mm).
    pub point: Vector3<f64>,
    /// Its direction (world; need not be unit length).
    pub direction: Vector3<f64>,
}

impl SeamLine {
    /// The line `(t, y0 + a·t, z0 + b·t)` of `frame` (mm, slopes a and b).
    #[must_use]
    pub fn in_frame(frame: &Location, y0_mm: f64, z0_mm: f64, a: f64, b: f64) -> Self {
        Self {
            point: frame.transform_point(&Vector3::new(0.0, y0_mm, z0_mm)),
            direction: frame.transform_vector(&Vector3::new(1.0, a, b)),
        }
    }
}

/// The seam point (xs, ys, zs) the sensor with frame `sensor` (world) would
/// read on `line`, or `None` when the seam runs (nearly) along the sheet.
#[must_use]
pub fn predict_reading(sensor: &Location, line: &SeamLine, alpha_deg: f64) -> Option<Vector3<f64>> {
    let a = alpha_deg.to_radians();
    let n = sensor.transform_vector(&Vector3::new(a.sin(), 0.0, -a.cos()));
    let denom = n.dot(&line.direction);
    if denom.abs() < 1e-9 * line.direction.norm() {
        return None;
    }
    let t = n.dot(&(sensor.position() - line.point)) / denom;
    let p = line.point + line.direction * t;
    Some(sensor.inverse_transform_point(&p))
}

/// The real sensor frame when the assumed TCP is commanded to `assumed` and
/// the tool error is `v_mm` (eq. 4: real = assumed : trans(V)), displaced by
/// the robot error `delta_mm` (world).
#[must_use]
pub fn real_sensor(assumed: &Location, v_mm: &[f64; 3], delta_mm: &Vector3<f64>) -> Location {
    let p = assumed.transform_point(&Vector3::new(v_mm[0], v_mm[1], v_mm[2])) + delta_mm;
    Location::from_parts(p, *assumed.rotation())
}

/// How (ys, zs) change per mm of displacement of the sensor in world x, y, z:
/// the sensitivity to the robot's positioning error at this pose.
#[must_use]
pub fn displacement_sensitivity(
    sensor: &Location,
    line: &SeamLine,
    alpha_deg: f64,
) -> Matrix2x3<f64> {
    let h = 1e-3;
    let mut g = Matrix2x3::zeros();
    for j in 0..3 {
        let mut d = Vector3::zeros();
        d[j] = h;
        let shifted = |s: f64| {
            let loc = Location::from_parts(sensor.position() + d * s, *sensor.rotation());
            predict_reading(&loc, line, alpha_deg).unwrap_or_else(Vector3::zeros)
        };
        let (p, m) = (shifted(1.0), shifted(-1.0));
        g[(0, j)] = (p.y - m.y) / (2.0 * h);
        g[(1, j)] = (p.z - m.z) / (2.0 * h);
    }
    g
}

/// The covariance (mm²) of one pose's (ys, zs): the sensor's noise averaged
/// over `samples` readings, plus the robot's error shared by all of them.
#[must_use]
pub fn pose_covariance(
    sensitivity: &Matrix2x3<f64>,
    robot_um: f64,
    sensor_um: f64,
    samples: usize,
) -> Matrix2<f64> {
    let s2 = (sensor_um * 1e-3).powi(2) / samples.max(1) as f64;
    let r2 = (robot_um * 1e-3).powi(2);
    Matrix2::identity() * s2 + sensitivity * sensitivity.transpose() * r2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reading_matches_hand_geometry() {
        // Sensor over a seam along world x at z = 0, pointing down, 2 mm above
        // it and 0.5 mm to the side: zs = 2, ys = ±0.5, xs = zs / tan α.
        let down = Location::trans(0.0, 0.5, 2.0, 0.0, 0.0, 0.0) * Location::rx(180.0);
        let line = SeamLine {
            point: Vector3::zeros(),
            direction: Vector3::x(),
        };
        let r = predict_reading(&down, &line, 50.0).expect("crosses");
        assert!((r.z - 2.0).abs() < 1e-12, "{r:?}");
        assert!((r.y - 0.5).abs() < 1e-12, "{r:?}");
        assert!((r.x - 2.0 / 50f64.to_radians().tan()).abs() < 1e-12);
    }
}
