//! The GUI's context layer: what every panel uses and none owns — the live
//! state the runtime's events build ([`live`]), the operator's requests
//! ([`actions`]), the preferences, the native dialogs, the theme, the
//! widgets, the strip chart and the 3-D view, and what a panel is
//! ([`panel`]). The panels (`crate::panels`) are built on it, the shell
//! (`crate::app`) on both — the split rerun makes between
//! `re_viewer_context` and `re_viewer`. Nothing here names a panel or the
//! shell.

pub mod actions;
pub mod decimate;
pub mod dialogs;
pub mod live;
pub mod panel;
pub mod prefs;
pub mod run;
pub mod strip_chart;
pub mod theme;
pub mod view3d;
pub mod widgets;

pub use panel::{Panel, PanelContext};
