//! The one place the wizards read the calibrations' reports and events:
//! [`TcpView::of`] and [`FocusView::of`] turn a `TcpReport` / `FocusReport`
//! into what the screens show, and the `live_*` functions read a running
//! procedure's events. A field renamed in the backend is a fix here, not in
//! the panels.

use nalgebra::{Rotation3, Vector3};

use super::plots::{CausticCurve, CurveFit, Fig4, Fig4Point};
use crate::backend::focus::FocusReport;
use crate::backend::focus::caustic::ScanGeometry;
use crate::backend::procedure::{ProcedureError, ProcedureEvent};
use crate::backend::tcp::TcpReport;
use crate::backend::tcp::components::LMethod;
use crate::files::tool::{CalibrationRecord, CausticRecord};
use crate::geometry::Location;

/// One calibration iteration (µm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationRow {
    /// 1-based.
    pub index: usize,
    /// The correction V (µm, tool axes).
    pub v_um: [f64; 3],
    /// Its predicted 1σ (µm).
    pub sigma_um: [f64; 3],
    /// Every |Vi| below its threshold.
    pub settled: bool,
}

/// One row of the error table (eq. 7, Table 1).
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorTableRow {
    /// "yA", "xA", "zA".
    pub axis: String,
    /// "move" / "measure".
    pub method: &'static str,
    /// The rotation (deg).
    pub theta_deg: f64,
    /// `ΔVx`, `ΔVy`, `ΔVz` (µm); `None` where the rotation gives no such component.
    pub d_um: [Option<f64>; 3],
    /// The component(s) the calibration took from this row.
    pub chosen: [bool; 3],
}

/// What the least-squares (best) method did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BestSummary {
    /// Poses measured.
    pub poses_used: usize,
    /// Poses planned.
    pub planned: usize,
    /// Candidate poses the planner considered, and how many were reachable.
    pub candidates: (usize, usize),
    /// χ² and its degrees of freedom.
    pub chi2: (f64, usize),
    /// Poses left out as bad measurements.
    pub flagged: usize,
}

/// The verification (Fig. 4).
#[derive(Clone, Debug, PartialEq)]
pub struct VerificationView {
    /// Every signal within ±ε.
    pub pass: bool,
    /// The largest |xs|, |ys|, |zs| (µm).
    pub max_abs_um: [f64; 3],
    /// The plot's data.
    pub fig: Fig4,
    /// Angles left out, with why.
    pub skipped: Vec<String>,
}

/// The sensor TCP calibration as the wizard shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct TcpView {
    /// "paper" / "best".
    pub method: &'static str,
    /// The tool it started from.
    pub assumed: [f64; 6],
    /// The calibrated tool.
    pub calibrated: [f64; 6],
    /// The simulator's true tool.
    pub truth: Option<[f64; 6]>,
    /// calibrated − assumed, tool axes (µm).
    pub correction_um: [f64; 3],
    /// Predicted 1σ (µm, tool axes).
    pub sigma_um: [f64; 3],
    /// calibrated − true, flange axes (µm; simulator only).
    pub error_um: Option<[f64; 3]>,
    /// Every iteration.
    pub iterations: Vec<IterationRow>,
    /// The error table for the run's angles and noise.
    pub table: Vec<ErrorTableRow>,
    /// The least-squares details (best method).
    pub best: Option<BestSummary>,
    /// The verification, when run.
    pub verification: Option<VerificationView>,
    /// Moves of the calibration.
    pub moves: usize,
    /// Sensor readings of the calibration.
    pub readings: usize,
    /// Cell time of the calibration (s).
    pub robot_time_s: f64,
}

fn method_name(m: LMethod) -> &'static str {
    m.name()
}

