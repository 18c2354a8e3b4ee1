//! A camera that is a program: raw RGB frames (`rgb24`, `width * height * 3` bytes each, one
//! after another) read from a command's standard output, so anything ffmpeg or GStreamer can
//! open (a V4L2 webcam, a network stream, a test pattern) is served. A reader thread keeps the
//! latest whole frame; the camera thread takes it at the camera's pace, as it renders the
//! simulator's, so a client gets the newest frame and a fast program costs only its reads.
//!
//! The command runs under `sh -c` (the operator's command line, with its quoting), in a
//! process group of its own, which is killed whole when the source is dropped (a shell may
//! leave the program it started running, holding the pipe open). When the command exits, the
//! source says why once on stderr and has no frame from then on (clients are told there is no
//! such device); the rest of the server, and a robot server beside it, go on.

use std::io::{self, Read};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use dsh_base::lock_ignoring_poison;

use crate::source::{Frame, FrameSource};

/// What the reader thread leaves for the camera thread.
#[derive(Default)]
struct Latest {
    frame: Option<Arc<Frame>>,
    /// Why the frames ended, once they have.
    ended: Option<String>,
}

/// Frames from a command's standard output.
pub struct CommandSource {
    latest: Arc<Mutex<Latest>>,
    child: Child,
    reader: Option<JoinHandle<()>>,
}

impl CommandSource {
    /// Starts `command` (under `sh -c`), reading `width` x `height` RGB frames from it. An
    /// error when it cannot be started.
    pub fn spawn(command: &str, width: usize, height: usize) -> io::Result<CommandSource> {
        let bytes = width
            .checked_mul(height)
            .and_then(|n| n.checked_mul(3))
            .filter(|&n| n > 0 && width <= 4096 && height <= 4096)
            .ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "a frame is 1 to 4096 pixels a side",
                )
            })?;
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(command)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()?;
        let mut out = child.stdout.take().expect("stdout was piped");
        let latest = Arc::new(Mutex::new(Latest::default()));
        let shared = latest.clone();
        let what = command.to_owned();
        let reader = std::thread::Builder::new()
            .name("oculo-command".into())
            .spawn(move || {
                let why = loop {
                    let mut rgb = vec![0; bytes];
                    match out.read_exact(&mut rgb) {
                        Ok(()) => {
                            let frame = Frame::new(width, height, rgb).map(Arc::new);
                            lock_ignoring_poison(&shared).frame = frame;
                        }
                        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
                            break "its output ended (the command exited)".to_owned();
                        }
                        Err(e) => break format!("reading its output failed: {e}"),
                    }
                };
                dsh_base::log::warn!("oculo", "the camera command {what:?} stopped: {why}");
                let mut latest = lock_ignoring_poison(&shared);
                latest.frame = None;
                latest.ended = Some(why);
            })?;
        Ok(CommandSource {
            latest,
            child,
            reader: Some(reader),
        })
    }

    /// Why the frames ended, once they have (None while the command runs).
    pub fn ended(&self) -> Option<String> {
        lock_ignoring_poison(&self.latest).ended.clone()
    }
}

impl FrameSource for CommandSource {
    fn capture(&mut self, device: u32, _pan_deg: f64) -> Option<Arc<Frame>> {
        (device == 0)
            .then(|| lock_ignoring_poison(&self.latest).frame.clone())
            .flatten()
    }
}

impl Drop for CommandSource {
    /// Stops the command's whole process group (its reader then sees the end of its output)
    /// and reaps it. `kill(1)` signals a group; std alone signals one process.
    fn drop(&mut self) {
        let group = format!("-{}", self.child.id());
        let killed = Command::new("kill")
            .args(["-KILL", "--", &group])
            .stderr(Stdio::null())
            .status();
        if !killed.is_ok_and(|s| s.success()) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
        if let Some(reader) = self.reader.take() {
            let _ = reader.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    fn wait_for<T>(mut f: impl FnMut() -> Option<T>) -> Option<T> {
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end {
            if let Some(v) = f() {
                return Some(v);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }

    #[test]
    fn frames_are_read_from_the_commands_output_and_its_end_is_told() {
        // Two 2x1 frames, then the command exits.
        let command = r"printf '\001\002\003\004\005\006\007\010\011\012\013\014'";
        let mut source = CommandSource::spawn(command, 2, 1).unwrap();
        let ended = wait_for(|| source.ended()).expect("the command ends");
        assert!(ended.contains("exited"), "{ended}");
        assert_eq!(source.capture(0, 0.0), None, "no frame once it has ended");
    }

    #[test]
    fn the_latest_frame_is_served_to_device_0_only() {
        let command = r"printf '\001\002\003\004\005\006'; sleep 5";
        let mut source = CommandSource::spawn(command, 2, 1).unwrap();
        let frame = wait_for(|| source.capture(0, 0.0)).expect("a frame");
        assert_eq!(frame.rgb, [1, 2, 3, 4, 5, 6]);
        assert_eq!(source.capture(1, 0.0), None);
        assert_eq!(source.ended(), None, "still running");
        let t0 = Instant::now();
        drop(source);
        assert!(
            t0.elapsed() < Duration::from_secs(2),
            "dropping stops the command"
        );
    }

    #[test]
    fn a_bad_size_is_refused() {
        assert!(CommandSource::spawn("true", 0, 10).is_err());
        assert!(CommandSource::spawn("true", 5000, 10).is_err());
    }
}
