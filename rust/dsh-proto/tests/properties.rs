//! Property tests with a seeded PRNG: random bytes and mutated packets never panic the decoders
//! and keep their counters consistent; every typed value survives encode -> decode.
use dsh_proto::jde::{self, ImageHeader, ImageKind, LineSplitter, Message, Stream};
use dsh_proto::p2os::{
    Arg, Command, ConfigPac, Decoder, LaserFormat, LaserPacket, LaserReading, LrfVia, Packet,
    Phase, ServerPacket, SimStat, Sip, SipTail, SyncReply,
};

/// SplitMix64: tiny, seedable, good enough to drive tests.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + self.below((hi - lo + 1) as u64) as i64
    }
    fn byte(&mut self) -> u8 {
        self.next() as u8
    }
    fn chance(&mut self, one_in: u64) -> bool {
        self.below(one_in) == 0
    }
    fn ascii(&mut self, max_len: u64) -> String {
        (0..self.below(max_len + 1))
            .map(|_| char::from(self.range(0x20, 0x7E) as u8))
            .collect()
    }
}

fn assert_balanced(d: &Decoder) {
    let s = d.stats();
    assert_eq!(
        s.bytes_in,
        s.packet_bytes + s.discarded_bytes + d.pending() as u64,
        "{s:?}"
    );
    assert!(s.garbage_bytes <= s.discarded_bytes);
}

/// Feeds `bytes` in random chunks, decoding every packet as a command and as a server packet.
fn drain_all(rng: &mut Rng, d: &mut Decoder, bytes: &[u8]) -> Vec<Packet> {
    let mut out = Vec::new();
    let mut rest = bytes;
    while !rest.is_empty() {
        let n = (rng.range(1, 300) as usize).min(rest.len());
        d.push(&rest[..n]);
        rest = &rest[n..];
        while let Some(p) = d.next_packet() {
            // Decoding must not panic, whatever it returns.
            let _ = Command::from_packet(&p, Phase::Sync);
            let _ = Command::from_packet(&p, Phase::Connected);
            let _ = ServerPacket::from_packet(&p);
            let _ = Arg::parse(&p.payload);
            out.push(p);
        }
        assert_balanced(d);
    }
    out
}

#[test]
fn random_bytes_never_panic_and_counters_balance() {
    let mut rng = Rng(0xD5E1);
    for (round, max_count) in [(0u64, 200u8), (1, 255)] {
        let mut d = Decoder::new(max_count);
        let mut bytes = Vec::with_capacity(1 << 21);
        for _ in 0..(1 << 21) {
            // Mostly the protocol's own bytes, so headers and counts occur often.
            let b = match rng.below(8) {
                0 => 0xFA,
                1 => 0xFB,
                2 => rng.below(8) as u8,
                _ => rng.byte(),
            };
            bytes.push(b);
        }
        let packets = drain_all(&mut rng, &mut d, &bytes);
        d.flush_partial();
        assert_eq!(d.pending(), 0);
        assert_balanced(&d);
        let s = *d.stats();
        assert_eq!(s.packets, packets.len() as u64);
        assert!(
            s.garbage_bytes > 0 && s.bad_checksum > 0 && s.undersized > 0,
            "round {round}: {s:?}"
        );
        if max_count < 255 {
            assert!(s.oversized > 0, "{s:?}");
        }
    }
}

