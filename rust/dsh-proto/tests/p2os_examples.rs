//! The byte-exact examples of pioneer-protocol.md, sections 2, 3, 6 and 8, and the simulator
//! commands and SIMSTAT packet as MobileSim's `EmulatePioneer.cc` and ARIA's `ArSimUtil.h` use them.
use dsh_proto::p2os::{
    Command, ConfigPac, Decoder, GPS_NONE, LrfVia, Packet, Phase, ServerPacket, SimStat, Sip,
    SipTail, SyncReply, checksum, cmd,
};

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).expect("test hex"))
        .collect()
}

/// Decodes exactly one packet from `bytes`, asserting nothing else was there.
fn decode_one(bytes: &[u8]) -> Packet {
    let mut d = Decoder::default();
    d.push(bytes);
    let p = d.next_packet().expect("one packet");
    assert_eq!(d.next_packet(), None);
    assert_eq!(d.pending(), 0);
    assert_eq!(d.stats().rejected(), 0);
    p
}

#[test]
fn checksum_worked_examples() {
    assert_eq!(checksum(&[0x00]), 0x0000);
    assert_eq!(checksum(&[0x01]), 0x0001);
    assert_eq!(checksum(&[0x01, 0x3B, 0x01, 0x00]), 0x023B);
    assert_eq!(checksum(&[0x0B, 0x1B, 0x2C, 0x01]), 0x371C);
    // Odd length: 0x2041, then 0x42 XORed into the low byte.
    assert_eq!(checksum(&[0x20, 0x41, 0x42]), 0x2003);
}

#[test]
fn sync_and_open_bytes() {
    assert_eq!(Command::Sync0.to_bytes(), hex("FA FB 03 00 00 00"));
    assert_eq!(Command::Sync1.to_bytes(), hex("FA FB 03 01 00 01"));
    assert_eq!(Command::Sync2.to_bytes(), hex("FA FB 03 02 00 02"));
    assert_eq!(Command::Open(None).to_bytes(), hex("FA FB 03 01 00 01"));
    assert_eq!(
        Command::Open(Some(1)).to_bytes(),
        hex("FA FB 06 01 3B 01 00 02 3B")
    );
    // The same bytes mean SYNC1 or OPEN depending on the phase.
    let p = decode_one(&hex("FA FB 06 01 3B 01 00 02 3B"));
    assert_eq!(Command::from_packet(&p, Phase::Sync), Ok(Command::Sync1));
    assert_eq!(
        Command::from_packet(&p, Phase::Connected),
        Ok(Command::Open(Some(1)))
    );
    let p = decode_one(&hex("FA FB 03 00 00 00"));
    assert_eq!(
        Command::from_packet(&p, Phase::Connected),
        Ok(Command::Pulse)
    );
}

#[test]
fn motion_command_bytes() {
    let cases = [
        (Command::Enable(true), "FA FB 06 04 3B 01 00 05 3B"),
        (Command::Vel(-300), "FA FB 06 0B 1B 2C 01 37 1C"),
        (Command::Head(-90), "FA FB 06 0C 1B 5A 00 66 1B"),
    ];
    for (command, bytes) in cases {
        assert_eq!(command.to_bytes(), hex(bytes), "{command:?}");
        let p = decode_one(&hex(bytes));
        assert_eq!(Command::from_packet(&p, Phase::Connected), Ok(command));
    }
}

#[test]
fn sim_set_pose_bytes() {
    let bytes = hex("FA FB 10 E0 3B E8 03 00 00 0C FE FF FF 5A 00 00 00 2F 3B");
    let pose = Command::SimSetPose {
        x_mm: 1000,
        y_mm: -500,
        th_deg: 90,
    };
    assert_eq!(pose.to_bytes(), bytes);
    assert_eq!(
        Command::from_packet(&decode_one(&bytes), Phase::Connected),
        Ok(pose)
    );
}

#[test]
fn sim_message_string_argument() {
    let bytes = hex("FA FB 07 EE 2B 02 68 69 F0 FA");
    let p = decode_one(&bytes);
    assert_eq!(p.kind, 238);
    assert_eq!(
        dsh_proto::p2os::Arg::parse(&p.payload),
        Ok(dsh_proto::p2os::Arg::Str(b"hi".to_vec()))
    );
    let command = Command::from_packet(&p, Phase::Connected).expect("decodes");
    assert_eq!(command, Command::SimMessage(b"hi".to_vec()));
    assert_eq!(command.to_bytes(), bytes);
    // An integer where the string belongs is refused, not taken for an empty message.
    let p = Packet::new(cmd::SIM_MESSAGE, vec![0x3B, 1, 0]);
    assert!(Command::from_packet(&p, Phase::Connected).is_err());
}

