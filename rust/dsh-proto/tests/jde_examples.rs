//! The examples of jde-protocol.md sections 0–3, parsed and formatted.
use dsh_proto::jde::{
    ImageHeader, ImageKind, JdeError, LineSplitter, MAX_LINE, Message, Stream, encode_name,
    parse_name,
};

fn parse(line: &str) -> Message {
    Message::parse(line.as_bytes())
        .expect("parses")
        .expect("is a message")
}

#[test]
fn client_name_field() {
    let field = encode_name("basicjde");
    assert_eq!(field.len(), 20);
    assert_eq!(&field[..8], b"basicjde");
    assert!(field[8..].iter().all(|&b| b == 0));
    assert_eq!(parse_name(&field), "basicjde");
    let long = encode_name("a-name-much-longer-than-twenty");
    assert_eq!(parse_name(&long), "a-name-much-longer-t");
}

#[test]
fn sonar_line() {
    let line = "1 4711 0 1523.0 1 812.5 2 3000.0\n";
    let m = parse(line);
    assert_eq!(
        m,
        Message::Sonars {
            tag: 4711,
            readings: vec![(0, 1523.0), (1, 812.5), (2, 3000.0)]
        }
    );
    assert_eq!(m.to_line(), line);
}

#[test]
fn encoder_line() {
    let line = "10 77 1250.3 -40.0 92.50000 123456789\n";
    let m = parse(line);
    assert_eq!(
        m,
        Message::Encoders {
            tag: 77,
            x_mm: 1250.3,
            y_mm: -40.0,
            theta_deg: 92.5,
            time_us: 123456789
        }
    );
    assert_eq!(m.to_line(), line);
}

#[test]
fn motor_lines() {
    assert_eq!(
        parse("22 300.0 0.0"),
        Message::DriveSpeed {
            v_mm_s: 300.0,
            acc: 0.0
        }
    );
    assert_eq!(parse("23 -15.0 0.0").to_line(), "23 -15.0 0.0\n");
    // The header comment lists only v; acc defaults to 0.
    assert_eq!(
        parse("22 120"),
        Message::DriveSpeed {
            v_mm_s: 120.0,
            acc: 0.0
        }
    );
    assert_eq!(parse("24"), Message::Limp);
    assert_eq!(parse("0"), Message::Goodbye);
}

#[test]
fn subscriptions() {
    let cases = [
        ("2", Message::Subscribe(Stream::Sonar)),
        ("3", Message::Unsubscribe(Stream::Sonar)),
        ("8", Message::Subscribe(Stream::Bumpers)),
        ("11", Message::Subscribe(Stream::Encoders)),
        ("15", Message::Unsubscribe(Stream::Battery)),
        ("27", Message::Subscribe(Stream::Laser)),
        ("1001", Message::Subscribe(Stream::PantiltEncoders)),
    ];
    for (line, message) in cases {
        assert_eq!(parse(line), message);
        assert_eq!(message.to_line(), format!("{line}\n"));
    }
}

#[test]
fn laser_line() {
    let m = parse("26 812 2450 2448 8000");
    assert_eq!(
        m,
        Message::Laser {
            tag: 812,
            ranges_mm: vec![2450, 2448, 8000]
        }
    );
    assert_eq!(m.to_line(), "26 812 2450 2448 8000\n");
}

#[test]
fn image_query_and_header() {
    assert_eq!(
        parse("1017 0"),
        Message::ImageQuery {
            kind: ImageKind::RgbSif,
            device: 0
        }
    );
    let header = ImageHeader {
        kind: ImageKind::RgbSif,
        tag: 99,
        device: 0,
        columns: 320,
        rows: 240,
        bytes_per_pixel: 3,
    };
    assert_eq!(parse("1018 99 0 320 240 3"), Message::ImageHeader(header));
    assert_eq!(header.body_len(), Some(230_400));
    assert_eq!(
        Message::ImageHeader(header).to_line(),
        "1018 99 0 320 240 3\n"
    );
    assert_eq!(
        parse("1015 1"),
        Message::ImageQuery {
            kind: ImageKind::Grey,
            device: 1
        }
    );
}