fn random_command(rng: &mut Rng) -> (Command, Phase) {
    let int = |rng: &mut Rng| rng.range(-65535, 65535) as i32;
    let via = |rng: &mut Rng| match rng.below(3) {
        0 => LrfVia::Old,
        1 => LrfVia::Sim { index: None },
        _ => LrfVia::Sim {
            index: Some(rng.byte()),
        },
    };
    let opt = |rng: &mut Rng| if rng.chance(2) { None } else { Some(int(rng)) };
    let c = match rng.below(37) {
        0 => return (Command::Sync0, Phase::Sync),
        1 => return (Command::Sync1, Phase::Sync),
        2 => return (Command::Sync2, Phase::Sync),
        3 => Command::Pulse,
        4 => Command::Open(opt(rng)),
        5 => Command::Close(opt(rng)),
        6 => Command::Enable(rng.chance(2)),
        7 => Command::SetA(int(rng)),
        8 => Command::SetV(int(rng)),
        9 => Command::SetO,
        10 => Command::Move(int(rng)),
        11 => Command::Rotate(int(rng)),
        12 => Command::SetRv(int(rng)),
        13 => Command::Vel(int(rng)),
        14 => Command::Head(int(rng)),
        15 => Command::DHead(int(rng)),
        16 => Command::Config(opt(rng)),
        17 => Command::RVel(int(rng)),
        18 => Command::SetRa(int(rng)),
        19 => Command::Sonar(int(rng)),
        20 => Command::Stop,
        21 => Command::Vel2 {
            left: rng.byte() as i8,
            right: rng.byte() as i8,
        },
        22 => Command::EStop,
        23 => Command::SimSetPose {
            x_mm: rng.next() as i32,
            y_mm: rng.next() as i32,
            th_deg: rng.next() as i32,
        },
        24 => Command::SimReset,
        25 => Command::LrfEnable {
            mode: int(rng),
            via: via(rng),
        },
        26 => Command::LrfFovStart {
            deg: int(rng),
            via: via(rng),
        },
        27 => Command::LrfFovEnd {
            deg: int(rng),
            via: via(rng),
        },
        28 => Command::LrfRes {
            centideg: int(rng),
            via: via(rng),
        },
        29 => Command::SimCtrl {
            op: int(rng),
            data: (0..rng.below(40)).map(|_| rng.byte()).collect(),
        },
        30 => Command::SimStat(opt(rng)),
        31 => Command::SimMessage((0..rng.below(190)).map(|_| rng.byte()).collect()),
        32 => Command::SimExit(opt(rng)),
        _ => {
            // Numbers no typed variant uses.
            let unused = [3u8, 15, 17, 19, 30, 31, 44, 62, 92, 200, 226, 250];
            let command = unused[rng.below(unused.len() as u64) as usize];
            let payload = (0..rng.below(40)).map(|_| rng.byte()).collect();
            Command::Unknown { command, payload }
        }
    };
    (c, Phase::Connected)
}

fn random_simstat(rng: &mut Rng) -> SimStat {
    let mut int4 = || rng.next() as i32;
    let mut s = SimStat::pose_only(int4(), int4(), int4(), 0);
    s.z_mm = int4();
    s.latitude = int4();
    s.longitude = int4();
    s.altitude_cm = int4();
    s.gps_dop = int4();
    s.odometry_error = [int4(), int4(), int4()];
    s.flags = rng.next() as u32;
    s.sim_interval_ms = rng.next() as u16;
    s.real_interval_ms = rng.next() as u16;
    s.last_interval_ms = rng.next() as u16;
    s
}

