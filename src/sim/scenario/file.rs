//! The scenario file's format as serde reads it: every table and key of
//! `docs/scenarios.md`, unknown keys refused, positions kept (`Spanned`) where
//! an error must name a line. `validate` turns it into a [`Scenario`].
//!
//! [`Scenario`]: super::Scenario

use serde::Deserialize;
use toml::Spanned;

use super::spec::NoisePreset;
use crate::backend::devices::SensorInfo;
use crate::backend::guard::SafetyLimits;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSpec {
    pub(super) name: Option<String>,
    pub(super) description: Option<String>,
    pub(super) seed: u64,
    #[serde(default)]
    pub(super) noise: NoiseSpec,
    #[serde(default)]
    pub(super) robot: RobotSpec,
    #[serde(default)]
    pub(super) sensor: SensorSpec,
    pub(super) sensor_tool: ToolSpec,
    pub(super) laser_tool: Option<ToolSpec>,
    #[serde(default)]
    pub(super) laser: LaserSpec,
    pub(super) beam_analyzer: Option<AnalyzerSpec>,
    #[serde(default)]
    pub(super) safety: SafetyLimits,
    #[serde(default)]
    pub(super) start: StartSpec,
    #[serde(default)]
    pub(super) timing: crate::sim::timing::TimingSpec,
    #[serde(default, rename = "workpiece")]
    pub(super) workpieces: Vec<Spanned<WorkpieceSpec>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NoiseSpec {
    #[serde(default)]
    pub(super) preset: NoisePreset,
    pub(super) robot_um: Option<f64>,
    pub(super) robot_rot_deg: Option<f64>,
    pub(super) sensor_um: Option<f64>,
    pub(super) rho_deg: Option<f64>,
    pub(super) kinematic_um: Option<f64>,
    pub(super) kinematic_deg: Option<f64>,
    pub(super) analyzer_diameter_pct: Option<f64>,
    pub(super) analyzer_centroid_um: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RobotSpec {
    pub(super) model: String,
    pub(super) start_joints: Option<[f64; 6]>,
    pub(super) accel_mm_s2: f64,
    pub(super) rot_speed_deg_s: f64,
    pub(super) rot_accel_deg_s2: f64,
    pub(super) joint_accel_deg_s2: f64,
    pub(super) settle_s: f64,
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
pub(super) struct SensorSpec {
    pub(super) alpha_deg: f64,
    pub(super) rate_hz: f64,
    pub(super) fov_y_mm: f64,
    pub(super) fov_z_mm: f64,
    pub(super) standoff_mm: f64,
    pub(super) max_incidence_deg: f64,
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
pub(super) struct ToolSpec {
    pub(super) assumed: Spanned<FrameSpec>,
    #[serde(rename = "true")]
    pub(super) truth: Spanned<FrameSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct LaserSpec {
    pub(super) max_power_w: f64,
    pub(super) wavelength_nm: f64,
    pub(super) focus_diameter_um: f64,
    pub(super) m2: f64,
    pub(super) max_pulse_s: f64,
    pub(super) standoff_mm: f64,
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
pub(super) struct AnalyzerSpec {
    pub(super) frame: Spanned<FrameSpec>,
    #[serde(default = "default_rated_power")]
    pub(super) rated_power_w: f64,
    #[serde(default = "default_half_aperture")]
    pub(super) half_aperture_mm: f64,
    #[serde(default = "default_frame_time")]
    pub(super) frame_time_s: f64,
}

pub(super) fn default_rated_power() -> f64 {
    500.0
}
pub(super) fn default_half_aperture() -> f64 {
    8.0
}
pub(super) fn default_frame_time() -> f64 {
    0.05
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StartSpec {
    pub(super) calibration: Option<Spanned<FrameSpec>>,
    pub(super) focus: Option<Spanned<FrameSpec>>,
    pub(super) teach: Option<Spanned<FrameSpec>>,
    pub(super) teach_workpiece: Option<Spanned<WorkpieceRef>>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(super) enum WorkpieceRef {
    Index(usize),
    Name(String),
}

/// A frame: `trans` values `[x, y, z, yaw, pitch, roll]`, or a calculator
/// expression such as `"frame(trans(0,0,0), trans(1,0,0), trans(0,1,0), trans(500,0,0))"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(super) enum FrameSpec {
    Trans(Vec<f64>),
    Expr(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WorkpieceSpec {
    pub(super) kind: Spanned<String>,
    pub(super) name: Option<String>,
    pub(super) frame: Spanned<FrameSpec>,
    #[serde(default)]
    pub(super) gaps: Vec<[f64; 2]>,
    pub(super) length: Option<Spanned<f64>>,
    pub(super) width: Option<Spanned<f64>>,
    pub(super) unevenness_um: Option<Spanned<f64>>,
    pub(super) unevenness_wavelength: Option<Spanned<f64>>,
    pub(super) radius: Option<Spanned<f64>>,
    pub(super) angle_deg: Option<Spanned<f64>>,
    pub(super) amplitude: Option<Spanned<f64>>,
    pub(super) wavelength: Option<Spanned<f64>>,
    pub(super) points: Option<Spanned<Vec<[f64; 2]>>>,
    pub(super) corner_radius: Option<Spanned<f64>>,
    pub(super) lead: Option<Spanned<f64>>,
    pub(super) start_deg: Option<Spanned<f64>>,
}
