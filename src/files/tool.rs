//! Tool definition files (`*.tool.json`): a named `trans` on the flange, and —
//! when a calibration produced it — which one, its σ, its date and the
//! assumed tool it started from. Schema in `docs/files.md`.

use serde::{Deserialize, Serialize};

use crate::geometry::Location;
use crate::model::ToolKind;
use crate::model::{CausticAxes, CausticFit};

/// The schema name every tool file carries.
pub const TOOL_SCHEMA: &str = "seampilot.tool";
/// The current tool-file version.
pub const TOOL_VERSION: u32 = 1;

/// A tool definition: TCP = flange : trans(x, y, z, yaw, pitch, roll).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolFile {
    /// Always [`TOOL_SCHEMA`].
    pub schema: String,
    /// [`TOOL_VERSION`] when written.
    pub version: u32,
    /// A name ("sensor", "laser", "sensor calibrated 2026-12-13").
    pub name: String,
    /// Which physical tool it describes, if known.
    #[serde(default)]
    pub kind: Option<ToolKind>,
    /// `trans` values on the flange: mm and degrees, Z-Y-Z.
    pub trans: [f64; 6],
    /// How it was obtained, if by a calibration.
    #[serde(default)]
    pub calibration: Option<CalibrationRecord>,
    /// The seam sensor's clock against the controller's, if measured
    /// (`seampilot calibrate-timing`): what teaching and replay on the move
    /// pair readings with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<TimingRecord>,
}

/// The sensor's clock as `calibrate-timing` measured it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingRecord {
    /// The sensor's clock minus the controller's (ms): a reading stamped t
    /// was taken at controller time t − offset.
    pub offset_ms: f64,
    /// How much faster the sensor's clock runs (ppm).
    pub drift_ppm: f64,
    /// The controller time the offset is given at (s): the calibration's
    /// middle. Absent in older files: 0, the controller's start.
    #[serde(default)]
    pub epoch_s: f64,
    /// 1σ of the offset at the epoch (ms).
    pub sigma_ms: f64,
    /// When (RFC 3339, UTC).
    pub date: String,
    /// The cell: a scenario name or a serial port.
    pub cell: String,
}

impl TimingRecord {
    /// The clock it records.
    #[must_use]
    pub fn clock(&self) -> crate::model::timing::SensorClock {
        crate::model::timing::SensorClock {
            offset_ms: self.offset_ms,
            drift_ppm: self.drift_ppm,
            epoch_s: self.epoch_s,
        }
    }
}

/// Where a calibrated tool came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationRecord {
    /// The procedure and method, e.g. `"sensor-tcp/best"`, `"laser-focus/paper"`.
    pub method: String,
    /// Predicted 1σ of the translation (µm), in the tool's own axes.
    pub sigma_um: [f64; 3],
    /// When (RFC 3339, UTC).
    pub date: String,
    /// The assumed tool the calibration started from (`trans` values).
    pub assumed: [f64; 6],
    /// The cell: a scenario name or a serial port.
    pub cell: String,
    /// Every caustic of a laser-focus calibration, measured and fitted
    /// planes (empty for the sensor).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub caustics: Vec<CausticRecord>,
}

/// One caustic of a focus calibration as the record keeps it: the raw
/// planes beside the fitted diameter at each, and the fits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CausticRecord {
    /// Which orientation ("0°", "yA +28°").
    pub orientation: String,
    /// Rotations about the assumed focus's x, y, z (deg).
    pub angles_deg: [f64; 3],
    /// The calibration iteration it belongs to (1-based).
    pub iteration: usize,
    /// The ISO 11146 fit of the mean diameter.
    pub fit: CausticFit,
    /// The fits along the analyzer's x and y, when both show a waist.
    #[serde(default)]
    pub axes: Option<CausticAxes>,
    /// Every plane: measured and fitted.
    pub planes: Vec<PlaneRecord>,
}

/// One plane of a recorded caustic.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneRecord {
    /// Scan position (mm).
    pub s_mm: f64,
    /// World z of the commanded focus (mm).
    pub z_mm: f64,
    /// The analyzer's raw D4σ diameters along its x and y (µm).
    pub d4s_um: [f64; 2],
    /// The beam diameter, oblique stretch divided out (µm).
    pub d_um: f64,
    /// The fit's diameter at this plane (µm).
    pub fit_d_um: f64,
    /// The beam centroid in the analyzer plane (mm).
    pub centroid_mm: [f64; 2],
}

impl ToolFile {
    /// A plain tool definition.
    #[must_use]
    pub fn new(name: &str, kind: Option<ToolKind>, tool: &Location) -> Self {
        Self {
            schema: TOOL_SCHEMA.to_owned(),
            version: TOOL_VERSION,
            name: name.to_owned(),
            kind,
            trans: tool.to_array(),
            calibration: None,
            timing: None,
        }
    }

    /// The tool as a location.
    #[must_use]
    pub fn location(&self) -> Location {
        Location::from_array(self.trans)
    }
}

impl ToolFile {
    /// Load and check a tool file.
    ///
    /// # Errors
    /// Unreadable, wrong schema or version, a missing or ill-typed field, a
    /// non-finite number, an empty name, a negative σ, a date that is not
    /// RFC 3339; the error names the file and the field.
    pub fn load(path: &std::path::Path) -> Result<Self, super::FileError> {
        let shown = path.display().to_string();
        let text = super::input::read_text_limited(path, super::input::MAX_INPUT_BYTES).map_err(
            |source| super::FileError::Io {
                action: "reading",
                path: shown.clone(),
                source,
            },
        )?;
        Self::parse(&text, &shown)
    }

