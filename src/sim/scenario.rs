//! Scenario files (TOML): everything the simulator needs — the robot, the
//! tools as assumed and as they really are, the sensor, the laser and beam
//! analyzer, the workpieces, the noise, a seed for every random draw. The
//! format is documented in `docs/scenarios.md`. An error names the line, the
//! key and what was expected, then the file.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use super::bounds;
use super::workpiece::{SeamShape, Workpiece, polyline_corners_fit};
use crate::backend::devices::SensorInfo;
use crate::backend::guard::SafetyLimits;
use crate::files::input::{MAX_INPUT_BYTES, check_input_file, read_text_limited};
use crate::geometry::{Location, RobotModel, expr};

/// A scenario file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read scenario: {source}: {path}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a valid scenario.
    #[error("invalid scenario: {}{}{message}: {path}",
        line.map(|l| format!("line {l}, ")).unwrap_or_default(),
        key.as_ref().map(|k| format!("key `{k}`: ")).unwrap_or_default())]
    Invalid {
        /// The file (or `<built-in>`).
        path: String,
        /// 1-based line, where known.
        line: Option<usize>,
        /// The key at fault, as a path (`workpiece[2].frame`), where known.
        key: Option<String>,
        /// What was expected.
        message: String,
    },
}

/// How noisy the cell is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum NoisePreset {
    /// Exact geometry: no noise, no kinematic error.
    None,
    /// The paper's error model (Gaussian): robot 50 µm per axis per move,
    /// sensor 40 µm on ys and zs, 3° on ρs; no systematic robot error.
    #[default]
    Paper,
    /// A real cell: 20 µm repeatability, small kinematic errors of the arm,
    /// the paper's sensor noise.
    Realistic,
}

/// The noise model, after the preset and the overrides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// The preset it started from.
    pub preset: NoisePreset,
    /// Robot position error per axis per move, 1σ (µm).
    pub robot_um: f64,
    /// Robot orientation error per axis per move, 1σ (deg).
    pub robot_rot_deg: f64,
    /// Sensor ys and zs noise, 1σ (µm).
    pub sensor_um: f64,
    /// Sensor ρs noise, 1σ (deg).
    pub rho_deg: f64,
    /// Systematic link-length errors of the true arm, 1σ (µm).
    pub kinematic_um: f64,
    /// Systematic joint-offset errors of the true arm, 1σ (deg).
    pub kinematic_deg: f64,
    /// Beam analyzer diameter noise, 1σ (% of the diameter).
    pub analyzer_diameter_pct: f64,
    /// Beam analyzer centroid noise, 1σ (µm).
    pub analyzer_centroid_um: f64,
}

impl Noise {
    /// The numbers of a preset.
    #[must_use]
    pub fn preset(preset: NoisePreset) -> Self {
        match preset {
            NoisePreset::None => Self {
                preset,
                robot_um: 0.0,
                robot_rot_deg: 0.0,
                sensor_um: 0.0,
                rho_deg: 0.0,
                kinematic_um: 0.0,
                kinematic_deg: 0.0,
                analyzer_diameter_pct: 0.0,
                analyzer_centroid_um: 0.0,
            },
            NoisePreset::Paper => Self {
                preset,
                robot_um: 50.0,
                robot_rot_deg: 0.0,
                sensor_um: 40.0,
                rho_deg: 3.0,
                kinematic_um: 0.0,
                kinematic_deg: 0.0,
                analyzer_diameter_pct: 1.0,
                analyzer_centroid_um: 3.0,
            },
            NoisePreset::Realistic => Self {
                preset,
                robot_um: 20.0,
                robot_rot_deg: 0.002,
                sensor_um: 40.0,
                rho_deg: 3.0,
                kinematic_um: 30.0,
                kinematic_deg: 0.003,
                analyzer_diameter_pct: 1.0,
                analyzer_centroid_um: 3.0,
            },
        }
    }
}

/// The robot's setup.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotSetup {
    /// The kinematic model the controller computes with.
    pub model: RobotModel,
    /// Joints at power-up (deg); `None`: 50 mm above the first start pose.
    pub start_joints: Option<[f64; 6]>,
    /// Cartesian acceleration (mm/s²).
    pub accel_mm_s2: f64,
    /// Reorientation speed (deg/s).
    pub rot_speed_deg_s: f64,
    /// Reorientation acceleration (deg/s²).
    pub rot_accel_deg_s2: f64,
    /// Joint acceleration (deg/s²).
    pub joint_accel_deg_s2: f64,
    /// Settling time after every move (s).
    pub settle_s: f64,
}

/// The sensor's setup.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorSetup {
    /// α, rate and field of view.
    pub info: SensorInfo,
    /// Distance from the housing's bottom to the TCP, along zs (mm).
    pub standoff_mm: f64,
    /// The largest angle between the viewing direction and the surface normal
    /// at which the seam is still seen (deg).
    pub max_incidence_deg: f64,
}

/// A tool as assumed (what the controller holds) and as it really is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolTruth {
    /// What the controller is told.
    pub assumed: Location,
    /// What it really is.
    pub truth: Location,
}

