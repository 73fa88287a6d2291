//! seampilot — operator software for a robotic laser-welding cell.
//!
//! The library holds everything; `main.rs` only parses the command line and
//! opens the GUI. See the README for the map of the modules.

pub mod app;
pub mod backend;
pub mod cli;
pub mod files;
pub mod geometry;
pub mod model;
pub mod panels;
pub mod runtime;
pub mod serial;
pub mod sim;
pub mod ui;
