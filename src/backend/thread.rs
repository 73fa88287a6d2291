//! The backend thread: it owns the cell (simulator or hardware), takes
//! [`Command`]s on a bounded channel and sends [`Event`]s back, waking the GUI
//! after each batch. The GUI never blocks on the cell, and the backend never
//! blocks on the GUI: samples (sensor stream, state snapshots, live readings)
//! travel on a bounded lossy channel whose drops are counted; everything else
//! (results, errors, taught locations, log lines) on a reliable one.
//!
//! STOP pre-empts everything: [`Backend::stop`] raises the cell's
//! [`StopSignal`] at once — devices poll it while they move, so it reaches
//! the robot before any queued work — and every motion command queued before
//! it is discarded. A running procedure ends at its next checkpoint.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::Serialize;

use super::cell::{Cell, CellLayout, CellMode, CellTools, StopSignal, ToolKind};
use super::center::{CenterParams, Centered, center_on_seam};
use super::devices::{MotionKind, MoveRequest, RobotState, SeamReading};
use super::focus::{FocusParams, FocusReport, calibrate_focus};
use super::procedure::{
    ConfirmRequest, ProcedureContext, ProcedureError, ProcedureEvent, run_safely,
};
use super::serial::{SerialConfig, open_serial_cell};
use super::tcp::{TcpParams, TcpReport, calibrate_tcp};
use super::teach::{ReplayParams, ReplayReport, TeachParams, TeachReport, replay, teach};
use crate::geometry::Location;
use crate::sim::{Scenario, SimCell, TimeMode};

/// Capacity of the command channel.
pub const COMMAND_CAPACITY: usize = 256;
/// Capacity of the lossy sample channel (about 5 s of a 200 Hz stream).
pub const SAMPLE_CAPACITY: usize = 1024;
/// How often a state snapshot is sent while idle.
const STATE_PERIOD: Duration = Duration::from_millis(50);
/// The sensor stream's period (200 Hz).
const SENSOR_PERIOD: Duration = Duration::from_millis(5);

/// Which cell to connect to.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum CellConfig {
    /// The built-in simulator on a scenario.
    Simulator {
        /// The scenario.
        scenario: Box<Scenario>,
        /// Virtual (instant) or real time.
        time: TimeMode,
    },
    /// The real cell over serial lines (or `seampilot sim-device`): the
    /// controller's port and baud rate, the beam analyzer's if it has its
    /// own line, and the cell's description (model, limits, tools, layout).
    Serial(Box<SerialConfig>),
}

/// The frame a jog moves in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum JogFrame {
    /// World axes, rotations about the TCP.
    World,
    /// The active tool's axes.
    Tool,
}

/// A procedure to run.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum ProcedureRequest {
    /// Servo the active tool's TCP onto the seam.
    CenterOnSeam(CenterParams),
    /// Calibrate the seam sensor's TCP on the calibration plates.
    CalibrateTcp(Box<TcpParams>),
    /// Calibrate the laser focus with the beam analyzer.
    CalibrateFocus(Box<FocusParams>),
    /// Teach the seam under the sensor (paper §4).
    Teach(Box<TeachParams>),
    /// Replay a taught path and judge it (Fig. 6b).
    Replay(Box<ReplayParams>),
}

impl ProcedureRequest {
    /// A short name for logs and the GUI.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::CenterOnSeam(_) => "center on seam",
            Self::CalibrateTcp(_) => "sensor TCP calibration",
            Self::CalibrateFocus(_) => "laser-focus calibration",
            Self::Teach(_) => "seam teaching",
            Self::Replay(_) => "replay",
        }
    }
}

/// What a procedure produced.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub enum ProcedureOutcome {
    /// Center on seam.
    Centered(Centered),
    /// Sensor TCP calibration.
    Tcp(Box<TcpReport>),
    /// Laser-focus calibration.
    Focus(Box<FocusReport>),
    /// Seam teaching.
    Teach(Box<TeachReport>),
    /// Replay.
    Replay(Box<ReplayReport>),
}

