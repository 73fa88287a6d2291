//! Writing an output file so that a crash, a full disk or a failed rename never
//! leaves half a file where a good one was: the bytes go to a temporary file in
//! the same folder (so the rename cannot cross file systems), are synced, and
//! the temporary is renamed over the target. On any failure the temporary is
//! removed and the target is untouched.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::FileError;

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
    let shown = path.display().to_string();
    let io = |source| FileError::Io {
        action: "writing",
        path: shown.clone(),
        source,
    };
    let tmp = temp_path_for(path);
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        // Best effort: the temporary may not exist if the create failed.
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
