//! The fuzz targets, as plain functions over bytes that panic when an invariant breaks, so the
//! same code runs under AFL++ (the `afl` feature's binaries, see `fuzz/run.sh`) and in
//! `cargo test` over the seed corpus and every input that once crashed (`tests/corpus.rs`).
//!
//! * [`p2os_stream`]: a byte stream through the P2OS [`Decoder`], fed whole and in chunks;
//! * [`p2os_packet`]: one packet (type byte + payload, no framing or checksum to get right)
//!   through every typed decoder and back;
//! * [`jde_line`]: one line through [`Message::parse`] and back, and the 20-byte name field;
//! * [`line_splitter`]: a server's byte stream (lines and image bodies) through [`LineSplitter`]
//!   in chunks, against a reference that splits the whole stream at once.
//!
//! Beyond "does not panic", each target checks what the codec promises: counters that account
//! for every byte, the same packets and lines whatever the chunking, and decode -> encode ->
//! decode giving the value back (up to the limits the encoders document: 32 sonar readings per
//! SIP, 32 laser readings per packet, 199-byte strings) with encode a fixed point.
use std::mem::discriminant;

use dsh_proto::jde::{
    LineSplitter, LineStats, MAX_LINE, Message, NAME_LEN, encode_name, parse_name,
};
use dsh_proto::p2os::{
    Arg, Command, ConfigPac, Decoder, LaserPacket, MAX_LASER_READINGS_PER_PACKET, MAX_PAYLOAD,
    Packet, Phase, ServerPacket, SimStat, Sip,
};

/// A fuzz target: panics when an invariant breaks.
pub type Target = fn(&[u8]);

/// The targets by name, for the replay test and tools.
pub const TARGETS: [(&str, Target); 4] = [
    ("p2os_stream", p2os_stream),
    ("p2os_packet", p2os_packet),
    ("jde_line", jde_line),
    ("line_splitter", line_splitter),
];

/// Chunk lengths drawn from one seed byte: single bytes, a few bytes, up to a read buffer.
struct Chunks(u32);

impl Chunks {
    fn new(seed: u8) -> Self {
        Chunks(u32::from(seed).wrapping_mul(0x9E37_79B9) | 1)
    }