/// What the GUI (or a CLI command) asks of the backend.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum Command {
    /// Open a cell (closing the current one).
    Connect(CellConfig),
    /// Close the cell.
    Disconnect,
    /// Move one axis by `step` (mm for axes 0–2, degrees for 3–5).
    Jog {
        /// World or tool axes.
        frame: JogFrame,
        /// 0 = x, 1 = y, 2 = z, 3 = rx, 4 = ry, 5 = rz.
        axis: usize,
        /// Step (mm or deg), signed.
        step: f64,
        /// TCP speed (mm/s).
        speed_mm_s: f64,
    },
    /// Move the TCP to a location.
    MoveTo {
        /// Target (world).
        target: Location,
        /// TCP speed (mm/s).
        speed_mm_s: f64,
        /// Straight line or joint-interpolated.
        kind: MotionKind,
    },
    /// Make a tool active on the robot.
    SelectTool(ToolKind),
    /// Change a tool definition (e.g. accept a calibration).
    SetTool {
        /// Which tool.
        kind: ToolKind,
        /// The new definition (flange : tool).
        tool: Location,
    },
    /// Run a procedure.
    Start(ProcedureRequest),
    /// Answer the procedure's confirmation request.
    Confirm(bool),
    /// Abort the running procedure (the cell halts).
    Abort,
    /// Hold the running procedure at its next step boundary: the current
    /// device action (a move, a reading) finishes, then nothing more runs
    /// until [`Command::Resume`]. STOP and abort still end it at once.
    Pause,
    /// Go on with a paused procedure.
    Resume,
    /// Start or stop the live sensor stream.
    StreamSensor(bool),
    /// End the backend thread.
    Shutdown,
}

impl Command {
    /// Commands that move the robot: discarded when a STOP overtakes them.
    fn moves(&self) -> bool {
        matches!(
            self,
            Self::Jog { .. } | Self::MoveTo { .. } | Self::Start(_)
        )
    }
}

/// A snapshot of the cell for the GUI.
#[derive(Clone, Debug, Serialize)]
pub struct Snapshot {
    /// The controller's state (location, joints, tool, status).
    pub robot: RobotState,
    /// Which tool is active.
    pub tool_kind: ToolKind,
    /// The tool table.
    pub tools: CellTools,
    /// The cell's clock (s).
    pub t_s: f64,
    /// Samples dropped so far because the GUI was slow.
    pub dropped_samples: u64,
    /// Flange location where it really is, when simulated (for the 3-D view).
    pub true_flange: Option<Location>,
}

/// Severity of a log line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Level {
    /// Information.
    Info,
    /// Something the operator should notice.
    Warning,
    /// A failure.
    Error,
}

/// What is known about a freshly opened cell.
#[derive(Clone, Debug)]
pub struct Connection {
    /// Simulator or hardware.
    pub mode: CellMode,
    /// Operator hints.
    pub layout: CellLayout,
    /// The tool table.
    pub tools: CellTools,
    /// The robot's kinematic model (the pre-flight check in the wizards).
    pub model: crate::geometry::RobotModel,
    /// The scenario, when simulated (for the 3-D view).
    pub scenario: Option<Arc<Scenario>>,
    /// The simulator itself, when simulated: tests and fault injection read
    /// its world (e.g. the laser's pulse count). The GUI never drives a
    /// device through it; commands go through the backend.
    pub sim: Option<SimCell>,
}

/// What the backend tells the GUI.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum Event {
    /// A cell is open.
    Connected(Box<Connection>),
    /// The cell is closed (with the reason if it was not asked for).
    Disconnected {
        /// Why, if it failed.
        reason: Option<String>,
    },
    /// A state snapshot (lossy).
    State(Box<Snapshot>),
    /// A live sensor reading (lossy).
    Sensor(SeamReading),
    /// A procedure began.
    Started {
        /// Its name.
        name: &'static str,
    },
    /// An event of the running procedure (readings and progress are lossy).
    Procedure(ProcedureEvent),
    /// The procedure waits for the operator.
    AwaitingConfirmation(ConfirmRequest),
    /// A procedure ended.
    Finished {
        /// Its name.
        name: &'static str,
        /// The outcome, or why it failed.
        result: Result<Box<ProcedureOutcome>, ProcedureError>,
    },
    /// STOP was executed: the cell is halted.
    Stopped {
        /// From the operator's press to the halt command issued to the devices.
        latency: Duration,
    },
    /// A command failed.
    Error(String),
    /// The running procedure is held (true) or goes on again (false).
    Paused(bool),
    /// A line for the log.
    Log {
        /// Severity.
        level: Level,
        /// Text.
        message: String,
    },
}

