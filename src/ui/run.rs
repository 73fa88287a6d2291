//! The run of a procedure that a panel started, followed from the live
//! state: [`RunTracker`] learns the procedure's kind from the start it sends,
//! takes the run as its own once it begins (not an older run, not another
//! panel's), hands over its events as they arrive and its result once, and
//! keeps a copy when it ends so the panel's result stays on screen whatever
//! runs next. The calibration wizards read it as a [`Phase`]; the teach and
//! replay panels take its events.

use super::actions::Action;
use super::live::{LiveState, ProcedureRun, RunResult};
use super::panel::PanelContext;
use crate::backend::procedure::{ConfirmKind, ConfirmRequest, ProcedureError, ProcedureEvent};
use crate::runtime::{Command, ProcedureKind, ProcedureOutcome, ProcedureRequest};

/// Which procedure run a panel started, and how much of it the panel has
/// taken. A start is given up when another procedure begins instead (it was
/// refused or lost), when the cell is closed before it began, or when STOP
/// was pressed before it began (the backend discards it).
#[derive(Debug, Default)]
pub struct RunTracker {
    /// The kind of the last start sent.
    kind: Option<ProcedureKind>,
    /// `live.runs` when the start was sent: the next run is this panel's.
    requested: Option<u64>,
    /// `live.last_stop_time()` when the start was sent.
    stop_at_request: Option<f64>,
    /// `live.runs` of the run this panel started.
    run: Option<u64>,
    /// Events of that run already taken.
    cursor: usize,
    /// Its result was taken.
    result_taken: bool,
    /// The run as it ended.
    finished: Option<ProcedureRun>,
}

impl RunTracker {
    /// Send `request` and follow its run.
    pub fn start(&mut self, cx: &mut PanelContext<'_>, request: ProcedureRequest) {
        let kind = request.kind();
        cx.act(Action::Send(Command::Start(request)));
        self.request(cx.live, kind);
    }

    /// The panel has just sent a start of `kind` itself: follow its run.
    pub fn request(&mut self, live: &LiveState, kind: ProcedureKind) {
        self.kind = Some(kind);
        self.requested = Some(live.runs);
        self.stop_at_request = live.last_stop_time();
    }

    /// This panel's run in the live state, running or ended.
    fn current<'a>(&self, live: &'a LiveState) -> Option<&'a ProcedureRun> {
        let run = self.run?;
        live.procedure
            .as_ref()
            .filter(|p| live.runs == run && Some(p.kind) == self.kind)
    }

    /// Take the run once it began, give up a start that will not run, and
    /// keep the run once it ended (call once per frame before reading).
    pub fn update(&mut self, live: &LiveState) {
        if let Some(r0) = self.requested {
            if live.runs > r0 {
                self.requested = None;
                // Something else started instead: this start was refused or lost.
                if live
                    .procedure
                    .as_ref()
                    .is_some_and(|p| Some(p.kind) == self.kind)
                {
                    self.run = Some(live.runs);
                    self.cursor = 0;
                    self.result_taken = false;
                    self.finished = None;
                }
            } else if live.connection().is_none()
                || (live.last_stop_time() != self.stop_at_request && !live.busy())
            {
                self.requested = None;
            }
        }
        if self.finished.is_none()
            && let Some(p) = self.current(live).filter(|p| !p.running)
        {
            self.finished = Some(p.clone());
        }
    }

    /// The events of this panel's run not taken yet, and its result the
    /// first time it is there; `None` when the current run is not this
    /// panel's.
    pub fn take<'a>(
        &mut self,
        live: &'a LiveState,
    ) -> Option<(&'a [ProcedureEvent], Option<&'a RunResult>)> {
        self.update(live);
        let p = self.current(live)?;
        let new = p.events.get(self.cursor..).unwrap_or_default();
        self.cursor = p.events.len();
        let result = if self.result_taken {
            None
        } else {
            p.result.as_ref()
        };
        self.result_taken |= result.is_some();
        Some((new, result))
    }

    /// Where the run stands.
    #[must_use]
    pub fn phase<'a>(&'a self, live: &'a LiveState) -> Phase<'a> {
        if let Some(p) = self.current(live).filter(|p| p.running) {
            return match &p.awaiting {
                Some(req) => Phase::Awaiting(p, req),
                None => Phase::Running(p),
            };
        }
        if self.requested.is_some() {
            return Phase::Starting;
        }
        match self.finished.as_ref().map(|p| (p, p.result.as_ref())) {
            Some((p, Some(Ok(o)))) => Phase::Done(p, o),
            Some((p, Some(Err(e)))) => Phase::Failed(p, e),
            _ => Phase::Idle,
        }
    }

    /// A start was sent and its run has not begun.
    #[must_use]
    pub fn waiting(&self) -> bool {
        self.requested.is_some()
    }

    /// This panel's run is under way.
    #[must_use]
    pub fn running(&self, live: &LiveState) -> bool {
        self.current(live).is_some_and(|p| p.running)
    }

    /// A run was started by this panel (running or ended).
    #[must_use]
    pub fn started(&self) -> bool {
        self.run.is_some()
    }

    /// This panel's run has ended.
    #[must_use]
    pub fn finished(&self) -> bool {
        self.finished.is_some()
    }

    /// Forget the last run (and a start still pending).
    pub fn forget(&mut self) {
        self.requested = None;
        self.run = None;
        self.finished = None;
    }
}

