//! The one place the wizards read the calibrations' reports and events:
//! [`TcpView::of`] and [`FocusView::of`] turn a `TcpReport` / `FocusReport`
//! into what the screens show, and the `live_*` functions ([`live`]) read a
//! running procedure's events. A field renamed in the backend is a fix
//! here, not in the panels.

mod live;

pub use live::{LiveOrientation, failure_title, live_caustic, live_orientation, step_reached};

use nalgebra::Vector3;

use super::plots::{CausticCurve, CurveFit, Fig4, Fig4Point};
use crate::backend::focus::FocusReport;
use crate::backend::focus::caustic::ScanGeometry;
use crate::backend::tcp::TcpReport;
use crate::backend::tcp::components::LMethod;
use crate::backend::tcp::iteration::IterationRecord;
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

impl IterationRow {
    /// An iteration of either calibration's history.
    #[must_use]
    pub fn of<D>(h: &IterationRecord<D>) -> Self {
        Self {
            index: h.index,
            v_um: h.v_um,
            sigma_um: h.sigma_um,
            settled: h.settled,
        }
    }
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
        let iterations = r.iterations.iter().map(IterationRow::of).collect();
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
        let iterations = r.iterations.iter().map(IterationRow::of).collect();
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
}
