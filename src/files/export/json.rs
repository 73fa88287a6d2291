//! seampilot's own JSON: the tool or path file itself, pretty-printed as
//! `save` writes it (schema in `docs/files.md` and `docs/paths.md`). Numbers
//! are written in full (shortest round-trip form): nothing is rounded.
//!
//! With `--rotation matrix|quaternion` every `trans` and `location` also
//! carries its orientation as `rotation_matrix` (rows) or `quaternion_wxyz`
//! beside it, for programs that do not speak Z-Y-Z. The file still loads: the
//! loader checks each against its `trans` and drops it.

use serde::Serialize;
use serde_json::Value;

use super::RotationColumns;
use crate::files::path::PathFile;
use crate::files::tool::ToolFile;

fn pretty<T: Serialize>(value: &T) -> String {
    // These types serialize to JSON without fail (no maps with non-string
    // keys, no non-finite numbers: export checks finiteness first).
    let mut s = serde_json::to_string_pretty(value).unwrap_or_default();
    s.push('\n');
    s
}

/// The derived field's name and value for one `trans`.
fn derived(trans: &Value, rotation: RotationColumns) -> Option<(&'static str, Value)> {
    let t: [f64; 6] = serde_json::from_value(trans.clone()).ok()?;
    let v = rotation.values(&t);
    match rotation {
        RotationColumns::Zyz => None,
        RotationColumns::Matrix => Some((
            "rotation_matrix",
            Value::from(v.chunks(3).map(<[f64]>::to_vec).collect::<Vec<_>>()),
        )),
        RotationColumns::Quaternion => Some(("quaternion_wxyz", Value::from(v))),
    }
}

/// Add the derived orientation beside every `key` in the objects of `v`.
fn carry(v: &mut Value, key: &str, rotation: RotationColumns) {
    match v {
        Value::Object(map) => {
            if let Some((name, value)) = map.get(key).and_then(|t| derived(t, rotation)) {
                map.insert(name.to_owned(), value);
            }
            for child in map.values_mut() {
                carry(child, key, rotation);
            }
        }
        Value::Array(items) => {
            for child in items {
                carry(child, key, rotation);
            }
        }
        _ => {}
    }
}

fn with_rotation<T: Serialize>(file: &T, rotation: RotationColumns) -> String {
    if rotation == RotationColumns::Zyz {
        return pretty(file);
    }
    let mut v = serde_json::to_value(file).unwrap_or(Value::Null);
    carry(&mut v, "trans", rotation);
    carry(&mut v, "location", rotation);
    pretty(&v)
}

pub(super) fn tool(t: &ToolFile, rotation: RotationColumns) -> String {
    with_rotation(t, rotation)
}

pub(super) fn path(p: &PathFile, rotation: RotationColumns) -> String {
    with_rotation(p, rotation)
}
