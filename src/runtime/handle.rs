//! The handle on the runtime thread: send commands (never blocking), press
//! STOP (never queued), receive events (reliable ones first).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::worker::{Outbox, Shared, Worker};
use super::{COMMAND_CAPACITY, Command, Event, SAMPLE_CAPACITY};
use crate::backend::cell::{Cell, StopSignal};
use crate::sim::Scenario;

/// The GUI's handle on the runtime thread.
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

/// The runtime thread is gone (it panicked or was shut down).
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("the runtime thread is not running")]
pub struct BackendGone;

impl Backend {
    /// Start the runtime thread with no cell; `wake` is called after events
    /// are sent (the GUI passes `ctx.request_repaint`).
    #[must_use]
    pub fn spawn(wake: Box<dyn Fn() + Send>) -> Self {
        Self::spawn_inner(None, wake)
    }

    /// Start the runtime thread on an already opened cell (the CLI's way).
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
        let mut worker = Worker::new(
            crx,
            Outbox::new(stx, rtx, Arc::clone(&dropped), wake),
            Shared {
                stop: stop.clone(),
                stop_generation: Arc::clone(&stop_generation),
                stop_pressed: Arc::clone(&stop_pressed),
                done: Arc::clone(&done),
            },
        );
        let thread = std::thread::Builder::new()
            .name("seampilot-runtime".into())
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
