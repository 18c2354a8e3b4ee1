//! The byte pipe to the Pioneer: a TCP socket, or a serial device opened with std and set raw
//! by `stty` (no termios binding is needed, and no unsafe code: `stty -F DEV BAUD raw -echo min
//! 0 time 1` makes a read return after at most 100 ms of silence).
use std::fs::{File, OpenOptions};
use std::io::{self, ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::path::Path;
use std::process::Command as Process;
use std::time::Duration;

use crate::config::RobotLink;

pub(crate) enum Transport {
    Tcp(TcpStream),
    Serial(File),
}

/// A read that found nothing within its timeout.
pub(crate) const IDLE: usize = 0;

impl Transport {
    pub(crate) fn open(link: &RobotLink, timeout: Duration) -> io::Result<Transport> {
        match link {
            RobotLink::Tcp(addr) => {
                let addr = addr.to_socket_addrs()?.next().ok_or_else(|| {
                    io::Error::new(ErrorKind::InvalidInput, format!("no address for {addr}"))
                })?;
                let stream = TcpStream::connect_timeout(&addr, timeout)?;
                stream.set_nodelay(true)?;
                Ok(Transport::Tcp(stream))
            }
            RobotLink::Serial { device, baud } => open_serial(device, *baud),
        }
    }

    /// Reads what arrives within `timeout`: `Ok(IDLE)` when nothing did, an error at EOF.
    pub(crate) fn read(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        match self {
            Transport::Tcp(s) => {
                s.set_read_timeout(Some(timeout.max(Duration::from_millis(1))))?;
                match s.read(buf) {
                    Ok(0) => Err(ErrorKind::UnexpectedEof.into()),
                    Ok(n) => Ok(n),
                    Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                        Ok(IDLE)
                    }
                    Err(e) => Err(e),
                }
            }
            // VTIME bounds the wait; 0 bytes means silence, not EOF, on a tty.
            Transport::Serial(f) => f.read(buf),
        }
    }

    pub(crate) fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        match self {
            Transport::Tcp(s) => s.write_all(bytes),
            Transport::Serial(f) => f.write_all(bytes),
        }
    }
}

fn open_serial(device: &Path, baud: u32) -> io::Result<Transport> {
    let status = Process::new("stty")
        .arg("-F")
        .arg(device)
        .args([&baud.to_string(), "raw", "-echo", "-ixon", "-crtscts"])
        .args(["min", "0", "time", "1"])
        .status()?;
    if !status.success() {
        return Err(io::Error::other(format!(
            "stty could not configure {}",
            device.display()
        )));
    }
    let file = OpenOptions::new().read(true).write(true).open(device)?;
    Ok(Transport::Serial(file))
}
