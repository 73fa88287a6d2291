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

use crate::backend::{Cell, StopSignal};
use crate::cli::progress::{PROGRESS_EVERY, ProgressLine};
use crate::files::output::OutputTarget;
use crate::serial::{SerialConfig, open_serial_cell};
use crate::sim::{Scenario, SimCell, TimeMode};

/// Which cell a subcommand runs on.
#[derive(Debug, Clone, Args)]
pub struct CellArgs {
    /// Scenario file, or the name of a shipped one (paper, helix): the built-in
    /// simulator. With `--port`: the hardware cell's description (robot model,
    /// safety limits, assumed tools, start poses), no truth; without one the
    /// sensor tool is the tool the controller holds.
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
                    Some(s) => SerialConfig::describing(port, load_scenario(s)?.description()),
                    None => SerialConfig::new(port),
                };
                cfg.baud = self.baud;
                cfg.analyzer_port.clone_from(&self.analyzer_port);
                cfg.analyzer_baud = self.analyzer_baud;
                let mut cell = open_serial_cell(&cfg, StopSignal::new())?;
                if description.is_none() {
                    // No description of the cell: the sensor tool is the one
                    // the controller holds now (the operator jogged with it),
                    // not an identity tool that would put the flange on the part.
                    let state = cell.robot.state().map_err(|e| {
                        anyhow::anyhow!("reading the controller's tool: {e}: {port}")
                    })?;
                    cell.tools.sensor = state.tool;
                }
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

impl CellArgs {
    /// An output target for a command on this cell, checked at once (before
    /// any work): the scenario file, when one is given, is one of its inputs.
    ///
    /// # Errors
    /// The output policy's refusal (`files::output`).
    pub fn output(
        &self,
        out: &Path,
        force: bool,
        inputs: &[(&str, &Path)],
    ) -> anyhow::Result<OutputTarget> {
        let mut t = OutputTarget::new(out, force);
        // A shipped scenario's name (`paper`) is no file.
        if let Some(s) = self.scenario.as_deref().filter(|s| Path::new(s).exists()) {
            t = t.input("scenario file", Path::new(s));
        }
        for (role, p) in inputs {
            t = t.input(role, p);
        }
        t.check()?;
        Ok(t)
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

/// How a headless run answers the procedure's confirmations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    /// Confirm every request (the simulator; or an operator's explicit flag).
    Yes,
    /// Confirm positioning, decline arming the laser.
    NoLaser,
}

/// A headless session on the runtime thread — the same path the GUI takes:
/// the same thread owns the cell, the same STOP, the same guard. Commands
/// are sent and waited for; confirmations are answered by an explicit policy.
pub struct Session {
    backend: crate::runtime::Backend,
    answer: Answer,
    verbose: bool,
    /// The cell's mode (simulator or hardware), for reports.
    pub mode: crate::backend::CellMode,
    /// The cell's layout hints.
    pub layout: crate::backend::CellLayout,
    /// The cell's tool table as connected (the caller keeps it up to date
    /// when it sends `SetTool`).
    pub tools: crate::backend::CellTools,
}

impl Session {
    /// Hand the opened cell to a runtime thread.
    pub fn start(opened: OpenedCell, answer: Answer, verbose: bool) -> anyhow::Result<Self> {
        use crate::runtime::{Backend, Command, Event};
        let scenario = opened.sim.as_ref().map(SimCell::scenario);
        let backend = Backend::spawn_with_cell(opened.cell, scenario, Box::new(|| {}));
        backend.send(Command::StreamSensor(false))?;
        let end = std::time::Instant::now() + std::time::Duration::from_secs(30);
        while std::time::Instant::now() < end {
            if let Some(Event::Connected(c)) =
                backend.recv_timeout(std::time::Duration::from_millis(50))
            {
                return Ok(Self {
                    backend,
                    answer,
                    verbose,
                    mode: c.mode,
                    layout: c.layout,
                    tools: c.tools,
                });
            }
        }
        anyhow::bail!("the backend did not open the cell within 30 s")
    }

