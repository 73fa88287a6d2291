//! A taught path against the simulator's true seam: how far each location
//! lies from it, and how well its axes follow the seam (xs along the
//! tangent, zs along the inward surface normal).
//!
//! The distance is the location's origin to the nearest point of the true
//! seam: with the sensor tool the path was taught with, exactly where the
//! robot would put that tool's TCP. It includes the sensor tool's own error
//! (teach with a calibrated tool to measure the algorithm alone).
//!
//! The path's error is judged along the whole path, not only at its
//! locations: the robot moves straight from one location to the next, so on
//! a curved seam a chord of length Δ sags κΔ²/8 from it (125 µm at Δ = 5 mm
//! on the sine plate's crests). [`PathAccuracy::rms_um`] and `max_um` sample
//! the polyline every [`SAMPLE_STEP_MM`].

use serde::{Deserialize, Serialize};

use crate::backend::cell::GroundTruth;
use crate::geometry::Location;

/// Spacing of the samples along the path's straight segments (mm).
pub const SAMPLE_STEP_MM: f64 = 0.25;

/// A path's error against the true seam.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathAccuracy {
    /// Locations judged.
    pub points: usize,
    /// RMS distance to the seam along the path: the polyline through the
    /// locations, sampled every [`SAMPLE_STEP_MM`] (µm).
    pub rms_um: f64,
    /// Largest distance to the seam along the path (µm).
    pub max_um: f64,
    /// RMS distance of the locations themselves (µm).
    pub location_rms_um: f64,
    /// Largest distance of a location (µm).
    pub location_max_um: f64,
    /// RMS of the part across the seam, in the surface (µm).
    pub lateral_rms_um: f64,
    /// RMS of the part along the surface normal (µm).
    pub height_rms_um: f64,
    /// RMS angle between xs and the seam's tangent (deg).
    pub tangent_rms_deg: f64,
    /// Largest angle between xs and the tangent (deg).
    pub tangent_max_deg: f64,
    /// RMS angle between zs and the inward normal (deg).
    pub normal_rms_deg: f64,
    /// Largest angle between zs and the inward normal (deg).
    pub normal_max_deg: f64,
    /// The distance of every location (µm), in path order.
    pub per_point_um: Vec<f64>,
}

fn angle_deg(a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>) -> f64 {
    let c = a.dot(b) / (a.norm() * b.norm()).max(1e-300);
    c.clamp(-1.0, 1.0).acos().to_degrees()
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    }
}

/// Judge `locations` against the seam nearest their first one. `None` for
/// an empty path or when no seam is near.
#[must_use]
pub fn path_accuracy(truth: &dyn GroundTruth, locations: &[Location]) -> Option<PathAccuracy> {
    let first = locations.first()?;
    let k = truth.nearest_seam(&first.position())?.workpiece;
    // The direction of travel along the seam's parameter.
    let t0 = truth.nearest_seam_on(k, &first.position())?.tangent;
    let sign = if first.x_axis().dot(&t0) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let mut dist = Vec::with_capacity(locations.len());
    let (mut lat, mut hgt, mut tan, mut nor) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for loc in locations {
        let p = loc.position();
        let near = truth.nearest_seam_on(k, &p)?;
        let d = p - near.point;
        let across = near.tangent.cross(&near.normal);
        dist.push(d.norm() * 1e3);
        lat.push(d.dot(&across) * 1e3);
        hgt.push(d.dot(&near.normal) * 1e3);
        tan.push(angle_deg(&loc.x_axis(), &(near.tangent * sign)));
        nor.push(angle_deg(&loc.z_axis(), &(-near.normal)));
    }
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    // Along the path: every straight segment, sampled (its ends included).
    let mut along = vec![dist[0]];
    for w in locations.windows(2) {
        let (a, b) = (w[0].position(), w[1].position());
        let n = (((b - a).norm() / SAMPLE_STEP_MM).ceil() as usize).max(1);
        for i in 1..=n {
            let p = a + (b - a) * (i as f64 / n as f64);
            along.push(truth.nearest_seam_on(k, &p)?.distance_mm * 1e3);
        }
    }
    Some(PathAccuracy {
        points: locations.len(),
        rms_um: rms(&along),
        max_um: max(&along),
        location_rms_um: rms(&dist),
        location_max_um: max(&dist),
        lateral_rms_um: rms(&lat),
        height_rms_um: rms(&hgt),
        tangent_rms_deg: rms(&tan),
        tangent_max_deg: max(&tan),
        normal_rms_deg: rms(&nor),
        normal_max_deg: max(&nor),
        per_point_um: dist,
    })
}