/// Where a run that a panel started stands.
#[derive(Clone, Copy, Debug)]
pub enum Phase<'a> {
    /// Nothing started (or forgotten).
    Idle,
    /// Sent; the backend has not started it yet.
    Starting,
    /// Running and waiting for the operator.
    Awaiting(&'a ProcedureRun, &'a ConfirmRequest),
    /// Running.
    Running(&'a ProcedureRun),
    /// Finished with a result.
    Done(&'a ProcedureRun, &'a ProcedureOutcome),
    /// Finished with an error.
    Failed(&'a ProcedureRun, &'a ProcedureError),
}

/// A [`Phase`] without its data, to notice changes between frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseKey {
    /// [`Phase::Idle`].
    Idle,
    /// [`Phase::Starting`].
    Starting,
    /// [`Phase::Awaiting`], with the confirmation's kind.
    Awaiting(ConfirmKind),
    /// [`Phase::Running`], with the procedure's step.
    Running(usize),
    /// [`Phase::Done`].
    Done,
    /// [`Phase::Failed`].
    Failed,
}

impl Phase<'_> {
    /// The run, once there is one.
    #[must_use]
    pub fn run(&self) -> Option<&ProcedureRun> {
        match self {
            Self::Idle | Self::Starting => None,
            Self::Awaiting(r, _) | Self::Running(r) | Self::Done(r, _) | Self::Failed(r, _) => {
                Some(r)
            }
        }
    }

    /// Started and not finished.
    #[must_use]
    pub fn active(&self) -> bool {
        matches!(self, Self::Starting | Self::Awaiting(..) | Self::Running(_))
    }

    /// The key of this phase.
    #[must_use]
    pub fn key(&self) -> PhaseKey {
        match self {
            Self::Idle => PhaseKey::Idle,
            Self::Starting => PhaseKey::Starting,
            Self::Awaiting(_, req) => PhaseKey::Awaiting(req.kind),
            Self::Running(r) => PhaseKey::Running(r.step.as_ref().map_or(0, |s| s.0)),
            Self::Done(..) => PhaseKey::Done,
            Self::Failed(..) => PhaseKey::Failed,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::runtime::Event;
    use crate::ui::live::{Link, TimeSource};

    /// A live state with a simulated cell open (a start is only followed
    /// while a cell is open).
    fn connected() -> LiveState {
        use crate::backend::cell::{CellLayout, CellMode, CellTools};
        use crate::geometry::{Location, RobotModel};
        let mut live = LiveState::new(TimeSource::Fixed { start_unix_s: 0.0 });
        live.link = Link::Connected(Box::new(crate::runtime::Connection {
            mode: CellMode::Simulator {
                scenario: "paper".into(),
            },
            layout: CellLayout::default(),
            tools: CellTools {
                sensor: Location::translation(0.0, 0.0, 250.0),
                laser: Location::translation(0.0, 60.0, 300.0),
            },
            model: RobotModel::rx90(),
            scenario: None,
            sim: None,
        }));
        live
    }

    fn started(kind: ProcedureKind) -> Event {
        Event::Started { kind }
    }

    fn finished(kind: ProcedureKind, e: ProcedureError) -> Event {
        Event::Finished {
            kind,
            result: Err(e),
        }
    }

    #[test]
    fn a_tracker_follows_its_own_run_and_keeps_it_when_another_starts() {
        let mut live = connected();
        let mut t = RunTracker::default();
        assert!(matches!(t.phase(&live), Phase::Idle));
        // An older run of the same kind is not this start's.
        live.apply(started(ProcedureKind::CalibrateTcp));
        live.apply(finished(
            ProcedureKind::CalibrateTcp,
            ProcedureError::Aborted,
        ));
        t.request(&live, ProcedureKind::CalibrateTcp);
        t.update(&live);
        assert!(matches!(t.phase(&live), Phase::Starting));
        assert!(t.waiting() && !t.started());
        live.apply(started(ProcedureKind::CalibrateTcp));
        live.apply(Event::AwaitingConfirmation(ConfirmRequest {
            kind: ConfirmKind::Positioned,
            message: "over the seam?".into(),
        }));
        t.update(&live);
        assert_eq!(
            t.phase(&live).key(),
            PhaseKey::Awaiting(ConfirmKind::Positioned)
        );
        assert!(t.running(&live) && t.started() && !t.waiting());
        live.apply(finished(
            ProcedureKind::CalibrateTcp,
            ProcedureError::Stopped,
        ));
        t.update(&live);
        assert!(matches!(
            t.phase(&live),
            Phase::Failed(_, ProcedureError::Stopped)
        ));
        assert!(t.finished() && !t.running(&live));
        // Another procedure runs: the panel still shows its own result.
        live.apply(started(ProcedureKind::CenterOnSeam));
        t.update(&live);
        assert!(matches!(
            t.phase(&live),
            Phase::Failed(_, ProcedureError::Stopped)
        ));
        t.forget();
        assert!(matches!(t.phase(&live), Phase::Idle));
        assert!(!t.started() && !t.finished());
    }

    #[test]
    fn a_tracker_takes_its_own_runs_events_once_and_its_result_once() {
        let mut live = connected();
        let log = |m: &str| ProcedureEvent::Log { message: m.into() };
        let mut mine = RunTracker::default();
        mine.request(&live, ProcedureKind::Teach);
        live.apply(started(ProcedureKind::Teach));
        live.apply(Event::Procedure(log("a")));
        let (events, result) = mine.take(&live).expect("my run");
        assert_eq!(events.len(), 1);
        assert!(result.is_none() && mine.running(&live) && !mine.waiting());
        // Nothing new: nothing taken twice.
        assert!(mine.take(&live).expect("my run").0.is_empty());
        live.apply(Event::Procedure(log("b")));
        live.apply(finished(ProcedureKind::Teach, ProcedureError::Stopped));
        let (events, result) = mine.take(&live).expect("my run");
        assert_eq!(events.len(), 1);
        assert!(matches!(result, Some(Err(ProcedureError::Stopped))));
        assert!(mine.finished() && !mine.running(&live));
        assert!(mine.take(&live).expect("my run").1.is_none(), "result once");
        // Another panel's run (or one nobody here started) is not mine.
        live.apply(started(ProcedureKind::Replay));
        assert!(mine.take(&live).is_none());
        assert!(RunTracker::default().take(&live).is_none());
    }

    #[test]
    fn a_start_is_given_up_when_another_kind_runs_instead() {
        let mut live = connected();
        let mut t = RunTracker::default();
        t.request(&live, ProcedureKind::CalibrateFocus);
        live.apply(started(ProcedureKind::CenterOnSeam));
        t.update(&live);
        assert!(matches!(t.phase(&live), Phase::Idle));
        assert!(!t.waiting() && !t.started());
        assert!(t.take(&live).is_none(), "the other kind's run is not taken");
    }

    #[test]
    fn a_start_is_given_up_when_the_cell_closes_or_stop_discards_it() {
        let mut live = connected();
        let mut t = RunTracker::default();
        t.request(&live, ProcedureKind::Replay);
        t.update(&live);
        assert!(t.waiting(), "still waiting while nothing happened");
        live.apply(Event::Stopped {
            latency: Duration::from_millis(1),
        });
        t.update(&live);
        assert!(!t.waiting(), "STOP before the run began discards its start");
        t.request(&live, ProcedureKind::Replay);
        live.link = Link::Connecting { what: "x".into() };
        t.update(&live);
        assert!(matches!(t.phase(&live), Phase::Idle), "no cell: lost");
    }
}
