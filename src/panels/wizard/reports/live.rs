//! A running calibration read from its events: the orientation being
//! measured (the sensor), the caustic being scanned (the laser focus), the
//! step reached, and a failed run's headline.

use nalgebra::Rotation3;

use super::super::plots::{CausticCurve, CurveFit};
use crate::backend::procedure::{ProcedureError, ProcedureEvent};
use crate::geometry::Location;

/// Where a running calibration is: the latest reading's label, the TCP it
/// was taken at, and its rotation from the run's first reading about the
/// sensor's xs, ys, zs (deg, rotation vector).
#[derive(Clone, Debug, PartialEq)]
pub struct LiveOrientation {
    /// The procedure's name for the pose ("yA +28°", "pose 5/27 (…)").
    pub label: String,
    /// Rotation about xs, ys, zs from the start (deg).
    pub angles_deg: [f64; 3],
    /// The reading there (ys, zs in mm, ρs in deg), if valid.
    pub reading: Option<[f64; 3]>,
    /// Readings so far.
    pub count: usize,
}

/// The orientation of a running sensor calibration, from its `Reading`s.
#[must_use]
pub fn live_orientation(events: &[ProcedureEvent]) -> Option<LiveOrientation> {
    let mut first: Option<Location> = None;
    let mut last = None;
    let mut count = 0;
    for e in events {
        if let ProcedureEvent::Reading {
            label,
            tcp,
            reading,
        } = e
        {
            count += 1;
            first.get_or_insert(*tcp);
            last = Some((label, *tcp, reading));
        }
    }
    let (label, tcp, reading) = last?;
    let start = first?;
    let rel = start.rotation().transpose() * tcp.rotation();
    let v = Rotation3::from_matrix_unchecked(rel).scaled_axis();
    Some(LiveOrientation {
        label: label.clone(),
        angles_deg: [v.x.to_degrees(), v.y.to_degrees(), v.z.to_degrees()],
        reading: reading
            .point
            .filter(|p| reading.is_valid() && p.is_finite())
            .map(|p| [p.ys_mm, p.zs_mm, p.rho_deg]),
        count,
    })
}

/// The planes measured so far for the latest orientation of a running focus
/// calibration, as raw D4σ (mean of x and y) against z, with its fit once
/// the procedure reported it (Θ along the beam).
#[must_use]
pub fn live_caustic(events: &[ProcedureEvent]) -> Option<(CausticCurve, usize)> {
    let label = events.iter().rev().find_map(|e| match e {
        ProcedureEvent::Caustic { orientation, .. } => Some(orientation.clone()),
        _ => None,
    })?;
    let mut curve = CausticCurve {
        label: label.clone(),
        ..CausticCurve::default()
    };
    // Only the planes since this orientation began (a later iteration may
    // repeat a name).
    let start = events
        .iter()
        .rposition(|e| match e {
            ProcedureEvent::Caustic { orientation, .. }
            | ProcedureEvent::CausticFit { orientation, .. } => *orientation != label,
            _ => false,
        })
        .map_or(0, |i| i + 1);
    let mut orientations = 0;
    let mut prev: Option<&str> = None;
    for e in events {
        if let ProcedureEvent::CausticFit { orientation, .. } = e
            && prev != Some(orientation.as_str())
        {
            orientations += 1;
            prev = Some(orientation.as_str());
        }
    }
    for e in &events[start..] {
        match e {
            ProcedureEvent::Caustic {
                z_mm, measurement, ..
            } => curve.points.push([*z_mm, measurement.diameter_um()]),
            ProcedureEvent::CausticFit { fit, .. } => {
                curve.fit = Some(CurveFit {
                    z0_mm: fit.z0_mm,
                    d0_um: fit.d0_um,
                    theta_scan_mrad: fit.theta_mrad,
                });
            }
            _ => {}
        }
    }
    Some((curve, orientations))
}

