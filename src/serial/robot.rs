//! The robot over the controller line. Queries (`WHERE`, `CHECK`, `TOOL`,
//! `STOP`) are idempotent and retried after a timeout; a motion command is
//! sent exactly once. When its acceptance or its end does not arrive, the
//! driver asks the controller for the last motion it received (`LAST`) and
//! acts on that — it never sends the motion again. While a motion runs,
//! `move_to` looks at the cell's STOP signal every couple of milliseconds and
//! sends STOP itself the moment it is raised. Continuous motion (`PATH`
//! lines and the position reports) is `super::path`.

use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use super::link::{Answer, Link, MotionEvent};
use super::protocol::{LastReply, MotionOutcome, ReplyBody, Request, WhereReply, parse_six};
use crate::backend::devices::{
    DeviceError, MotionKind, MoveReport, MoveRequest, PathReports, PathRequest, Robot, RobotState,
    RobotStatus,
};
use crate::geometry::{Location, RobotModel};

/// The robot arm behind the controller line (wrap it in the safety guard).
#[derive(Debug)]
pub struct SerialRobot {
    pub(super) link: Link,
    model: RobotModel,
    /// The continuous motion in progress (`super::path`).
    pub(super) path: Option<super::path::PathState>,
}

/// What `LAST` says about our motion.
pub(super) enum Resolution {
    /// The controller is running it.
    Running,
    /// It has ended; the samples that arrived before the `LAST` reply may
    /// predate standstill.
    Ended(MotionOutcome, u64),
    /// The controller never received it.
    NotReceived,
}

pub(super) fn pose(l: &Location) -> [f64; 6] {
    l.decompose().to_array()
}

/// The `MOVE` line for a request: a joint move with the planner's joints is
/// a precision point (`MOVE P speed q1 … q6`; the safety guard has checked
/// that they put the TCP at the target), any other `MOVE L|J` to the target.
fn move_request(req: &MoveRequest) -> Request {
    match (req.kind, req.joints) {
        (MotionKind::Joint, Some(joints)) => Request::MovePoint {
            speed_mm_s: req.speed_mm_s,
            joints,
        },
        _ => Request::Move {
            kind: req.kind,
            target: pose(&req.target),
            speed_mm_s: req.speed_mm_s,
        },
    }
}

/// The `CHECK` line for a request, as [`move_request`] chooses.
fn check_request(req: &MoveRequest) -> Request {
    match (req.kind, req.joints) {
        (MotionKind::Joint, Some(joints)) => Request::CheckPoint { joints },
        _ => Request::Check {
            kind: req.kind,
            target: pose(&req.target),
        },
    }
}

impl SerialRobot {
    /// A robot on `link`, computing with `model` (the controller's own
    /// kinematics are authoritative for where it is; the model serves the
    /// safety guard's reachability checks).
    #[must_use]
    pub fn new(link: Link, model: RobotModel) -> Self {
        Self {
            link,
            model,
            path: None,
        }
    }

    /// The TCP now, by the controller (`WHERE`).
    pub(super) fn current_tcp(&mut self) -> Result<Location, DeviceError> {
        self.where_tcp().map(|w| Location::from_array(w.tcp))
    }

    /// `WHERE`: the TCP and the status.
    fn where_tcp(&self) -> Result<WhereReply, DeviceError> {
        let fields = self.link.sh.request(&Request::Where)?;
        WhereReply::decode(&fields).map_err(|e| self.protocol_error("WHERE reply", &e))
    }

    /// `WHERE J` or `WHERE T`: six numbers.
    fn where_six(&self, req: Request, what: &str) -> Result<[f64; 6], DeviceError> {
        let fields = self.link.sh.request(&req)?;
        parse_six(&fields).map_err(|e| self.protocol_error(what, &e))
    }

    /// The controller line.
    #[must_use]
    pub fn link(&self) -> &Link {
        &self.link
    }

    fn protocol_error(&self, what: &str, e: &impl std::fmt::Display) -> DeviceError {
        DeviceError::Protocol(format!("{what}: {e} on {}", self.link.port()))
    }

    /// An outcome learned from `LAST`: the samples that arrived before its
    /// reply may predate standstill (the `D` line that flushes them was lost).
    fn outcome_from_last(&self, o: MotionOutcome, mark: u64) -> Result<MoveReport, DeviceError> {
        self.link.sh.flush_samples_before(mark);
        self.outcome(o)
    }

    fn outcome(&self, o: MotionOutcome) -> Result<MoveReport, DeviceError> {
        match o {
            MotionOutcome::Done { duration_s, joints } => Ok(MoveReport { joints, duration_s }),
            MotionOutcome::Failed { code, message } => Err(self.link.sh.remote(code, &message)),
        }
    }