    /// [`ToolFile::load`] on text already in memory; `shown` names it in errors.
    ///
    /// # Errors
    /// As [`ToolFile::load`].
    pub fn parse(text: &str, shown: &str) -> Result<Self, super::FileError> {
        let t: Self = super::parse_json(text, shown, "tool file", TOOL_SCHEMA, TOOL_VERSION)?;
        t.check()
            .map_err(|(field, message)| super::FileError::Invalid {
                what: "tool file",
                path: shown.to_owned(),
                field: Some(field),
                message,
            })?;
        Ok(t)
    }

    /// Save atomically.
    ///
    /// # Errors
    /// The file system.
    pub fn save(&self, path: &std::path::Path) -> Result<(), super::FileError> {
        super::write_json(path, self)
    }

    /// Whether `name` can name a tool: not empty, on one line, no control
    /// characters (a name every later command can load).
    ///
    /// # Errors
    /// What is wrong with it.
    pub fn check_name(name: &str) -> Result<(), String> {
        if name.trim().is_empty() || name.chars().any(char::is_control) {
            return Err("must be a non-empty name on one line".into());
        }
        Ok(())
    }

    fn check(&self) -> Result<(), (String, String)> {
        Self::check_name(&self.name).map_err(|m| ("name".to_owned(), m))?;
        super::check_finite(&self.trans, "trans")?;
        // The importers' bounds, so that what one command writes every
        // other reads: no tool reaches 5 m from the flange, and every
        // controller writes its angles within one turn (issue 26: 1e308
        // was taken from JSON, and a 5,001 mm tool exported to files that
        // no importer took back).
        if let Some(v) = self.trans[..3]
            .iter()
            .find(|v| v.abs() > super::import::MAX_TOOL_OFFSET_MM)
        {
            return Err((
                "trans".into(),
                format!(
                    "{} mm is beyond {} mm: no tool reaches that far",
                    super::limits::short(*v),
                    super::import::MAX_TOOL_OFFSET_MM
                ),
            ));
        }
        if let Some(v) = self.trans[3..]
            .iter()
            .find(|v| v.abs() > super::import::MAX_ANGLE_DEG)
        {
            return Err((
                "trans".into(),
                format!(
                    "{}° is beyond ±{}°",
                    super::limits::short(*v),
                    super::import::MAX_ANGLE_DEG
                ),
            ));
        }
        if let Some(c) = &self.calibration {
            if c.method.trim().is_empty() {
                return Err(("calibration.method".into(), "must not be empty".into()));
            }
            super::check_finite(&c.sigma_um, "calibration.sigma_um")?;
            if c.sigma_um.iter().any(|s| *s < 0.0) {
                return Err((
                    "calibration.sigma_um".into(),
                    format!("a standard deviation cannot be negative ({:?})", c.sigma_um),
                ));
            }
            super::check_rfc3339(&c.date).map_err(|m| ("calibration.date".to_owned(), m))?;
            super::check_finite(&c.assumed, "calibration.assumed")?;
            if c.cell.trim().is_empty() {
                return Err((
                    "calibration.cell".into(),
                    "must name the cell (a scenario or a serial port)".into(),
                ));
            }
        }
        if let Some(t) = &self.timing {
            super::check_finite(&[t.offset_ms, t.drift_ppm, t.epoch_s, t.sigma_ms], "timing")?;
            if t.sigma_ms < 0.0 {
                return Err((
                    "timing.sigma_ms".into(),
                    format!("a standard deviation cannot be negative ({})", t.sigma_ms),
                ));
            }
            super::check_rfc3339(&t.date).map_err(|m| ("timing.date".to_owned(), m))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_timing(timing: &str) -> String {
        format!(
            r#"{{"schema":"seampilot.tool","version":1,"name":"sensor","kind":"sensor",
            "trans":[0.8,-0.5,251.2,0,0,0],"timing":{timing}}}"#
        )
    }

    #[test]
    fn a_sensor_clock_round_trips_and_a_bad_one_is_named_by_its_field() {
        let good = with_timing(
            r#"{"offset_ms":7.24,"drift_ppm":53.1,"sigma_ms":0.12,"date":"2026-12-16T19:17:54Z","cell":"paper"}"#,
        );
        let t = ToolFile::parse(&good, "good.tool.json").expect("valid");
        let clock = t.timing.as_ref().expect("timing").clock();
        assert!((clock.offset_ms - 7.24).abs() < 1e-12 && (clock.drift_ppm - 53.1).abs() < 1e-12);
        let back =
            ToolFile::parse(&serde_json::to_string(&t).expect("json"), "back").expect("valid");
        assert_eq!(back, t);
        // Without a clock the file is written as before (no "timing" key).
        let plain = ToolFile::new("sensor", Some(ToolKind::Sensor), &Location::identity());
        assert!(
            !serde_json::to_string(&plain)
                .expect("json")
                .contains("timing")
        );
        for (timing, field) in [
            (
                r#"{"offset_ms":7.2,"drift_ppm":0,"sigma_ms":-0.1,"date":"2026-12-16T19:17:54Z","cell":"paper"}"#,
                "timing.sigma_ms",
            ),
            (
                r#"{"offset_ms":7.2,"drift_ppm":0,"sigma_ms":0.1,"date":"yesterday","cell":"paper"}"#,
                "timing.date",
            ),
            (
                r#"{"offset_ms":7.2,"drift_ppm":0,"sigma_ms":0.1,"date":"2026-12-16T19:17:54Z","cell":"paper","skew":1}"#,
                "skew",
            ),
        ] {
            let e = ToolFile::parse(&with_timing(timing), "bad.tool.json").expect_err(field);
            assert!(e.to_string().contains(field), "{field}: {e}");
        }
    }
}
