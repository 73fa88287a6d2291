//! seampilot's own JSON: the tool or path file itself, pretty-printed as
//! `save` writes it (schema in `docs/files.md` and `docs/paths.md`). Numbers
//! are written in full (shortest round-trip form): nothing is rounded.

use serde::Serialize;

use crate::files::path::PathFile;
use crate::files::tool::ToolFile;

fn pretty<T: Serialize>(value: &T) -> String {
    // These types serialize to JSON without fail (no maps with non-string
    // keys, no non-finite numbers: export checks finiteness first).
    let mut s = serde_json::to_string_pretty(value).unwrap_or_default();
    s.push('\n');
    s
}

pub(super) fn tool(t: &ToolFile) -> String {
    pretty(t)
}

pub(super) fn path(p: &PathFile) -> String {
    pretty(p)
}
