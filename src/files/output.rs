//! Writing an output file so that a crash, a full disk or a failed rename never
//! leaves half a file where a good one was: the bytes go to a temporary file in
//! the same folder (so the rename cannot cross file systems), are synced, and
//! the temporary is renamed over the target. On any failure the temporary is
//! removed and the target is untouched.
//!
//! Before any work, [`OutputTarget::check`] applies the output policy every
//! command shares: never write over one of the command's own inputs, never
//! over something that is not a regular file (a device node, a folder, a
//! FIFO), and never replace an existing file unless the user said so
//! (`--force`, or a save dialog that already asked).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::FileError;

/// Why an output target is refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The output is one of the command's inputs.
    #[error(
        "refusing to write over the {role}, an input of this command (choose another output): {path}"
    )]
    IsInput {
        /// Which input (`sensor tool`, `journal`, ...).
        role: String,
        /// The output.
        path: String,
    },
    /// The target exists and is not a regular file.
    #[error("refusing to write to a {kind}, not a regular file: {path}")]
    NotRegular {
        /// What it is (`directory`, `character device`, ...).
        kind: &'static str,
        /// The output.
        path: String,
    },
    /// The target exists and `force` was not given.
    #[error("refusing to replace an existing file (give --force to replace it): {path}")]
    Exists {
        /// The output.
        path: String,
    },
    /// Writing failed.
    #[error(transparent)]
    File(#[from] FileError),
}

/// An output file with the inputs it must not overwrite and whether an
/// existing file may be replaced.
#[derive(Clone, Debug)]
pub struct OutputTarget {
    path: PathBuf,
    inputs: Vec<(String, PathBuf)>,
    force: bool,
}

impl OutputTarget {
    /// A target at `path`; `force` allows replacing an existing regular file.
    #[must_use]
    pub fn new(path: &Path, force: bool) -> Self {
        Self {
            path: path.to_owned(),
            inputs: Vec::new(),
            force,
        }
    }

    /// Name one of the command's inputs (`role` names it in the message).
    /// Inputs that do not exist yet are compared by their path.
    #[must_use]
    pub fn input(mut self, role: &str, path: &Path) -> Self {
        self.inputs.push((role.to_owned(), path.to_owned()));
        self
    }

    /// The target's path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Apply the policy: not an input, a regular file if it exists, and an
    /// existing file only with `force`.
    ///
    /// # Errors
    /// [`OutputError::IsInput`], [`OutputError::NotRegular`] or
    /// [`OutputError::Exists`], naming the target.
    pub fn check(&self) -> Result<(), OutputError> {
        let shown = self.path.display().to_string();
        for (role, input) in &self.inputs {
            if same_file(&self.path, input) {
                return Err(OutputError::IsInput {
                    role: role.clone(),
                    path: shown,
                });
            }
        }
        match std::fs::metadata(&self.path) {
            Ok(m) if !m.is_file() => Err(OutputError::NotRegular {
                kind: kind_of(m.file_type()),
                path: shown,
            }),
            Ok(_) if !self.force => Err(OutputError::Exists { path: shown }),
            _ => Ok(()),
        }
    }

    /// Check the policy again (the file system may have changed while the
    /// command worked) and write `bytes` atomically.
    ///
    /// # Errors
    /// As [`OutputTarget::check`], or [`OutputError::File`] when writing fails
    /// (the target keeps its previous content).
    pub fn write(&self, bytes: &[u8]) -> Result<(), OutputError> {
        self.check()?;
        Ok(write_atomic(&self.path, bytes)?)
    }
}

/// What a non-regular file is, in words.
fn kind_of(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return "character device";
        }
        if t.is_block_device() {
            return "block device";
        }
        if t.is_fifo() {
            return "FIFO";
        }
        if t.is_socket() {
            return "socket";
        }
    }
    if t.is_dir() {
        "directory"
    } else {
        "special file"
    }
}

/// Whether `a` and `b` name the same file: the same inode when both exist,
/// else the same absolute path (folder resolved, links followed).
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        use std::os::unix::fs::MetadataExt;
        return ma.dev() == mb.dev() && ma.ino() == mb.ino();
    }
    let resolved = |p: &Path| -> Option<PathBuf> {
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let parent = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.canonicalize().ok()?,
            _ => std::env::current_dir().ok()?,
        };
        Some(parent.join(p.file_name()?))
    };
    matches!((resolved(a), resolved(b)), (Some(x), Some(y)) if x == y)
}