/// The laser source and its beam.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaserSetup {
    /// The source's maximum power (W).
    pub max_power_w: f64,
    /// Wavelength (nm).
    pub wavelength_nm: f64,
    /// D4σ diameter at the waist (µm).
    pub focus_diameter_um: f64,
    /// Beam quality factor M².
    pub m2: f64,
    /// Longest single pulse the source allows (s).
    pub max_pulse_s: f64,
    /// Distance from the processing head's nozzle to the focus (mm).
    pub standoff_mm: f64,
}

impl LaserSetup {
    /// Rayleigh length zR = π w0² / (M² λ) (mm).
    #[must_use]
    pub fn rayleigh_mm(&self) -> f64 {
        let w0_mm = 0.5 * self.focus_diameter_um * 1e-3;
        std::f64::consts::PI * w0_mm * w0_mm / (self.m2 * self.wavelength_nm * 1e-6)
    }
}

/// The beam analyzer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyzerSetup {
    /// The measurement plane is z = 0 of this frame.
    pub frame: Location,
    /// The highest power it may see (W).
    pub rated_power_w: f64,
    /// Half width of the square measuring area (mm).
    pub half_aperture_mm: f64,
    /// Time per measurement (s).
    pub frame_time_s: f64,
}

/// Where an operator would put the robot before each procedure.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StartPoses {
    /// Assumed sensor TCP over the calibration seam.
    pub calibration: Option<Location>,
    /// Assumed laser focus over the analyzer.
    pub focus: Option<Location>,
    /// Assumed sensor TCP at the start of the seam to teach.
    pub teach: Option<Location>,
    /// Which workpiece to teach (0-based), if given.
    pub teach_workpiece: Option<usize>,
}

/// A validated scenario, ready to build a simulated cell from.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// A short name.
    pub name: String,
    /// One line on what it is for.
    pub description: String,
    /// Where it came from.
    pub source: String,
    /// Seed of every random draw.
    pub seed: u64,
    /// Noise model.
    pub noise: Noise,
    /// Robot.
    pub robot: RobotSetup,
    /// Seam sensor.
    pub sensor: SensorSetup,
    /// Sensor tool, assumed and true.
    pub sensor_tool: ToolTruth,
    /// Laser tool, assumed and true.
    pub laser_tool: ToolTruth,
    /// Laser source.
    pub laser: LaserSetup,
    /// Beam analyzer, if present.
    pub analyzer: Option<AnalyzerSetup>,
    /// Safety limits.
    pub safety: SafetyLimits,
    /// The workpieces.
    pub workpieces: Vec<Workpiece>,
    /// Start poses.
    pub start: StartPoses,
}

