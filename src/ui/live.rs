//! The GUI's picture of the cell, built from the backend's events: the
//! connection, the latest state snapshot, the sensor history, the running
//! procedure and the log. Nothing here persists; it is rebuilt from the cell
//! on every connection.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use super::decimate::MinMaxSeries;
use crate::backend::cell::{CellMode, CellTools};
use crate::backend::devices::{RobotStatus, SeamReading};
use crate::backend::procedure::{ConfirmRequest, ProcedureError, ProcedureEvent};
use crate::geometry::RobotModel;
use crate::runtime::{Connection, Event, Level, ProcedureKind, ProcedureOutcome, Snapshot};
use crate::sim::Scenario;

/// Sensor samples kept per series: two hours at 200 Hz.
pub const SENSOR_HISTORY_LIMIT: usize = 2 * 3600 * 200;

/// Where log time stamps come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeSource {
    /// The system clock.
    System,
    /// A fixed start (s since 1970) plus the cell's clock: deterministic
    /// renders on a virtual-time simulator.
    Fixed {
        /// Seconds since 1970 at cell time 0.
        start_unix_s: f64,
    },
}

impl TimeSource {
    /// Now, in seconds since 1970, given the cell's latest time.
    #[must_use]
    pub fn now(&self, cell_t_s: f64) -> f64 {
        match self {
            Self::System => SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64()),
            Self::Fixed { start_unix_s } => start_unix_s + cell_t_s,
        }
    }
}

/// Who a log line comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The operator's own actions.
    Operator,
    /// The backend and the cell.
    Cell,
    /// A running procedure.
    Procedure,
}

impl Source {
    /// A short name for the log table.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Operator => "operator",
            Self::Cell => "cell",
            Self::Procedure => "procedure",
        }
    }
}

/// One line of the log.
#[derive(Clone, Debug, PartialEq)]
pub struct LogEntry {
    /// When (s since 1970).
    pub unix_s: f64,
    /// Severity.
    pub level: Level,
    /// Who.
    pub source: Source,
    /// What.
    pub message: String,
}

/// The state of the link to the cell.
#[derive(Clone, Debug)]
pub enum Link {
    /// No cell (with the reason if it was not asked for).
    Disconnected {
        /// Why, if it failed.
        reason: Option<String>,
    },
    /// A connect command is on its way.
    Connecting {
        /// What is being opened.
        what: String,
    },
    /// A cell is open.
    Connected(Box<Connection>),
}

/// The live sensor readings.
#[derive(Debug)]
pub struct SensorHistory {
    /// ys (mm) against the cell's time (s).
    pub ys: MinMaxSeries,
    /// zs (mm).
    pub zs: MinMaxSeries,
    /// ρs (deg).
    pub rho: MinMaxSeries,
    /// The latest reading.
    pub last: Option<SeamReading>,
    /// Readings received.
    pub readings: u64,
    /// *Seam lost* readings received.
    pub lost: u64,
    /// Time stamps of the last second of readings, for the rate.
    recent: VecDeque<f64>,
}

impl Default for SensorHistory {
    fn default() -> Self {
        Self {
            ys: MinMaxSeries::with_limit(SENSOR_HISTORY_LIMIT),
            zs: MinMaxSeries::with_limit(SENSOR_HISTORY_LIMIT),
            rho: MinMaxSeries::with_limit(SENSOR_HISTORY_LIMIT),
            last: None,
            readings: 0,
            lost: 0,
            recent: VecDeque::new(),
        }
    }
}

impl SensorHistory {
    /// Add a reading.
    pub fn push(&mut self, r: SeamReading) {
        self.readings += 1;
        match r.point {
            Some(p) if r.is_valid() => {
                self.ys.push(r.t_s, p.ys_mm);
                self.zs.push(r.t_s, p.zs_mm);
                self.rho.push(r.t_s, p.rho_deg);
            }
            _ => self.lost += 1,
        }
        self.recent.push_back(r.t_s);
        while self.recent.front().is_some_and(|&t| t < r.t_s - 1.0) {
            self.recent.pop_front();
        }
        self.last = Some(r);
    }

    /// Readings per second of cell time over the last second.
    #[must_use]
    pub fn rate_hz(&self) -> f64 {
        match (self.recent.front(), self.recent.back()) {
            (Some(a), Some(b)) if b - a > 0.2 => (self.recent.len() - 1) as f64 / (b - a),
            _ => 0.0,
        }
    }