#[test]
fn vel2_negative_high_byte_is_rebuilt() {
    // ARIA: (left << 8) + right as a signed short, sent as sign + magnitude.
    let left: i8 = -1;
    let right: i8 = 5;
    let packed = (i32::from(left) << 8) + i32::from(right); // -251
    assert_eq!(packed, -251);
    let bytes = Command::Vel2 { left, right }.to_bytes();
    assert_eq!(bytes[3..7], [cmd::VEL2, 0x1B, 0xFB, 0x00]);
    let decoded = Command::from_packet(&decode_one(&bytes), Phase::Connected);
    assert_eq!(decoded, Ok(Command::Vel2 { left, right }));
}

#[test]
fn laser_request_commands_as_aria_sends_them() {
    // AriaCoda's simulated laser: 36 (-90), 37 (90), 38 (100), 35 (2).
    let p = Packet::new(36, vec![0x1B, 90, 0]);
    assert_eq!(
        Command::from_packet(&p, Phase::Connected),
        Ok(Command::LrfFovStart {
            deg: -90,
            via: LrfVia::Old
        })
    );
    let p = Packet::new(230, vec![0x3B, 2, 0, 1]);
    assert_eq!(
        Command::from_packet(&p, Phase::Connected),
        Ok(Command::LrfEnable {
            mode: 2,
            via: LrfVia::Sim { index: Some(1) }
        })
    );
}

#[test]
fn sync2_reply_bytes() {
    let bytes = hex(
        "FA FB 1A 02 4D 6F 62 69 6C 65 53 69 6D 00 50 69 6F 6E 65 65 72 00 70 33 64 78 00 93 45",
    );
    let reply = ServerPacket::SyncReply(SyncReply {
        name: "MobileSim".into(),
        class: "Pioneer".into(),
        subclass: "p3dx".into(),
    });
    assert_eq!(reply.to_bytes(), bytes);
    assert_eq!(ServerPacket::from_packet(&decode_one(&bytes)), Ok(reply));
}

#[test]
fn sip_example_bytes() {
    let bytes = hex(
        "FA FB 29 32 E8 03 00 00 00 04 00 00 00 00 82 00 00 00 00 01 00 00 01 03 DC 05 00 00 00 \
         FF FF 82 00 00 00 00 00 00 00 00 81 00 C6 C7",
    );
    let sip = Sip {
        moving: false,
        x: 1000,
        th: 1024,
        battery: 130,
        flags: 1,
        sonar: vec![(3, 1500)],
        digin: 0xFF,
        digout: 0xFF,
        tail: Some(SipTail {
            battery_x10: 130,
            temperature: -127,
            ..SipTail::default()
        }),
        ..Sip::default()
    };
    assert_eq!(bytes.len(), 44);
    assert_eq!(sip.to_packet().to_bytes(), bytes);
    assert_eq!(
        ServerPacket::from_packet(&decode_one(&bytes)),
        Ok(ServerPacket::Sip(sip))
    );
}

#[test]
fn p2os_length_sip_has_no_tail() {
    let sip = Sip {
        x: 0x7FFF,
        y: 12,
        th: -2048,
        sonar: vec![(0, 1), (15, 5000)],
        ..Sip::default()
    };
    let packet = sip.to_packet();
    // 18 fixed bytes + count + 2 readings + 5 bytes to DIGOUT.
    assert_eq!(packet.payload.len(), 18 + 1 + 6 + 5);
    assert_eq!(Sip::from_packet(&packet), Ok(sip));
}

#[test]
fn sip_positions_wrap_modulo_0x8000() {
    let sip = Sip {
        x: 0x8005,
        ..Sip::default()
    };
    let decoded = Sip::from_packet(&sip.to_packet()).expect("decodes");
    assert_eq!(decoded.x, 5);
}

#[test]
fn configpac_mobilesim_values() {
    let config = ConfigPac::mobilesim();
    let bytes = config.to_packet().to_bytes();
    // Section 8: "With the MobileSim values the packet is 124–126 bytes long".
    assert_eq!(bytes.len(), 126);
    assert_eq!(bytes[3], 0x20);
    assert_eq!(&bytes[4..21], b"Pioneer\0p3dx\0SIM\0");
    let decoded = match ServerPacket::from_packet(&decode_one(&bytes)) {
        Ok(ServerPacket::Config(c)) => *c,
        other => panic!("not a CONFIGpac: {other:?}"),
    };
    assert_eq!(decoded, config);
    assert_eq!(decoded.watchdog_ms, 2000);
    assert_eq!(decoded.trans_vel_max, 3000);
    assert_eq!(decoded.firmware_version, "S.0");
}