impl Event {
    fn lossy(&self) -> bool {
        matches!(
            self,
            Self::State(_)
                | Self::Sensor(_)
                | Self::Procedure(ProcedureEvent::Reading { .. } | ProcedureEvent::Progress { .. })
        )
    }
}

/// The GUI's handle on the backend thread.
pub struct Backend {
    commands: SyncSender<(u64, Command)>,
    samples: Receiver<Event>,
    reliable: Receiver<Event>,
    stop: StopSignal,
    stop_generation: Arc<AtomicU64>,
    stop_pressed: Arc<std::sync::Mutex<Option<Instant>>>,
    dropped: Arc<AtomicU64>,
    /// Commands accepted by [`Backend::send`].
    sent: AtomicU64,
    /// Commands the worker has finished with (run, refused or discarded).
    done: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Backend").finish_non_exhaustive()
    }
}

/// The backend thread is gone (it panicked or was shut down).
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("the backend thread is not running")]
pub struct BackendGone;

impl Backend {
    /// Start the backend thread with no cell; `wake` is called after events
    /// are sent (the GUI passes `ctx.request_repaint`).
    #[must_use]
    pub fn spawn(wake: Box<dyn Fn() + Send>) -> Self {
        Self::spawn_inner(None, wake)
    }

    /// Start the backend thread on an already opened cell (the CLI's way).
    #[must_use]
    pub fn spawn_with_cell(
        cell: Cell,
        scenario: Option<Arc<Scenario>>,
        wake: Box<dyn Fn() + Send>,
    ) -> Self {
        Self::spawn_inner(Some((cell, scenario)), wake)
    }

    fn spawn_inner(
        cell: Option<(Cell, Option<Arc<Scenario>>)>,
        wake: Box<dyn Fn() + Send>,
    ) -> Self {
        let (ctx, crx) = mpsc::sync_channel(COMMAND_CAPACITY);
        let (stx, srx) = mpsc::sync_channel(SAMPLE_CAPACITY);
        let (rtx, rrx) = mpsc::channel();
        let stop = cell
            .as_ref()
            .map_or_else(StopSignal::new, |c| c.0.stop.clone());
        let stop_generation = Arc::new(AtomicU64::new(0));
        let stop_pressed = Arc::new(std::sync::Mutex::new(None));
        let dropped = Arc::new(AtomicU64::new(0));
        let done = Arc::new(AtomicU64::new(0));
        let mut worker = Worker {
            commands: crx,
            out: Outbox {
                samples: stx,
                reliable: rtx,
                dropped: Arc::clone(&dropped),
                wake,
            },
            stop: stop.clone(),
            stop_generation: Arc::clone(&stop_generation),
            handled_generation: 0,
            stop_pressed: Arc::clone(&stop_pressed),
            done: Arc::clone(&done),
            cell: None,
            scenario: None,
            tool_kind: ToolKind::Sensor,
            streaming: true,
            last_state: Instant::now(),
            last_sample: Instant::now(),
            state_error: None,
        };
        let thread = std::thread::Builder::new()
            .name("seampilot-backend".into())
            .spawn(move || {
                if let Some((cell, scenario)) = cell {
                    worker.attach(cell, scenario, None);
                }
                worker.run();
            })
            .ok();
        Self {
            commands: ctx,
            samples: srx,
            reliable: rrx,
            stop,
            stop_generation,
            stop_pressed,
            dropped,
            sent: AtomicU64::new(0),
            done,
            thread,
        }
    }

