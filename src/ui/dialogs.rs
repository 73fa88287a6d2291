//! Native file dialogs (rfd) on a helper thread, so the window — and its STOP
//! button — keeps running while the operator picks a file. A panel requests
//! a dialog for a purpose and takes the chosen path for that purpose on a
//! later frame. Dialogs only ever open on an operator's click; tests never
//! click those buttons.

use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, TryRecvError};

/// Open an existing file or choose where to save.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DialogKind {
    /// Pick an existing file.
    Open,
    /// Choose a file to write, proposing a name.
    Save {
        /// The proposed file name.
        file_name: String,
    },
}

/// What to ask the operator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DialogSpec {
    /// The dialog's title.
    pub title: String,
    /// Open or save.
    pub kind: DialogKind,
    /// File type filters: a name and its extensions (without dots).
    pub filters: Vec<(String, Vec<String>)>,
}

/// The file dialog of the application (one at a time).
#[derive(Debug, Default)]
pub struct Dialogs {
    pending: Option<(&'static str, Receiver<Option<PathBuf>>)>,
    chosen: Option<(&'static str, PathBuf)>,
}

impl Dialogs {
    /// Open a dialog for `purpose`, unless one is already open.
    pub fn request(&mut self, ctx: &egui::Context, purpose: &'static str, spec: DialogSpec) {
        if self.pending.is_some() {
            return;
        }
        let (tx, rx) = mpsc::channel();
        let ctx = ctx.clone();
        let spawned = std::thread::Builder::new()
            .name("seampilot-file-dialog".into())
            .spawn(move || {
                let mut d = rfd::FileDialog::new().set_title(&spec.title);
                for (name, ext) in &spec.filters {
                    d = d.add_filter(name, ext);
                }
                let path = match spec.kind {
                    DialogKind::Open => d.pick_file(),
                    DialogKind::Save { file_name } => d.set_file_name(&file_name).save_file(),
                };
                let _ = tx.send(path);
                ctx.request_repaint();
            });
        if spawned.is_ok() {
            self.pending = Some((purpose, rx));
        }
    }

    /// Is a dialog open?
    #[must_use]
    pub fn is_open(&self) -> bool {
        self.pending.is_some()
    }

    /// Collect a finished dialog's answer (each frame).
    pub fn poll(&mut self) {
        let Some((purpose, rx)) = &self.pending else {
            return;
        };
        match rx.try_recv() {
            Ok(Some(path)) => {
                self.chosen = Some((purpose, path));
                self.pending = None;
            }
            Ok(None) | Err(TryRecvError::Disconnected) => self.pending = None,
            Err(TryRecvError::Empty) => {}
        }
    }

    /// Answer for `purpose` as if the operator had picked `path` in its
    /// dialog, without opening one (tests: no dialog may open in a test).
    pub fn answer(&mut self, purpose: &'static str, path: PathBuf) {
        self.pending = None;
        self.chosen = Some((purpose, path));
    }

    /// The path chosen for `purpose`, once.
    pub fn take(&mut self, purpose: &'static str) -> Option<PathBuf> {
        if self.chosen.as_ref().is_some_and(|(p, _)| *p == purpose) {
            self.chosen.take().map(|(_, path)| path)
        } else {
            None
        }
    }
}
