//! Taught path files (`*.path.json`): the stored locations of a teach, the
//! tool they were taught with, the sensor reading at each, and metadata.
//! Schema in `docs/paths.md`.

use serde::{Deserialize, Serialize};

use crate::geometry::Location;
use crate::model::SeamPoint;
use crate::model::TeachEnd;

/// The schema name every path file carries.
pub const PATH_SCHEMA: &str = "seampilot.path";
/// The current path-file version.
pub const PATH_VERSION: u32 = 1;

/// A taught path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathFile {
    /// Always [`PATH_SCHEMA`].
    pub schema: String,
    /// [`PATH_VERSION`] when written.
    pub version: u32,
    /// The tool the locations are for (the sensor tool while teaching).
    pub tool: PathTool,
    /// The stored locations, in order along the seam.
    pub points: Vec<PathPoint>,
    /// Where and how it was taught.
    pub meta: PathMeta,
    /// The locations as taught (one per robot stop), when `points` is a
    /// smoothed and resampled path made from them; empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub raw: Vec<PathPoint>,
}

/// The tool of a path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathTool {
    /// Its name.
    pub name: String,
    /// `trans` values on the flange (mm, deg).
    pub trans: [f64; 6],
}

/// One stored location.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathPoint {
    /// The TCP location (world): `[x, y, z, yaw, pitch, roll]`, mm and deg.
    pub location: [f64; 6],
    /// The sensor reading it was computed from, if any.
    #[serde(default)]
    pub reading: Option<SeamPoint>,
    /// Arc length along the path from its first point (mm).
    pub arc_mm: f64,
}

/// Metadata of a path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathMeta {
    /// The cell: a scenario name or a serial port.
    pub cell: String,
    /// When the teach started (RFC 3339, UTC).
    pub date: String,
    /// The teaching method (`paper`, `best`) and its options.
    pub method: String,
    /// The step Δ (mm); for adaptive steps the nominal one.
    pub step_mm: f64,
    /// Free text (workpiece, operator).
    #[serde(default)]
    pub note: String,
    /// The improvements of the best method in force (`predict`, `adapt`,
    /// `average4`, `smooth12mm`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub options: Vec<String>,
    /// Spacing of a resampled path (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_mm: Option<f64>,
    /// Why teaching ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ended: Option<TeachEnd>,
    /// Robot stops that stored a location.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stops: Option<usize>,
}

impl PathFile {
    /// Load and check a path file.
    ///
    /// # Errors
    /// Unreadable, wrong schema or version, a missing or ill-typed field, a
    /// non-finite number, fewer than 2 locations, arc lengths that decrease;
    /// the error names the file and the field (`points[3].location`).
    pub fn load(path: &std::path::Path) -> Result<Self, super::FileError> {
        let p: Self = super::read_json(path, "path file", PATH_SCHEMA, PATH_VERSION)?;
        p.check()
            .map_err(|(field, message)| super::FileError::Invalid {
                what: "path file",
                path: path.display().to_string(),
                field: Some(field),
                message,
            })?;
        Ok(p)
    }

    /// Save atomically.
    ///
    /// # Errors
    /// The file system.
    pub fn save(&self, path: &std::path::Path) -> Result<(), super::FileError> {
        super::write_json(path, self)
    }

    fn check(&self) -> Result<(), (String, String)> {
        super::check_finite(&self.tool.trans, "tool.trans")?;
        if !(self.meta.step_mm.is_finite() && self.meta.step_mm >= 0.0) {
            return Err(("meta.step_mm".into(), "must be zero or positive".into()));
        }
        if let Some(s) = self.meta.spacing_mm
            && !(s.is_finite() && s > 0.0)
        {
            return Err(("meta.spacing_mm".into(), "must be positive".into()));
        }
        if self.points.len() < 2 {
            return Err((
                "points".into(),
                format!(
                    "a path needs at least 2 locations, found {}: one location has no direction to follow, replay or export",
                    self.points.len()
                ),
            ));
        }
        check_points(&self.points, "points")?;
        check_points(&self.raw, "raw")
    }

    /// The locations, in order.
    #[must_use]
    pub fn locations(&self) -> Vec<Location> {
        self.points
            .iter()
            .map(|p| Location::from_array(p.location))
            .collect()
    }

    /// The tool the path was taught with.
    #[must_use]
    pub fn tool_location(&self) -> Location {
        Location::from_array(self.tool.trans)
    }

    /// The same path with every location moved by `trans(dx, dy, dz)` in its
    /// own frame (a deliberately wrong path, for verification tests).
    #[must_use]
    pub fn offset(&self, dx_mm: f64, dy_mm: f64, dz_mm: f64) -> Self {
        let mut out = self.clone();
        for p in &mut out.points {
            let l = Location::from_array(p.location) * Location::translation(dx_mm, dy_mm, dz_mm);
            p.location = l.to_array();
        }
        out
    }
}

fn check_points(points: &[PathPoint], name: &str) -> Result<(), (String, String)> {
    let mut last_arc = f64::NEG_INFINITY;
    for (i, p) in points.iter().enumerate() {
        super::check_finite(&p.location, &format!("{name}[{i}].location"))?;
        if let Some(r) = &p.reading
            && !r.is_finite()
        {
            return Err((
                format!("{name}[{i}].reading"),
                "numbers must be finite".into(),
            ));
        }
        if !(p.arc_mm.is_finite() && p.arc_mm >= last_arc) {
            return Err((
                format!("{name}[{i}].arc_mm"),
                format!(
                    "must not decrease along the path ({} after {last_arc})",
                    p.arc_mm
                ),
            ));
        }
        last_arc = p.arc_mm;
    }
    Ok(())
}