impl TcpView {
    /// Read a report.
    #[must_use]
    pub fn of(r: &TcpReport) -> Self {
        let choice = r.paper.as_ref().map(|p| p.choice);
        let table = r
            .error_table
            .iter()
            .map(|row| {
                let chosen = std::array::from_fn(|i| {
                    choice.is_some_and(|c| c[i].axis == row.axis && c[i].method == row.method)
                });
                ErrorTableRow {
                    axis: format!("{}A", row.axis.name()),
                    method: method_name(row.method),
                    theta_deg: row.theta_deg,
                    d_um: row.errors_um(),
                    chosen,
                }
            })
            .collect();
        let iterations = r
            .iterations
            .iter()
            .map(|h| IterationRow {
                index: h.index,
                v_um: h.v_um,
                sigma_um: h.sigma_um,
                settled: h.settled,
            })
            .collect();
        let best = r.best.as_ref().map(|b| BestSummary {
            poses_used: b.estimate.poses_used,
            planned: b.plan.poses.iter().filter(|p| p.measure).count(),
            candidates: (b.plan.candidates, b.plan.reachable),
            chi2: (b.estimate.chi2, b.estimate.dof),
            flagged: b.estimate.flagged.len(),
        });
        let verification = r.verification.as_ref().map(|v| {
            let mut fig = Fig4 {
                band_um: v.band_um,
                limits_deg: r.params.plan.limits_deg,
                ..Fig4::default()
            };
            for s in &v.samples {
                fig.per_axis[s.axis.index()].push(Fig4Point {
                    angle_deg: s.angle_deg,
                    xs_um: s.xs_um,
                    ys_um: s.ys_um,
                    zs_um: s.zs_um,
                });
            }
            VerificationView {
                pass: v.pass,
                max_abs_um: v.max_abs_um,
                fig,
                skipped: v
                    .skipped
                    .iter()
                    .map(|s| format!("{}s {:+.0}°: {}", s.axis.name(), s.angle_deg, s.reason))
                    .collect(),
            }
        });
        Self {
            method: r.method.name(),
            assumed: r.assumed_tool,
            calibrated: r.calibrated_tool,
            truth: r.true_tool,
            correction_um: r.correction_um,
            sigma_um: r.predicted_sigma_um,
            error_um: r.error_um,
            iterations,
            table,
            best,
            verification,
            moves: r.moves,
            readings: r.readings,
            robot_time_s: r.robot_time_s,
        }
    }

    /// The record a saved tool file carries.
    #[must_use]
    pub fn record(&self, date: String, cell: String) -> CalibrationRecord {
        CalibrationRecord {
            method: format!("sensor-tcp/{}", self.method),
            sigma_um: self.sigma_um,
            date,
            assumed: self.assumed,
            cell,
            caustics: Vec::new(),
        }
    }
}

/// The beam, from the final 0° caustic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamView {
    /// Waist diameter (D4σ, µm).
    pub d0_um: f64,
    /// Rayleigh length (mm).
    pub rayleigh_mm: f64,
    /// Beam quality M².
    pub m2: f64,
    /// Full divergence (mrad).
    pub theta_mrad: f64,
    /// World z of the assumed focus with the waist in the plane (mm).
    pub z0_mm: f64,
    /// Its 1σ (µm).
    pub z0_sigma_um: f64,
}

/// One caustic of the focus calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct CausticView {
    /// The plot's data.
    pub curve: CausticCurve,
    /// The calibration iteration it belongs to.
    pub iteration: usize,
    /// Waist diameter (µm).
    pub d0_um: f64,
    /// M².
    pub m2: f64,
    /// World z of the waist (mm) and its 1σ (µm).
    pub z0: (f64, f64),
    /// Planes of the fit, and within one Rayleigh length.
    pub planes: (usize, usize),
    /// Where the waist crosses the plane (mm).
    pub centroid_mm: [f64; 2],
}

impl CausticView {
    /// The selector's label ("yA +24°", "it. 2 · 0°").
    #[must_use]
    pub fn title(&self) -> String {
        if self.iteration > 1 {
            format!("it. {} · {}", self.iteration, self.curve.label)
        } else {
            self.curve.label.clone()
        }
    }
}

