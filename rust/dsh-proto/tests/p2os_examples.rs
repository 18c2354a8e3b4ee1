//! The byte-exact examples of pioneer-protocol.md, sections 2, 3, 6 and 8.
use dsh_proto::p2os::{
    Command, ConfigPac, Decoder, LrfVia, Packet, Phase, ServerPacket, Sip, SipTail, SyncReply,
    checksum, cmd,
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
    assert_eq!(
        command,
        Command::Unknown {
            command: 238,
            payload: hex("2B 02 68 69")
        }
    );
    assert_eq!(command.to_bytes(), bytes);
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
