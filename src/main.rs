//! The `seampilot` binary: the command line, or the GUI when no subcommand is given.

fn main() -> std::process::ExitCode {
    seampilot::cli::main_with(seampilot::app::run)
}