    /// Ask `LAST` (idempotent, retried) what became of motion `seq`.
    pub(super) fn resolve(&self, seq: u16) -> Result<Resolution, DeviceError> {
        let (fields, mark) = self.link.sh.request_marked(&Request::Last)?;
        let last = LastReply::decode(&fields).map_err(|e| self.protocol_error("LAST reply", &e))?;
        Ok(match last {
            LastReply::Running { seq: s } if s == seq => Resolution::Running,
            LastReply::Ended { seq: s, outcome } if s == seq => Resolution::Ended(outcome, mark),
            // Only one motion is ever outstanding: if the last one the
            // controller knows is another, ours never arrived.
            _ => Resolution::NotReceived,
        })
    }

    /// Phase 1: wait for `OK` (accepted), an `ERR`, or the motion's end
    /// overtaking a lost `OK`. `Ok(None)`: accepted, now wait for the end.
    fn await_acceptance(
        &self,
        seq: u16,
        reply: &Receiver<Answer>,
        motion: &Receiver<MotionEvent>,
    ) -> Result<Option<MoveReport>, DeviceError> {
        let sh = &self.link.sh;
        let poll = Duration::from_secs_f64(sh.timings.stop_poll_s.max(2e-4));
        let sent = Instant::now();
        let timeout = sh.reply_timeout();
        let deadline = sent + timeout;
        loop {
            if sh.stop.is_raised() {
                // STOP now; whether or not the motion was accepted, the
                // controller stops or never starts it.
                sh.stop_on_raise();
                return Ok(None);
            }
            match reply.recv_timeout(poll) {
                Ok(Answer::Body(ReplyBody::Ok(_), _)) => {
                    sh.observe_reply(sent.elapsed());
                    return Ok(None);
                }
                Ok(Answer::Body(ReplyBody::Err { code, message }, _)) => {
                    sh.observe_reply(sent.elapsed());
                    sh.forget_motion(seq);
                    return Err(sh.remote(code, &message));
                }
                Ok(Answer::Down) | Err(RecvTimeoutError::Disconnected) => {
                    sh.forget_motion(seq);
                    return Err(sh.disconnected());
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
            if let Ok(ev) = motion.try_recv() {
                sh.forget_reply(seq);
                return self.on_event(ev).map(Some);
            }
            if Instant::now() >= deadline {
                sh.forget_reply(seq);
                sh.stats.count_timeout();
                sh.observe_timeout();
                // Never send it again: ask what became of it.
                let resolution = self.resolve(seq);
                if let Ok(ev) = motion.try_recv() {
                    return self.on_event(ev).map(Some);
                }
                return match resolution {
                    Ok(Resolution::Running) => Ok(None),
                    Ok(Resolution::Ended(o, mark)) => {
                        sh.forget_motion(seq);
                        self.outcome_from_last(o, mark).map(Some)
                    }
                    Ok(Resolution::NotReceived) => {
                        sh.forget_motion(seq);
                        Err(DeviceError::Timeout {
                            what: format!(
                                "MOVE {seq} (the controller never received it; not sent again) on {}",
                                self.link.port()
                            ),
                            after_s: timeout.as_secs_f64(),
                        })
                    }
                    Err(e) => {
                        sh.forget_motion(seq);
                        sh.send_stop();
                        Err(e)
                    }
                };
            }
        }
    }

    fn on_event(&self, ev: MotionEvent) -> Result<MoveReport, DeviceError> {
        match ev {
            MotionEvent::End(o) => self.outcome(o),
            MotionEvent::Down => Err(self.link.sh.disconnected()),
        }
    }

    /// Phase 2: wait for the motion's end, sending STOP when it is raised
    /// and asking `LAST` when the controller has been quiet too long.
    fn await_end(
        &self,
        seq: u16,
        motion: &Receiver<MotionEvent>,
    ) -> Result<MoveReport, DeviceError> {
        let sh = &self.link.sh;
        let t = &sh.timings;
        let poll = Duration::from_secs_f64(t.stop_poll_s.max(2e-4));
        let quiet = Duration::from_secs_f64(t.motion_poll_s.max(0.01));
        let mut last_look = Instant::now();
        let mut stopped_at: Option<Instant> = None;
        loop {
            if sh.stop.is_raised() {
                // Sent at once, then repeated every heartbeat period until the end.
                sh.stop_on_raise();
                stopped_at.get_or_insert_with(Instant::now);
            }
            match motion.recv_timeout(poll) {
                Ok(ev) => return self.on_event(ev),
                Err(RecvTimeoutError::Disconnected) => return Err(sh.disconnected()),
                Err(RecvTimeoutError::Timeout) => {}
            }
            if let Some(at) = stopped_at
                && at.elapsed().as_secs_f64() > t.stop_timeout_s
            {
                sh.forget_motion(seq);
                return Err(DeviceError::Timeout {
                    what: format!("the end of MOVE {seq} after STOP on {}", self.link.port()),
                    after_s: t.stop_timeout_s,
                });
            }
            if last_look.elapsed() >= quiet {
                let resolution = self.resolve(seq);
                last_look = Instant::now();
                if let Ok(ev) = motion.try_recv() {
                    return self.on_event(ev);
                }
                match resolution {
                    Ok(Resolution::Running) => {}
                    Ok(Resolution::Ended(o, mark)) => {
                        sh.forget_motion(seq);
                        return self.outcome_from_last(o, mark);
                    }
                    Ok(Resolution::NotReceived) if stopped_at.is_some() => {
                        // STOP overtook a motion that never arrived: nothing moved.
                        sh.forget_motion(seq);
                        return Err(DeviceError::Stopped);
                    }
                    Ok(Resolution::NotReceived) => {
                        sh.forget_motion(seq);
                        sh.send_stop();
                        return Err(DeviceError::Protocol(format!(
                            "the controller lost track of MOVE {seq} on {}",
                            self.link.port()
                        )));
                    }
                    Err(e) => {
                        // The line is failing; the controller's watchdog stops
                        // the arm when our heartbeat no longer arrives.
                        sh.forget_motion(seq);
                        sh.send_stop();
                        return Err(e);
                    }
                }
            }
        }
    }
}

impl Robot for SerialRobot {
    fn model(&self) -> &RobotModel {
        &self.model
    }

    fn move_to(&mut self, req: &MoveRequest) -> Result<MoveReport, DeviceError> {
        let sh = &self.link.sh;
        if sh.stop.is_raised() {
            return Err(DeviceError::Stopped);
        }
        if !sh.is_up() {
            return Err(sh.disconnected());
        }
        let seq = sh.next_seq();
        let body = move_request(req)
            .encode(seq)
            .map_err(|e| self.protocol_error("MOVE", &e))?;
        let motion = sh.expect_motion(seq);
        let reply = sh.expect_reply(seq);
        if let Err(e) = sh.send(&body) {
            sh.forget_reply(seq);
            sh.forget_motion(seq);
            return Err(e);
        }
        let accepted = self.await_acceptance(seq, &reply, &motion);
        // Whatever came of it, nobody waits for that OK any more.
        sh.forget_reply(seq);
        if let Some(report) = accepted? {
            return Ok(report);
        }
        self.await_end(seq, &motion)
    }

    fn check_move(&mut self, req: &MoveRequest) -> Result<(), DeviceError> {
        self.link.sh.request(&check_request(req)).map(|_| ())
    }

    /// `WHERE`, `WHERE J`, `WHERE T` in turn (version 3 split the v2 reply,
    /// too long for a V+ string, in three).
    fn state(&mut self) -> Result<RobotState, DeviceError> {
        let w = self.where_tcp()?;
        let joints = self.where_six(Request::WhereJoints, "WHERE J reply")?;
        let tool = Location::from_array(self.where_six(Request::WhereTool, "WHERE T reply")?);
        let tcp = Location::from_array(w.tcp);
        Ok(RobotState {
            tcp,
            flange: tcp * tool.inverse(),
            joints,
            tool,
            status: w.status,
        })
    }

    fn status(&mut self) -> Result<RobotStatus, DeviceError> {
        if !self.link.sh.is_up() {
            return Err(self.link.sh.disconnected());
        }
        match self.link.cached_status() {
            Some(s) => Ok(s),
            None => self.where_tcp().map(|w| w.status),
        }
    }

    fn set_tool(&mut self, tool: &Location) -> Result<(), DeviceError> {
        self.link
            .sh
            .request(&Request::Tool { tool: pose(tool) })
            .map(|_| ())
    }

    fn stop(&mut self) -> Result<(), DeviceError> {
        let r = self.link.sh.request(&Request::Stop).map(|_| ());
        self.forget_path();
        r
    }

    fn path(&mut self, req: &PathRequest) -> Result<(), DeviceError> {
        self.send_path(req)
    }

    fn line_delay_s(&self) -> f64 {
        self.link.reply_time().0.unwrap_or(0.0)
    }

    fn path_reports(&mut self) -> Result<PathReports, DeviceError> {
        self.take_path_reports()
    }
}
