//! Writes the seed corpus: `cargo run --manifest-path fuzz/Cargo.toml --bin seeds -- fuzz/corpus`.
//!
//! The seeds are the byte-exact examples of `pioneer-protocol.md` and `jde-protocol.md` (the
//! ones `rust/dsh-proto/tests/*_examples.rs` check), what ARIA sends when it connects, and
//! what dsh-proto's own encoders make of a SIP, a CONFIGpac, laser scans and SIMSTAT, plus a few
//! damaged streams: the fuzzer starts from real traffic. Each file is small (the largest, with
//! two overlong JDE lines, is 4.2 KB; 6.6 KB in all).
use std::fs;
use std::path::Path;

use dsh_proto::jde::{ImageHeader, ImageKind, Message, encode_name};
use dsh_proto::p2os::{
    Command, ConfigPac, LaserFormat, LaserPacket, LaserReading, LrfVia, Packet, ServerPacket,
    SimStat, Sip, SipTail, SyncReply,
};

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).expect("seed hex"))
        .collect()
}

/// The examples of pioneer-protocol.md, sections 2, 3 and 6.
const NOTES: [(&str, &str); 11] = [
    ("sync0", "FA FB 03 00 00 00"),
    ("sync1", "FA FB 03 01 00 01"),
    ("sync2", "FA FB 03 02 00 02"),
    ("open1", "FA FB 06 01 3B 01 00 02 3B"),
    ("enable1", "FA FB 06 04 3B 01 00 05 3B"),
    ("vel-300", "FA FB 06 0B 1B 2C 01 37 1C"),
    ("head-90", "FA FB 06 0C 1B 5A 00 66 1B"),
    (
        "sync2-reply",
        "FA FB 1A 02 4D 6F 62 69 6C 65 53 69 6D 00 50 69 6F 6E 65 65 72 00 70 33 64 78 00 93 45",
    ),
    (
        "sim-set-pose",
        "FA FB 10 E0 3B E8 03 00 00 0C FE FF FF 5A 00 00 00 2F 3B",
    ),
    ("sim-message-hi", "FA FB 07 EE 2B 02 68 69 F0 FA"),
    (
        "sip",
        "FA FB 29 32 E8 03 00 00 00 04 00 00 00 00 82 00 00 00 00 01 00 00 01 03 DC 05 00 00 00 FF FF 82 00 00 00 00 00 00 00 00 81 00 C6 C7",
    ),
];

fn sip() -> Sip {
    Sip {
        moving: true,
        x: 1000,
        y: 0x7FF0,
        th: -1024,
        left_vel: 300,
        right_vel: 280,
        battery: 125,
        stall_bumpers: 0x0102,
        flags: 0x0003,
        sonar: (0..16).map(|i| (i, 500 + 100 * u16::from(i))).collect(),
        tail: Some(SipTail {
            battery_x10: 125,
            rot_vel: -15,
            temperature: -3,
            ..SipTail::default()
        }),
        ..Sip::default()
    }
}

/// Server packets as dsh-proto encodes them.
fn server_packets() -> Vec<(&'static str, Packet)> {
    let scan: Vec<LaserReading> = (0..181)
        .map(|i| LaserReading {
            range_mm: 1000 + 7 * i,
            reflectance: (i % 3) as u8,
        })
        .collect();
    let old = LaserPacket::split_scan(
        LaserFormat::Old {
            x: 10,
            y: -20,
            th: 90,
        },
        &scan,
    );
    let extended = LaserPacket::split_scan(
        LaserFormat::Extended {
            laser_index: 1,
            moved: true,
        },
        &scan,
    );
    vec![
        ("echo0", ServerPacket::SyncEcho(0).to_packet()),
        (
            "sync-reply",
            ServerPacket::SyncReply(SyncReply {
                name: "MobileSim".into(),
                class: "Pioneer".into(),
                subclass: "p3dx".into(),
            })
            .to_packet(),
        ),
        ("sip-tail", sip().to_packet()),
        ("config", ConfigPac::mobilesim().to_packet()),
        ("laser-old", old[0].to_packet()),
        ("laser-old-last", old[old.len() - 1].to_packet()),
        ("laser-extended", extended[0].to_packet()),
        (
            "simstat",
            SimStat::pose_only(1000, -500, 90, 100).to_packet(),
        ),
    ]
}