/// The highest step a run's `Step` events reached.
#[must_use]
pub fn step_reached(events: &[ProcedureEvent]) -> usize {
    events
        .iter()
        .filter_map(|e| match e {
            ProcedureEvent::Step { index, .. } => Some(*index),
            _ => None,
        })
        .max()
        .unwrap_or(0)
}

/// A failed run's headline.
#[must_use]
pub fn failure_title(e: &ProcedureError) -> &'static str {
    match e {
        ProcedureError::Stopped => "Stopped by the operator (STOP)",
        ProcedureError::Aborted => "Aborted by the operator",
        ProcedureError::Declined(_) => "Cancelled: a confirmation was declined",
        ProcedureError::SeamLost { .. } => "The sensor lost the seam",
        ProcedureError::NoConvergence { .. } => "The calibration did not converge",
        ProcedureError::Invalid(_) => "The settings cannot work",
        _ => "The calibration failed",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::devices::{SeamPoint, SeamReading};

    fn reading(tcp: Location, label: &str) -> ProcedureEvent {
        ProcedureEvent::Reading {
            label: label.into(),
            tcp,
            reading: SeamReading::valid(
                0.0,
                SeamPoint {
                    xs_mm: 0.0,
                    ys_mm: 0.01,
                    zs_mm: -0.02,
                    rho_deg: 0.5,
                },
            ),
        }
    }

    #[test]
    fn the_live_orientation_is_the_rotation_from_the_first_reading_in_the_sensor_frame() {
        let start = Location::trans(650.0, 0.0, -600.0, 0.0, 180.0, 0.0);
        let events = vec![
            reading(start, "center on seam"),
            reading(start * Location::ry(28.0), "yA +28°"),
        ];
        let o = live_orientation(&events).expect("readings");
        assert_eq!(o.label, "yA +28°");
        assert_eq!(o.count, 2);
        assert!(o.angles_deg[0].abs() < 1e-9 && o.angles_deg[2].abs() < 1e-9);
        assert!((o.angles_deg[1] - 28.0).abs() < 1e-9, "{:?}", o.angles_deg);
        let o = live_orientation(&[
            reading(start, "a"),
            reading(start * Location::rx(-18.0), "b"),
        ])
        .expect("readings");
        assert!((o.angles_deg[0] + 18.0).abs() < 1e-9);
        assert_eq!(o.reading, Some([0.01, -0.02, 0.5]));
    }

    #[test]
    fn the_live_caustic_keeps_only_the_latest_orientation() {
        use crate::backend::devices::BeamMeasurement;
        use crate::backend::procedure::CausticSummary;
        let m = |d: f64| BeamMeasurement {
            t_s: 0.0,
            d4s_x_um: d,
            d4s_y_um: d + 2.0,
            centroid_x_mm: 0.0,
            centroid_y_mm: 0.0,
            power_w: 100.0,
        };
        let fit = CausticSummary {
            z0_mm: -600.9,
            z0_sigma_mm: 0.017,
            d0_um: 300.0,
            theta_mrad: 112.0,
            rayleigh_mm: 2.68,
            m2: 25.0,
        };
        let caustic = |o: &str, z: f64, d: f64| ProcedureEvent::Caustic {
            orientation: o.into(),
            z_mm: z,
            measurement: m(d),
        };
        let events = vec![
            caustic("0°", -601.0, 310.0),
            caustic("0°", -600.0, 400.0),
            ProcedureEvent::CausticFit {
                orientation: "0°".into(),
                fit,
            },
            caustic("yA +24°", -602.0, 600.0),
        ];
        let (c, fitted) = live_caustic(&events).expect("planes");
        assert_eq!(c.label, "yA +24°");
        assert_eq!(c.points, vec![[-602.0, 601.0]]);
        assert!(c.fit.is_none());
        assert_eq!(fitted, 1);
        let (c0, _) = live_caustic(&events[..3]).expect("planes");
        assert_eq!(c0.points.len(), 2);
        assert!(c0.fit.is_some_and(|f| (f.d0_um - 300.0).abs() < 1e-12));
    }
}
