//! The beam analyzer's line: the simulated analyzer served with its own
//! sentence codec.

use std::io::{self, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::line::transient;
use crate::backend::devices::BeamAnalyzer;
use crate::serial::Halves;
use crate::serial::analyzer::{AnalyzerReply, AnalyzerRequest, decode_sentence};
use crate::serial::protocol::{Frame, LineReader};
use crate::sim::SimCell;
use crate::sim::beam::SimAnalyzer;

/// Serve the beam analyzer's codec for `sim` until the PC closes the line or
/// `shutdown` is raised. Returns at once if the scenario has no analyzer.
///
/// # Errors
/// The reader or writer fails for good.
pub fn serve_analyzer(
    sim: &SimCell,
    (reader, mut writer): Halves,
    shutdown: &AtomicBool,
) -> io::Result<()> {
    let Some(mut analyzer) =
        SimAnalyzer::new(Arc::clone(&sim.world), sim.clock(), sim.stop_signal())
    else {
        return Ok(());
    };
    let mut lines = LineReader::new(reader);
    loop {
        if shutdown.load(Ordering::SeqCst) {
            return Ok(());
        }
        let raw = match lines.read_frame() {
            Ok(Frame::Line(raw)) => raw,
            Ok(Frame::TooLong { .. }) => continue,
            Ok(Frame::Eof) => return Ok(()),
            Err(e) if transient(&e) => continue,
            Err(e) => return Err(e),
        };
        // Hung up while the request was on its way: it goes unanswered and
        // the line closes (the writer is dropped).
        if shutdown.load(Ordering::SeqCst) {
            return Ok(());
        }
        let Ok(req) = decode_sentence(&raw).and_then(|f| AnalyzerRequest::decode(&f)) else {
            continue;
        };
        let reply = match req {
            AnalyzerRequest::Info { id } => AnalyzerReply::Info {
                id,
                info: analyzer.info(),
            },
            AnalyzerRequest::Measure { id } => match analyzer.measure() {
                Ok(m) => AnalyzerReply::Beam {
                    id,
                    d4s_x_um: m.d4s_x_um,
                    d4s_y_um: m.d4s_y_um,
                    centroid_x_mm: m.centroid_x_mm,
                    centroid_y_mm: m.centroid_y_mm,
                    power_w: m.power_w,
                },
                Err(error) => AnalyzerReply::Error { id, error },
            },
        };
        match writer
            .write_all(&reply.encode())
            .and_then(|()| writer.flush())
        {
            Ok(()) => {}
            Err(e) if transient(&e) => {}
            Err(e) => return Err(e),
        }
    }
}
