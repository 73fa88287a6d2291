//! Continuous motion over the controller line (`docs/protocol.md`,
//! "Continuous motion and the position stream"): a path's waypoints go out
//! as `PATH id k …` lines — idempotent, so retried like a query — and its
//! end comes back as `D id`/`X id`; the position reports (`P`) the reader
//! queued are handed over by [`SerialRobot::path_reports`]. A path that
//! falls silent is asked about with `LAST`, and stopped when it stays so.
//!
//! The lines are not sent one round trip at a time: over the V+ program a
//! `PATH` reply takes 28 ms (median) behind the stream, so a waypoint every
//! 2 mm at 50 mm/s — 25 a second — kept the PC waiting 70 % of the time,
//! readings piled up and the arm ran dry. Up to [`IN_FLIGHT`] lines are on
//! the line unanswered; their answers are taken in order as they come. A
//! path's waypoints wait on the PC ([`AHEAD`]) so the controller never holds
//! more than it has room for. An `ERR` or a lost answer that comes after
//! the call that queued it stops the path.

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use super::link::{Answer, MotionEvent};
use super::protocol::{MotionOutcome, ReplyBody, Request};
use super::robot::{Resolution, SerialRobot, pose};
use crate::backend::devices::{DeviceError, PathProgress, PathReports, PathRequest};
use crate::geometry::Location;

/// `PATH` lines on the line at once, unanswered: about 500 bytes, well
/// inside any serial input buffer, and four round trips' worth of waypoints
/// in one round trip.
pub const IN_FLIGHT: usize = 4;
/// Waypoints the PC lets the controller hold beyond the one the position
/// reports put the arm at (`docs/protocol.md`: a controller takes at least
/// this many; the shipped V+ program's ring takes 63).
pub const AHEAD: usize = 32;

/// A `PATH` line sent and not yet answered.
struct InFlight {
    line: Request,
    /// Its waypoint's index, if it has one.
    waypoint: Option<u32>,
    seq: u16,
    answer: Receiver<Answer>,
    sent: Instant,
    /// Times it was sent before this one.
    retries: u32,
}

/// A `PATH` line waiting on the PC for room on the controller.
struct Waiting {
    line: Request,
    waypoint: Option<u32>,
}

/// The path in progress, as the PC knows it.
pub(super) struct PathState {
    /// Its motion number (`PATH id`, `D id`, `X id`, `LAST`).
    id: u16,
    /// Waypoints queued so far (the next one's index).
    next: u32,
    /// Its `D`/`X`.
    events: Receiver<MotionEvent>,
    /// Its `D` arrived: at rest at its last waypoint.
    ended: bool,
    /// Where the TCP was when it started, then each waypoint queued.
    queued_to: Location,
    /// Length of the waypoints queued (mm).
    length_mm: f64,
    /// The length to each waypoint queued, by index (mm).
    to_waypoint_mm: Vec<f64>,
    /// Lines sent and not yet answered, oldest first.
    in_flight: VecDeque<InFlight>,
    /// Lines not sent yet, oldest first.
    waiting: VecDeque<Waiting>,
    /// Waypoints sent so far.
    sent: u32,
    /// Waypoints whose `OK` has come.
    answered: u32,
    /// Waypoints behind the arm when it last came to rest (a `D`).
    rest_floor: u32,
    /// Travelled so far, by the reports (mm).
    travelled_mm: f64,
    /// The last report: (controller time, TCP).
    last: Option<(f64, Location)>,
    /// The TCP's speed between the last two reports (mm/s).
    speed_mm_s: f64,
    /// When a position report last arrived (or the path started).
    heard: Instant,
    /// When the PC last asked `LAST` about a silent path.
    asked: Instant,
}

impl std::fmt::Debug for PathState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PathState")
            .field("id", &self.id)
            .field("next", &self.next)
            .field("ended", &self.ended)
            .field("in_flight", &self.in_flight.len())
            .field("waiting", &self.waiting.len())
            .finish_non_exhaustive()
    }
}

impl PathState {
    /// Waypoints the reports put the arm past (conservative: a blended
    /// corner is shorter than the polyline, so fewer are counted).
    fn passed(&self) -> u32 {
        let n = self
            .to_waypoint_mm
            .partition_point(|&l| l <= self.travelled_mm);
        u32::try_from(n).unwrap_or(u32::MAX).max(self.rest_floor)
    }
}