    /// Send commands and wait until the backend has done them all; the
    /// first error it reports is returned.
    pub fn command(&self, cmds: Vec<crate::runtime::Command>) -> anyhow::Result<()> {
        use crate::runtime::Event;
        for c in cmds {
            self.backend.send(c)?;
        }
        let mut first_error = None;
        loop {
            match self
                .backend
                .recv_timeout(std::time::Duration::from_millis(20))
            {
                Some(Event::Error(e)) => {
                    first_error.get_or_insert(e);
                }
                None if self.backend.pending_commands() == 0 => break,
                Some(_) | None => {}
            }
        }
        // Drain what arrived with the last command.
        while let Some(e) = self.backend.try_recv() {
            if let Event::Error(msg) = e {
                first_error.get_or_insert(msg);
            }
        }
        first_error.map_or(Ok(()), |e| Err(anyhow::anyhow!(e)))
    }

    /// Where a procedure starts: with `from_here`, where the operator has
    /// jogged the robot (only the tool of `kind` made active); else `kind`'s
    /// TCP at the cell's start pose for it, `target` ("the {what}").
    pub fn position_for(
        &self,
        kind: crate::backend::ToolKind,
        target: Option<crate::geometry::Location>,
        what: &str,
        from_here: bool,
    ) -> anyhow::Result<()> {
        if from_here {
            return self.command(vec![crate::runtime::Command::SelectTool(kind)]);
        }
        self.operator_to(
            kind,
            target,
            &format!("{what} (or start --from-here, where the robot is)"),
        )
    }

    /// Move as an operator would: make `kind` the active tool and joint-move
    /// its TCP to `target`.
    pub fn operator_to(
        &self,
        kind: crate::backend::ToolKind,
        target: Option<crate::geometry::Location>,
        what: &str,
    ) -> anyhow::Result<()> {
        use crate::backend::devices::MotionKind;
        use crate::runtime::Command;
        let target = target.ok_or_else(|| anyhow::anyhow!("the cell's layout gives no {what}"))?;
        self.command(vec![
            Command::SelectTool(kind),
            Command::MoveTo {
                target,
                speed_mm_s: crate::backend::motion::OPERATOR_SPEED_MM_S,
                kind: MotionKind::Joint,
            },
        ])
        // The backend's error names the target already ("move to X: ...").
        .map_err(|e| anyhow::anyhow!("cannot move to the {what}: {e}"))
    }

    /// Run a procedure; returns its result and every event it emitted.
    pub fn run(
        &self,
        request: crate::runtime::ProcedureRequest,
    ) -> anyhow::Result<(
        Result<crate::runtime::ProcedureOutcome, crate::backend::ProcedureError>,
        Vec<crate::backend::ProcedureEvent>,
    )> {
        use crate::backend::procedure::ConfirmKind;
        use crate::runtime::{Command, Event};
        self.backend.send(Command::Start(request))?;
        let mut events = Vec::new();
        let started = std::time::Instant::now();
        let mut progress = ProgressLine::new(started, PROGRESS_EVERY);
        loop {
            let now = std::time::Instant::now();
            if now.duration_since(started) > std::time::Duration::from_hours(1) {
                anyhow::bail!("the procedure did not finish within an hour");
            }
            if self.verbose
                && let Some(line) = progress.due(now)
            {
                eprintln!("{line}");
            }
            let Some(e) = self
                .backend
                .recv_timeout(std::time::Duration::from_millis(250))
            else {
                if !self.backend.is_alive() {
                    anyhow::bail!("the runtime thread ended without the procedure's result");
                }
                continue;
            };
            match e {
                Event::Procedure(p) => {
                    progress.event(std::time::Instant::now(), &p);
                    if self.verbose
                        && let crate::backend::ProcedureEvent::Step { index, total, name } = &p
                    {
                        eprintln!("[{index}/{total}] {name}");
                    }
                    events.push(p);
                }
                Event::AwaitingConfirmation(req) => {
                    let yes = match self.answer {
                        Answer::Yes => true,
                        Answer::NoLaser => req.kind != ConfirmKind::ArmLaser,
                    };
                    if self.verbose {
                        eprintln!(
                            "{} → {}",
                            req.message,
                            if yes { "confirmed" } else { "declined" }
                        );
                    }
                    self.backend.send(Command::Confirm(yes))?;
                }
                Event::Finished { result, .. } => return Ok((result.map(|b| *b), events)),
                Event::Error(msg) if self.verbose => eprintln!("error: {msg}"),
                _ => {}
            }
        }
    }
}
