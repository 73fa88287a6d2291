//! What the sensor-TCP tests share: scenarios with a chosen noise, tool
//! error and plate placement, and a cell started as an operator starts it.
//! Needs `support::scenarios`.
#![allow(dead_code)] // each test crate uses a part

use seampilot::backend::{Cell, ToolKind};
use seampilot::sim::monte_carlo::operator_to;
use seampilot::sim::{NoisePreset, Scenario, SimCell, TimeMode};

/// The shipped paper scenario with another noise preset.
pub fn paper(noise: NoisePreset) -> Scenario {
    super::scenarios::paper(noise)
}

/// A cell with the calibration plates at `plates` (trans values) and the
/// sensor tool `assumed` / `truth`, noise `noise`.
pub fn custom(
    noise: NoisePreset,
    assumed: [f64; 6],
    truth: [f64; 6],
    plates: [f64; 6],
) -> Scenario {
    let f = |a: [f64; 6]| {
        format!(
            "[{}, {}, {}, {}, {}, {}]",
            a[0], a[1], a[2], a[3], a[4], a[5]
        )
    };
    let text = format!(
        r#"
name = "tcp-test"
seed = 7
[sensor_tool]
assumed = {}
true = {}
[[workpiece]]
kind = "calibration_plates"
frame = {}
"#,
        f(assumed),
        f(truth),
        f(plates)
    );
    Scenario::from_str_at(&text, "tcp-test.toml", None)
        .expect("valid inline scenario")
        .with_noise_preset(noise)
}

/// The simulator and its cell, the assumed sensor TCP moved (as an operator
/// would) to the layout's calibration start.
pub fn at_start(s: Scenario) -> (SimCell, Cell) {
    let sim = SimCell::new(s, TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = cell.layout.calibration_start;
    operator_to(&mut cell, ToolKind::Sensor, start, "calibration start").expect("start reachable");
    (sim, cell)
}

/// |calibrated − true| per component (µm).
pub fn abs_error_um(r: &seampilot::backend::tcp::TcpReport) -> [f64; 3] {
    r.error_um.expect("simulator truth").map(f64::abs)
}