impl SerialRobot {
    /// [`crate::backend::devices::Robot::path`] over the line.
    pub(super) fn send_path(&mut self, req: &PathRequest) -> Result<(), DeviceError> {
        let sh = &self.link().sh;
        if sh.stop.is_raised() {
            return Err(DeviceError::Stopped);
        }
        if !sh.is_up() {
            return Err(sh.disconnected());
        }
        // A path that has come to rest (or failed) is over: this starts a new one.
        self.poll_path_end()?;
        let fresh = self.path.as_ref().is_none_or(|p| p.ended);
        if fresh {
            if req.waypoints.is_empty() {
                return Ok(());
            }
            // The path before, come to rest: no line of it is awaited.
            self.forget_path();
            let here = self.current_tcp()?;
            let sh = &self.link().sh;
            let id = sh.next_seq();
            let events = sh.expect_path_end(id);
            sh.clear_positions();
            self.path = Some(PathState {
                id,
                next: 0,
                events,
                ended: false,
                queued_to: here,
                length_mm: 0.0,
                to_waypoint_mm: Vec::new(),
                in_flight: VecDeque::new(),
                waiting: VecDeque::new(),
                sent: 0,
                answered: 0,
                rest_floor: 0,
                travelled_mm: 0.0,
                last: None,
                speed_mm_s: 0.0,
                heard: Instant::now(),
                asked: Instant::now(),
            });
        }
        let Some(p) = self.path.as_mut() else {
            return Ok(());
        };
        let line = |index: u32, waypoint: Option<&Location>| Request::Path {
            id: p.id,
            index,
            speed_mm_s: req.speed_mm_s,
            blend_mm: req.blend_mm,
            waypoint: waypoint.map(pose),
        };
        if req.waypoints.is_empty() {
            let l = line(p.next, None);
            p.waiting.push_back(Waiting {
                line: l,
                waypoint: None,
            });
        }
        for w in &req.waypoints {
            let l = line(p.next, Some(w));
            p.waiting.push_back(Waiting {
                line: l,
                waypoint: Some(p.next),
            });
            p.next += 1;
            p.length_mm += (w.position() - p.queued_to.position()).norm();
            p.to_waypoint_mm.push(p.length_mm);
            p.queued_to = *w;
        }
        if fresh {
            // Waypoint 0 starts the arm: its refusal (E-stop, not enabled,
            // another motion running, out of range) is this call's.
            if let Err(e) = self.start_path() {
                self.forget_path();
                return Err(e);
            }
        }
        self.pump_path()
    }

    /// Send the new path's first line and wait for its answer.
    fn start_path(&mut self) -> Result<(), DeviceError> {
        let Some(p) = self.path.as_mut() else {
            return Ok(());
        };
        let Some(first) = p.waiting.pop_front() else {
            return Ok(());
        };
        self.link.sh.request(&first.line)?;
        p.sent += 1;
        p.answered += 1;
        Ok(())
    }

    /// Take the answers that have come, in order, then send what waits as
    /// far as [`IN_FLIGHT`] and [`AHEAD`] allow. A refusal or an answer lost
    /// for good stops the arm: the path it is on is not the one the PC
    /// planned.
    fn pump_path(&mut self) -> Result<(), DeviceError> {
        if let Err(e) = self.take_answers() {
            self.link.sh.send_stop();
            self.forget_path();
            return Err(e);
        }
        let sh = &self.link.sh;
        let Some(p) = self.path.as_mut() else {
            return Ok(());
        };
        let passed = p.passed();
        while p.in_flight.len() < IN_FLIGHT
            && let Some(front) = p.waiting.front()
        {
            if front.waypoint.is_some() && p.sent.saturating_sub(passed) as usize >= AHEAD {
                break;
            }
            let (seq, answer) = match sh.send_unanswered(&front.line) {
                Ok(x) => x,
                Err(e) => {
                    self.forget_path();
                    return Err(e);
                }
            };
            let Some(w) = p.waiting.pop_front() else {
                break;
            };
            if w.waypoint.is_some() {
                p.sent += 1;
                // More waypoints after a `D`: the controller starts the
                // path again from where it stopped.
                p.ended = false;
            }
            p.in_flight.push_back(InFlight {
                line: w.line,
                waypoint: w.waypoint,
                seq,
                answer,
                sent: Instant::now(),
                retries: 0,
            });
        }
        Ok(())
    }

