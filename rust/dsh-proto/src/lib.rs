//! Wire codecs without I/O: Pioneer P2OS packets and the JDE otos/oculo line protocol.
//!
//! Everything here is a pure function over bytes or lines, so it can be tested and fuzzed alone;
//! sockets, timing and state machines live in the servers that use these codecs.
//!
//! # P2OS (module [`p2os`])
//!
//! A packet on the wire is `FA FB`, a count byte *N*, then *N* bytes: the type (server packets) or
//! command (client packets) byte, *N* − 3 payload bytes, and a 16-bit checksum sent **high byte
//! first**. The checksum sums the type and payload bytes as big-endian pairs (first byte high),
//! discarding overflow, and XORs a trailing odd byte into the low byte.
//!
//! Field-order rules inside payloads: every multi-byte integer is **little-endian** (low byte
//! first) — the checksum is the only big-endian item. Strings in server packets are
//! NUL-terminated; a string command argument is `0x2B`, a length byte, then the characters with no
//! NUL. An integer command argument is `0x3B` + magnitude (≥ 0) or `0x1B` + magnitude (< 0), the
//! magnitude being an unsigned 16-bit value. Fields appear exactly in the order of
//! `pioneer-protocol.md` (SIP section 6, CONFIGpac section 8, laser packets section 9); optional
//! tails are read only when their bytes are present, as ARIA does.
//!
//! # JDE (module [`jde`])
//!
//! A client first sends a 20-byte NUL-padded name, then one ASCII line per message: a decimal
//! code, space-separated arguments, `\n`. Numbers always use `.` as the decimal point. Images are
//! a header line followed by raw pixel bytes.
pub mod jde;
pub mod p2os;
