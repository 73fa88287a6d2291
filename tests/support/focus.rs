//! What the laser-focus tests share: scenarios with a chosen noise, laser
//! tool and beam, and a cell started as an operator starts it.
#![allow(dead_code)]

use seampilot::backend::{Cell, ToolKind};
use seampilot::cli::calibrate::operator_to;
use seampilot::sim::{Scenario, SimCell, TimeMode};

/// The paper scenario with another noise preset and laser tool (`truth`),
/// the assumed one left at [0, 60, 300, 0, 0, 0].
pub fn paper(noise: &str, truth: [f64; 6]) -> Scenario {
    let text = seampilot::sim::scenario::SHIPPED[0]
        .1
        .replace("preset = \"paper\"", &format!("preset = \"{noise}\""))
        .replace(
            "true    = [0.3, 60.4, 299.1, 0.0, 0.0, 0.0]",
            &format!(
                "true    = [{}, {}, {}, {}, {}, {}]",
                truth[0], truth[1], truth[2], truth[3], truth[4], truth[5]
            ),
        );
    Scenario::from_str_at(&text, "paper.toml", None).expect("valid")
}

/// The shipped laser tool error.
pub const SHIPPED: [f64; 6] = [0.3, 60.4, 299.1, 0.0, 0.0, 0.0];

/// The simulator and its cell, the assumed focus moved (as an operator
/// would) to the layout's focus start with the laser tool active.
pub fn at_start(s: Scenario) -> (SimCell, Cell) {
    let sim = SimCell::new(s, TimeMode::Virtual);
    let mut cell = sim.cell();
    let start = cell.layout.focus_start;
    operator_to(&mut cell, ToolKind::Laser, start, "focus start").expect("start reachable");
    (sim, cell)
}

/// |calibrated − true| per component (µm).
pub fn abs_error_um(r: &seampilot::backend::focus::FocusReport) -> [f64; 3] {
    r.error_um.expect("simulator truth").map(f64::abs)
}
