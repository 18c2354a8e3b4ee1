//! A simulated robot driven under the virtual clock and recorded: the file reads back with the
//! mcap crate's reader, with every channel, the counts the rates give and the simulator's values.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use dsh_core::{ClockKind, Kind, NoHost, Placement, Runtime};
use dsh_record::{CHANNELS, Options, Profile, Recorder, SimSource, Source};
use dsh_ros2_msgs::{LaserScan, Odometry, Range, TfMessage, cdr};
use dsh_schemas::Stepper;
use dsh_sim::{Pose, RobotId, SimWorld, World, WorldConfig};

struct Shared(Mutex<World>);

impl SimWorld for Shared {
    fn with_world(&self, f: &mut dyn FnMut(&mut World)) {
        f(&mut self.0.lock().unwrap())
    }
}

fn world() -> (Arc<Shared>, RobotId) {
    let mut w = World::office(WorldConfig::default());
    let model = dsh_sim::RobotModel::by_name("p3dx").expect("p3dx");
    let id = w.add_robot(model, Pose::new(3.0, 6.0, 0.0)).expect("robot");
    w.robot_mut(id).unwrap().set_velocity(0.3, 0.2).unwrap();
    (Arc::new(Shared(Mutex::new(w))), id)
}

/// Drives for `secs` under the virtual clock, recording into `path`; the robot's true pose at
/// each step of the clock, by time in nanoseconds.
fn record(
    path: &std::path::Path,
    secs: f64,
    source: Box<dyn Source>,
    sim: Arc<Shared>,
    id: RobotId,
    options: Options,
) -> BTreeMap<u64, Pose> {
    let mut poses = BTreeMap::new();
    let rt = Runtime::new(ClockKind::Virtual, 1, Arc::new(NoHost));
    let stepper = Arc::new(Stepper::new(sim.clone(), 10));
    rt.add(
        "sim",
        Kind::Perceptual,
        Duration::from_millis(100),
        stepper,
        Placement::default(),
    )
    .unwrap();
    rt.start("sim", vec![]).unwrap();
    let mut recorder = Recorder::create(path, rt.watch(), source, options).unwrap();
    // The runtime takes the samples; the poses kept here are those of the same instants.
    rt.run(Some(Duration::from_secs_f64(secs)), &mut || {
        let pose = sim.0.lock().unwrap().robot(id).unwrap().pose();
        poses.insert(rt.now().0, pose);
        false
    })
    .unwrap();
    recorder.close().unwrap();
    assert_eq!((recorder.dropped(), recorder.errors()), (0, 0));
    rt.stop();
    poses
}

/// The number after the first `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let rest = &text[text.find(key).expect(key) + key.len()..];
    let end = rest.find([',', '}']).unwrap_or(rest.len());
    rest[..end].parse().expect("a number")
}

