//! Names the teach panel's output files: the journal of a run
//! (`teach-CELL.journal.jsonl`) and the saved path (`CELL-YYYYMMDD-HHMMSS.path.json`),
//! file-safe and never over an existing file.

use std::path::{Path, PathBuf};

use crate::files::path::PathFile;

/// The journal of a new teach on `cell` in `folder`: `teach-CELL.journal.jsonl`,
/// or the first free `teach-CELL-N.journal.jsonl`.
pub(super) fn journal_path(folder: &Path, cell: &str) -> PathBuf {
    free_name(
        folder,
        &format!("teach-{}", file_safe(cell)),
        ".journal.jsonl",
    )
}

/// Where "Save path" puts `file` in `folder`: its default name, or the first
/// free one after it.
pub(super) fn quick_save_path(folder: &Path, file: &PathFile) -> PathBuf {
    free_name(folder, &default_stem(file), ".path.json")
}

/// The file name "Save as…" offers for `file`.
pub(super) fn path_file_name(file: &PathFile) -> String {
    format!("{}.path.json", default_stem(file))
}

/// `folder/STEM.EXT`, or `STEM-2.EXT`, … — the first that does not exist.
fn free_name(folder: &Path, stem: &str, ext: &str) -> PathBuf {
    let first = folder.join(format!("{stem}{ext}"));
    if !first.exists() {
        return first;
    }
    (2..10_000)
        .map(|i| folder.join(format!("{stem}-{i}{ext}")))
        .find(|p| !p.exists())
        .unwrap_or(first)
}

/// Letters, digits, `-` and `_` only.
fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `CELL-YYYYMMDD-HHMMSS` from the path's metadata.
fn default_stem(f: &PathFile) -> String {
    let date: String = f.meta.date.chars().filter(char::is_ascii_digit).collect();
    let stamp = if date.len() >= 14 {
        format!("{}-{}", &date[..8], &date[8..14])
    } else {
        date
    };
    file_safe(&format!("{}-{stamp}", f.meta.cell))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_names_do_not_overwrite_and_stems_are_file_safe() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = free_name(dir.path(), "teach-sine", ".journal.jsonl");
        assert_eq!(a, dir.path().join("teach-sine.journal.jsonl"));
        std::fs::write(&a, "x").expect("write");
        let b = free_name(dir.path(), "teach-sine", ".journal.jsonl");
        assert_eq!(b, dir.path().join("teach-sine-2.journal.jsonl"));
        assert_eq!(file_safe("paper.toml sine/1"), "paper_toml_sine_1");
    }
}