    /// The answers of the lines in flight that have come, oldest first. A
    /// line whose answer does not come within the reply timeout is sent
    /// again with every line after it (idempotent by `id` and `k`: the
    /// controller answers `ERR 1` to a waypoint after a lost one, and that
    /// answer is dropped with the rest).
    fn take_answers(&mut self) -> Result<(), DeviceError> {
        let sh = &self.link.sh;
        let Some(p) = self.path.as_mut() else {
            return Ok(());
        };
        let timeout = sh.reply_timeout();
        while let Some(front) = p.in_flight.front() {
            match front.answer.try_recv() {
                Ok(Answer::Body(ReplyBody::Ok(_), _)) => {
                    sh.observe_reply(front.sent.elapsed());
                    if front.waypoint.is_some() {
                        p.answered += 1;
                    }
                    p.in_flight.pop_front();
                }
                Ok(Answer::Body(ReplyBody::Err { code, message }, _)) => {
                    let k = front
                        .waypoint
                        .map_or_else(String::new, |k| format!(" (waypoint {k})"));
                    return Err(match sh.remote(code, &message) {
                        DeviceError::Remote { code, message } => DeviceError::Remote {
                            code,
                            message: format!("{message}{k}"),
                        },
                        e => e,
                    });
                }
                Ok(Answer::Down) | Err(TryRecvError::Disconnected) => {
                    return Err(sh.disconnected());
                }
                Err(TryRecvError::Empty) if front.sent.elapsed() < timeout => return Ok(()),
                Err(TryRecvError::Empty) => {
                    sh.stats.count_timeout();
                    sh.observe_timeout();
                    if front.retries >= sh.timings.retries {
                        return Err(DeviceError::Timeout {
                            what: format!("PATH ({} attempts) on {}", front.retries + 1, sh.port),
                            after_s: front.sent.elapsed().as_secs_f64(),
                        });
                    }
                    for f in &mut p.in_flight {
                        sh.forget_reply(f.seq);
                        sh.stats.count_retry();
                        let (seq, answer) = sh.send_unanswered(&f.line)?;
                        f.seq = seq;
                        f.answer = answer;
                        f.sent = Instant::now();
                        f.retries += 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// [`crate::backend::devices::Robot::path_reports`] over the line.
    pub(super) fn take_path_reports(&mut self) -> Result<PathReports, DeviceError> {
        if !self.link.sh.is_up() {
            return Err(self.link.sh.disconnected());
        }
        // The end first: every report sent before a `D` is queued by then.
        self.poll_path_end()?;
        let poses = self.link.sh.take_positions();
        if let Some(p) = self.path.as_mut()
            && !poses.is_empty()
        {
            p.heard = Instant::now();
        }
        self.check_silence()?;
        let Some(p) = self.path.as_mut() else {
            return Ok(PathReports {
                poses,
                progress: PathProgress::default(),
            });
        };
        for q in &poses {
            if let Some((t, at)) = p.last {
                let d_mm = (q.tcp.position() - at.position()).norm();
                p.travelled_mm += d_mm;
                if q.t_s > t {
                    p.speed_mm_s = d_mm / (q.t_s - t);
                }
            }
            p.last = Some((q.t_s, q.tcp));
        }
        self.pump_path()?;
        let Some(p) = self.path.as_ref() else {
            return Ok(PathReports {
                poses,
                progress: PathProgress::default(),
            });
        };
        Ok(PathReports {
            poses,
            progress: PathProgress {
                moving: !p.ended,
                travelled_mm: p.travelled_mm,
                remaining_mm: (p.length_mm - p.travelled_mm).max(0.0),
                speed_mm_s: if p.ended { 0.0 } else { p.speed_mm_s },
            },
        })
    }

    /// Has the path's `D` or `X` arrived? An `X` is the error it names.
    fn poll_path_end(&mut self) -> Result<(), DeviceError> {
        let Some(p) = self.path.as_mut() else {
            return Ok(());
        };
        if p.ended {
            return Ok(());
        }
        match p.events.try_recv() {
            Ok(MotionEvent::End(MotionOutcome::Done { .. })) => self.path_done(),
            Ok(MotionEvent::End(MotionOutcome::Failed { code, message })) => {
                self.forget_path();
                Err(self.link.sh.remote(code, &message))
            }
            Ok(MotionEvent::Down) | Err(TryRecvError::Disconnected) => {
                self.path = None;
                Err(self.link.sh.disconnected())
            }
            Err(TryRecvError::Empty) => Ok(()),
        }
    }

    /// The path's `D`: at rest at the last waypoint the controller had. It
    /// may be a pause: waypoints that reached the controller while it was
    /// ending the path (its last look at them came before they did), and
    /// those still to be sent, start it again under the same id
    /// (docs/protocol.md). With nothing left to send, `LAST` says which: it
    /// is read after every line in flight.
    fn path_done(&mut self) -> Result<(), DeviceError> {
        if let Err(e) = self.take_answers() {
            self.link.sh.send_stop();
            self.forget_path();
            return Err(e);
        }
        let Some(p) = self.path.as_mut() else {
            return Ok(());
        };
        // At rest: every waypoint answered before the `D` is behind the arm
        // or starts it again, so it takes no room ahead.
        p.rest_floor = p.answered;
        p.heard = Instant::now();
        if !p.waiting.is_empty() {
            self.link.sh.stats.count_path_restart();
            return Ok(());
        }
        let id = p.id;
        match self.resolve(id) {
            Ok(Resolution::Running) => {
                self.link.sh.stats.count_path_restart();
                Ok(())
            }
            Ok(Resolution::Ended(MotionOutcome::Failed { code, message }, _)) => {
                self.forget_path();
                Err(self.link.sh.remote(code, &message))
            }
            Ok(Resolution::Ended(MotionOutcome::Done { .. }, _) | Resolution::NotReceived) => {
                if let Some(p) = self.path.as_mut() {
                    p.ended = true;
                }
                Ok(())
            }
            Err(e) => {
                self.link.sh.send_stop();
                self.forget_path();
                Err(e)
            }
        }
    }

    /// A running path reports every trajectory period. When nothing has
    /// come for `motion_poll_s` the PC asks `LAST`; a path the controller
    /// still calls running but that has sent nothing for `stop_timeout_s`
    /// is stopped (the controller's program lost its reporting task, say):
    /// readings that cannot be paired must not steer the arm.
    fn check_silence(&mut self) -> Result<(), DeviceError> {
        let t = &self.link.sh.timings;
        let (poll, give_up) = (
            Duration::from_secs_f64(t.motion_poll_s.max(0.01)),
            Duration::from_secs_f64(t.stop_timeout_s.max(0.05)),
        );
        let Some(p) = self.path.as_ref() else {
            return Ok(());
        };
        if p.ended || p.heard.elapsed() < poll || p.asked.elapsed() < poll {
            return Ok(());
        }
        let (id, silent) = (p.id, p.heard.elapsed());
        let resolution = self.resolve(id);
        if let Some(p) = self.path.as_mut() {
            p.asked = Instant::now();
        }
        // Its end may have come in the meantime.
        self.poll_path_end()?;
        if self.path.as_ref().is_none_or(|p| p.ended) {
            return Ok(());
        }
        let port = self.link.port().to_owned();
        let fail = |robot: &mut Self, e: DeviceError| {
            robot.link.sh.send_stop();
            robot.forget_path();
            Err(e)
        };
        match resolution {
            Ok(Resolution::Running) if silent < give_up => Ok(()),
            Ok(Resolution::Running) => fail(
                self,
                DeviceError::Protocol(format!(
                    "no position report for {:.1} s while path {id} runs: stopped, on {port}",
                    silent.as_secs_f64()
                )),
            ),
            Ok(Resolution::Ended(MotionOutcome::Done { .. }, _)) => {
                if let Some(p) = self.path.as_mut() {
                    p.ended = true;
                }
                Ok(())
            }
            Ok(Resolution::Ended(MotionOutcome::Failed { code, message }, _)) => {
                self.forget_path();
                Err(self.link.sh.remote(code, &message))
            }
            Ok(Resolution::NotReceived) => fail(
                self,
                DeviceError::Protocol(format!(
                    "the controller lost track of path {id}: stopped, on {port}"
                )),
            ),
            Err(e) => fail(self, e),
        }
    }

    /// STOP ends the path: nobody waits for its `X`.
    pub(super) fn forget_path(&mut self) {
        if let Some(p) = self.path.take() {
            self.link.sh.forget_motion(p.id);
            for f in &p.in_flight {
                self.link.sh.forget_reply(f.seq);
            }
        }
    }
}