// ---------------------------------------------------------------------------
// The file format (serde), then validation into `Scenario`.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    name: Option<String>,
    description: Option<String>,
    seed: u64,
    #[serde(default)]
    noise: NoiseSpec,
    #[serde(default)]
    robot: RobotSpec,
    #[serde(default)]
    sensor: SensorSpec,
    sensor_tool: ToolSpec,
    laser_tool: Option<ToolSpec>,
    #[serde(default)]
    laser: LaserSpec,
    beam_analyzer: Option<AnalyzerSpec>,
    #[serde(default)]
    safety: SafetyLimits,
    #[serde(default)]
    start: StartSpec,
    #[serde(default, rename = "workpiece")]
    workpieces: Vec<Spanned<WorkpieceSpec>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseSpec {
    #[serde(default)]
    preset: NoisePreset,
    robot_um: Option<f64>,
    robot_rot_deg: Option<f64>,
    sensor_um: Option<f64>,
    rho_deg: Option<f64>,
    kinematic_um: Option<f64>,
    kinematic_deg: Option<f64>,
    analyzer_diameter_pct: Option<f64>,
    analyzer_centroid_um: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RobotSpec {
    model: String,
    start_joints: Option<[f64; 6]>,
    accel_mm_s2: f64,
    rot_speed_deg_s: f64,
    rot_accel_deg_s2: f64,
    joint_accel_deg_s2: f64,
    settle_s: f64,
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self {
            model: "rx90".to_owned(),
            start_joints: None,
            accel_mm_s2: 2000.0,
            rot_speed_deg_s: 180.0,
            rot_accel_deg_s2: 720.0,
            joint_accel_deg_s2: 1500.0,
            settle_s: 0.15,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct SensorSpec {
    alpha_deg: f64,
    rate_hz: f64,
    fov_y_mm: f64,
    fov_z_mm: f64,
    standoff_mm: f64,
    max_incidence_deg: f64,
}

impl Default for SensorSpec {
    fn default() -> Self {
        let i = SensorInfo::default();
        Self {
            alpha_deg: i.alpha_deg,
            rate_hz: i.rate_hz,
            fov_y_mm: i.fov_y_mm,
            fov_z_mm: i.fov_z_mm,
            standoff_mm: 60.0,
            max_incidence_deg: 60.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ToolSpec {
    assumed: Spanned<FrameSpec>,
    #[serde(rename = "true")]
    truth: Spanned<FrameSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct LaserSpec {
    max_power_w: f64,
    wavelength_nm: f64,
    focus_diameter_um: f64,
    m2: f64,
    max_pulse_s: f64,
    standoff_mm: f64,
}

impl Default for LaserSpec {
    fn default() -> Self {
        Self {
            max_power_w: 4000.0,
            wavelength_nm: 1064.0,
            focus_diameter_um: 300.0,
            m2: 25.0,
            max_pulse_s: 5.0,
            standoff_mm: 80.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AnalyzerSpec {
    frame: Spanned<FrameSpec>,
    #[serde(default = "default_rated_power")]
    rated_power_w: f64,
    #[serde(default = "default_half_aperture")]
    half_aperture_mm: f64,
    #[serde(default = "default_frame_time")]
    frame_time_s: f64,
}

fn default_rated_power() -> f64 {
    500.0
}
fn default_half_aperture() -> f64 {
    8.0
}
fn default_frame_time() -> f64 {
    0.05
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartSpec {
    calibration: Option<Spanned<FrameSpec>>,
    focus: Option<Spanned<FrameSpec>>,
    teach: Option<Spanned<FrameSpec>>,
    teach_workpiece: Option<Spanned<WorkpieceRef>>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum WorkpieceRef {
    Index(usize),
    Name(String),
}

/// A frame: `trans` values `[x, y, z, yaw, pitch, roll]`, or a calculator
/// expression such as `"frame(trans(0,0,0), trans(1,0,0), trans(0,1,0), trans(500,0,0))"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum FrameSpec {
    Trans(Vec<f64>),
    Expr(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkpieceSpec {
    kind: Spanned<String>,
    name: Option<String>,
    frame: Spanned<FrameSpec>,
    #[serde(default)]
    gaps: Vec<[f64; 2]>,
    length: Option<Spanned<f64>>,
    width: Option<Spanned<f64>>,
    unevenness_um: Option<Spanned<f64>>,
    unevenness_wavelength: Option<Spanned<f64>>,
    radius: Option<Spanned<f64>>,
    angle_deg: Option<Spanned<f64>>,
    amplitude: Option<Spanned<f64>>,
    wavelength: Option<Spanned<f64>>,
    points: Option<Spanned<Vec<[f64; 2]>>>,
    corner_radius: Option<Spanned<f64>>,
    lead: Option<Spanned<f64>>,
    start_deg: Option<Spanned<f64>>,
}

/// The shipped scenarios, by file name, for the GUI's picker and the tests.
pub const SHIPPED: &[(&str, &str)] = &[
    (
        "paper.toml",
        include_str!("../../assets/scenarios/paper.toml"),
    ),
    (
        "helix.toml",
        include_str!("../../assets/scenarios/helix.toml"),
    ),
    (
        "sine.toml",
        include_str!("../../assets/scenarios/sine.toml"),
    ),
    ("arc.toml", include_str!("../../assets/scenarios/arc.toml")),
    (
        "polyline.toml",
        include_str!("../../assets/scenarios/polyline.toml"),
    ),
    ("gap.toml", include_str!("../../assets/scenarios/gap.toml")),
    (
        "awkward.toml",
        include_str!("../../assets/scenarios/awkward.toml"),
    ),
];

impl Scenario {
    /// Load and validate a scenario file.
    ///
    /// # Errors
    /// Unreadable file; syntax; a missing, unknown or ill-typed key; a value
    /// out of range; a degenerate frame; an unknown workpiece kind.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text =
            read_text_limited(path, MAX_INPUT_BYTES).map_err(|source| ScenarioError::Io {
                path: path.display().to_string(),
                source,
            })?;
        Self::from_str_at(&text, &path.display().to_string(), path.parent())
    }

    /// One of the shipped scenarios, by file name (`paper.toml`).
    ///
    /// # Errors
    /// No such scenario, or (a bug) an invalid shipped file.
    pub fn shipped(name: &str) -> Result<Self, ScenarioError> {
        let (file, text) = SHIPPED
            .iter()
            .find(|(f, _)| *f == name || f.trim_end_matches(".toml") == name)
            .ok_or_else(|| ScenarioError::Invalid {
                path: name.to_owned(),
                line: None,
                key: None,
                message: format!(
                    "no shipped scenario of that name (shipped: {})",
                    SHIPPED.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
                ),
            })?;
        Self::from_str_at(text, &format!("assets/scenarios/{file}"), None)
    }

    /// The paper's cell (`assets/scenarios/paper.toml`).
    ///
    /// # Errors
    /// Only if the shipped file were broken (a test guards it).
    pub fn paper() -> Result<Self, ScenarioError> {
        Self::shipped("paper.toml")
    }

    /// Parse and validate scenario text; `path` names it in errors, `dir`
    /// resolves a relative robot model file.
    ///
    /// # Errors
    /// As [`Scenario::from_file`].
    pub fn from_str_at(text: &str, path: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let ctx = Ctx { text, path };
        let de = toml::Deserializer::parse(text).map_err(|e| ctx.toml_error(&e, None))?;
        let spec: FileSpec = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = clean_key(&e.path().to_string());
            let key = (key != ".").then_some(key);
            ctx.toml_error(e.inner(), key)
        })?;
        ctx.build(spec, dir)
    }
}

/// A number as a message shows it: `1e308`, not 309 digits.
fn short_number(v: f64) -> String {
    if v.abs() >= 1e6 {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// A key path as the user wrote it: serde's internal name for a spanned
/// value removed, and workpieces counted from 1 as in every other message
/// (`workpiece[0].$__serde_spanned_private_value.length` → `workpiece[1].length`).
fn clean_key(key: &str) -> String {
    const INTERNAL: &str = "$__serde_spanned_private_value";
    let parts: Vec<&str> = key.split('.').filter(|p| *p != INTERNAL).collect();
    let mut out = parts.join(".");
    if let Some(rest) = out.strip_prefix("workpiece[")
        && let Some((n, tail)) = rest.split_once(']')
        && let Ok(i) = n.parse::<usize>()
    {
        out = format!("workpiece[{}]{tail}", i + 1);
    }
    out
}

/// The 1-based line of `key` (`robot.accel_mm_s2`, `seed`) in TOML `text`:
/// the line of `name = ...` inside the table `[section]`; for keys whose
/// value carries no position, so a range error still names its line.
fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let (section, name) = key.rsplit_once('.').unwrap_or(("", key));
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix('[') {
            current.clear();
            current.push_str(
                h.trim_start_matches('[')
                    .split(']')
                    .next()
                    .unwrap_or("")
                    .trim(),
            );
            continue;
        }
        if current == section
            && let Some(rest) = t.strip_prefix(name)
            && rest.trim_start().starts_with('=')
        {
            return Some(i + 1);
        }
    }
    None
}

struct Ctx<'a> {
    text: &'a str,
    path: &'a str,
}

impl Ctx<'_> {
    fn line_of(&self, offset: usize) -> usize {
        self.text[..offset.min(self.text.len())]
            .bytes()
            .filter(|b| *b == b'\n')
            .count()
            + 1
    }

    fn toml_error(&self, e: &toml::de::Error, key: Option<String>) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_owned(),
            line: e.span().map(|s| self.line_of(s.start)),
            key,
            message: e.message().trim().to_owned(),
        }
    }

    fn err(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        message: impl fmt::Display,
    ) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_owned(),
            line: span
                .map(|s| self.line_of(s.start))
                .or_else(|| line_of_key(self.text, key)),
            key: Some(key.to_owned()),
            message: message.to_string(),
        }
    }

    /// A number (already checked) no larger than the cell allows.
    fn at_most(&self, v: f64, key: &str, max: f64) -> Result<f64, ScenarioError> {
        if v > max {
            return Err(self.err(
                None,
                key,
                format!(
                    "{} is larger than a welding cell allows (at most {max})",
                    short_number(v)
                ),
            ));
        }
        Ok(v)
    }

    /// A positive number no larger than the cell allows.
    fn bounded(
        &self,
        v: f64,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        max: f64,
    ) -> Result<f64, ScenarioError> {
        let v = self.positive(v, span.clone(), key)?;
        if v > max {
            return Err(self.err(
                span,
                key,
                format!(
                    "{} is larger than a welding cell allows (at most {max})",
                    short_number(v)
                ),
            ));
        }
        Ok(v)
    }

    fn frame(&self, f: &Spanned<FrameSpec>, key: &str) -> Result<Location, ScenarioError> {
        let span = Some(f.span());
        match f.get_ref() {
            FrameSpec::Trans(v) => {
                if v.len() != 6 {
                    return Err(self.err(
                        span,
                        key,
                        format!(
                            "expected six numbers [x, y, z, yaw, pitch, roll] (mm, deg), got {}",
                            v.len()
                        ),
                    ));
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(self.err(span, key, "expected finite numbers"));
                }
                Ok(Location::from_array([v[0], v[1], v[2], v[3], v[4], v[5]]))
            }
            FrameSpec::Expr(s) => expr::eval(s, &RobotModel::rx90()).map_err(|e| {
                // A hostile expression can be kilobytes long: quote its start.
                let shown: String = s.chars().take(60).collect();
                let more = if shown.len() < s.len() { "…" } else { "" };
                self.err(
                    span,
                    key,
                    format!("in the expression \"{shown}{more}\": {e}"),
                )
            }),
        }
    }

    fn positive(
        &self,
        v: f64,
        span: Option<std::ops::Range<usize>>,
        key: &str,
    ) -> Result<f64, ScenarioError> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(span, key, format!("expected a positive number, got {v}")))
        }
    }

    fn non_negative(
        &self,
        v: f64,
        span: Option<std::ops::Range<usize>>,
        key: &str,
    ) -> Result<f64, ScenarioError> {
        if v >= 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(
                span,
                key,
                format!("expected zero or a positive number, got {v}"),
            ))
        }
    }

    /// A wavelength the seam's samples can follow.
    fn min_wavelength(
        &self,
        v: f64,
        span: std::ops::Range<usize>,
        key: &str,
    ) -> Result<f64, ScenarioError> {
        if v < bounds::MIN_WAVELENGTH_MM {
            return Err(self.err(
                Some(span),
                key,
                format!(
                    "a wavelength of {v} mm is shorter than the simulator follows (at least {} mm)",
                    bounds::MIN_WAVELENGTH_MM
                ),
            ));
        }
        Ok(v)
    }

    fn build(&self, spec: FileSpec, dir: Option<&Path>) -> Result<Scenario, ScenarioError> {
        let mut noise = Noise::preset(spec.noise.preset);
        let n = &spec.noise;
        for (slot, over, key) in [
            (&mut noise.robot_um, n.robot_um, "noise.robot_um"),
            (
                &mut noise.robot_rot_deg,
                n.robot_rot_deg,
                "noise.robot_rot_deg",
            ),
            (&mut noise.sensor_um, n.sensor_um, "noise.sensor_um"),
            (&mut noise.rho_deg, n.rho_deg, "noise.rho_deg"),
            (
                &mut noise.kinematic_um,
                n.kinematic_um,
                "noise.kinematic_um",
            ),
            (
                &mut noise.kinematic_deg,
                n.kinematic_deg,
                "noise.kinematic_deg",
            ),
            (
                &mut noise.analyzer_diameter_pct,
                n.analyzer_diameter_pct,
                "noise.analyzer_diameter_pct",
            ),
            (
                &mut noise.analyzer_centroid_um,
                n.analyzer_centroid_um,
                "noise.analyzer_centroid_um",
            ),
        ] {
            if let Some(v) = over {
                *slot = self.non_negative(v, None, key)?;
            }
        }

        let model = if spec.robot.model.eq_ignore_ascii_case("rx90") {
            RobotModel::rx90()
        } else {
            let p = PathBuf::from(&spec.robot.model);
            let p = match dir {
                Some(d) if p.is_relative() => d.join(p),
                _ => p,
            };
            check_input_file(&p, MAX_INPUT_BYTES)
                .map_err(|e| self.err(None, "robot.model", format!("{e}: {}", p.display())))?;
            RobotModel::from_file(&p).map_err(|e| self.err(None, "robot.model", e))?
        };
        if let Some(q) = &spec.robot.start_joints
            && !model.within_limits(q)
        {
            return Err(self.err(
                None,
                "robot.start_joints",
                "the start joints are outside the joint limits",
            ));
        }
        let r = &spec.robot;
        let robot = RobotSetup {
            model,
            start_joints: r.start_joints,
            accel_mm_s2: self.bounded(r.accel_mm_s2, None, "robot.accel_mm_s2", 1e6)?,
            rot_speed_deg_s: self.bounded(r.rot_speed_deg_s, None, "robot.rot_speed_deg_s", 1e5)?,
            rot_accel_deg_s2: self.bounded(
                r.rot_accel_deg_s2,
                None,
                "robot.rot_accel_deg_s2",
                1e7,
            )?,
            joint_accel_deg_s2: self.bounded(
                r.joint_accel_deg_s2,
                None,
                "robot.joint_accel_deg_s2",
                1e7,
            )?,
            settle_s: self.at_most(
                self.non_negative(r.settle_s, None, "robot.settle_s")?,
                "robot.settle_s",
                10.0,
            )?,
        };

        let s = &spec.sensor;
        if !(s.alpha_deg > 5.0 && s.alpha_deg < 85.0) {
            return Err(self.err(
                None,
                "sensor.alpha_deg",
                format!("expected an angle between 5 and 85°, got {}", s.alpha_deg),
            ));
        }
        let sensor = SensorSetup {
            info: SensorInfo {
                alpha_deg: s.alpha_deg,
                rate_hz: self.bounded(s.rate_hz, None, "sensor.rate_hz", 10_000.0)?,
                fov_y_mm: self.bounded(s.fov_y_mm, None, "sensor.fov_y_mm", 1000.0)?,
                fov_z_mm: self.bounded(s.fov_z_mm, None, "sensor.fov_z_mm", 1000.0)?,
            },
            standoff_mm: self.at_most(
                self.non_negative(s.standoff_mm, None, "sensor.standoff_mm")?,
                "sensor.standoff_mm",
                2000.0,
            )?,
            max_incidence_deg: self.bounded(
                s.max_incidence_deg,
                None,
                "sensor.max_incidence_deg",
                90.0,
            )?,
        };
        let sensor_tool = ToolTruth {
            assumed: self.frame(&spec.sensor_tool.assumed, "sensor_tool.assumed")?,
            truth: self.frame(&spec.sensor_tool.truth, "sensor_tool.true")?,
        };
        let laser_tool = match &spec.laser_tool {
            Some(t) => ToolTruth {
                assumed: self.frame(&t.assumed, "laser_tool.assumed")?,
                truth: self.frame(&t.truth, "laser_tool.true")?,
            },
            None => ToolTruth {
                assumed: Location::from_array([0.0, 60.0, 300.0, 0.0, 0.0, 0.0]),
                truth: Location::from_array([0.0, 60.0, 300.0, 0.0, 0.0, 0.0]),
            },
        };
        let l = &spec.laser;
        let laser = LaserSetup {
            max_power_w: self.bounded(l.max_power_w, None, "laser.max_power_w", 100_000.0)?,
            wavelength_nm: self.bounded(l.wavelength_nm, None, "laser.wavelength_nm", 100_000.0)?,
            focus_diameter_um: self.bounded(
                l.focus_diameter_um,
                None,
                "laser.focus_diameter_um",
                100_000.0,
            )?,
            m2: if l.m2 >= 1.0 {
                l.m2
            } else {
                return Err(self.err(None, "laser.m2", format!("M² is at least 1, got {}", l.m2)));
            },
            max_pulse_s: self.bounded(l.max_pulse_s, None, "laser.max_pulse_s", 600.0)?,
            standoff_mm: self.at_most(
                self.non_negative(l.standoff_mm, None, "laser.standoff_mm")?,
                "laser.standoff_mm",
                2000.0,
            )?,
        };
        let analyzer = match &spec.beam_analyzer {
            Some(a) => Some(AnalyzerSetup {
                frame: self.frame(&a.frame, "beam_analyzer.frame")?,
                rated_power_w: self.bounded(
                    a.rated_power_w,
                    None,
                    "beam_analyzer.rated_power_w",
                    100_000.0,
                )?,
                half_aperture_mm: self.bounded(
                    a.half_aperture_mm,
                    None,
                    "beam_analyzer.half_aperture_mm",
                    1000.0,
                )?,
                frame_time_s: self.bounded(
                    a.frame_time_s,
                    None,
                    "beam_analyzer.frame_time_s",
                    10.0,
                )?,
            }),
            None => None,
        };

        if let Err((field, message)) = spec.safety.validate() {
            return Err(self.err(None, &format!("safety.{field}"), message));
        }
        if spec.workpieces.len() > bounds::MAX_WORKPIECES {
            return Err(self.err(
                spec.workpieces
                    .get(bounds::MAX_WORKPIECES)
                    .map(Spanned::span),
                "workpiece",
                format!(
                    "{} workpieces, a cell holds at most {}",
                    spec.workpieces.len(),
                    bounds::MAX_WORKPIECES
                ),
            ));
        }
        let mut workpieces = Vec::with_capacity(spec.workpieces.len());
        for (i, w) in spec.workpieces.iter().enumerate() {
            workpieces.push(self.workpiece(i, w)?);
        }
        let reach = bounds::reach_mm(
            &robot.model,
            &[
                sensor_tool.assumed,
                sensor_tool.truth,
                laser_tool.assumed,
                laser_tool.truth,
            ],
        );
        let base = Location::from_array(robot.model.base);
        if let Err(m) = bounds::check_placement(&workpieces, &base, reach) {
            return Err(self.err(
                spec.workpieces.get(m.index).map(Spanned::span),
                &format!("workpiece[{}]", m.index + 1),
                m.message,
            ));
        }

        let start = StartPoses {
            calibration: spec
                .start
                .calibration
                .as_ref()
                .map(|f| self.frame(f, "start.calibration"))
                .transpose()?,
            focus: spec
                .start
                .focus
                .as_ref()
                .map(|f| self.frame(f, "start.focus"))
                .transpose()?,
            teach: spec
                .start
                .teach
                .as_ref()
                .map(|f| self.frame(f, "start.teach"))
                .transpose()?,
            teach_workpiece: match &spec.start.teach_workpiece {
                None => None,
                Some(r) => Some(match r.get_ref() {
                    WorkpieceRef::Index(i) if *i >= 1 && *i <= workpieces.len() => i - 1,
                    WorkpieceRef::Name(n) => workpieces
                        .iter()
                        .position(|w| &w.name == n)
                        .ok_or_else(|| {
                            self.err(
                                Some(r.span()),
                                "start.teach_workpiece",
                                format!("no workpiece named \"{n}\""),
                            )
                        })?,
                    WorkpieceRef::Index(i) => {
                        return Err(self.err(
                            Some(r.span()),
                            "start.teach_workpiece",
                            format!(
                                "expected a workpiece number 1…{}, got {i}",
                                workpieces.len()
                            ),
                        ));
                    }
                }),
            },
        };

        Ok(Scenario {
            name: spec.name.unwrap_or_else(|| {
                Path::new(self.path).file_stem().map_or_else(
                    || "scenario".to_owned(),
                    |s| s.to_string_lossy().into_owned(),
                )
            }),
            description: spec.description.unwrap_or_default(),
            source: self.path.to_owned(),
            seed: spec.seed,
            noise,
            robot,
            sensor,
            sensor_tool,
            laser_tool,
            laser,
            analyzer,
            safety: spec.safety,
            workpieces,
            start,
        })
    }

    fn workpiece(&self, i: usize, w: &Spanned<WorkpieceSpec>) -> Result<Workpiece, ScenarioError> {
        let table_span = Some(w.span());
        let w = w.get_ref();
        let k = |name: &str| format!("workpiece[{}].{name}", i + 1);
        let kind = w.kind.get_ref().as_str();
        let frame = self.frame(&w.frame, &k("frame"))?;

        // Which keys each kind takes; any other shape key is an error.
        let allowed: &[&str] = match kind {
            "calibration_plates" => &["length", "width", "unevenness_um", "unevenness_wavelength"],
            "line" => &["length"],
            "arc" => &["radius", "angle_deg"],
            "sine" => &["length", "amplitude", "wavelength"],
            "polyline" => &["points", "corner_radius"],
            "helix" => &["radius", "lead", "length", "start_deg"],
            other => {
                return Err(self.err(
                    Some(w.kind.span()),
                    &k("kind"),
                    format!(
                        "unknown workpiece kind \"{other}\" (expected calibration_plates, line, arc, sine, polyline or helix)"
                    ),
                ));
            }
        };
        let present: [(&str, Option<std::ops::Range<usize>>); 12] = [
            ("length", w.length.as_ref().map(Spanned::span)),
            ("width", w.width.as_ref().map(Spanned::span)),
            ("unevenness_um", w.unevenness_um.as_ref().map(Spanned::span)),
            (
                "unevenness_wavelength",
                w.unevenness_wavelength.as_ref().map(Spanned::span),
            ),
            ("radius", w.radius.as_ref().map(Spanned::span)),
            ("angle_deg", w.angle_deg.as_ref().map(Spanned::span)),
            ("amplitude", w.amplitude.as_ref().map(Spanned::span)),
            ("wavelength", w.wavelength.as_ref().map(Spanned::span)),
            ("points", w.points.as_ref().map(Spanned::span)),
            ("corner_radius", w.corner_radius.as_ref().map(Spanned::span)),
            ("lead", w.lead.as_ref().map(Spanned::span)),
            ("start_deg", w.start_deg.as_ref().map(Spanned::span)),
        ];
        for (name, span) in &present {
            if let Some(span) = span
                && !allowed.contains(name)
            {
                return Err(self.err(
                    Some(span.clone()),
                    &k(name),
                    format!(
                        "does not apply to a workpiece of kind \"{kind}\" (it takes: {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        let req = |v: &Option<Spanned<f64>>,
                   name: &str|
         -> Result<(f64, std::ops::Range<usize>), ScenarioError> {
            v.as_ref().map(|s| (*s.get_ref(), s.span())).ok_or_else(|| {
                self.err(
                    table_span.clone(),
                    &k(name),
                    format!("missing: a workpiece of kind \"{kind}\" needs it"),
                )
            })
        };
        // Required, positive and within the cell: a length along the seam,
        // or a size (radius, lead, wavelength).
        let bounded =
            |v: &Option<Spanned<f64>>, name: &str, max: f64| -> Result<f64, ScenarioError> {
                let (x, span) = req(v, name)?;
                self.bounded(x, Some(span), &k(name), max)
            };
        let length = |v: &Option<Spanned<f64>>| bounded(v, "length", bounds::MAX_LENGTH_MM);
        let size = |v: &Option<Spanned<f64>>, name: &str| bounded(v, name, bounds::MAX_SIZE_MM);
        let opt =
            |v: &Option<Spanned<f64>>, default: f64| v.as_ref().map_or(default, |s| *s.get_ref());

        let shape = match kind {
            "calibration_plates" => SeamShape::CalibrationPlates {
                length: match &w.length {
                    Some(_) => length(&w.length)?,
                    None => 300.0,
                },
                width: match &w.width {
                    Some(_) => size(&w.width, "width")?,
                    None => 100.0,
                },
                unevenness: match &w.unevenness_um {
                    Some(s) => {
                        let v =
                            self.non_negative(*s.get_ref(), Some(s.span()), &k("unevenness_um"))?;
                        if v > bounds::MAX_UNEVENNESS_UM {
                            return Err(self.err(
                                Some(s.span()),
                                &k("unevenness_um"),
                                format!(
                                    "{v} is larger than a welding cell allows (at most {})",
                                    bounds::MAX_UNEVENNESS_UM
                                ),
                            ));
                        }
                        v
                    }
                    None => 0.0,
                } * 1e-3,
                unevenness_wavelength: match &w.unevenness_wavelength {
                    Some(s) => {
                        let v = size(&w.unevenness_wavelength, "unevenness_wavelength")?;
                        self.min_wavelength(v, s.span(), &k("unevenness_wavelength"))?
                    }
                    None => 150.0,
                },
            },
            "line" => SeamShape::Line {
                length: length(&w.length)?,
            },
            "arc" => {
                let (angle_deg, span) = req(&w.angle_deg, "angle_deg")?;
                if !(angle_deg.abs() > 0.0 && angle_deg.abs() <= 350.0) {
                    return Err(self.err(
                        Some(span),
                        &k("angle_deg"),
                        format!("expected a swept angle 0 < |a| ≤ 350°, got {angle_deg}"),
                    ));
                }
                let radius = size(&w.radius, "radius")?;
                let arc_mm = radius * angle_deg.abs().to_radians();
                if arc_mm > bounds::MAX_LENGTH_MM {
                    return Err(self.err(
                        Some(span),
                        &k("angle_deg"),
                        format!(
                            "the arc is {arc_mm:.0} mm long, longer than a welding cell allows (at most {} mm)",
                            bounds::MAX_LENGTH_MM
                        ),
                    ));
                }
                SeamShape::Arc { radius, angle_deg }
            }
            "sine" => {
                let (amplitude, span) = req(&w.amplitude, "amplitude")?;
                if !(amplitude.abs() <= bounds::MAX_SIZE_MM) {
                    return Err(self.err(
                        Some(span),
                        &k("amplitude"),
                        format!(
                            "expected a finite number of at most ±{} mm, got {amplitude}",
                            bounds::MAX_SIZE_MM
                        ),
                    ));
                }
                let wavelength = size(&w.wavelength, "wavelength")?;
                if let Some(s) = &w.wavelength {
                    self.min_wavelength(wavelength, s.span(), &k("wavelength"))?;
                }
                SeamShape::Sine {
                    length: length(&w.length)?,
                    amplitude,
                    wavelength,
                }
            }
            "polyline" => {
                let pts = w.points.as_ref().ok_or_else(|| {
                    self.err(
                        table_span.clone(),
                        &k("points"),
                        "missing: a polyline needs at least two points [[x, y], ...]",
                    )
                })?;
                let points = pts.get_ref().clone();
                if points.len() < 2 || points.len() > bounds::MAX_POINTS {
                    return Err(self.err(
                        Some(pts.span()),
                        &k("points"),
                        format!(
                            "expected 2 to {} points [[x, y], ...], got {}",
                            bounds::MAX_POINTS,
                            points.len()
                        ),
                    ));
                }
                if let Some(c) = points
                    .iter()
                    .flatten()
                    .find(|c| !(c.abs() <= bounds::MAX_SIZE_MM))
                {
                    return Err(self.err(
                        Some(pts.span()),
                        &k("points"),
                        format!(
                            "a coordinate of {c} mm: expected finite numbers within ±{} mm",
                            bounds::MAX_SIZE_MM
                        ),
                    ));
                }
                let total_mm: f64 = points
                    .windows(2)
                    .map(|p| (p[0][0] - p[1][0]).hypot(p[0][1] - p[1][1]))
                    .sum();
                if total_mm > bounds::MAX_LENGTH_MM {
                    return Err(self.err(
                        Some(pts.span()),
                        &k("points"),
                        format!(
                            "the polyline is {total_mm:.0} mm long, longer than a welding cell allows (at most {} mm)",
                            bounds::MAX_LENGTH_MM
                        ),
                    ));
                }
                for pair in points.windows(2) {
                    if (pair[0][0] - pair[1][0]).hypot(pair[0][1] - pair[1][1]) < 1e-6 {
                        return Err(self.err(
                            Some(pts.span()),
                            &k("points"),
                            "two consecutive points coincide",
                        ));
                    }
                }
                let corner_radius = match &w.corner_radius {
                    Some(s) => {
                        let r =
                            self.non_negative(*s.get_ref(), Some(s.span()), &k("corner_radius"))?;
                        polyline_corners_fit(&points, r)
                            .map_err(|m| self.err(Some(s.span()), &k("corner_radius"), m))?;
                        r
                    }
                    None => 0.0,
                };
                SeamShape::Polyline {
                    points,
                    corner_radius,
                }
            }
            "helix" => SeamShape::Helix {
                radius: size(&w.radius, "radius")?,
                lead: size(&w.lead, "lead")?,
                length: length(&w.length)?,
                start_deg: match &w.start_deg {
                    Some(s) if !s.get_ref().is_finite() => {
                        return Err(self.err(
                            Some(s.span()),
                            &k("start_deg"),
                            "expected a finite number",
                        ));
                    }
                    _ => opt(&w.start_deg, 0.0),
                },
            },
            _ => unreachable!("kinds are checked above"),
        };
        if w.gaps.len() > bounds::MAX_POINTS {
            return Err(self.err(
                table_span.clone(),
                &k("gaps"),
                format!("{} gaps, at most {}", w.gaps.len(), bounds::MAX_POINTS),
            ));
        }
        for g in &w.gaps {
            if !(g[0] < g[1]) || !g[0].is_finite() || !g[1].is_finite() {
                return Err(self.err(
                    table_span.clone(),
                    &k("gaps"),
                    format!("a gap [from, to] needs from < to, got {g:?}"),
                ));
            }
        }
        let name = w.name.clone().unwrap_or_else(|| kind.replace('_', " "));
        Ok(Workpiece::new(name, frame, shape, w.gaps.clone()))
    }
}
