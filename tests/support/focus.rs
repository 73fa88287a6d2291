//! What the laser-focus tests share: scenarios with a chosen noise, laser
//! tool and beam, and a cell started as an operator starts it. Needs
//! `support::scenarios`.
#![allow(dead_code)] // each test crate uses a part

use seampilot::backend::{Cell, ToolKind};
use seampilot::geometry::Location;
use seampilot::sim::monte_carlo::operator_to;
use seampilot::sim::{NoisePreset, Scenario, SimCell, TimeMode};

/// The paper scenario with another noise preset and laser tool (`truth`),
/// the assumed one left at [0, 60, 300, 0, 0, 0].
pub fn paper(noise: NoisePreset, truth: [f64; 6]) -> Scenario {
    let mut s = super::scenarios::paper(noise);
    s.laser_tool.truth = Location::from_array(truth);
    s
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