fn random_server_packet(rng: &mut Rng) -> ServerPacket {
    match rng.below(7) {
        0 => ServerPacket::SyncEcho(rng.below(2) as u8),
        1 => ServerPacket::SyncReply(SyncReply {
            name: rng.ascii(30),
            class: rng.ascii(20),
            subclass: rng.ascii(20),
        }),
        2 => {
            let sonar = (0..rng.below(33))
                .map(|_| (rng.byte(), rng.next() as u16))
                .collect();
            let tail = (!rng.chance(3)).then(|| SipTail {
                battery_x10: rng.next() as u16,
                charge_state: rng.byte(),
                rot_vel: rng.next() as i16,
                fault_flags: rng.next() as u16,
                lat_vel: rng.next() as i16,
                temperature: rng.byte() as i8,
                state_of_charge: rng.byte(),
            });
            ServerPacket::Sip(Sip {
                moving: rng.chance(2),
                x: rng.next() as u16 & 0x7FFF,
                y: rng.next() as u16 & 0x7FFF,
                th: rng.next() as i16,
                left_vel: rng.next() as i16,
                right_vel: rng.next() as i16,
                battery: rng.byte(),
                stall_bumpers: rng.next() as u16,
                control: rng.next() as i16,
                flags: rng.next() as u16,
                compass: rng.byte(),
                sonar,
                grip_state: rng.byte(),
                anport: rng.byte(),
                analog: rng.byte(),
                digin: rng.byte(),
                digout: rng.byte(),
                tail,
            })
        }
        3 => {
            let mut c = ConfigPac::mobilesim();
            c.robot_subtype = rng.ascii(12);
            c.serial_number = rng.ascii(8);
            c.watchdog_ms = rng.next() as u16;
            c.drift_factor = rng.next() as i16;
            c.sonar_cycle_ms = rng.byte();
            c.powerbot_charge_threshold = rng.next() as u16;
            ServerPacket::Config(Box::new(c))
        }
        4 => {
            let extended = rng.chance(2);
            let readings = (0..rng.below(33))
                .map(|_| LaserReading {
                    range_mm: rng.next() as u16,
                    reflectance: if extended { rng.byte() } else { 0 },
                })
                .collect();
            let format = if extended {
                LaserFormat::Extended {
                    laser_index: rng.byte(),
                    moved: rng.chance(2),
                }
            } else {
                LaserFormat::Old {
                    x: rng.next() as i16,
                    y: rng.next() as i16,
                    th: rng.next() as i16,
                }
            };
            ServerPacket::Laser(LaserPacket {
                format,
                total: rng.next() as u16,
                first: rng.next() as u16,
                readings,
            })
        }
        5 => ServerPacket::SimStat(random_simstat(rng)),
        _ => {
            let kinds = [0x30u8, 0x63, 0x90, 0xF0];
            let kind = kinds[rng.below(kinds.len() as u64) as usize];
            ServerPacket::Other(Packet::new(
                kind,
                (0..rng.below(60)).map(|_| rng.byte()).collect(),
            ))
        }
    }
}

#[test]
fn every_command_round_trips() {
    let mut rng = Rng(7);
    let mut d = Decoder::new(Decoder::SERVER_MAX_COUNT);
    for _ in 0..20_000 {
        let (command, phase) = random_command(&mut rng);
        d.push(&command.to_bytes());
        let packet = d.next_packet().expect("a packet");
        assert_eq!(Command::from_packet(&packet, phase), Ok(command));
    }
    assert_eq!(d.stats().rejected(), 0);
}

#[test]
fn every_server_packet_round_trips() {
    let mut rng = Rng(11);
    let mut d = Decoder::default();
    for _ in 0..20_000 {
        let packet = random_server_packet(&mut rng);
        let bytes = packet.to_bytes();
        assert!(bytes.len() <= 200, "{} bytes: {packet:?}", bytes.len());
        d.push(&bytes);
        let decoded = d.next_packet().expect("a packet");
        assert_eq!(ServerPacket::from_packet(&decoded), Ok(packet));
    }
    assert_eq!(d.stats().rejected(), 0);
}

#[test]
fn laser_scan_splits_into_packets_of_32() {
    let scan: Vec<LaserReading> = (0..181)
        .map(|i| LaserReading {
            range_mm: 1000 + i,
            reflectance: 0,
        })
        .collect();
    let format = LaserFormat::Extended {
        laser_index: 0,
        moved: true,
    };
    let packets = LaserPacket::split_scan(format, &scan);
    assert_eq!(packets.len(), 6);
    let mut rebuilt = Vec::new();
    for (i, p) in packets.iter().enumerate() {
        assert_eq!(p.total, 181);
        assert_eq!(usize::from(p.first), rebuilt.len());
        assert_eq!(
            p.format,
            LaserFormat::Extended {
                laser_index: 0,
                moved: i == 0
            }
        );
        rebuilt.extend_from_slice(&p.readings);
    }
    assert_eq!(rebuilt, scan);
}