    fn next_len(&mut self) -> usize {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let r = (self.0 >> 8) as usize;
        match self.0 >> 30 {
            0 => 1,
            1 => 1 + r % 8,
            2 => 1 + r % 300,
            _ => 1 + r % 5000,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// P2OS

fn assert_balanced(d: &Decoder) {
    let s = d.stats();
    assert_eq!(
        s.bytes_in,
        s.packet_bytes + s.discarded_bytes + d.pending() as u64,
        "every byte is in a packet, discarded or pending: {s:?}"
    );
    assert!(s.garbage_bytes <= s.discarded_bytes, "{s:?}");
}

fn drain(d: &mut Decoder, out: &mut Vec<Packet>) {
    while let Some(p) = d.next_packet() {
        out.push(p);
    }
}

/// The packets of `stream` pushed at once, each with the offset where its bytes start (every
/// byte before the decoder's read position is in a packet or discarded).
fn decode_at(max_count: u8, stream: &[u8]) -> Vec<(usize, Packet)> {
    let mut d = Decoder::new(max_count);
    d.push(stream);
    let mut out = Vec::new();
    while let Some(p) = d.next_packet() {
        let s = d.stats();
        let end = (s.packet_bytes + s.discarded_bytes) as usize;
        out.push((end - (p.payload.len() + 6), p));
    }
    out
}

/// A packet every decoder accepts: ARIA's ENABLE 1.
const ENABLE: [u8; 9] = [0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x01, 0x00, 0x05, 0x3B];

/// First byte: bit 0 picks the count limit (a server's 200 or a client's 255), the rest seeds
/// the chunking; the other bytes are the stream.
pub fn p2os_stream(data: &[u8]) {
    let Some((&config, stream)) = data.split_first() else {
        return;
    };
    let max_count = if config & 1 == 0 {
        Decoder::SERVER_MAX_COUNT
    } else {
        u8::MAX
    };
    let mut whole = Decoder::new(max_count);
    whole.push(stream);
    let mut whole_packets = Vec::new();
    drain(&mut whole, &mut whole_packets);
    assert_balanced(&whole);

    let mut chunked = Decoder::new(max_count);
    let mut chunks = Chunks::new(config >> 1);
    let mut chunked_packets = Vec::new();
    let mut rest = stream;
    while !rest.is_empty() {
        let n = chunks.next_len().min(rest.len());
        chunked.push(&rest[..n]);
        rest = &rest[n..];
        drain(&mut chunked, &mut chunked_packets);
        assert_balanced(&chunked);
        // Whatever is pending could still start a packet.
        let pending = &stream[stream.len() - rest.len() - chunked.pending()..][..chunked.pending()];
        assert!(
            pending.is_empty() || pending[0] == 0xFA,
            "pending bytes start at a header: {pending:02X?}"
        );
    }
    assert_eq!(
        whole_packets, chunked_packets,
        "chunking changed the packets"
    );
    assert_eq!(
        whole.stats(),
        chunked.stats(),
        "chunking changed the counters"
    );
    assert_eq!(whole.pending(), chunked.pending());

    for p in &whole_packets {
        assert!(p.payload.len() + 3 <= usize::from(max_count), "{p:?}");
        check_packet(p);
    }

    // Each packet re-frames to the very bytes it came from; and a good packet after whatever
    // came before is found (resynchronisation), unless a packet accepted before overlaps it.
    // The zeros after it complete any candidate cut off in the stream (a robot keeps sending),
    // so that its checksum is tried.
    let mut followed = stream.to_vec();
    followed.extend_from_slice(&ENABLE);
    followed.extend_from_slice(&[0; 258]);
    let at = decode_at(max_count, &followed);
    let mut end = 0;
    for (start, p) in &at {
        assert!(*start >= end, "packets overlap");
        end = start + p.payload.len() + 6;
        assert_eq!(
            p.to_bytes(),
            followed[*start..end],
            "a packet re-frames to its bytes"
        );
    }
    let found = at
        .iter()
        .any(|(start, p)| *start == stream.len() && p.to_bytes() == ENABLE);
    let covered = at
        .iter()
        .any(|(start, p)| *start < stream.len() && start + p.payload.len() + 6 > stream.len());
    assert!(
        found || covered,
        "ENABLE after the stream was lost: {:?}",
        at.last()
    );

    for d in [&mut whole, &mut chunked] {
        d.flush_partial();
        assert_eq!(d.pending(), 0);
        assert_balanced(d);
        let s = *d.stats();
        assert_eq!(s.packets, whole_packets.len() as u64);
    }
    assert_eq!(whole.stats(), chunked.stats());
}

/// First byte: the type (or command) byte; the rest: the payload, cut at 252 bytes.
pub fn p2os_packet(data: &[u8]) {
    let Some((&kind, payload)) = data.split_first() else {
        return;
    };
    let p = Packet::new(kind, payload[..payload.len().min(MAX_PAYLOAD)].to_vec());
    assert_frames(&p);
    check_packet(&p);
}

/// `p` framed decodes back to itself alone.
fn assert_frames(p: &Packet) {
    assert!(p.payload.len() <= MAX_PAYLOAD);
    let bytes = p.to_bytes();
    assert_eq!(bytes.len(), p.payload.len() + 6);
    let mut d = Decoder::new(u8::MAX);
    d.push(&bytes);
    assert_eq!(d.next_packet().as_ref(), Some(p), "framing round trip");
    assert_eq!(d.next_packet(), None);
    assert_eq!(d.pending(), 0);
    assert_eq!(d.stats().rejected() + d.stats().garbage_bytes, 0);
}

/// Decodes `p` every way it can be read; whatever decodes must encode and decode back.
fn check_packet(p: &Packet) {
    if let Ok(arg) = Arg::parse(&p.payload) {
        let mut bytes = Vec::new();
        arg.encode(&mut bytes);
        let again = Arg::parse(&bytes).expect("an encoded argument parses");
        assert_eq!(again, arg_within_limits(arg), "argument round trip");
    }
    for phase in [Phase::Sync, Phase::Connected] {
        if let Ok(command) = Command::from_packet(p, phase) {
            let encoded = command.to_packet();
            let again = Command::from_packet(&encoded, phase).unwrap_or_else(|e| {
                panic!("{command:?} encodes to {encoded:?}, which does not decode: {e}")
            });
            assert_eq!(
                again,
                command_within_limits(command),
                "command round trip of {p:?}"
            );
            assert_eq!(
                again.to_packet(),
                encoded,
                "command encoding is a fixed point"
            );
            if encoded.payload.len() <= MAX_PAYLOAD {
                assert_frames(&encoded);
            }
        }
    }
    if let Ok(packet) = ServerPacket::from_packet(p) {
        let encoded = packet.to_packet();
        let again = ServerPacket::from_packet(&encoded).unwrap_or_else(|e| {
            panic!("{packet:?} encodes to {encoded:?}, which does not decode: {e}")
        });
        assert_eq!(
            again,
            server_packet_within_limits(packet),
            "server packet round trip of {p:?}"
        );
        assert_eq!(
            again.to_packet(),
            encoded,
            "server packet encoding is a fixed point"
        );
        if encoded.payload.len() <= MAX_PAYLOAD {
            assert_frames(&encoded);
        }
    }
    // The typed decoders on their own, whatever the type byte says.
    let _ = Sip::from_packet(p);
    let _ = LaserPacket::from_packet(p);
    if let Ok(stat) = SimStat::from_payload(&p.payload) {
        let again = SimStat::from_payload(&stat.to_packet().payload).expect("SIMSTAT re-decodes");
        assert_eq!(again, stat, "SIMSTAT round trip");
    }
    let config = ConfigPac::from_payload(&p.payload);
    assert_eq!(
        ConfigPac::from_payload(&config.to_packet().payload),
        config,
        "CONFIGpac round trip"
    );
}

fn cut(bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len().min(Arg::MAX_STR);
    bytes[..n].to_vec()
}

fn arg_within_limits(arg: Arg) -> Arg {
    match arg {
        Arg::Str(s) => Arg::Str(cut(s)),
        other => other,
    }
}

fn command_within_limits(command: Command) -> Command {
    match command {
        Command::SimMessage(s) => Command::SimMessage(cut(s)),
        other => other,
    }
}

fn server_packet_within_limits(packet: ServerPacket) -> ServerPacket {
    match packet {
        ServerPacket::Sip(mut sip) => {
            sip.sonar.truncate(Sip::MAX_SONAR);
            ServerPacket::Sip(sip)
        }
        ServerPacket::Laser(mut laser) => {
            laser.readings.truncate(MAX_LASER_READINGS_PER_PACKET);
            ServerPacket::Laser(laser)
        }
        other => other,
    }
}

// ---------------------------------------------------------------------------------------------
// JDE

/// The float fields of a message with the rounding its line format allows (half a unit in the
/// last decimal written).
fn floats(m: &Message) -> Vec<(f64, f64)> {
    const D1: f64 = 0.05;
    const D5: f64 = 0.000_005;
    const D6: f64 = 0.000_000_5;
    match m {
        Message::Sonars { readings, .. } => readings.iter().map(|(_, mm)| (*mm, D1)).collect(),
        Message::Encoders {
            x_mm,
            y_mm,
            theta_deg,
            ..
        } => vec![(*x_mm, D1), (*y_mm, D1), (*theta_deg, D5)],
        Message::Battery { volts, .. } => vec![(*volts, D1)],
        Message::DriveSpeed { v_mm_s, acc } => vec![(*v_mm_s, D1), (*acc, D1)],
        Message::SteerSpeed { w_deg_s, acc } => vec![(*w_deg_s, D1), (*acc, D1)],
        Message::PantiltEncoders {
            pan_deg, tilt_deg, ..
        } => vec![(*pan_deg, D6), (*tilt_deg, D6)],
        Message::PantiltLimits {
            max_pan,
            max_tilt,
            min_pan,
            min_tilt,
            max_pan_speed,
            max_tilt_speed,
        } => [
            max_pan,
            max_tilt,
            min_pan,
            min_tilt,
            max_pan_speed,
            max_tilt_speed,
        ]
        .iter()
        .map(|v| (**v, D6))
        .collect(),
        Message::PantiltPosition {
            pan_deg,
            tilt_deg,
            speeds,
        } => {
            let mut v = vec![(*pan_deg, D1), (*tilt_deg, D1)];
            if let Some((p, t)) = speeds {
                v.extend([(*p, D1), (*t, D1)]);
            }
            v
        }
        _ => Vec::new(),
    }
}

/// The message with every float replaced by 0, to compare the rest exactly.
fn without_floats(m: &Message) -> Message {
    let mut m = m.clone();
    match &mut m {
        Message::Sonars { readings, .. } => readings.iter_mut().for_each(|(_, mm)| *mm = 0.0),
        Message::Encoders {
            x_mm,
            y_mm,
            theta_deg,
            ..
        } => (*x_mm, *y_mm, *theta_deg) = (0.0, 0.0, 0.0),
        Message::Battery { volts, .. } => *volts = 0.0,
        Message::DriveSpeed { v_mm_s, acc } => (*v_mm_s, *acc) = (0.0, 0.0),
        Message::SteerSpeed { w_deg_s, acc } => (*w_deg_s, *acc) = (0.0, 0.0),
        Message::PantiltEncoders {
            pan_deg, tilt_deg, ..
        } => (*pan_deg, *tilt_deg) = (0.0, 0.0),
        Message::PantiltLimits {
            max_pan,
            max_tilt,
            min_pan,
            min_tilt,
            max_pan_speed,
            max_tilt_speed,
        } => {
            for v in [
                max_pan,
                max_tilt,
                min_pan,
                min_tilt,
                max_pan_speed,
                max_tilt_speed,
            ] {
                *v = 0.0;
            }
        }
        Message::PantiltPosition {
            pan_deg,
            tilt_deg,
            speeds,
        } => {
            (*pan_deg, *tilt_deg) = (0.0, 0.0);
            if let Some((p, t)) = speeds {
                (*p, *t) = (0.0, 0.0);
            }
        }
        _ => {}
    }
    m
}

/// A line (any bytes) through the parser and back; its first 20 bytes as a name field.
pub fn jde_line(data: &[u8]) {
    if let Some(field) = data.first_chunk::<NAME_LEN>() {
        let name = parse_name(field);
        let end = field.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
        if std::str::from_utf8(&field[..end]).is_ok() {
            assert_eq!(parse_name(&encode_name(&name)), name, "name round trip");
        }
    }
    let m = match Message::parse(data) {
        Err(e) => {
            let _ = e.to_string();
            return;
        }
        Ok(None) => {
            let text = std::str::from_utf8(data).expect("a blank line or comment is text");
            let text = text.trim_ascii();
            assert!(text.is_empty() || text.starts_with('#'), "{text:?}");
            return;
        }
        Ok(Some(m)) => m,
    };
    let line = m.to_line();
    assert!(line.is_ascii(), "{line:?}");
    assert_eq!(
        line.bytes().position(|b| b == b'\n'),
        Some(line.len() - 1),
        "one line, newline last: {line:?}"
    );
    let again = Message::parse(line.as_bytes())
        .unwrap_or_else(|e| panic!("{m:?} writes {line:?}, which does not parse: {e}"))
        .unwrap_or_else(|| panic!("{m:?} writes {line:?}, which is blank"));
    assert_eq!(discriminant(&again), discriminant(&m), "{line:?}");
    assert_eq!(again.to_line(), line, "the line format is a fixed point");
    assert_eq!(
        without_floats(&again),
        without_floats(&m),
        "everything but floats survives exactly: {line:?}"
    );
    for ((a, tol), (b, _)) in floats(&m).into_iter().zip(floats(&again)) {
        assert!(
            (a - b).abs() <= tol * (1.0 + 1e-9) + a.abs() * 1e-15,
            "{a} written as {line:?} reads back as {b}"
        );
    }
    if let Message::ImageHeader(h) = m {
        let _ = h.body_len();
    }
}

// ---------------------------------------------------------------------------------------------
// Line splitter

/// Largest image body the splitter target reads after a header (a real client allows 48 MB; a
/// small limit keeps inputs small).
const MAX_BODY: usize = 4096;

/// What a reader got out of the stream, in order.
#[derive(Debug, PartialEq, Eq)]
enum Event {
    Line(Vec<u8>),
    Body(Vec<u8>),
}

/// The body that follows `line` if it is an image header (`1016`/`1018`/`1020 tag device
/// columns rows bpp`) of at most [`MAX_BODY`] bytes.
fn body_after(line: &[u8]) -> Option<usize> {
    match Message::parse(line) {
        Ok(Some(Message::ImageHeader(h))) => h.body_len().filter(|&n| n <= MAX_BODY),
        _ => None,
    }
}

/// Lines and bodies from the splitter, as `dsh-net`'s client reader takes them.
fn pump(s: &mut LineSplitter, body: &mut Option<(usize, Vec<u8>)>, events: &mut Vec<Event>) {
    loop {
        if let Some((want, got)) = body.as_mut() {
            let more = s.take_raw(*want - got.len());
            assert!(more.len() <= *want - got.len());
            got.extend_from_slice(&more);
            if got.len() < *want {
                assert_eq!(s.pending(), 0, "a short body took everything buffered");
                return;
            }
            if let Some((_, got)) = body.take() {
                events.push(Event::Body(got));
            }
        }
        let Some(line) = s.next_line() else {
            assert!(s.pending() <= MAX_LINE, "pending {}", s.pending());
            return;
        };
        assert!(line.len() <= MAX_LINE, "a line of {} bytes", line.len());
        assert!(!line.contains(&b'\n'));
        let next = body_after(&line);
        events.push(Event::Line(line));
        if let Some(n) = next {
            *body = Some((n, Vec::with_capacity(n)));
        }
    }
}

/// The whole stream at once, written from the splitter's contract rather than its code: a
/// segment up to `\n` longer than [`MAX_LINE`] (a `\r` before the newline counted) is dropped
/// with its newline, any other loses one trailing `\r`; an unfinished segment is pending unless
/// already too long (then dropped); an image header's body is taken raw.
fn reference(stream: &[u8]) -> (Vec<Event>, LineStats, usize) {
    let mut events = Vec::new();
    let mut stats = LineStats {
        bytes_in: stream.len() as u64,
        ..LineStats::default()
    };
    let mut pos = 0;
    let mut body: Option<usize> = None;
    loop {
        let rest = &stream[pos..];
        if let Some(n) = body.take() {
            if rest.len() < n {
                return (events, stats, 0);
            }
            events.push(Event::Body(rest[..n].to_vec()));
            pos += n;
            continue;
        }
        let Some(nl) = rest.iter().position(|&b| b == b'\n') else {
            if rest.len() > MAX_LINE {
                stats.overlong += 1;
                stats.dropped_bytes += rest.len() as u64;
                return (events, stats, 0);
            }
            return (events, stats, rest.len());
        };
        pos += nl + 1;
        let mut line = rest[..nl].to_vec();
        if line.len() > MAX_LINE {
            stats.overlong += 1;
            stats.dropped_bytes += nl as u64 + 1;
            continue;
        }
        if line.last() == Some(&b'\r') {
            line.pop();
        }
        stats.lines += 1;
        body = body_after(&line);
        events.push(Event::Line(line));
    }
}

/// First byte: seeds the chunking; the rest: what a server sent.
pub fn line_splitter(data: &[u8]) {
    let Some((&seed, stream)) = data.split_first() else {
        return;
    };
    let mut s = LineSplitter::new();
    let mut chunks = Chunks::new(seed);
    let mut body = None;
    let mut events = Vec::new();
    let mut rest = stream;
    while !rest.is_empty() {
        let n = chunks.next_len().min(rest.len());
        s.push(&rest[..n]);
        rest = &rest[n..];
        pump(&mut s, &mut body, &mut events);
    }
    let (expected, stats, pending) = reference(stream);
    assert_eq!(events, expected, "lines and bodies");
    assert_eq!(*s.stats(), stats, "counters");
    assert_eq!(s.pending(), pending, "pending bytes");
}
