//! Reading an input file with a size limit, so that a wrong path (`/dev/zero`,
//! a log of gigabytes) ends in a clear error instead of eating the memory.
//! Every scenario, robot model, tool and path file seampilot reads is small:
//! [`MAX_INPUT_BYTES`] is far above any real one.

use std::io::Read;
use std::path::Path;

/// The largest input file read (bytes): 4 MiB.
pub const MAX_INPUT_BYTES: u64 = 4 << 20;

/// Read `path` as UTF-8 text of at most `max_bytes`.
///
/// # Errors
/// The file system's error, or `InvalidData` when the file is larger than
/// `max_bytes` (or not UTF-8).
pub fn read_text_limited(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    // Before the open: opening a FIFO waits for a writer for ever, and a
    // device (`/dev/zero`, or a symlink to it) has no end.
    regular(path)?;
    let f = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    f.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large(max_bytes));
    }
    String::from_utf8(bytes)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text"))
}

/// Check, before another reader opens it, that `path` is a regular file of
/// at most `max_bytes` (a device node or a FIFO has no size to check).
///
/// # Errors
/// The file system's error, or `InvalidData` for a non-regular or too large file.
pub fn check_input_file(path: &Path, max_bytes: u64) -> std::io::Result<()> {
    if regular(path)?.len() > max_bytes {
        return Err(too_large(max_bytes));
    }
    Ok(())
}

/// The metadata of `path` (symlinks followed) if it is a regular file; else
/// an `InvalidData` error that says what it is.
fn regular(path: &Path) -> std::io::Result<std::fs::Metadata> {
    let m = std::fs::metadata(path)?;
    if m.is_file() {
        return Ok(m);
    }
    let kind = if m.is_dir() {
        "a directory"
    } else {
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            let t = m.file_type();
            if t.is_fifo() {
                "a FIFO, which would wait for a writer for ever"
            } else if t.is_char_device() || t.is_block_device() {
                "a device"
            } else if t.is_socket() {
                "a socket"
            } else {
                "not a file"
            }
        }
        #[cfg(not(unix))]
        {
            "not a file"
        }
    };
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("not a regular file: {kind}"),
    ))
}

fn too_large(max_bytes: u64) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!(
            "larger than {} KiB, too large for this kind of file",
            max_bytes >> 10
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_endless_device_is_refused_before_it_is_read() {
        let e = read_text_limited(Path::new("/dev/zero"), 1024).expect_err("a device");
        assert!(
            e.to_string().contains("not a regular file: a device"),
            "{e}"
        );
        let e = check_input_file(Path::new("/dev/zero"), 1024).expect_err("a device");
        assert!(e.to_string().contains("regular"), "{e}");
    }

    #[test]
    fn a_large_file_is_cut_at_the_limit() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("big.csv");
        std::fs::write(&p, vec![b'1'; 2048]).expect("write");
        let e = read_text_limited(&p, 1024).expect_err("too large");
        assert!(e.to_string().contains("larger than 1 KiB"), "{e}");
    }

    /// Issue 26, case 4: a FIFO as an input waited for a writer for ever.
    #[cfg(unix)]
    #[test]
    fn a_fifo_or_a_symlink_to_a_device_is_refused_at_once() {
        let dir = tempfile::tempdir().expect("tempdir");
        let fifo = dir.path().join("in.toml");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo runs");
        assert!(made.success());
        let e = read_text_limited(&fifo, 1024).expect_err("a FIFO");
        assert!(e.to_string().contains("a FIFO"), "{e}");
        let link = dir.path().join("zero.json");
        std::os::unix::fs::symlink("/dev/zero", &link).expect("symlink");
        let e = read_text_limited(&link, 1024).expect_err("a device");
        assert!(e.to_string().contains("a device"), "{e}");
    }

    #[test]
    fn a_small_file_is_read() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("a.toml");
        std::fs::write(&p, "seed = 1\n").expect("write");
        assert_eq!(read_text_limited(&p, 100).expect("read"), "seed = 1\n");
        check_input_file(&p, 100).expect("small");
        assert!(check_input_file(&p, 3).is_err());
    }
}
