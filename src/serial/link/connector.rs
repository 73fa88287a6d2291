//! Opening the controller line: the [`Connector`] the link opens (and
//! re-opens) it through, and the serial port one.

use std::io::{self, Read, Write};
use std::time::Duration;

/// A byte stream split into its two directions.
pub type Halves = (Box<dyn Read + Send>, Box<dyn Write + Send>);

/// Opens (and re-opens) a line: a serial port, a pseudo-terminal, or an
/// in-process pipe in tests.
pub trait Connector: Send {
    /// The port's name, for error messages.
    fn port(&self) -> &str;

    /// Open the line.
    ///
    /// # Errors
    /// The port cannot be opened.
    fn connect(&mut self) -> io::Result<Halves>;
}

/// A serial port (or a pty's slave device) by path, 8N1.
#[derive(Debug, Clone)]
pub struct PortConnector {
    path: String,
    baud: u32,
}

impl PortConnector {
    /// The port at `path` at `baud` bits per second.
    #[must_use]
    pub fn new(path: &str, baud: u32) -> Self {
        Self {
            path: path.to_owned(),
            baud,
        }
    }
}

/// How long the reader blocks before it looks at the shutdown flag.
const READ_POLL: Duration = Duration::from_millis(20);
/// How long a write may wait for room in the port's buffer.
const WRITE_TIMEOUT: Duration = Duration::from_millis(500);

impl Connector for PortConnector {
    fn port(&self) -> &str {
        &self.path
    }

    fn connect(&mut self) -> io::Result<Halves> {
        use serialport::SerialPort as _;
        let reader = serialport::new(&self.path, self.baud)
            .timeout(READ_POLL)
            .open_native()
            .map_err(io::Error::from)?;
        let mut writer = reader.try_clone_native().map_err(io::Error::from)?;
        writer.set_timeout(WRITE_TIMEOUT).map_err(io::Error::from)?;
        // Whatever waited in the buffers belongs to an earlier session.
        reader
            .clear(serialport::ClearBuffer::All)
            .map_err(io::Error::from)?;
        Ok((Box::new(reader), Box::new(writer)))
    }
}