    /// The newest time stamp (s).
    #[must_use]
    pub fn latest_t_s(&self) -> Option<f64> {
        self.last.map(|r| r.t_s)
    }

    /// Forget everything.
    pub fn clear(&mut self) {
        *self = Self::default();
    }
}

/// A procedure that runs or ran.
#[derive(Clone, Debug)]
pub struct ProcedureRun {
    /// Which procedure.
    pub kind: ProcedureKind,
    /// Still running?
    pub running: bool,
    /// The current step (index, total, name).
    pub step: Option<(usize, usize, String)>,
    /// The latest progress (fraction, message).
    pub progress: Option<(f64, String)>,
    /// A confirmation the procedure waits for.
    pub awaiting: Option<ConfirmRequest>,
    /// Held by the operator's pause (at a step boundary, the robot at rest).
    pub paused: bool,
    /// Every event of the run, in order (for the panels' plots).
    pub events: Vec<ProcedureEvent>,
    /// How it ended.
    pub result: Option<Result<Box<ProcedureOutcome>, ProcedureError>>,
}

/// A procedure run's outcome, as the live state keeps it.
pub type RunResult = Result<Box<ProcedureOutcome>, ProcedureError>;

/// Everything the GUI knows about the cell now.
#[derive(Debug)]
pub struct LiveState {
    /// The link.
    pub link: Link,
    /// The tool table when the cell was opened (the assumed tools).
    pub assumed_tools: Option<CellTools>,
    /// The latest state snapshot.
    pub snapshot: Option<Box<Snapshot>>,
    /// The sensor stream.
    pub sensor: SensorHistory,
    /// The current or last procedure.
    pub procedure: Option<ProcedureRun>,
    /// The log.
    pub log: Vec<LogEntry>,
    /// The last STOP: when (s since 1970) and its latency.
    pub last_stop: Option<(f64, Duration)>,
    /// A connection error to show on the connection panel.
    pub connect_error: Option<String>,
    /// Errors logged since the operator last looked at the log.
    pub unread_errors: usize,
    /// Where time stamps come from.
    pub time: TimeSource,
    /// The next `Stopped` event ends a hold-to-jog, not an operator's STOP.
    pub expect_jog_release: bool,
    /// Procedures started since the application began (tells one run from the next).
    pub runs: u64,
}

impl LiveState {
    /// Nothing known yet.
    #[must_use]
    pub fn new(time: TimeSource) -> Self {
        Self {
            link: Link::Disconnected { reason: None },
            assumed_tools: None,
            snapshot: None,
            sensor: SensorHistory::default(),
            procedure: None,
            log: Vec::new(),
            last_stop: None,
            connect_error: None,
            unread_errors: 0,
            time,
            expect_jog_release: false,
            runs: 0,
        }
    }

    /// Now (s since 1970).
    #[must_use]
    pub fn now(&self) -> f64 {
        self.time.now(self.snapshot.as_ref().map_or(0.0, |s| s.t_s))
    }

    /// Add a log line.
    pub fn log(&mut self, level: Level, source: Source, message: impl Into<String>) {
        if level == Level::Error {
            self.unread_errors += 1;
        }
        let unix_s = self.now();
        self.log.push(LogEntry {
            unix_s,
            level,
            source,
            message: message.into(),
        });
    }

    /// The open connection, if any.
    #[must_use]
    pub fn connection(&self) -> Option<&Connection> {
        match &self.link {
            Link::Connected(c) => Some(c),
            _ => None,
        }
    }

    /// The simulator's scenario, if the cell is simulated.
    #[must_use]
    pub fn scenario(&self) -> Option<&Arc<Scenario>> {
        self.connection().and_then(|c| c.scenario.as_ref())
    }

    /// The robot model the controller computes with (the RX90 when unknown).
    #[must_use]
    pub fn model(&self) -> RobotModel {
        self.scenario()
            .map_or_else(RobotModel::rx90, |s| s.robot.model.clone())
    }

    /// The guard's Cartesian speed limit (mm/s).
    #[must_use]
    pub fn speed_limit_mm_s(&self) -> f64 {
        self.scenario().map_or_else(
            || crate::backend::guard::SafetyLimits::default().max_speed_mm_s,
            |s| s.safety.max_speed_mm_s,
        )
    }

