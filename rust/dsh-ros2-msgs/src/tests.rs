//! Round trips through CDR (little endian, as RustDDS and Cyclone send it), and the byte
//! layout of messages whose alignment is easy to get wrong.
use byteorder::LittleEndian;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::*;

fn encode<T: Serialize>(m: &T) -> Vec<u8> {
    cdr_encoding::to_vec::<T, LittleEndian>(m).expect("encodes")
}

fn round_trip<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(m: &T) {
    let bytes = encode(m);
    let (back, used) = cdr_encoding::from_bytes::<T, LittleEndian>(&bytes).expect("decodes");
    assert_eq!(&back, m);
    assert_eq!(used, bytes.len(), "every byte read");
}

fn header(frame: &str) -> Header {
    Header::new(
        Time {
            sec: 12,
            nanosec: 345,
        },
        frame,
    )
}

#[test]
fn every_message_round_trips() {
    round_trip(&Clock {
        clock: Time::from_secs(3.25),
    });
    round_trip(&StringMsg {
        data: "{\"a\": 1}".into(),
    });
    round_trip(&TwistStamped {
        header: header("base_link"),
        twist: Twist::planar(0.3, -0.2),
    });
    round_trip(&Odometry {
        header: header("odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose::planar(1.0, -2.0, 0.5),
            covariance: Covariance::diagonal([1e-3, 1e-3, 1e6, 1e6, 1e6, 1e-2]),
        },
        twist: TwistWithCovariance {
            twist: Twist::planar(0.5, 0.1),
            covariance: Covariance::default(),
        },
    });
    round_trip(&OccupancyGrid {
        header: header("map"),
        info: MapMetaData {
            map_load_time: Time::default(),
            resolution: 0.05,
            width: 3,
            height: 2,
            origin: Pose::planar(-1.0, -1.0, 0.0),
        },
        data: vec![0, 100, -1, 0, 0, 100],
    });
    round_trip(&LaserScan {
        header: header("laser"),
        angle_min: -1.5,
        angle_max: 1.5,
        angle_increment: 1.0,
        time_increment: 0.0,
        scan_time: 0.1,
        range_min: 0.02,
        range_max: 30.0,
        ranges: vec![1.0, f32::INFINITY, 2.5, 0.5],
        intensities: vec![],
    });
    round_trip(&Range {
        header: header("sonar_3"),
        radiation_type: Range::ULTRASOUND,
        field_of_view: 0.26,
        min_range: 0.1,
        max_range: 5.0,
        range: 2.0,
        variance: 0.0,
    });
    round_trip(&Image {
        header: header("camera_optical"),
        height: 2,
        width: 1,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: 3,
        data: vec![1, 2, 3, 4, 5, 6],
    });
    round_trip(&TfMessage {
        transforms: vec![
            TransformStamped {
                header: header("odom"),
                child_frame_id: "base_link".into(),
                transform: Transform::planar(1.0, 2.0, 3.0),
            },
            TransformStamped::default(),
        ],
    });
}

#[test]
fn a_twist_is_six_doubles() {
    let bytes = encode(&Twist::planar(1.0, 0.5));
    assert_eq!(bytes.len(), 48);
    assert_eq!(bytes[..8], 1.0f64.to_le_bytes());
    assert_eq!(bytes[40..], 0.5f64.to_le_bytes());
}

#[test]
fn odometry_aligns_its_doubles_to_eight() {
    let bytes = encode(&Odometry {
        header: header("odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose::planar(7.0, 0.0, 0.0),
            ..Default::default()
        },
        ..Default::default()
    });
    // stamp (8), "odom" with its length and NUL (4 + 5) = 17, padded to 20 for the next
    // string's length; "base_link" (4 + 10) ends at 34, padded to 40 for the first double.
    assert_eq!(bytes[..8], [12, 0, 0, 0, 0x59, 1, 0, 0]);
    assert_eq!(bytes[8..12], 5u32.to_le_bytes());
    assert_eq!(&bytes[12..17], b"odom\0");
    assert_eq!(bytes[20..24], 10u32.to_le_bytes());
    assert_eq!(&bytes[24..34], b"base_link\0");
    assert_eq!(bytes[40..48], 7.0f64.to_le_bytes());
    // pose (7 doubles), covariance (36), twist (6), covariance (36), no length prefixes.
    assert_eq!(bytes.len(), 40 + 8 * (7 + 36 + 6 + 36));
}

#[test]
fn a_short_covariance_is_an_error_not_a_panic() {
    let bytes = encode(&PoseWithCovariance::default());
    let cut = &bytes[..bytes.len() - 8];
    assert!(cdr_encoding::from_bytes::<PoseWithCovariance, LittleEndian>(cut).is_err());
}