#[test]
fn configpac_cut_short_reads_zero_for_missing_fields() {
    let full = ConfigPac::mobilesim().to_packet().payload;
    // Cut inside the name string (after class, subtype, serial and 4MOTS..PwmMax).
    let cut = &full[..17 + 1 + 10 + 4];
    let config = ConfigPac::from_payload(cut);
    assert_eq!(config.serial_number, "SIM");
    assert_eq!(config.pwm_max, 400);
    assert_eq!(config.name, "Mobi");
    assert_eq!(config.watchdog_ms, 0);
}

#[test]
fn sim_stat_requests_as_aria_sends_them() {
    // ArSimUtil: comInt(SIM_STAT, 2) on connect, comInt(SIM_STAT, 0) when destroyed.
    let on = Command::SimStat(Some(2));
    assert_eq!(on.to_bytes()[3..7], [cmd::SIM_STAT, 0x3B, 2, 0]);
    assert_eq!(
        Command::from_packet(&decode_one(&on.to_bytes()), Phase::Connected),
        Ok(on)
    );
    // ArCommands.h documents SIM_STAT without an argument.
    let bare = Packet::new(cmd::SIM_STAT, Vec::new());
    assert_eq!(
        Command::from_packet(&bare, Phase::Connected),
        Ok(Command::SimStat(None))
    );
    // SIM_CTRL: the operation as an int, then its data (here SIM_CTRL_LOAD_MAP's length + name).
    let p = Packet::new(cmd::SIM_CTRL, hex("3B 01 00 05 00 61 2E 6D 61 70"));
    let ctrl = Command::from_packet(&p, Phase::Connected).expect("decodes");
    assert_eq!(
        ctrl,
        Command::SimCtrl {
            op: 1,
            data: hex("05 00 61 2E 6D 61 70")
        }
    );
    assert_eq!(ctrl.to_packet(), p);
    assert_eq!(
        Command::from_packet(
            &Packet::new(cmd::SIM_EXIT, hex("3B 00 00")),
            Phase::Connected
        ),
        Ok(Command::SimExit(Some(0)))
    );
}

/// Reads a SIMSTAT payload field by field in the order and widths of ARIA's
/// `ArSimUtil::handleRobotPacket`: two bytes, flags uint4, three uint2, then x, y, z, th int4.
fn read_like_arsimutil(payload: &[u8]) -> (u32, [u16; 3], [i32; 4]) {
    let u16_at = |i: usize| u16::from_le_bytes([payload[i], payload[i + 1]]);
    let i32_at = |i: usize| i32::from_le_bytes(payload[i..i + 4].try_into().expect("4 bytes"));
    let flags = u32::from_le_bytes(payload[2..6].try_into().expect("4 bytes"));
    let intervals = [u16_at(6), u16_at(8), u16_at(10)];
    let pose = [i32_at(12), i32_at(16), i32_at(20), i32_at(24)];
    (flags, intervals, pose)
}

#[test]
fn simstat_layout_matches_mobilesim_and_arsimutil() {
    let stat = SimStat::pose_only(1000, -500, 90, 10);
    let packet = stat.to_packet();
    assert_eq!(packet.kind, 0x62);
    // 2 string bytes + flags + 3 intervals + 4 pose + 4 GPS + 3 odometry-error fields.
    assert_eq!(packet.payload.len(), 2 + 4 + 6 + 16 + 16 + 12);
    let p = &packet.payload;
    assert_eq!(p[..2], [0, 0]);
    assert_eq!(
        read_like_arsimutil(p),
        (0, [10, 10, 10], [1000, -500, 0, 90])
    );
    // No georeference: latitude, longitude, altitude 0 and DOP -1, as MobileSim writes them.
    assert_eq!(
        p[28..44],
        hex("00 00 00 00 00 00 00 00 00 00 00 00 FF FF FF FF")
    );
    assert_eq!(stat.gps_dop, GPS_NONE);
    let bytes = packet.to_bytes();
    assert_eq!(bytes[2], 59, "count = type + 56 + checksum");
    assert_eq!(
        ServerPacket::from_packet(&decode_one(&bytes)),
        Ok(ServerPacket::SimStat(stat))
    );
    // A packet cut after the pose still decodes, with "no GPS" for the rest.
    let cut = Packet::new(0x62, p[..28].to_vec());
    assert_eq!(
        ServerPacket::from_packet(&cut),
        Ok(ServerPacket::SimStat(stat))
    );
    assert!(ServerPacket::from_packet(&Packet::new(0x62, p[..20].to_vec())).is_err());
}