    /// The controller's status flags, when connected and known.
    #[must_use]
    pub fn status(&self) -> Option<&RobotStatus> {
        self.connection()?;
        self.snapshot.as_ref().map(|s| &s.robot.status)
    }

    /// Is a procedure running?
    #[must_use]
    pub fn busy(&self) -> bool {
        self.procedure.as_ref().is_some_and(|p| p.running)
    }

    /// When the last STOP was executed (s since 1970), if ever.
    #[must_use]
    pub fn last_stop_time(&self) -> Option<f64> {
        self.last_stop.map(|(t, _)| t)
    }

    /// May the operator move the robot now? `Err` says why not.
    pub fn can_jog(&self) -> Result<(), &'static str> {
        if self.connection().is_none() {
            return Err("not connected");
        }
        if self.busy() {
            return Err("a procedure is running");
        }
        match self.status() {
            None => Err("waiting for the controller"),
            Some(s) if s.estop => Err("emergency stop pressed"),
            Some(s) if s.fault.is_some() => Err("controller fault"),
            Some(s) if !s.enabled => Err("robot not enabled"),
            Some(_) => Ok(()),
        }
    }

    /// A short description of the cell for the top bar.
    #[must_use]
    pub fn mode_text(&self) -> String {
        match self.connection().map(|c| &c.mode) {
            Some(CellMode::Simulator { scenario }) => format!("Simulator · {scenario}"),
            Some(CellMode::Hardware { port }) => format!("Hardware · {port}"),
            None => "No cell".to_owned(),
        }
    }

    /// Apply one backend event.
    pub fn apply(&mut self, event: Event) {
        match event {
            Event::Connected(c) => {
                self.assumed_tools = Some(c.tools);
                self.link = Link::Connected(c);
                self.snapshot = None;
                self.sensor.clear();
                self.procedure = None;
                self.connect_error = None;
            }
            Event::Disconnected { reason } => {
                match &reason {
                    Some(r) => {
                        self.log(Level::Error, Source::Cell, format!("disconnected: {r}"));
                        self.connect_error = Some(r.clone());
                    }
                    None => self.log(Level::Info, Source::Cell, "disconnected"),
                }
                self.link = Link::Disconnected { reason };
                self.snapshot = None;
            }
            Event::State(s) => self.snapshot = Some(s),
            Event::Sensor(r) => self.sensor.push(r),
            Event::Started { kind } => {
                self.runs += 1;
                self.log(Level::Info, Source::Procedure, format!("{kind}: started"));
                self.procedure = Some(ProcedureRun {
                    kind,
                    running: true,
                    step: None,
                    progress: None,
                    awaiting: None,
                    paused: false,
                    events: Vec::new(),
                    result: None,
                });
            }
            Event::Procedure(e) => self.procedure_event(e),
            Event::AwaitingConfirmation(req) => {
                self.log(
                    Level::Info,
                    Source::Procedure,
                    format!("waiting for the operator: {}", req.message),
                );
                if let Some(p) = &mut self.procedure {
                    p.awaiting = Some(req);
                }
            }
            Event::Finished { kind, result } => {
                match &result {
                    Ok(_) => self.log(Level::Info, Source::Procedure, format!("{kind}: done")),
                    Err(e) => self.log(
                        Level::Error,
                        Source::Procedure,
                        format!("{kind}: failed: {e}"),
                    ),
                }
                if let Some(p) = &mut self.procedure {
                    p.running = false;
                    p.awaiting = None;
                    p.paused = false;
                    p.result = Some(result);
                }
            }
            Event::Stopped { latency } => {
                let ms = latency.as_secs_f64() * 1e3;
                if std::mem::take(&mut self.expect_jog_release) {
                    self.log(
                        Level::Info,
                        Source::Cell,
                        format!("jog released: robot halted ({ms:.1} ms)"),
                    );
                } else {
                    self.log(
                        Level::Warning,
                        Source::Cell,
                        format!("STOP executed: cell halted {ms:.1} ms after the press"),
                    );
                    self.last_stop = Some((self.now(), latency));
                }
            }
            Event::Paused(paused) => {
                if let Some(p) = self.procedure.as_mut().filter(|p| p.running) {
                    p.paused = paused;
                    let what = if paused {
                        "paused: holding at the next step, the robot at rest"
                    } else {
                        "resumed"
                    };
                    let message = format!("{}: {what}", p.kind);
                    self.log(Level::Info, Source::Procedure, message);
                }
            }
            Event::Error(error) => self.log(Level::Error, Source::Cell, error.to_string()),
            Event::Log { level, message } => self.log(level, Source::Cell, message),
        }
    }

    fn procedure_event(&mut self, e: ProcedureEvent) {
        let line = match &e {
            ProcedureEvent::Step { index, total, name } => {
                Some(format!("step {index}/{total}: {name}"))
            }
            ProcedureEvent::Log { message } => Some(message.clone()),
            ProcedureEvent::Iteration { index, v_um } => Some(format!(
                "iteration {index}: V = ({:.1}, {:.1}, {:.1}) µm",
                v_um[0], v_um[1], v_um[2]
            )),
            ProcedureEvent::CausticFit { orientation, fit } => Some(format!(
                "caustic {orientation}: z0 = {:.3} mm, d0 = {:.0} µm, M² = {:.2}",
                fit.z0_mm, fit.d0_um, fit.m2
            )),
            _ => None,
        };
        if let Some(line) = line {
            self.log(Level::Info, Source::Procedure, line);
        }
        let Some(p) = &mut self.procedure else {
            return;
        };
        // A procedure sends nothing while it waits, so an event after the
        // question means it was answered — but only an event of the reliable
        // channel says so: readings and progress travel on the lossy one and
        // can arrive after a question that was sent after them.
        if !matches!(
            e,
            ProcedureEvent::Confirm(_)
                | ProcedureEvent::Reading { .. }
                | ProcedureEvent::Progress { .. }
        ) {
            p.awaiting = None;
        }
        match &e {
            ProcedureEvent::Step { index, total, name } => {
                p.step = Some((*index, *total, name.clone()));
            }
            ProcedureEvent::Progress { fraction, message } => {
                p.progress = Some((*fraction, message.clone()));
            }
            ProcedureEvent::Confirm(req) => p.awaiting = Some(req.clone()),
            _ => {}
        }
        p.events.push(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::devices::SeamPoint;

    #[test]
    fn sensor_history_counts_lost_readings_and_measures_the_rate() {
        let mut h = SensorHistory::default();
        for i in 0..400 {
            let t = f64::from(i) * 0.005;
            if i % 4 == 0 {
                h.push(SeamReading::lost(t));
            } else {
                h.push(SeamReading::valid(
                    t,
                    SeamPoint {
                        xs_mm: 0.0,
                        ys_mm: 0.1,
                        zs_mm: -0.2,
                        rho_deg: 1.0,
                    },
                ));
            }
        }
        assert_eq!(h.readings, 400);
        assert_eq!(h.lost, 100);
        assert_eq!(h.ys.len(), 300);
        assert!((h.rate_hz() - 200.0).abs() < 1.0, "{}", h.rate_hz());
    }

    #[test]
    fn a_confirmation_is_cleared_once_the_procedure_moves_on() {
        use crate::backend::procedure::{ConfirmKind, ConfirmRequest};
        let mut live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
        live.apply(Event::Started {
            kind: ProcedureKind::CenterOnSeam,
        });
        live.apply(Event::AwaitingConfirmation(ConfirmRequest {
            kind: ConfirmKind::Positioned,
            message: "over the plates?".into(),
        }));
        let p = live.procedure.as_ref().expect("running");
        assert_eq!(
            p.awaiting.as_ref().map(|r| r.kind),
            Some(ConfirmKind::Positioned)
        );
        live.apply(Event::Procedure(ProcedureEvent::Step {
            index: 2,
            total: 3,
            name: "measure".into(),
        }));
        let p = live.procedure.as_ref().expect("running");
        assert!(p.awaiting.is_none());
        assert_eq!(p.step.as_ref().map(|s| s.0), Some(2));
        assert_eq!(p.events.len(), 1);
    }

    #[test]
    fn a_jog_release_is_not_logged_as_an_operator_stop() {
        let mut live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
        live.expect_jog_release = true;
        live.apply(Event::Stopped {
            latency: Duration::from_millis(3),
        });
        assert!(live.last_stop.is_none());
        live.apply(Event::Stopped {
            latency: Duration::from_millis(3),
        });
        assert!(live.last_stop.is_some());
        assert_eq!(live.log.len(), 2);
        assert_eq!(live.log[1].level, Level::Warning);
    }
}