    /// Send a command. Never blocks: a full queue is an error (the operator
    /// is told; STOP does not need the queue).
    ///
    /// # Errors
    /// The queue is full or the thread is gone.
    pub fn send(&self, cmd: Command) -> Result<(), BackendGone> {
        let generation = self.stop_generation.load(Ordering::SeqCst);
        match self.commands.try_send((generation, cmd)) {
            Ok(()) => {
                self.sent.fetch_add(1, Ordering::SeqCst);
                Ok(())
            }
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => Err(BackendGone),
        }
    }

    /// STOP: raise the stop signal now (devices see it at once), and discard
    /// every motion command queued before it.
    pub fn stop(&self) {
        self.stop.raise();
        if let Ok(mut p) = self.stop_pressed.lock() {
            p.get_or_insert_with(Instant::now);
        }
        self.stop_generation.fetch_add(1, Ordering::SeqCst);
    }

    /// The next event, if any: reliable events first.
    #[must_use]
    pub fn try_recv(&self) -> Option<Event> {
        self.reliable
            .try_recv()
            .ok()
            .or_else(|| self.samples.try_recv().ok())
    }

    /// Wait up to `timeout` for the next event.
    #[must_use]
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Event> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(e) = self.try_recv() {
                return Some(e);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Samples dropped so far because they were not drained in time.
    #[must_use]
    pub fn dropped_samples(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Commands sent and not yet finished with (queued or running). A jog
    /// counts until its move has ended and the state snapshot after it is
    /// sent; a command discarded by STOP or refused while busy counts as
    /// finished. The GUI paces hold-to-jog with it.
    #[must_use]
    pub fn pending_commands(&self) -> u64 {
        let sent = self.sent.load(Ordering::SeqCst);
        sent.saturating_sub(self.done.load(Ordering::SeqCst))
    }

    /// Is the thread still running?
    #[must_use]
    pub fn is_alive(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl Drop for Backend {
    fn drop(&mut self) {
        self.stop.raise();
        let _ = self.commands.try_send((u64::MAX, Command::Shutdown));
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct Outbox {
    samples: SyncSender<Event>,
    reliable: mpsc::Sender<Event>,
    dropped: Arc<AtomicU64>,
    wake: Box<dyn Fn() + Send>,
}

impl Outbox {
    fn send(&self, e: Event) {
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

struct Worker {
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

/// How the main loop should go on after a command.
enum Flow {
    Continue,
    Exit,
}

impl Worker {
    fn run(&mut self) {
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
            let _ = cell.halt();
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
        if let Some(Err(e)) = halted {
            self.out.send(Event::Error(format!("STOP: {e}")));
        }
        self.out.send(Event::Stopped {
            latency: pressed.elapsed(),
        });
        self.handled_generation = generation;
        self.stop.clear();
    }

    fn attach(&mut self, mut cell: Cell, scenario: Option<Arc<Scenario>>, sim: Option<SimCell>) {
        // One stop signal for the handle and the devices.
        cell.stop = self.stop.clone();
        self.tool_kind = ToolKind::Sensor;
        if let Err(e) = cell.use_tool(self.tool_kind) {
            self.out
                .send(Event::Error(format!("selecting the sensor tool: {e}")));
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
                    let _ = old.halt();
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
                    self.out.send(Event::Error("no cell is connected".into()));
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
    ) -> Result<(), String> {
        match cmd {
            Command::Jog {
                frame,
                axis,
                step,
                speed_mm_s,
            } => {
                let state = cell.robot.state().map_err(|e| format!("jog: {e}"))?;
                let target = jog_target(&state.tcp, frame, axis, step)
                    .ok_or_else(|| format!("jog: no axis {axis}"))?;
                cell.robot
                    .move_to(&MoveRequest::operator(
                        target,
                        speed_mm_s,
                        MotionKind::Linear,
                    ))
                    .map_err(|e| format!("jog: {e}"))?;
            }
            Command::MoveTo {
                target,
                speed_mm_s,
                kind,
            } => {
                let req = crate::backend::motion::operator_move(cell, target, speed_mm_s, kind);
                cell.robot
                    .move_to(&req)
                    .map_err(|e| format!("move to {target}: {e}"))?;
            }
            Command::SelectTool(kind) => {
                cell.use_tool(kind)
                    .map_err(|e| format!("select tool: {e}"))?;
                *tool_kind = kind;
            }
            Command::SetTool { kind, tool } => {
                match kind {
                    ToolKind::Sensor => cell.tools.sensor = tool,
                    ToolKind::Laser => cell.tools.laser = tool,
                }
                if kind == *tool_kind {
                    cell.use_tool(kind).map_err(|e| format!("set tool: {e}"))?;
                }
                ctx.out
                    .log(Level::Info, format!("{kind:?} tool set to {tool}"));
            }
            Command::Start(request) => {
                let name = request.name();
                ctx.out.send(Event::Started { name });
                let result = run_procedure(cell, ctx, &request);
                // The active tool may have changed; restore the one the operator chose.
                let _ = cell.use_tool(*tool_kind);
                ctx.out.send(Event::Finished {
                    name,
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
                    self.out
                        .send(Event::Error(format!("sensor stream stopped: {e}")));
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
                let reason = format!("the robot does not answer: {e}");
                if self.state_error.as_deref() != Some(reason.as_str()) {
                    self.out.send(Event::Error(reason.clone()));
                    self.state_error = Some(reason);
                }
                if e.is_cell_fault() {
                    let _ = cell.halt();
                }
            }
        }
    }
}

/// Run a procedure request on the cell.
///
/// # Errors
/// The procedure's error; the cell is halted first.
pub fn run_procedure(
    cell: &mut Cell,
    ctx: &mut dyn ProcedureContext,
    request: &ProcedureRequest,
) -> Result<ProcedureOutcome, ProcedureError> {
    match request {
        ProcedureRequest::CenterOnSeam(p) => {
            run_safely(cell, ctx, |cell, ctx| center_on_seam(cell, ctx, p))
                .map(ProcedureOutcome::Centered)
        }
        // Both calibrations halt the cell on failure themselves (run_safely inside).
        ProcedureRequest::CalibrateTcp(p) => {
            calibrate_tcp(cell, ctx, p).map(|r| ProcedureOutcome::Tcp(Box::new(r)))
        }
        ProcedureRequest::CalibrateFocus(p) => {
            calibrate_focus(cell, ctx, p).map(|r| ProcedureOutcome::Focus(Box::new(r)))
        }
        ProcedureRequest::Teach(p) => run_safely(cell, ctx, |cell, ctx| teach(cell, ctx, p))
            .map(|r| ProcedureOutcome::Teach(Box::new(r))),
        ProcedureRequest::Replay(p) => run_safely(cell, ctx, |cell, ctx| replay(cell, ctx, p))
            .map(|r| ProcedureOutcome::Replay(Box::new(r))),
    }
}

/// The target of a jog: world axes translate in the world and rotate about
/// the TCP's position; tool axes translate and rotate in the tool frame.
#[must_use]
pub fn jog_target(tcp: &Location, frame: JogFrame, axis: usize, step: f64) -> Option<Location> {
    let delta = match axis {
        0 => Location::translation(step, 0.0, 0.0),
        1 => Location::translation(0.0, step, 0.0),
        2 => Location::translation(0.0, 0.0, step),
        3 => Location::rx(step),
        4 => Location::ry(step),
        5 => Location::rz(step),
        _ => return None,
    };
    Some(match frame {
        JogFrame::Tool => *tcp * delta,
        JogFrame::World if axis < 3 => {
            let d = delta.position();
            tcp.shift(d.x, d.y, d.z)
        }
        JogFrame::World => Location::from_parts(tcp.position(), delta.rotation() * tcp.rotation()),
    })
}

/// The procedure's context on the backend thread: events go out through the
/// outbox, STOP and abort come in through the command queue and the signal.
struct ProcCtx<'a> {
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
                self.out.send(Event::Error(format!(
                    "busy: a procedure is running; {other:?} was refused"
                )));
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
