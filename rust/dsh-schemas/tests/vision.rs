//! Vision against the simulator's geometry: the colour blob's bearing and distance of balls
//! at known places (two colours, two balls, one behind a wall), and the tracker keeping the
//! ball's place while it is out of view, in a runtime under the virtual clock; the camera
//! renders only while the blob is awake.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use dsh_core::{ClockKind, Kind, NoHost, Placement, Runtime, Schema, Value};
use dsh_schemas::vision::{Camera, Classifier, ColourRange, SimCamera, locate};
use dsh_schemas::{BallTracker, ColourBlob, Stepper};
use dsh_sim::geometry::normalize_angle;
use dsh_sim::{
    BallSpec, CameraConfig, Image, Pose, RobotId, RobotModel, SimWorld, Vec2, World, parse_map,
};

struct Shared(Mutex<World>);

impl SimWorld for Shared {
    fn with_world(&self, f: &mut dyn FnMut(&mut World)) {
        f(&mut self.0.lock().unwrap())
    }
}

const RED: [u8; 3] = [230, 40, 30];
const BLUE: [u8; 3] = [30, 60, 220];
const MAGENTA: [u8; 3] = [200, 40, 200];

/// A room 8 m square with a short wall at x = 2.5 from y = 1 to 3, the robot at `pose`.
fn room(pose: Pose) -> World {
    let map = "2D-Map\nLINES\n-4000 -4000 4000 -4000\n4000 -4000 4000 4000\n\
               4000 4000 -4000 4000\n-4000 4000 -4000 -4000\n2500 1000 2500 3000\n";
    let mut world = World::new(parse_map(map).unwrap(), Default::default());
    world.add_robot(RobotModel::default(), pose).unwrap();
    world
}

fn ball(colour: [u8; 3], radius: f64) -> BallSpec {
    BallSpec {
        colour,
        radius,
        ..BallSpec::default()
    }
}

#[test]
fn the_blob_gives_each_balls_bearing_within_2_degrees_and_distance_within_15_percent() {
    let pose = Pose::new(-1.0, -0.5, 0.3);
    // Red at 1.2 m, 15 degrees left; blue (larger) at 3 m, 15 degrees right; and, with
    // `hidden`, a second red ball behind the short wall, in view but for it.
    let place = |d: f64, b: f64| pose.transform_point(Vec2::from_angle(b) * d);
    let cases = [
        (RED, 0.1, 1.2, 15_f64.to_radians()),
        (BLUE, 0.15, 3.0, -0.26),
    ];
    let frame = |hidden: bool| {
        let mut world = room(pose);
        for &(colour, radius, d, b) in &cases {
            world.add_ball(place(d, b), ball(colour, radius)).unwrap();
        }
        if hidden {
            world.add_ball(Vec2::new(3.2, 1.6), ball(RED, 0.1)).unwrap();
        }
        let sim: Arc<dyn SimWorld> = Arc::new(Shared(Mutex::new(world)));
        let camera = SimCamera::new(sim, RobotId(0), CameraConfig::default()).unwrap();
        let mut image = Image::default();
        let odometry = camera.grab(&mut image).unwrap().unwrap();
        assert_eq!(
            odometry,
            [0.0, 0.0, 0.0],
            "the frame comes with its odometry"
        );
        assert_eq!(camera.frames(), 1);
        (image, camera.optics())
    };
    let (image, optics) = frame(true);
    for &(colour, radius, d, b) in &cases {
        let blob = Classifier::new(ColourRange::around(colour))
            .blob(&image.data, image.width, image.height)
            .unwrap();
        if colour == MAGENTA {
            assert_eq!(blob.bottom, image.height, "cut by the bottom: {blob:?}");
        }
        let s = locate(&blob, image.width, image.height, &optics, radius);
        let off = normalize_angle(s.bearing - b).abs().to_degrees();
        assert!(off < 2.0, "{colour:?}: bearing {} vs {b}", s.bearing);
        assert!(
            (s.distance - d).abs() < 0.15 * d,
            "{colour:?}: {} vs {d}",
            s.distance
        );
    }
    // The ball behind the wall adds no pixel: the image is the one without it.
    assert!(frame(false).0 == image);
}

#[test]
fn the_tracker_keeps_the_balls_place_out_of_view_and_nothing_renders_asleep() {
    // The ball rolls from 1.5 m ahead out of the camera's view to the robot's left, then
    // stays there.
    let mut world = room(Pose::new(0.0, 0.0, 0.0));
    let spec = BallSpec {
        path: vec![Vec2::new(1.0, 1.5)],
        speed: 0.2,
        ..ball(RED, 0.1)
    };
    world.add_ball(Vec2::new(1.5, 0.0), spec).unwrap();
    let shared = Arc::new(Shared(Mutex::new(world)));
    let sim: Arc<dyn SimWorld> = shared.clone();
    let camera =
        Arc::new(SimCamera::new(sim.clone(), RobotId(0), CameraConfig::default()).unwrap());
    let rt = Runtime::new(ClockKind::Virtual, 0, Arc::new(NoHost));
    let add = |name: &str, schema: Arc<dyn Schema>| {
        let period = Duration::from_millis(if name == "stepper" { 10 } else { 100 });
        rt.add(name, Kind::Perceptual, period, schema, Placement::default())
            .unwrap();
    };
    add("stepper", Arc::new(Stepper::new(sim, 1)));
    add("blob", Arc::new(ColourBlob::new(camera.clone())));
    add("tracker", Arc::new(BallTracker::new("blob")));
    rt.start("stepper", vec![]).unwrap();
    rt.run(Some(Duration::from_secs(1)), &mut || false).unwrap();
    assert_eq!(
        camera.frames(),
        0,
        "no schema needs images: none is rendered"
    );

    let red = Value::List(RED.map(|c| Value::Int(i64::from(c))).to_vec().into());
    rt.fix_params("blob", vec![("color".into(), red)], None)
        .unwrap();
    rt.follow("tracker", "blob").unwrap();
    rt.start("tracker", vec![]).unwrap();
    let cx = rt.context("stepper").unwrap();
    rt.run(Some(Duration::from_secs(6)), &mut || false).unwrap();
    let frames = camera.frames();
    assert!(
        (50..=70).contains(&frames),
        "{frames} frames in 6 s at 10 Hz"
    );
    let get = |k: &str| cx.stimulus("tracker", k).unwrap().unwrap().0;
    assert!(matches!(get("known"), Value::Bool(true)));
    assert!(
        matches!(get("seen"), Value::Bool(false)),
        "the ball is out of view"
    );
    let Value::Array(at) = get("position") else {
        panic!()
    };
    // Last seen whole near the edge of the view, on its way from (1.5, 0) to (1, 1.5): the
    // place is on that line, between them, within 10 cm.
    let (a, b) = (Vec2::new(1.5, 0.0), Vec2::new(1.0, 1.5));
    let p = Vec2::new(at.data[0], at.data[1]);
    let along = (p - a).dot(b - a) / (b - a).dot(b - a);
    let off = ((p - a).cross(b - a) / (b - a).length()).abs();
    assert!(
        off < 0.1 && along > 0.1 && along < 0.9,
        "{at:?}: {along} {off}"
    );
    let Value::Float(age) = get("age") else {
        panic!()
    };
    assert!(age > 1.0 && age < 6.0, "{age}");
    let Value::Float(bearing) = get("bearing") else {
        panic!()
    };
    // To the left, where it was last seen whole: near the side of the view (24 degrees).
    assert!(bearing > 0.2 && bearing < 0.42, "{bearing}");
    rt.stop();
}