#[test]
fn times_and_yaws_convert_both_ways() {
    let t = Time::from_secs(1.5);
    assert_eq!((t.sec, t.nanosec), (1, 500_000_000));
    assert_eq!(Time::from_secs(f64::NAN), Time::default());
    assert_eq!(Time::from_secs(-0.25).sec, -1);
    assert_eq!(Time::from_secs(1e12).sec, i32::MAX);
    for yaw in [-3.0, -1.0, 0.0, 0.7, 3.1] {
        assert!((Quaternion::from_yaw(yaw).yaw() - yaw).abs() < 1e-12);
    }
    assert_eq!(Quaternion::default().w, 1.0);
}

#[test]
fn type_names_are_the_interface_names() {
    assert_eq!(
        (LaserScan::PACKAGE, LaserScan::NAME),
        ("sensor_msgs", "LaserScan")
    );
    assert_eq!(
        (TfMessage::PACKAGE, TfMessage::NAME),
        ("tf2_msgs", "TFMessage")
    );
    assert_eq!(
        (StringMsg::PACKAGE, StringMsg::NAME),
        ("std_msgs", "String")
    );
}

/// The top-level keys of a JSON object, in order.
fn keys(json: &str) -> Vec<String> {
    let (mut depth, mut in_string, mut escaped) = (0, false, false);
    let (mut current, mut out) = (String::new(), Vec::new());
    let mut after_key = false;
    for c in json.chars() {
        if in_string {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = false,
                _ if depth == 1 && !after_key => current.push(c),
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_string = true,
            '{' | '[' => depth += 1,
            '}' | ']' => depth -= 1,
            ':' if depth == 1 => {
                out.push(std::mem::take(&mut current));
                after_key = true;
            }
            ',' if depth == 1 => after_key = false,
            _ => {}
        }
    }
    out
}

/// The field names of a `.msg` definition, in order (constants left out).
fn fields(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| {
            let l = l.split('#').next().unwrap_or_default().trim();
            let mut words = l.split_whitespace();
            let (_ty, name) = (words.next()?, words.next()?);
            (!l.contains('=')).then(|| name.to_string())
        })
        .collect()
}

fn check_fields<M: Message + Serialize + Default>() {
    let text = definitions::msg(&M::type_name())
        .unwrap_or_else(|| panic!("no definition of {}", M::type_name()));
    let json = serde_json::to_string(&M::default()).expect("to JSON");
    assert_eq!(keys(&json), fields(text), "{}", M::type_name());
    assert!(definitions::full_text(&M::type_name()).is_some());
}

#[test]
fn every_type_has_its_definition_with_its_fields_in_order() {
    check_fields::<Time>();
    check_fields::<Duration>();
    check_fields::<Clock>();
    check_fields::<Header>();
    check_fields::<StringMsg>();
    check_fields::<Vector3>();
    check_fields::<Point>();
    check_fields::<Quaternion>();
    check_fields::<Pose>();
    check_fields::<PoseArray>();
    check_fields::<PoseWithCovariance>();
    check_fields::<Twist>();
    check_fields::<TwistStamped>();
    check_fields::<TwistWithCovariance>();
    check_fields::<Transform>();
    check_fields::<TransformStamped>();
    check_fields::<MapMetaData>();
    check_fields::<OccupancyGrid>();
    check_fields::<Odometry>();
    check_fields::<CompressedImage>();
    check_fields::<Image>();
    check_fields::<LaserScan>();
    check_fields::<Range>();
    check_fields::<TfMessage>();
}

#[test]
fn a_payload_has_the_little_endian_header_and_reads_back() {
    let bytes = cdr::encode(&Twist::planar(1.0, 0.5)).unwrap();
    assert_eq!(bytes[..4], cdr::CDR_LE);
    assert_eq!(bytes.len(), 4 + 48);
    assert_eq!(
        cdr::decode::<Twist>(&bytes).unwrap(),
        Twist::planar(1.0, 0.5)
    );
    // Alignment counts from after the header: the stamp's 8 bytes, "odom" (4 + 5), padded
    // to 20 for the next string's length (the empty child frame: its NUL alone).
    let odom = cdr::encode(&Odometry {
        header: header("odom"),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(odom[4 + 20..4 + 24], 1u32.to_le_bytes());
    assert!(cdr::decode::<Twist>(&bytes[..10]).is_err());
    assert!(
        cdr::decode::<Twist>(&[0, 0, 0, 0, 1]).is_err(),
        "big endian"
    );
    assert!(cdr::decode::<Twist>(&[0]).is_err());
}

#[test]
fn a_payload_reads_as_json_by_its_type_name() {
    let scan = LaserScan {
        ranges: vec![1.5, f32::INFINITY],
        ..Default::default()
    };
    let bytes = cdr::encode(&scan).unwrap();
    let text = json::to_json("sensor_msgs/msg/LaserScan", &bytes).unwrap();
    assert!(text.contains("\"ranges\":[1.5,null]"), "{text}");
    assert!(json::to_json("sensor_msgs/LaserScan", &bytes).is_ok());
    assert!(json::to_json("sensor_msgs/msg/Nothing", &bytes).is_err());
}