/// A counter that makes the temporary names of one process distinct.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary file beside `path`: `.NAME.PID.N.tmp~` in the same folder.
fn temp_path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = format!(".{name}.{}.{n}.tmp~", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// Write `bytes` to `path` atomically (temporary file, fsync, rename).
///
/// # Errors
/// [`FileError::Io`] naming `path`; the temporary file is removed and an
/// existing `path` keeps its previous content.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    through_temporary(path, bytes, |tmp| std::fs::rename(tmp, path))
}

/// Write `bytes` to a new file at `path`, atomically, never replacing one:
/// the temporary is hard-linked to `path`, which fails if `path` exists —
/// also when another process created it a microsecond ago. `Ok(false)`:
/// `path` exists, nothing was written (try another name).
///
/// # Errors
/// [`FileError::Io`] naming `path`; the temporary file is removed.
pub fn write_new(path: &Path, bytes: &[u8]) -> Result<bool, FileError> {
    through_temporary(path, bytes, |tmp| {
        let linked = match std::fs::hard_link(tmp, path) {
            Ok(()) => Ok(true),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
            Err(e) => Err(e),
        };
        // The target holds the data now (or never will): the temporary's
        // name goes either way.
        let _ = std::fs::remove_file(tmp);
        linked
    })
}

/// `bytes` into a new synced temporary beside `path`, then `finish` on it
/// (a rename, a link); on any failure the temporary is removed.
fn through_temporary<T>(
    path: &Path,
    bytes: &[u8],
    finish: impl FnOnce(&Path) -> std::io::Result<T>,
) -> Result<T, FileError> {
    let tmp = temp_path_for(path);
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        finish(&tmp)
    })();
    result.map_err(|source| {
        // Best effort: the temporary may not exist if the create failed.
        let _ = std::fs::remove_file(&tmp);
        FileError::Io {
            action: "writing",
            path: path.display().to_string(),
            source,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_is_refused_even_through_another_name() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("cal.tool.json");
        std::fs::write(&p, "{}").expect("write");
        let other = dir.path().join(".").join("cal.tool.json");
        let t = OutputTarget::new(&other, true).input("sensor tool", &p);
        let err = t.check().expect_err("an input");
        assert!(matches!(err, OutputError::IsInput { .. }), "{err}");
        assert!(err.to_string().contains("sensor tool"), "{err}");
        assert_eq!(std::fs::read_to_string(&p).expect("read"), "{}");
    }

    #[test]
    fn an_input_not_yet_written_is_compared_by_path() {
        let dir = tempfile::tempdir().expect("tempdir");
        let j = dir.path().join("j.jsonl");
        let t = OutputTarget::new(&dir.path().join("./j.jsonl"), false).input("journal", &j);
        assert!(matches!(t.check(), Err(OutputError::IsInput { .. })));
    }

    #[test]
    fn an_existing_file_needs_force_and_a_device_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("a.txt");
        std::fs::write(&p, "old").expect("write");
        let err = OutputTarget::new(&p, false)
            .write(b"new")
            .expect_err("exists");
        assert!(err.to_string().contains("--force"), "{err}");
        assert!(err.to_string().contains("a.txt"), "{err}");
        assert_eq!(std::fs::read_to_string(&p).expect("read"), "old");
        OutputTarget::new(&p, true).write(b"new").expect("forced");
        assert_eq!(std::fs::read_to_string(&p).expect("read"), "new");
        let err = OutputTarget::new(Path::new("/dev/null"), true)
            .check()
            .expect_err("a device");
        assert!(err.to_string().contains("character device"), "{err}");
        let err = OutputTarget::new(dir.path(), true)
            .check()
            .expect_err("a folder");
        assert!(err.to_string().contains("directory"), "{err}");
    }

    #[test]
    fn replaces_content_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("a.txt");
        std::fs::write(&p, "old").expect("write");
        write_atomic(&p, b"new").expect("atomic write");
        assert_eq!(std::fs::read_to_string(&p).expect("read"), "new");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn a_failed_rename_keeps_the_target_and_removes_the_temporary() {
        let dir = tempfile::tempdir().expect("tempdir");
        // A directory as the target: the rename of a file over it fails.
        let p = dir.path().join("target");
        std::fs::create_dir(&p).expect("mkdir");
        std::fs::write(p.join("inside"), "keep").expect("write");
        let err = write_atomic(&p, b"new").expect_err("rename over a directory fails");
        assert!(err.to_string().contains("target"), "{err}");
        assert_eq!(
            std::fs::read_to_string(p.join("inside")).expect("read"),
            "keep"
        );
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names.len(), 1, "a temporary was left: {names:?}");
    }
}