/// Commands as ARIA sends them after the handshake.
fn commands() -> Vec<(&'static str, Packet)> {
    let via = LrfVia::Sim { index: Some(0) };
    vec![
        ("vel2", Command::Vel2 { left: -1, right: 5 }.to_packet()),
        ("rvel", Command::RVel(-15).to_packet()),
        ("config-req", Command::Config(None).to_packet()),
        ("sonar-off", Command::Sonar(0).to_packet()),
        (
            "lrf-enable",
            Command::LrfEnable {
                mode: 2,
                via: LrfVia::Old,
            }
            .to_packet(),
        ),
        (
            "lrf-res",
            Command::LrfRes { centideg: 100, via }.to_packet(),
        ),
        (
            "sim-ctrl",
            Command::SimCtrl {
                op: 1,
                data: b"\x08office.map".to_vec(),
            }
            .to_packet(),
        ),
        ("sim-stat", Command::SimStat(Some(2)).to_packet()),
        ("close", Command::Close(None).to_packet()),
    ]
}

fn packet_seed(p: &Packet) -> Vec<u8> {
    let mut v = vec![p.kind];
    v.extend_from_slice(&p.payload);
    v
}

/// JDE lines of jde-protocol.md and `jde_examples.rs`, and a few that must be refused.
const LINES: [&str; 24] = [
    "1 4711 0 1523.0 1 812.5 2 3000.0",
    "10 77 1250.3 -40.0 92.50000 123456789",
    "22 300.0 0.0",
    "23 -15.0 0.0",
    "22 120",
    "26 812 2450 2448 8000",
    "1017 0",
    "1018 99 0 320 240 3",
    "1015 1",
    "1016 3 1 320 240 1",
    "1019 0",
    "1020 5 0 640 480 3",
    "1003 55 -12.0 5.5",
    "1006 30.0 -10.0 100.0 100.0",
    "1006 0.0 0.0",
    "1005 159.0 31.0 -159.0 -47.0 300.0 300.0",
    "7 12 0 0 1 1 2 0",
    "13 8 12.5",
    "11",
    "1001",
    "0",
    "24",
    "22 300,0 0.0",
    "# recorded run",
];

/// A server's stream for the splitter: readings, CRLF, image headers with their bodies, an
/// overlong line, a line cut across the end.
fn splitter_streams() -> Vec<(&'static str, Vec<u8>)> {
    let mut readings = Vec::new();
    for tag in 1..4u64 {
        let m = Message::Encoders {
            tag,
            x_mm: 10.0 * tag as f64,
            y_mm: -2.5,
            theta_deg: 1.5,
            time_us: 100_000 * tag,
        };
        readings.extend_from_slice(m.to_line().as_bytes());
    }
    readings.extend_from_slice(b"1 4711 0 1523.0 1 812.5\r\n13 5 12.5\r\n26 9 2450 2448 8000");
    let header = |kind, columns, rows, bpp| {
        Message::ImageHeader(ImageHeader {
            kind,
            tag: 7,
            device: 0,
            columns,
            rows,
            bytes_per_pixel: bpp,
        })
        .to_line()
        .into_bytes()
    };
    let mut images = header(ImageKind::Grey, 2, 2, 1);
    images.extend_from_slice(b"\x01\x02\x0a\x04");
    images.extend_from_slice(b"13 5 12.5\n");
    images.extend(header(ImageKind::Rgb, 4, 2, 3));
    images.extend((0..24u8).map(|i| if i % 5 == 0 { b'\n' } else { i }));
    images.extend_from_slice(b"10 4 1.0 2.0 3.00000 4\n");
    let mut overlong = vec![b'7'; 2100];
    overlong.extend_from_slice(b"\n11\n");
    overlong.extend(vec![b'x'; 2047]);
    overlong.extend_from_slice(b"\r\n2\n");
    let mut garbage = b"\xff\xfe\x00garbage\x01\nhello world\n".to_vec();
    garbage.extend_from_slice(&encode_name("basicjde"));
    garbage.extend_from_slice(b"\n0\n");
    vec![
        ("readings", readings),
        ("images", images),
        ("overlong", overlong),
        ("garbage", garbage),
    ]
}

