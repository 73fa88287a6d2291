//! What the teach tests share: the shipped scenarios with a chosen noise
//! preset and seed (needs `support::scenarios`), and a simulated cell put at the teach start
//! as an operator would, with the sensor tool calibrated (the simulator's
//! true tool) unless a test wants the assumed one.

#![allow(dead_code)] // each test file uses a different part

use seampilot::backend::Cell;
use seampilot::backend::ToolKind;
use seampilot::backend::devices::{MotionKind, MoveRequest};
use seampilot::backend::procedure::RecordingContext;
use seampilot::backend::teach::{TeachParams, TeachReport, teach};
use seampilot::sim::{NoisePreset, Scenario, SimCell, TimeMode};

/// A scenario from text, with a seed.
pub fn scenario(text: &str, seed: u64) -> Scenario {
    let mut sc = Scenario::from_str_at(text, "test.toml", None).expect("valid scenario");
    sc.seed = seed;
    sc
}

/// A shipped scenario with a noise preset and a seed.
pub fn shipped(name: &str, preset: NoisePreset, seed: u64) -> Scenario {
    let mut sc = super::scenarios::shipped(name, preset);
    sc.seed = seed;
    sc
}

/// A scenario with one straight seam on a plate at `frame` (trans values),
/// `length` mm long, with optional gaps `[[from, to], …]`.
pub fn line(frame: &str, length: f64, gaps: &str, preset: NoisePreset, seed: u64) -> Scenario {
    let text = format!(
        r#"seed = {seed}
[sensor_tool]
assumed = [0.0, 0.0, 250.0, 0.0, 0.0, 0.0]
true    = [0.8, -0.5, 251.2, 0.0, 0.0, 0.0]
[[workpiece]]
kind = "line"
name = "straight seam"
frame = {frame}
length = {length}
gaps = {gaps}
"#
    );
    scenario(&text, seed).with_noise_preset(preset)
}

/// A simulated cell and its handle.
pub struct Rig {
    /// The simulator (truth, fault injection).
    pub sim: SimCell,
    /// The cell procedures run on.
    pub cell: Cell,
}

/// The cell of `sc`, the sensor tool calibrated (`true_tool`) or as assumed,
/// the sensor TCP put at the scenario's teach start by an operator move.
pub fn rig_with(sc: Scenario, true_tool: bool) -> Rig {
    let sim = SimCell::new(sc, TimeMode::Virtual);
    let mut cell = sim.cell();
    if true_tool {
        cell.tools.sensor = cell.truth.as_ref().expect("simulator").true_sensor_tool();
    }
    cell.use_tool(ToolKind::Sensor).expect("tool");
    let start = cell
        .layout
        .teach_start
        .expect("the scenario has a seam to teach");
    cell.robot
        .move_to(&MoveRequest::operator(start, 100.0, MotionKind::Joint))
        .unwrap_or_else(|e| panic!("the operator cannot reach the teach start {start}: {e}"));
    Rig { sim, cell }
}

/// [`rig_with`] with the calibrated (true) sensor tool.
pub fn rig(sc: Scenario) -> Rig {
    rig_with(sc, true)
}

impl Rig {
    /// Teach with `p`, events recorded.
    pub fn teach(&mut self, p: &TeachParams) -> (TeachReport, RecordingContext) {
        let mut ctx = RecordingContext::new(self.sim.stop_signal());
        let r = teach(&mut self.cell, &mut ctx, p).unwrap_or_else(|e| panic!("teach: {e}"));
        (r, ctx)
    }
}

/// Teach `sc` with `p` on a calibrated cell.
pub fn teach_on(sc: Scenario, p: &TeachParams) -> TeachReport {
    rig(sc).teach(p).0
}

/// Largest curvature of the paper's sine plate: A·(2π/λ)² (A = 10, λ = 100 mm).
pub fn sine_kappa_max() -> f64 {
    10.0 * (std::f64::consts::TAU / 100.0).powi(2)
}

/// Curvature of the helix: R/(R² + c²), R = 20 mm, c = lead/2π = 10 mm.
pub fn helix_kappa() -> f64 {
    let c = 62.832 / std::f64::consts::TAU;
    20.0 / (400.0 + c * c)
}
