//! Cuts a received byte stream into lines, dropping (and counting) lines over the 2048-byte limit.
//!
//! A line longer than [`MAX_LINE`] is dropped whole: the bytes already buffered and everything
//! up to its newline, however many chunks it spans. Raw image bodies are taken out of the same
//! buffer with [`LineSplitter::take_raw`], because the bytes after a header line may already be
//! here.

/// Longest accepted line, newline excluded.
pub const MAX_LINE: usize = 2048;

/// Counters of a [`LineSplitter`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LineStats {
    pub bytes_in: u64,
    /// Lines returned.
    pub lines: u64,
    /// Lines dropped for exceeding [`MAX_LINE`].
    pub overlong: u64,
    /// Bytes dropped with them.
    pub dropped_bytes: u64,
}

/// Incremental line splitter.
#[derive(Debug, Clone, Default)]
pub struct LineSplitter {
    buf: Vec<u8>,
    /// Inside an overlong line: drop bytes until its newline.
    discarding: bool,
    stats: LineStats,
}

impl LineSplitter {
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends received bytes; call [`LineSplitter::next_line`] until `None` afterwards.
    pub fn push(&mut self, bytes: &[u8]) {
        self.stats.bytes_in += bytes.len() as u64;
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete line without its `\n` (and without a `\r` before it).
    pub fn next_line(&mut self) -> Option<Vec<u8>> {
        loop {
            let Some(nl) = self.buf.iter().position(|&b| b == b'\n') else {
                if self.discarding || self.buf.len() > MAX_LINE {
                    if !self.discarding {
                        self.stats.overlong += 1;
                        self.discarding = true;
                    }
                    self.stats.dropped_bytes += self.buf.len() as u64;
                    self.buf.clear();
                }
                return None;
            };
            let mut line: Vec<u8> = self.buf.drain(..=nl).collect();
            line.pop();
            if self.discarding || line.len() > MAX_LINE {
                if !self.discarding {
                    self.stats.overlong += 1;
                }
                self.discarding = false;
                self.stats.dropped_bytes += line.len() as u64 + 1;
                continue;
            }
            if line.last() == Some(&b'\r') {
                line.pop();
            }
            self.stats.lines += 1;
            return Some(line);
        }
    }

    /// Takes up to `max` buffered bytes as raw data (an image body after its header line).
    pub fn take_raw(&mut self, max: usize) -> Vec<u8> {
        let n = max.min(self.buf.len());
        self.buf.drain(..n).collect()
    }

    /// Bytes buffered and not yet returned.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    pub fn stats(&self) -> &LineStats {
        &self.stats
    }
}
