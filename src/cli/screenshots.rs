//! `seampilot screenshots`: render every panel of the GUI in a deterministic
//! state to PNG files (1366×768), headless.

use std::path::PathBuf;

use clap::Args;

/// Arguments of `seampilot screenshots`.
#[derive(Debug, Args)]
pub struct ScreenshotsArgs {
    /// Directory for the PNG files.
    #[arg(long, default_value = "screenshots")]
    pub out: PathBuf,
}

/// Render and list the files written.
pub fn run(a: &ScreenshotsArgs) -> anyhow::Result<()> {
    for f in crate::app::screenshots::render_all(&a.out)? {
        outln!("{}", f.display())?;
    }
    Ok(())
}
