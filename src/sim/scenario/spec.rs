//! What a validated scenario holds: the noise model and its presets, the
//! robot, sensor, tools, laser and analyzer setups, the start poses, and
//! [`Scenario`] itself. Reading a file into these is `parse` and `validate`.

use serde::Deserialize;

use crate::backend::devices::SensorInfo;
use crate::backend::guard::SafetyLimits;
use crate::geometry::{Location, RobotModel};
use crate::sim::workpiece::Workpiece;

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
    /// The cell's timing on the move: position reports, exposure, latencies, clocks.
    pub timing: crate::sim::timing::Timing,
}
