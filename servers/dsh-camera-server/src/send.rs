//! A frame to one client: the header line (`1018 tag dev 320 240 3`) and the pixels queued as two
//! messages, so the client's writer puts them on the socket in two writes, as the 2007
//! networkserver did.
//!
//! Why two writes: JDE 3.x clients (`jde.c` 3.4, jdeneo 0.1) copy the image bytes that arrive in
//! the same `read` as the header with `strncpy`, which stops at the first 0 byte and zero-fills
//! the rest of what it copies; only the bytes of later reads are copied whole. When header and
//! pixels land in one read, the pixel bytes of that read after its first 0 come out 0 (676 of
//! 230,400 bytes wrong per frame of the simulated camera, as measured). A header written alone,
//! with `TCP_NODELAY`, usually reaches the client before the pixels, so its first read holds
//! only the header. This makes the bug less likely; nothing a server does can rule it out (a
//! client that reads late gets both in one read whatever the writes were).
use std::sync::Arc;

use dsh_net::server::Outbox;

use crate::convert::Encoded;

/// Where a client's messages go: its [`Outbox`], or a recorder in tests.
pub(crate) trait Sink {
    /// Queues one message; false when it was dropped.
    fn send(&self, message: Arc<[u8]>) -> bool;
}

impl Sink for Outbox {
    fn send(&self, message: Arc<[u8]>) -> bool {
        Outbox::send(self, message)
    }
}

/// What became of a frame sent to a client.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sent {
    /// Header and pixels queued.
    Whole,
    /// Nothing queued (the client's queue is full or it is gone): the client loses this frame.
    Dropped,
    /// The header went but the pixels were dropped: the client's stream is out of step (it would
    /// read whatever comes next as pixels), so its session must end.
    OutOfStep,
}

/// Queues `frame`'s header, then its pixels, as two messages.
pub(crate) fn send_frame(sink: &impl Sink, frame: &Encoded) -> Sent {
    if !sink.send(Arc::clone(&frame.header)) {
        return Sent::Dropped;
    }
    if !sink.send(Arc::clone(&frame.pixels)) {
        return Sent::OutOfStep;
    }
    Sent::Whole
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    use dsh_proto::jde::ImageKind;

    use crate::convert::encode_parts;
    use crate::source::Pattern;

    /// Records each message as one write; refuses every message after `room`.
    struct Recorder {
        writes: RefCell<Vec<Vec<u8>>>,
        room: usize,
    }

    impl Sink for Recorder {
        fn send(&self, message: Arc<[u8]>) -> bool {
            let mut w = self.writes.borrow_mut();
            if w.len() >= self.room {
                return false;
            }
            w.push(message.to_vec());
            true
        }
    }

    fn recorder(room: usize) -> Recorder {
        Recorder {
            writes: RefCell::new(Vec::new()),
            room,
        }
    }

    #[test]
    fn the_header_and_the_pixels_are_two_writes() {
        let frame = encode_parts(&Pattern::frame(320, 240), ImageKind::RgbSif, 0, 7);
        let sink = recorder(usize::MAX);
        assert_eq!(send_frame(&sink, &frame), Sent::Whole);
        let writes = sink.writes.into_inner();
        assert_eq!(writes.len(), 2);
        assert_eq!(writes[0], b"1018 7 0 320 240 3\n");
        assert_eq!(writes[1].len(), 230_400);
        assert_eq!(&writes[1][..], &frame.pixels[..]);
    }

    #[test]
    fn a_full_queue_drops_the_frame_or_puts_the_stream_out_of_step() {
        let frame = encode_parts(&Pattern::frame(320, 240), ImageKind::Grey, 1, 2);
        assert_eq!(send_frame(&recorder(0), &frame), Sent::Dropped);
        assert_eq!(send_frame(&recorder(1), &frame), Sent::OutOfStep);
    }
}