#[test]
fn pantilt_lines() {
    assert_eq!(
        parse("1003 55 -12.0 5.5"),
        Message::PantiltEncoders {
            tag: 55,
            pan_deg: -12.0,
            tilt_deg: 5.5
        }
    );
    let full = parse("1006 30.0 -10.0 100.0 100.0");
    assert_eq!(
        full,
        Message::PantiltPosition {
            pan_deg: 30.0,
            tilt_deg: -10.0,
            speeds: Some((100.0, 100.0))
        }
    );
    assert_eq!(full.to_line(), "1006 30.0 -10.0 100.0 100.0\n");
    assert_eq!(
        parse("1006 0.0 0.0"),
        Message::PantiltPosition {
            pan_deg: 0.0,
            tilt_deg: 0.0,
            speeds: None
        }
    );
    // A pan speed without a tilt speed is incomplete.
    assert_eq!(
        Message::parse(b"1006 1.0 2.0 3.0"),
        Err(JdeError::Missing {
            field: "tilt_speed"
        })
    );
}

#[test]
fn errors_for_unknown_codes_and_bad_numbers() {
    assert_eq!(Message::parse(b"77 1 2"), Err(JdeError::UnknownCode(77)));
    assert!(matches!(
        Message::parse(b"22 fast 0.0"),
        Err(JdeError::BadNumber { field: "v", .. })
    ));
    // A comma decimal (a C locale bug) is not a number here.
    assert!(matches!(
        Message::parse(b"22 300,0 0.0"),
        Err(JdeError::BadNumber { .. })
    ));
    assert!(matches!(
        Message::parse(b"22 inf 0.0"),
        Err(JdeError::BadNumber { .. })
    ));
    assert!(matches!(
        Message::parse(b"1 5 0"),
        Err(JdeError::Missing { field: "reading" })
    ));
    assert!(matches!(
        Message::parse(b"hello"),
        Err(JdeError::BadNumber { field: "code", .. })
    ));
    assert_eq!(Message::parse(&[0x31, 0xFF]), Err(JdeError::NotText));
    assert_eq!(Message::parse(b"# recorded run"), Ok(None));
    assert_eq!(Message::parse(b"   "), Ok(None));
}

#[test]
fn non_finite_values_are_written_as_zero() {
    let m = Message::DriveSpeed {
        v_mm_s: f64::NAN,
        acc: f64::INFINITY,
    };
    assert_eq!(m.to_line(), "22 0.0 0.0\n");
}

#[test]
fn splitter_cuts_lines_across_chunks() {
    let mut s = LineSplitter::new();
    s.push(b"22 300");
    assert_eq!(s.next_line(), None);
    s.push(b".0 0.0\r\n23 -15");
    assert_eq!(s.next_line(), Some(b"22 300.0 0.0".to_vec()));
    assert_eq!(s.next_line(), None);
    s.push(b".0 0.0\n");
    assert_eq!(s.next_line(), Some(b"23 -15.0 0.0".to_vec()));
    assert_eq!(s.stats().lines, 2);
}

#[test]
fn splitter_drops_overlong_lines_and_recovers() {
    let mut s = LineSplitter::new();
    let long = vec![b'7'; MAX_LINE + 1];
    // Spread over chunks with no newline: dropped once the limit is passed.
    s.push(&long[..1000]);
    assert_eq!(s.next_line(), None);
    s.push(&long[1000..]);
    assert_eq!(s.next_line(), None);
    assert_eq!(s.stats().overlong, 1);
    // The rest of the long line, up to its newline, is dropped too.
    s.push(b"more of it\n2\n");
    assert_eq!(s.next_line(), Some(b"2".to_vec()));
    assert_eq!(s.stats().overlong, 1);
    // A whole overlong line inside one chunk is dropped the same way.
    let mut chunk = vec![b'1'; MAX_LINE + 5];
    chunk.extend_from_slice(b"\n0\n");
    s.push(&chunk);
    assert_eq!(s.next_line(), Some(b"0".to_vec()));
    assert_eq!(s.stats().overlong, 2);
    // A line of exactly the limit is kept.
    let mut exact = vec![b'9'; MAX_LINE];
    exact.push(b'\n');
    s.push(&exact);
    assert_eq!(s.next_line().map(|l| l.len()), Some(MAX_LINE));
}

#[test]
fn splitter_hands_out_raw_image_bytes() {
    let mut s = LineSplitter::new();
    s.push(b"1016 1 0 2 2 1\n\x01\x02\x0a\x0413 5 12.5\n");
    let header = s.next_line().expect("header");
    let Ok(Some(Message::ImageHeader(h))) = Message::parse(&header) else {
        panic!("not a header");
    };
    let body = s.take_raw(h.body_len().expect("size"));
    // The body holds a newline byte that must not be read as a line end.
    assert_eq!(body, vec![1, 2, 10, 4]);
    assert_eq!(s.next_line(), Some(b"13 5 12.5".to_vec()));
}