fn write(dir: &Path, target: &str, name: &str, bytes: &[u8]) {
    let dir = dir.join(target);
    fs::create_dir_all(&dir).expect("corpus directory");
    fs::write(dir.join(name), bytes).expect("seed file");
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "fuzz/corpus".into());
    let out = Path::new(&out);
    let mut client_stream = Vec::new();
    let mut server_stream = Vec::new();
    for (name, text) in NOTES {
        let bytes = hex(text);
        // Packets from the notes alone, for the server's decoder (config byte 0: count <= 200).
        let mut seed = vec![0u8];
        seed.extend_from_slice(&bytes);
        write(out, "p2os_stream", &format!("notes-{name}"), &seed);
        let packet = {
            let mut d = dsh_proto::p2os::Decoder::default();
            d.push(&bytes);
            d.next_packet().expect("the notes' packets decode")
        };
        write(
            out,
            "p2os_packet",
            &format!("notes-{name}"),
            &packet_seed(&packet),
        );
        if matches!(name, "sync2-reply" | "sip") {
            server_stream.extend_from_slice(&bytes);
        } else {
            client_stream.extend_from_slice(&bytes);
        }
    }
    for (name, p) in server_packets() {
        write(
            out,
            "p2os_packet",
            &format!("server-{name}"),
            &packet_seed(&p),
        );
        server_stream.extend(p.to_bytes());
    }
    for (name, p) in commands() {
        write(
            out,
            "p2os_packet",
            &format!("command-{name}"),
            &packet_seed(&p),
        );
        client_stream.extend(p.to_bytes());
    }
    // What ARIA sends from connecting to driving, and what a simulator answers (a client's
    // decoder: config byte 1, counts up to 255).
    write(
        out,
        "p2os_stream",
        "aria-commands",
        &[&[0u8][..], &client_stream].concat(),
    );
    write(
        out,
        "p2os_stream",
        "server-replies",
        &[&[1u8][..], &server_stream].concat(),
    );
    // Damage: garbage before, a bad checksum, an undersized and an oversized count, a packet
    // cut off at the end.
    let mut damaged = vec![0x00, 0x12, 0xFA, 0x00, 0xFA];
    let mut bad = Command::Vel(-300).to_bytes();
    let last = bad.len() - 1;
    bad[last] ^= 0x55;
    damaged.extend(bad);
    damaged.extend_from_slice(&[0xFA, 0xFB, 0x02, 0xFA, 0xFB, 0xFF]);
    damaged.extend(Command::Enable(true).to_bytes());
    damaged.extend(&sip().to_packet().to_bytes()[..20]);
    write(out, "p2os_stream", "damaged", &damaged);

    for (i, line) in LINES.iter().enumerate() {
        write(out, "jde_line", &format!("line-{i:02}"), line.as_bytes());
    }
    write(out, "jde_line", "name-basicjde", &encode_name("basicjde"));

    for (seed, (name, stream)) in splitter_streams().into_iter().enumerate() {
        let mut data = vec![seed as u8 * 67 + 3];
        data.extend(stream);
        write(out, "line_splitter", name, &data);
    }
    eprintln!("seeds written under {}", out.display());
}
