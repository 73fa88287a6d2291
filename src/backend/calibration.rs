//! What every tool calibration reports and keeps, whichever tool it
//! calibrated: the shared head of `TcpReport` and `FocusReport`
//! ([`ToolCalibration`], flattened into both so their JSON is unchanged),
//! the calibration record a saved tool file carries (built here once, for
//! the GUI and the CLI alike), and the tool file itself.

use serde::Serialize;

use crate::backend::cell::ToolKind;
use crate::backend::focus::{FocusMethod, FocusReport};
use crate::backend::tcp::components::offset_in_tool;
use crate::backend::tcp::{TcpMethod, TcpReport};
use crate::files::tool::{CalibrationRecord, CausticRecord, ToolFile};
use crate::geometry::Location;

/// The fields every calibration report starts with: the method, the tool
/// before and after, the truth (simulator), the correction and its
/// predicted uncertainty. `M` is the calibration's method type.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ToolCalibration<M> {
    /// The method.
    pub method: M,
    /// The tool the calibration started from (`[x, y, z, yaw, pitch, roll]`).
    pub assumed_tool: [f64; 6],
    /// The calibrated tool.
    pub calibrated_tool: [f64; 6],
    /// The simulator's true tool (simulator only).
    pub true_tool: Option<[f64; 6]>,
    /// calibrated − assumed, in the assumed tool's frame (µm).
    pub correction_um: [f64; 3],
    /// calibrated − true translation, flange axes (simulator only, µm).
    pub error_um: Option<[f64; 3]>,
    /// Predicted 1σ of the calibrated translation, tool axes (µm).
    pub predicted_sigma_um: [f64; 3],
    /// Its covariance (µm², tool axes).
    pub predicted_cov_um2: [[f64; 3]; 3],
}

impl<M> ToolCalibration<M> {
    /// The head of a report: `assumed` calibrated to `calibrated` with the
    /// translation's covariance `cov_um2` (tool axes); `truth` is the
    /// simulator's true tool.
    #[must_use]
    pub fn new(
        method: M,
        assumed: &Location,
        calibrated: &Location,
        truth: Option<&Location>,
        cov_um2: [[f64; 3]; 3],
    ) -> Self {
        Self {
            method,
            assumed_tool: assumed.to_array(),
            calibrated_tool: calibrated.to_array(),
            true_tool: truth.map(Location::to_array),
            correction_um: offset_in_tool(assumed, calibrated).map(|v| v * 1e3),
            error_um: truth.map(|t| {
                let d = calibrated.position() - t.position();
                [d.x * 1e3, d.y * 1e3, d.z * 1e3]
            }),
            predicted_sigma_um: [0, 1, 2].map(|i| cov_um2[i][i].max(0.0).sqrt()),
            predicted_cov_um2: cov_um2,
        }
    }
}

/// The shared head reads as the report's own fields (`report.calibrated_tool`),
/// as it does in the JSON.
impl std::ops::Deref for TcpReport {
    type Target = ToolCalibration<TcpMethod>;

    fn deref(&self) -> &Self::Target {
        &self.calibration
    }
}

/// As for [`TcpReport`]: the head reads as the report's own fields.
impl std::ops::Deref for FocusReport {
    type Target = ToolCalibration<FocusMethod>;

    fn deref(&self) -> &Self::Target {
        &self.calibration
    }
}

impl TcpReport {
    /// The record a tool file saved from this calibration carries, `date`
    /// (RFC 3339) on the cell named `cell`.
    #[must_use]
    pub fn record(&self, date: String, cell: String) -> CalibrationRecord {
        CalibrationRecord {
            method: format!("sensor-tcp/{}", self.method.name()),
            sigma_um: self.predicted_sigma_um,
            date,
            assumed: self.assumed_tool,
            cell,
            caustics: Vec::new(),
        }
    }
}

impl FocusReport {
    /// The record a tool file saved from this calibration carries (with
    /// every caustic), `date` (RFC 3339) on the cell named `cell`.
    #[must_use]
    pub fn record(&self, date: String, cell: String) -> CalibrationRecord {
        CalibrationRecord {
            method: format!("laser-focus/{}", self.method.name()),
            sigma_um: self.predicted_sigma_um,
            date,
            assumed: self.assumed_tool,
            cell,
            caustics: self.caustics.iter().map(CausticRecord::of).collect(),
        }
    }
}

/// The name a calibrated tool's file gets when the operator gives none.
#[must_use]
pub const fn default_tool_name(kind: ToolKind) -> &'static str {
    match kind {
        ToolKind::Sensor => "sensor (calibrated)",
        ToolKind::Laser => "laser (calibrated)",
    }
}

/// The tool file of an accepted calibration: `trans` with its `record`,
/// named `name` (trimmed; the default name when empty).
#[must_use]
pub fn tool_file(
    name: &str,
    kind: ToolKind,
    trans: [f64; 6],
    record: CalibrationRecord,
) -> ToolFile {
    let name = match name.trim() {
        "" => default_tool_name(kind),
        n => n,
    };
    let mut f = ToolFile::new(name, Some(kind), &Location::from_array(trans));
    f.trans = trans;
    f.calibration = Some(record);
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::float_cmp)] // exact: the values are exact in binary
    fn the_head_reads_the_correction_in_tool_axes_and_the_error_against_the_truth() {
        let assumed = Location::trans(0.0, 0.0, 250.0, 0.0, 0.0, 0.0);
        let calibrated = Location::trans(0.1, -0.2, 250.3, 0.0, 0.0, 0.0);
        let truth = Location::trans(0.1, -0.2, 250.0, 0.0, 0.0, 0.0);
        let mut cov = [[0.0; 3]; 3];
        cov[0][0] = 4.0;
        cov[1][1] = 9.0;
        cov[2][2] = -1.0;
        let h = ToolCalibration::new("m", &assumed, &calibrated, Some(&truth), cov);
        assert!((h.correction_um[0] - 100.0).abs() < 1e-6);
        assert!((h.correction_um[2] - 300.0).abs() < 1e-6);
        let e = h.error_um.expect("truth");
        assert!(e[0].abs() < 1e-6 && (e[2] - 300.0).abs() < 1e-6);
        assert_eq!(
            h.predicted_sigma_um,
            [2.0, 3.0, 0.0],
            "a negative variance is 0"
        );
        assert_eq!(h.true_tool, Some(truth.to_array()));
    }

    #[test]
    #[allow(clippy::float_cmp)] // the values are copied, not computed
    fn a_tool_file_without_a_name_takes_the_default_one() {
        let record = CalibrationRecord {
            method: "sensor-tcp/best".into(),
            sigma_um: [1.0; 3],
            date: "2026-01-01T00:00:00Z".into(),
            assumed: [0.0; 6],
            cell: "paper".into(),
            caustics: Vec::new(),
        };
        let t = [0.1, 0.0, 250.0, 0.0, 0.0, 0.0];
        let f = tool_file("  ", ToolKind::Sensor, t, record.clone());
        assert_eq!(f.name, "sensor (calibrated)");
        assert_eq!(f.trans, t);
        assert_eq!(f.calibration, Some(record.clone()));
        assert_eq!(tool_file(" mine ", ToolKind::Laser, t, record).name, "mine");
    }
}