/// One mutation that breaks the packet: flip a bit, delete, insert, or cut the tail off. An
/// insertion that leaves the packet whole (before the header, or a copy of the bytes at its end)
/// is retried.
fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>) {
    let original = bytes.clone();
    while bytes.starts_with(&original) {
        *bytes = original.clone();
        let at = rng.below(bytes.len() as u64) as usize;
        match rng.below(4) {
            0 => bytes[at] ^= 1 << rng.below(8),
            1 => {
                bytes.remove(at);
            }
            2 => bytes.insert(at.max(1), rng.byte()),
            _ => bytes.truncate(at),
        }
    }
}

#[test]
fn mutated_packets_are_dropped_and_the_rest_recovered() {
    let mut rng = Rng(0xBAD);
    let mut d = Decoder::new(Decoder::SERVER_MAX_COUNT);
    let mut stream = Vec::new();
    let mut intact = Vec::new();
    let mut mutated = 0;
    for _ in 0..100_000 {
        let (command, _) = random_command(&mut rng);
        let mut bytes = command.to_bytes();
        if rng.chance(4) {
            mutate(&mut rng, &mut bytes);
            mutated += 1;
        } else {
            intact.push(command.to_packet());
        }
        if rng.chance(10) {
            stream.extend((0..rng.below(20)).map(|_| rng.byte()));
        }
        stream.extend_from_slice(&bytes);
    }
    let decoded = drain_all(&mut rng, &mut d, &stream);
    d.flush_partial();
    assert_balanced(&d);
    // Intact packets come out in order, even right after a damaged or cut-off one. The 16-bit
    // checksum lets about one random candidate in 65536 through, and such a false packet can
    // swallow its successor, so a handful of losses is the protocol's own limit.
    let mut next = 0;
    let mut lost = 0;
    for p in &decoded {
        let window = intact.len().min(next + 4);
        if let Some(k) = intact[next..window].iter().position(|q| q == p) {
            lost += k;
            next += k + 1;
        }
    }
    lost += intact.len() - next;
    assert!(
        lost <= intact.len() / 5000,
        "{lost} of {} intact packets lost",
        intact.len()
    );
    let s = d.stats();
    // A damaged packet can still combine with its neighbours into a valid one (a deleted leading
    // FA when the previous checksum ends in FA, a lucky checksum): rare, but not impossible.
    let spurious = decoded.len() + lost - intact.len();
    assert!(
        spurious <= mutated / 200,
        "{spurious} false packets from {mutated} mutated"
    );
    assert!(s.rejected() + s.garbage_bytes > 0);
    assert!(s.bad_checksum as usize >= mutated / 2, "{s:?}");
}

#[test]
fn random_lines_never_panic_and_counters_balance() {
    let mut rng = Rng(0x1D);
    let mut s = LineSplitter::new();
    let mut returned = 0u64;
    let tokens = [
        "1", "10", "22", "1018", "1006", "-", ".", "1e9", "nan", "7", "0", "#",
    ];
    for _ in 0..20_000 {
        let mut chunk = Vec::new();
        for _ in 0..rng.below(400) {
            match rng.below(6) {
                0 => chunk.push(b'\n'),
                1 => chunk.push(b' '),
                2 => chunk
                    .extend_from_slice(tokens[rng.below(tokens.len() as u64) as usize].as_bytes()),
                // No '\r', so every returned line accounts for exactly its bytes plus '\n'.
                _ => chunk.push(match rng.byte() {
                    b'\r' => b'x',
                    b => b,
                }),
            }
        }
        if rng.chance(200) {
            chunk.extend(std::iter::repeat_n(b'5', 3000));
        }
        s.push(&chunk);
        while let Some(line) = s.next_line() {
            assert!(line.len() <= jde::MAX_LINE);
            returned += line.len() as u64 + 1;
            let _ = Message::parse(&line);
        }
        let st = s.stats();
        assert_eq!(
            st.bytes_in,
            returned + st.dropped_bytes + s.pending() as u64,
            "{st:?}"
        );
        assert!(s.pending() <= jde::MAX_LINE);
    }
    assert!(s.stats().overlong > 0);
}

