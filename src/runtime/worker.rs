//! The runtime thread's loop: it owns the cell, runs commands on it, streams
//! the sensor and state snapshots, and is the procedure's context
//! (confirmations, pause, abort, STOP).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender};
use std::time::{Duration, Instant};

use super::{
    CellConfig, CellError, Command, Connection, Event, Level, SENSOR_PERIOD, STATE_PERIOD,
    Snapshot, jog_target, run_procedure,
};
use crate::backend::cell::{Cell, StopSignal, ToolKind};
use crate::backend::devices::{MotionKind, MoveRequest};
use crate::backend::procedure::{ConfirmRequest, ProcedureContext, ProcedureError, ProcedureEvent};
use crate::serial::{SerialConfig, open_serial_cell};
use crate::sim::{Scenario, SimCell};

pub(crate) struct Outbox {
    samples: SyncSender<Event>,
    reliable: mpsc::Sender<Event>,
    dropped: Arc<AtomicU64>,
    wake: Box<dyn Fn() + Send>,
}

impl Outbox {
    pub(crate) fn send(&self, e: Event) {
        if e.lossy() {
            if self.samples.try_send(e).is_err() {
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
        } else {
            // The receiver may be gone at shutdown; nothing to do then.
            let _ = self.reliable.send(e);
        }
        (self.wake)();
    }

    fn log(&self, level: Level, message: impl Into<String>) {
        self.send(Event::Log {
            level,
            message: message.into(),
        });
    }
}

pub(crate) struct Worker {
    commands: Receiver<(u64, Command)>,
    out: Outbox,
    stop: StopSignal,
    stop_generation: Arc<AtomicU64>,
    handled_generation: u64,
    stop_pressed: Arc<std::sync::Mutex<Option<Instant>>>,
    done: Arc<AtomicU64>,
    cell: Option<Cell>,
    scenario: Option<Arc<Scenario>>,
    tool_kind: ToolKind,
    streaming: bool,
    last_state: Instant,
    last_sample: Instant,
    /// The last state-query failure reported, so a dead line is reported
    /// once (and its recovery), not at every snapshot period.
    state_error: Option<String>,
}

impl Outbox {
    pub(crate) fn new(
        samples: SyncSender<Event>,
        reliable: mpsc::Sender<Event>,
        dropped: Arc<AtomicU64>,
        wake: Box<dyn Fn() + Send>,
    ) -> Self {
        Self {
            samples,
            reliable,
            dropped,
            wake,
        }
    }
}

/// The state the handle shares with the worker.
pub(crate) struct Shared {
    pub stop: StopSignal,
    pub stop_generation: Arc<AtomicU64>,
    pub stop_pressed: Arc<std::sync::Mutex<Option<Instant>>>,
    pub done: Arc<AtomicU64>,
}

/// How the main loop should go on after a command.
enum Flow {
    Continue,
    Exit,
}

impl Worker {
    pub(crate) fn new(commands: Receiver<(u64, Command)>, out: Outbox, shared: Shared) -> Self {
        Self {
            commands,
            out,
            stop: shared.stop,
            stop_generation: shared.stop_generation,
            handled_generation: 0,
            stop_pressed: shared.stop_pressed,
            done: shared.done,
            cell: None,
            scenario: None,
            tool_kind: ToolKind::Sensor,
            streaming: true,
            last_state: Instant::now(),
            last_sample: Instant::now(),
            state_error: None,
        }
    }

    /// Halt the cell, and say so when the halt itself fails: the robot or
    /// the laser may still be live, which the operator must know.
    fn halt(out: &Outbox, cell: &mut Cell, when: &'static str) {
        if let Err(source) = cell.halt() {
            out.send(Event::Error(CellError::Halt { when, source }));
        }
    }