/// The laser-focus calibration as the wizard shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct FocusView {
    /// "paper" / "best".
    pub method: &'static str,
    /// The laser tool it started from.
    pub assumed: [f64; 6],
    /// The calibrated laser tool.
    pub calibrated: [f64; 6],
    /// The simulator's true laser tool.
    pub truth: Option<[f64; 6]>,
    /// calibrated − assumed, tool axes (µm; z along the beam).
    pub correction_um: [f64; 3],
    /// Predicted 1σ (µm).
    pub sigma_um: [f64; 3],
    /// calibrated − true, flange axes (µm; simulator only).
    pub error_um: Option<[f64; 3]>,
    /// The beam.
    pub beam: BeamView,
    /// Every caustic.
    pub caustics: Vec<CausticView>,
    /// Every iteration.
    pub iterations: Vec<IterationRow>,
    /// Orientations the robot could not take.
    pub skipped: Vec<String>,
    /// The sensor tool the transform uses.
    pub sensor_tool: [f64; 6],
    /// The focus in the sensor frame: inverse(sensor) : laser.
    pub sensor_to_laser: [f64; 6],
    /// The same from the simulator's true tools.
    pub true_sensor_to_laser: Option<[f64; 6]>,
    /// Moves.
    pub moves: usize,
    /// Cell time (s).
    pub robot_time_s: f64,
    /// Laser emission (s).
    pub laser_on_s: f64,
    /// Pulses fired.
    pub pulses: usize,
    /// Power of every pulse (W).
    pub power_w: f64,
    /// Every caustic as the calibration record keeps it (raw and fitted planes).
    pub records: Vec<CausticRecord>,
}

impl FocusView {
    /// Read a report; `plane` is the analyzer's measurement plane (for the
    /// divergence along the scan of tilted caustics).
    #[must_use]
    pub fn of(r: &FocusReport, plane: Option<&Location>) -> Self {
        let caustics = r
            .caustics
            .iter()
            .map(|c| {
                // The fit's Θ is along the beam; along the scan (world z) it
                // is Θ / obliquity.
                let obliquity = plane.map_or(1.0, |pl| {
                    ScanGeometry {
                        plane: *pl,
                        beam: c.base.z_axis(),
                        scan: Vector3::z(),
                    }
                    .obliquity()
                });
                let obliquity = if obliquity.is_finite() && obliquity > 1e-6 {
                    obliquity
                } else {
                    1.0
                };
                CausticView {
                    curve: CausticCurve {
                        label: c.orientation.clone(),
                        points: c.planes.iter().map(|pl| [pl.z_mm, pl.d_um]).collect(),
                        fit: Some(CurveFit {
                            z0_mm: c.fit.z0_mm,
                            d0_um: c.fit.d0_um,
                            theta_scan_mrad: c.fit.theta_mrad / obliquity,
                        }),
                    },
                    iteration: c.iteration,
                    d0_um: c.fit.d0_um,
                    m2: c.fit.m2,
                    z0: (c.fit.z0_mm, c.fit.s0_sigma_um),
                    planes: (c.fit.planes, c.fit.within_rayleigh),
                    centroid_mm: c.centroid_mm,
                }
            })
            .collect();
        let iterations = r
            .iterations
            .iter()
            .map(|h| IterationRow {
                index: h.index,
                v_um: h.v_um,
                sigma_um: h.sigma_um,
                settled: h.settled,
            })
            .collect();
        Self {
            method: r.method.name(),
            assumed: r.assumed_tool,
            calibrated: r.calibrated_tool,
            truth: r.true_tool,
            correction_um: r.correction_um,
            sigma_um: r.predicted_sigma_um,
            error_um: r.error_um,
            beam: BeamView {
                d0_um: r.caustic.d0_um,
                rayleigh_mm: r.caustic.rayleigh_mm,
                m2: r.caustic.m2,
                theta_mrad: r.caustic.theta_mrad,
                z0_mm: r.caustic.z0_mm,
                z0_sigma_um: r.caustic.z0_sigma_um,
            },
            caustics,
            records: r.caustics.iter().map(CausticRecord::of).collect(),
            iterations,
            skipped: r.skipped.clone(),
            sensor_tool: r.sensor_tool,
            sensor_to_laser: r.sensor_to_laser,
            true_sensor_to_laser: r.true_sensor_to_laser,
            moves: r.moves,
            robot_time_s: r.robot_time_s,
            laser_on_s: r.laser_on_s,
            pulses: r.pulses,
            power_w: r.params.power_w,
        }
    }

    /// The record a saved tool file carries.
    #[must_use]
    pub fn record(&self, date: String, cell: String) -> CalibrationRecord {
        CalibrationRecord {
            method: format!("laser-focus/{}", self.method),
            sigma_um: self.sigma_um,
            date,
            assumed: self.assumed,
            cell,
            caustics: self.records.clone(),
        }
    }
}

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