fn random_message(rng: &mut Rng) -> Message {
    // Values on the printed precision's grid survive formatting exactly.
    let tenth = |rng: &mut Rng| rng.range(-100_000, 100_000) as f64 / 10.0;
    let micro = |rng: &mut Rng| rng.range(-400_000_000, 400_000_000) as f64 / 1e6;
    let streams = [
        Stream::Sonar,
        Stream::Bumpers,
        Stream::Encoders,
        Stream::Battery,
        Stream::Laser,
        Stream::PantiltEncoders,
    ];
    let kinds = [ImageKind::Grey, ImageKind::RgbSif, ImageKind::Rgb];
    let tag = rng.next();
    match rng.below(19) {
        0 => Message::Goodbye,
        1 => Message::OculoGoodbye,
        2 => Message::Subscribe(streams[rng.below(6) as usize]),
        3 => Message::Unsubscribe(streams[rng.below(6) as usize]),
        4 => Message::Sonars {
            tag,
            readings: (0..rng.below(17))
                .map(|_| (rng.below(32) as u32, tenth(rng)))
                .collect(),
        },
        5 => Message::Bumpers {
            tag,
            contacts: (0..rng.below(11))
                .map(|i| (i as u32, rng.chance(2)))
                .collect(),
        },
        6 => Message::Encoders {
            tag,
            x_mm: tenth(rng),
            y_mm: tenth(rng),
            theta_deg: rng.range(-36_000_000, 36_000_000) as f64 / 1e5,
            time_us: rng.next(),
        },
        7 => Message::Battery {
            tag,
            volts: tenth(rng),
        },
        8 => Message::DriveSpeed {
            v_mm_s: tenth(rng),
            acc: tenth(rng),
        },
        9 => Message::SteerSpeed {
            w_deg_s: tenth(rng),
            acc: tenth(rng),
        },
        10 => Message::Limp,
        11 => Message::Laser {
            tag,
            ranges_mm: (0..rng.below(181)).map(|_| rng.next() as i32).collect(),
        },
        12 => Message::PantiltEncoders {
            tag,
            pan_deg: micro(rng),
            tilt_deg: micro(rng),
        },
        13 => Message::PantiltLimitsQuery,
        14 => Message::PantiltLimits {
            max_pan: micro(rng),
            max_tilt: micro(rng),
            min_pan: micro(rng),
            min_tilt: micro(rng),
            max_pan_speed: micro(rng),
            max_tilt_speed: micro(rng),
        },
        15 => Message::PantiltPosition {
            pan_deg: tenth(rng),
            tilt_deg: tenth(rng),
            speeds: rng.chance(2).then(|| (tenth(rng), tenth(rng))),
        },
        16 => Message::ImageQuery {
            kind: kinds[rng.below(3) as usize],
            device: rng.next() as u32,
        },
        _ => Message::ImageHeader(ImageHeader {
            kind: kinds[rng.below(3) as usize],
            tag,
            device: rng.below(4) as u32,
            columns: rng.next() as u32,
            rows: rng.next() as u32,
            bytes_per_pixel: rng.below(5) as u32,
        }),
    }
}

#[test]
fn every_message_round_trips_through_a_line() {
    let mut rng = Rng(3);
    let mut s = LineSplitter::new();
    for _ in 0..20_000 {
        let m = random_message(&mut rng);
        let line = m.to_line();
        assert!(line.ends_with('\n') && !line.contains(','));
        s.push(line.as_bytes());
        let got = s.next_line().expect("one line");
        assert_eq!(Message::parse(&got), Ok(Some(m)));
    }
    assert_eq!(s.stats().overlong, 0);
}

#[test]
fn name_field_round_trips() {
    let mut rng = Rng(5);
    for _ in 0..1000 {
        let name = rng.ascii(20);
        assert_eq!(jde::parse_name(&jde::encode_name(&name)), name);
    }
}