    pub(crate) fn run(&mut self) {
        loop {
            self.handle_stop();
            let timeout = if self.cell.is_some() && self.streaming {
                SENSOR_PERIOD.saturating_sub(self.last_sample.elapsed())
            } else {
                STATE_PERIOD
            };
            match self.commands.recv_timeout(timeout) {
                Ok((generation, cmd)) => {
                    self.handle_stop();
                    if cmd.moves() && generation < self.handled_generation {
                        self.out.log(
                            Level::Warning,
                            "a motion command queued before STOP was discarded",
                        );
                        self.done.fetch_add(1, Ordering::SeqCst);
                        continue;
                    }
                    let flow = self.command(cmd);
                    self.done.fetch_add(1, Ordering::SeqCst);
                    if let Flow::Exit = flow {
                        break;
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            self.idle_tick();
        }
        if let Some(mut cell) = self.cell.take() {
            Self::halt(&self.out, &mut cell, "as the runtime ends");
        }
    }

    /// If STOP was pressed: halt the cell, report, lower the signal.
    fn handle_stop(&mut self) {
        let generation = self.stop_generation.load(Ordering::SeqCst);
        if !self.stop.is_raised() && generation == self.handled_generation {
            return;
        }
        let halted = self.cell.as_mut().map(Cell::halt);
        let pressed = self
            .stop_pressed
            .lock()
            .ok()
            .and_then(|mut p| p.take())
            .unwrap_or_else(Instant::now);
        if let Some(Err(source)) = halted {
            self.out.send(Event::Error(CellError::Halt {
                when: "on STOP",
                source,
            }));
        }
        self.out.send(Event::Stopped {
            latency: pressed.elapsed(),
        });
        self.handled_generation = generation;
        self.stop.clear();
    }

    pub(crate) fn attach(
        &mut self,
        mut cell: Cell,
        scenario: Option<Arc<Scenario>>,
        sim: Option<SimCell>,
    ) {
        // One stop signal for the handle and the devices.
        cell.stop = self.stop.clone();
        self.tool_kind = ToolKind::Sensor;
        if let Err(e) = cell.use_tool(self.tool_kind) {
            self.out.send(Event::Error(CellError::device(
                "selecting the sensor tool",
                e,
            )));
        }
        self.out.send(Event::Connected(Box::new(Connection {
            mode: cell.mode.clone(),
            layout: cell.layout.clone(),
            tools: cell.tools,
            model: cell.robot.model().clone(),
            scenario: scenario.clone(),
            sim,
        })));
        self.cell = Some(cell);
        self.scenario = scenario;
        self.send_state();
    }

    /// Open the serial cell on the handle's stop signal (so STOP reaches the
    /// line at once, as the devices watch it), or report why not, naming
    /// the port.
    fn connect_serial(&mut self, cfg: &SerialConfig) {
        let what = match &cfg.analyzer_port {
            Some(a) => format!(
                "{} at {} baud (beam analyzer on {a} at {} baud)",
                cfg.port, cfg.baud, cfg.analyzer_baud
            ),
            None => format!("{} at {} baud", cfg.port, cfg.baud),
        };
        match open_serial_cell(cfg, self.stop.clone()) {
            Ok(cell) => {
                self.out.log(
                    Level::Info,
                    format!("connected to the controller on {what}"),
                );
                self.attach(cell, None, None);
            }
            Err(e) => self.out.send(Event::Disconnected {
                reason: Some(format!("cannot connect to the controller on {what}: {e}")),
            }),
        }
    }

    fn command(&mut self, cmd: Command) -> Flow {
        match cmd {
            Command::Shutdown => return Flow::Exit,
            Command::Connect(cfg) => {
                if let Some(mut old) = self.cell.take() {
                    Self::halt(&self.out, &mut old, "before connecting another cell");
                }
                match cfg {
                    CellConfig::Simulator { scenario, time } => {
                        let sim = SimCell::with_stop(*scenario, time, self.stop.clone());
                        let sc = sim.scenario();
                        self.out.log(
                            Level::Info,
                            format!("connected to the simulator: {}", sc.name),
                        );
                        let cell = sim.cell();
                        self.attach(cell, Some(sc), Some(sim));
                    }
                    CellConfig::Serial(cfg) => self.connect_serial(&cfg),
                }
            }
            Command::Disconnect => {
                if let Some(mut cell) = self.cell.take() {
                    // The robot stops (and the laser goes off) before the
                    // line closes: dropping the cell closes a serial line.
                    if let Err(e) = cell.halt() {
                        self.out
                            .log(Level::Warning, format!("halting before disconnecting: {e}"));
                    }
                    drop(cell);
                    self.out.send(Event::Disconnected { reason: None });
                }
            }
            Command::StreamSensor(on) => self.streaming = on,
            Command::Confirm(_) => self
                .out
                .log(Level::Warning, "nothing is waiting for a confirmation"),
            Command::Abort | Command::Pause | Command::Resume => {
                self.out.log(Level::Info, "no procedure is running");
            }
            other => {
                let Some(cell) = self.cell.as_mut() else {
                    self.out.send(Event::Error(CellError::NoCell));
                    return Flow::Continue;
                };
                let mut ctx = ProcCtx {
                    commands: &self.commands,
                    out: &self.out,
                    stop: &self.stop,
                    done: &self.done,
                    exit: false,
                    disconnect: false,
                    paused: false,
                };
                if let Err(e) = Self::cell_command(cell, &mut self.tool_kind, other, &mut ctx) {
                    self.out.send(Event::Error(e));
                }
                let (exit, disconnect) = (ctx.exit, ctx.disconnect);
                if disconnect {
                    // Asked for during the procedure, which has ended (and
                    // halted the cell); now close it, the robot stopped first.
                    return self.command(Command::Disconnect);
                }
                self.send_state();
                if exit {
                    return Flow::Exit;
                }
            }
        }
        Flow::Continue
    }

    fn cell_command(
        cell: &mut Cell,
        tool_kind: &mut ToolKind,
        cmd: Command,
        ctx: &mut ProcCtx<'_>,
    ) -> Result<(), CellError> {
        match cmd {
            Command::Jog {
                frame,
                axis,
                step,
                speed_mm_s,
            } => {
                let state = cell
                    .robot
                    .state()
                    .map_err(|e| CellError::device("jog", e))?;
                let target =
                    jog_target(&state.tcp, frame, axis, step).ok_or(CellError::NoAxis(axis))?;
                cell.robot
                    .move_to(&MoveRequest::operator(
                        target,
                        speed_mm_s,
                        MotionKind::Linear,
                    ))
                    .map_err(|e| CellError::device("jog", e))?;
            }
            Command::MoveTo {
                target,
                speed_mm_s,
                kind,
            } => {
                let way = crate::backend::motion::operator_way(cell, target, speed_mm_s, kind)
                    .map_err(|e| CellError::device(format!("move to {target}"), e))?;
                for req in &way {
                    cell.robot
                        .move_to(req)
                        .map_err(|e| CellError::device(format!("move to {target}"), e))?;
                }
            }
            Command::SelectTool(kind) => {
                cell.use_tool(kind)
                    .map_err(|e| CellError::device("select tool", e))?;
                *tool_kind = kind;
            }
            Command::SetTool { kind, tool } => {
                match kind {
                    ToolKind::Sensor => cell.tools.sensor = tool,
                    ToolKind::Laser => cell.tools.laser = tool,
                }
                if kind == *tool_kind {
                    cell.use_tool(kind)
                        .map_err(|e| CellError::device("set tool", e))?;
                }
                ctx.out
                    .log(Level::Info, format!("{kind:?} tool set to {tool}"));
            }
            Command::Start(request) => {
                let kind = request.kind();
                ctx.out.send(Event::Started { kind });
                let result = run_procedure(cell, ctx, &request);
                // The active tool may have changed; restore the one the operator chose.
                if let Err(e) = cell.use_tool(*tool_kind) {
                    ctx.out.send(Event::Error(CellError::device(
                        format!("restoring the {tool_kind:?} tool after the {kind}"),
                        e,
                    )));
                }
                ctx.out.send(Event::Finished {
                    kind,
                    result: result.map(Box::new),
                });
            }
            _ => {}
        }
        Ok(())
    }

    fn idle_tick(&mut self) {
        let Some(cell) = self.cell.as_mut() else {
            return;
        };
        if self.streaming && self.last_sample.elapsed() >= SENSOR_PERIOD {
            self.last_sample = Instant::now();
            match cell.sensor.read() {
                Ok(r) => self.out.send(Event::Sensor(r)),
                Err(e) => {
                    self.streaming = false;
                    self.out.send(Event::Error(CellError::SensorStream(e)));
                }
            }
        }
        if self.last_state.elapsed() >= STATE_PERIOD {
            self.send_state();
        }
    }

    fn send_state(&mut self) {
        self.last_state = Instant::now();
        let Some(cell) = self.cell.as_mut() else {
            return;
        };
        match cell.robot.state() {
            Ok(robot) => {
                if self.state_error.take().is_some() {
                    self.out.send(Event::Log {
                        level: Level::Info,
                        message: "the robot answers again".into(),
                    });
                }
                let snap = Snapshot {
                    robot,
                    tool_kind: self.tool_kind,
                    tools: cell.tools,
                    t_s: cell.now_s(),
                    dropped_samples: self.out.dropped.load(Ordering::Relaxed),
                    true_flange: cell.truth.as_ref().map(|t| t.true_flange()),
                };
                self.out.send(Event::State(Box::new(snap)));
            }
            Err(e) => {
                let reason = e.to_string();
                let fault = e.is_cell_fault();
                if self.state_error.as_deref() != Some(reason.as_str()) {
                    self.out.send(Event::Error(CellError::RobotSilent(e)));
                    self.state_error = Some(reason);
                }
                if fault {
                    Self::halt(&self.out, cell, "after the robot stopped answering");
                }
            }
        }
    }
}

/// The procedure's context on the runtime thread: events go out through the
/// outbox, STOP and abort come in through the command queue and the signal.
pub(crate) struct ProcCtx<'a> {
    commands: &'a Receiver<(u64, Command)>,
    out: &'a Outbox,
    stop: &'a StopSignal,
    /// Commands finished with (those a procedure consumes count too).
    done: &'a AtomicU64,
    exit: bool,
    /// A disconnect arrived during the procedure: close the cell after it.
    disconnect: bool,
    /// The operator paused the procedure.
    paused: bool,
}

/// What one look at the command queue found.
enum Polled {
    /// Nothing queued.
    Empty,
    /// A command that does not apply now (refused and reported).
    Other,
    /// The operator's answer to a confirmation.
    Answer(bool),
}

impl ProcCtx<'_> {
    /// Look at the next queued command: abort or disconnect end the
    /// procedure; a confirmation answer is returned when one is awaited;
    /// anything else is refused while busy.
    fn poll(&mut self, waiting: bool, timeout: Duration) -> Result<Polled, ProcedureError> {
        if self.stop.is_raised() {
            return Err(ProcedureError::Stopped);
        }
        let next = if timeout.is_zero() {
            self.commands.try_recv().ok()
        } else {
            self.commands.recv_timeout(timeout).ok()
        };
        let Some((_, cmd)) = next else {
            return Ok(Polled::Empty);
        };
        self.done.fetch_add(1, Ordering::SeqCst);
        match cmd {
            Command::Abort => Err(ProcedureError::Aborted),
            Command::Disconnect => {
                self.disconnect = true;
                Err(ProcedureError::Aborted)
            }
            Command::Shutdown => {
                self.exit = true;
                Err(ProcedureError::Aborted)
            }
            Command::Confirm(yes) if waiting => Ok(Polled::Answer(yes)),
            Command::StreamSensor(_) => Ok(Polled::Other),
            Command::Pause | Command::Resume => {
                let pause = matches!(cmd, Command::Pause);
                if pause != self.paused {
                    self.paused = pause;
                    self.out.send(Event::Paused(pause));
                }
                Ok(Polled::Other)
            }
            other => {
                self.out
                    .send(Event::Error(CellError::Busy(format!("{other:?}"))));
                Ok(Polled::Other)
            }
        }
    }
}

impl ProcedureContext for ProcCtx<'_> {
    fn emit(&mut self, event: ProcedureEvent) {
        self.out.send(Event::Procedure(event));
    }

    fn checkpoint(&mut self) -> Result<(), ProcedureError> {
        // Drain what is queued without waiting.
        while !matches!(self.poll(false, Duration::ZERO)?, Polled::Empty) {}
        // Paused: hold here, between two device actions (the robot is at
        // rest), until resumed; STOP, abort and disconnect end the wait.
        while self.paused {
            self.poll(false, Duration::from_millis(10))?;
        }
        Ok(())
    }

    fn confirm(&mut self, request: ConfirmRequest) -> Result<(), ProcedureError> {
        let message = request.message.clone();
        self.out.send(Event::AwaitingConfirmation(request));
        loop {
            match self.poll(true, Duration::from_millis(10))? {
                Polled::Answer(true) => return Ok(()),
                Polled::Answer(false) => return Err(ProcedureError::Declined(message)),
                Polled::Empty | Polled::Other => {}
            }
        }
    }
}
