//! What the headless subcommands share: opening a cell from `--scenario` (the
//! built-in simulator on virtual time) or `--port` (a real controller, or
//! `seampilot sim-device`), and loading scenarios.
//!
//! With `--port`, a `--scenario` given as well is read as the *description*
//! of the hardware cell: its robot model, safety limits, assumed tools and
//! layout hints (start poses). Nothing of its truth or noise is used. Without
//! it the cell is an RX90 with the default limits, both tools at the flange
//! and no start poses.

use std::path::Path;

use anyhow::Context;
use clap::Args;

use crate::backend::serial::{SerialConfig, open_serial_cell};
use crate::backend::{Cell, StopSignal};
use crate::sim::{Scenario, SimCell, TimeMode};

/// Which cell a subcommand runs on.
#[derive(Debug, Clone, Args)]
pub struct CellArgs {
    /// Scenario file, or the name of a shipped one (paper, helix): the built-in
    /// simulator. With `--port`: the hardware cell's description (robot model,
    /// safety limits, assumed tools, start poses), no truth.
    #[arg(long, required_unless_present = "port")]
    pub scenario: Option<String>,
    /// Serial port of the robot controller (the real cell, or `seampilot sim-device`).
    #[arg(long)]
    pub port: Option<String>,
    /// Baud rate of the controller's line.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Serial port of the beam analyzer, if it has its own line.
    #[arg(long, requires = "port")]
    pub analyzer_port: Option<String>,
    /// Baud rate of the beam analyzer's line.
    #[arg(long, default_value_t = 115_200)]
    pub analyzer_baud: u32,
    /// Override the scenario's seed (simulator only).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// An open cell, with the simulator behind it when there is one.
pub struct OpenedCell {
    /// The cell the procedures run on.
    pub cell: Cell,
    /// The simulator (for its truth and scenario), if simulated.
    pub sim: Option<SimCell>,
}

impl CellArgs {
    /// Open the cell these arguments name.
    pub fn open(&self) -> anyhow::Result<OpenedCell> {
        match (&self.scenario, &self.port) {
            (description, Some(port)) => {
                if self.seed.is_some() {
                    anyhow::bail!("--seed applies to the simulator only, not with --port");
                }
                let mut cfg = match description {
                    Some(s) => crate::sim::device::serial_config(port, &load_scenario(s)?),
                    None => SerialConfig::new(port),
                };
                cfg.baud = self.baud;
                cfg.analyzer_port.clone_from(&self.analyzer_port);
                cfg.analyzer_baud = self.analyzer_baud;
                let cell = open_serial_cell(&cfg, StopSignal::new())?;
                Ok(OpenedCell { cell, sim: None })
            }
            (Some(s), None) => {
                let sim = open_sim(s, self.seed)?;
                Ok(OpenedCell {
                    cell: sim.cell(),
                    sim: Some(sim),
                })
            }
            (None, None) => anyhow::bail!("give --scenario FILE or --port DEVICE"),
        }
    }
}

/// Load a scenario file, or a shipped scenario by name (`paper`, `helix`).
pub fn load_scenario(arg: &str) -> anyhow::Result<Scenario> {
    let path = Path::new(arg);
    if path.exists() {
        Ok(Scenario::from_file(path)?)
    } else {
        Scenario::shipped(arg).with_context(|| format!("no scenario file {arg}"))
    }
}

/// A simulated cell on virtual time.
pub fn open_sim(arg: &str, seed: Option<u64>) -> anyhow::Result<SimCell> {
    let mut scenario = load_scenario(arg)?;
    if let Some(s) = seed {
        scenario.seed = s;
    }
    Ok(SimCell::new(scenario, TimeMode::Virtual))
}