#[test]
fn a_recording_reads_back_with_every_channel_and_the_rates_counts() {
    let dir = scratch("drive");
    let path = dir.join("drive.mcap");
    let (sim, id) = world();
    let poses = record(
        &path,
        3.0,
        Box::new(SimSource::new(sim.clone(), id)),
        sim,
        id,
        Options {
            metadata: BTreeMap::from([("seed".to_string(), "1".to_string())]),
            ..Options::default()
        },
    );
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert_eq!(summary.channels.len(), CHANNELS.len());
    let counts = counts(&path);
    // 10 Hz over 3 s from t = 0: 30 readings; the camera at 0.2 Hz; the hierarchy at 2.5 Hz.
    for topic in [
        "/robot/true_pose",
        "/robot/odometry",
        "/robot/sonar",
        "/robot/laser",
    ] {
        assert_eq!(counts.get(topic), Some(&30), "{topic}");
    }
    assert_eq!(counts.get("/robot/camera"), Some(&1));
    assert_eq!(counts.get("/dsh/hierarchy"), Some(&8));
    assert_eq!(counts.get("/map"), Some(&1));
    assert!(
        counts.get("/dsh/trace").copied().unwrap_or(0) >= 1,
        "the state events"
    );
    let mut checked = 0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let text = std::str::from_utf8(&message.data).unwrap();
        if message.channel.topic == "/robot/true_pose" {
            // The sample was taken at this instant, between the same steps as the pose kept.
            let p = poses[&message.log_time];
            // Coordinates are written to 1e-9 m.
            let (x, y) = (number_after(text, "\"x\":"), number_after(text, "\"y\":"));
            assert!(
                (x - p.x).abs() <= 0.5e-9 && (y - p.y).abs() <= 0.5e-9,
                "{text} has ({}, {})",
                p.x,
                p.y
            );
            assert!(text.contains("\"frame_id\":\"map\""), "{text}");
            checked += 1;
        }
        if message.channel.topic == "/robot/camera" {
            assert!(text.contains("\"format\":\"jpeg\"") && text.contains("\"data\":\"/9j/"));
        }
    }
    assert_eq!(checked, 30);
    let end = poses.values().next_back().unwrap();
    assert!(end.x > 3.3, "the robot drove: {end:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A new directory for one test's files.
fn scratch(test: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dsh-record-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Message counts per topic of the file at `path`.
fn counts(path: &std::path::Path) -> BTreeMap<String, u64> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    summary
        .stats
        .as_ref()
        .unwrap()
        .channel_message_counts
        .iter()
        .map(|(id, n)| (summary.channels[id].topic.clone(), *n))
        .collect()
}

#[test]
fn the_laser_and_the_camera_go_at_their_own_rates() {
    let dir = scratch("rates");
    let path = dir.join("rates.mcap");
    let (sim, id) = world();
    let source = Box::new(SimSource::new(sim.clone(), id));
    let options = Options {
        laser_rate: Some(5.0),
        camera_rate: 1.0,
        ..Options::default()
    };
    record(&path, 3.0, source, sim.clone(), id, options);
    let n = counts(&path);
    // 10 Hz readings over 3 s; every second one with a scan; a frame a second.
    assert_eq!(n.get("/robot/sonar"), Some(&30));
    assert_eq!(n.get("/robot/laser"), Some(&15));
    assert_eq!(n.get("/robot/camera"), Some(&3));
    let none = Options {
        laser_rate: Some(0.0),
        camera_rate: 0.0,
        ..Options::default()
    };
    record(
        &path,
        1.0,
        Box::new(SimSource::new(sim.clone(), id)),
        sim,
        id,
        none,
    );
    let n = counts(&path);
    assert_eq!(n.get("/robot/sonar"), Some(&10));
    assert_eq!(n.get("/robot/laser").copied().unwrap_or(0), 0, "no scans");
    assert_eq!(n.get("/robot/camera").copied().unwrap_or(0), 0, "no frames");
    let too_fast = Options {
        laser_rate: Some(20.0),
        ..Options::default()
    };
    let err = too_fast.validate().unwrap_err().to_string();
    assert!(
        err.contains("laser_rate must be between 0 and rate (10)"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// (x, y, yaw) of `a` then `b` (b given in a's frame).
fn compose(a: (f64, f64, f64), b: (f64, f64, f64)) -> (f64, f64, f64) {
    let (s, c) = a.2.sin_cos();
    (a.0 + c * b.0 - s * b.1, a.1 + s * b.0 + c * b.1, a.2 + b.2)
}

#[test]
fn a_ros2_recording_has_cdr_messages_with_ros2msg_schemas_and_the_true_poses() {
    let dir = scratch("ros2");
    let path = dir.join("drive.mcap");
    let (sim, id) = world();
    let options = Options {
        profile: Profile::Ros2,
        ..Options::default()
    };
    let source = Box::new(SimSource::new(sim.clone(), id));
    let poses = record(&path, 3.0, source, sim, id, options);
    let bytes = std::fs::read(&path).unwrap();
    let header = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Header(h) => Some(h),
            _ => None,
        })
        .expect("a header");
    assert_eq!(header.profile, "ros2");
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert_eq!(summary.channels.len(), Profile::Ros2.topics().len());
    for c in summary.channels.values() {
        assert_eq!(c.message_encoding, "cdr", "{}", c.topic);
        let schema = c.schema.as_ref().expect("a schema");
        assert_eq!(schema.encoding, "ros2msg");
        assert!(schema.name.contains("/msg/"), "{}", schema.name);
    }
    let n = counts(&path);
    for topic in ["/odom", "/tf", "/scan", "/dsh/contact", "/cmd_vel"] {
        assert_eq!(n.get(topic), Some(&30), "{topic}");
    }
    assert_eq!(n.get("/sonar"), Some(&(30 * 16)), "a Range per disc");
    for once in [
        "/tf_static",
        "/map",
        "/dsh/map",
        "/camera/image_raw/compressed",
    ] {
        assert_eq!(n.get(once), Some(&1), "{once}");
    }
    assert_eq!(n.get("/dsh/hierarchy"), Some(&8));
    let mut checked = 0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let data = &message.data[..];
        match message.channel.topic.as_str() {
            "/tf" => {
                let tf: TfMessage = cdr::decode(data).unwrap();
                let planar = |i: usize| {
                    let t = &tf.transforms[i].transform;
                    (t.translation.x, t.translation.y, t.rotation.yaw())
                };
                assert_eq!(tf.transforms[0].child_frame_id, "base_link");
                assert_eq!(tf.transforms[1].header.frame_id, "map");
                let (x, y, _) = compose(planar(1), planar(0));
                let p = poses[&message.log_time];
                assert!((x - p.x).abs() < 1e-9 && (y - p.y).abs() < 1e-9);
                checked += 1;
            }
            "/odom" => {
                let odom: Odometry = cdr::decode(data).unwrap();
                assert_eq!(odom.header.frame_id, "odom");
            }
            "/scan" => {
                let scan: LaserScan = cdr::decode(data).unwrap();
                assert_eq!(scan.ranges.len(), 181);
                assert_eq!(scan.header.frame_id, "laser");
            }
            "/sonar" => {
                let _: Range = cdr::decode(data).unwrap();
            }
            _ => {}
        }
    }
    assert_eq!(checked, 30);
    std::fs::remove_dir_all(&dir).unwrap();
}
