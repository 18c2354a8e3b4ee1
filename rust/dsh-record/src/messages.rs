//! What one message of each channel holds: each function writes the JSON object of its
//! channel's schema (`channels`). Times are runtime time: simulated seconds under the virtual
//! clock, so a recording of a 2000x run replays in real time.

use std::fmt::Write;

use dsh_core::{SchemaInfo, Value};
use dsh_sim::{Image, Pose};

use crate::channels::Topic;
use crate::json::{
    array, base64, bool_field, key, number, number_field, pose, range, stamp_field, str_field,
    turn, vector,
};
use crate::source::{MapGeometry, Reading};

/// The frames: the world's (true poses, the map), the odometry's, and the robot's body.
pub const MAP: &str = "map";
pub const ODOM: &str = "odom";
pub const ROBOT: &str = "robot";

/// Sonar readings at or beyond this (m) are no echo: left out of the echo points.
const NO_ECHO: f64 = 4.9;

/// The laser's field of view (rad): 181 readings from right to left.
pub const LASER_FOV: f64 = std::f64::consts::PI;

// The messages of a reading are written into one buffer that the writer keeps (`reading`):
// each function appends one object to `out`.

fn pose_in_frame(out: &mut String, t: f64, frame: &str, p: &Pose) {
    out.push('{');
    stamp_field(out, "timestamp", t);
    str_field(out, "frame_id", frame);
    key(out, "pose");
    pose(out, p);
    out.push('}');
}

fn transform(out: &mut String, t: f64, parent: &str, p: &Pose) {
    out.push('{');
    stamp_field(out, "timestamp", t);
    str_field(out, "parent_frame_id", parent);
    str_field(out, "child_frame_id", ROBOT);
    key(out, "translation");
    vector(out, p.x, p.y, 0.0);
    key(out, "rotation");
    turn(out, p.theta);
    out.push('}');
}

/// The echo points (robot frame) of the readings that heard one.
pub fn echo_points(ranges: &[f64], mounts: &[Pose]) -> Vec<(f64, f64)> {
    ranges
        .iter()
        .zip(mounts)
        .filter(|(r, _)| r.is_finite() && **r < NO_ECHO)
        .map(|(r, m)| (m.x + r * m.theta.cos(), m.y + r * m.theta.sin()))
        .collect()
}

fn sonar(out: &mut String, t: f64, ranges: &[f64], mounts: &[Pose]) {
    out.push('{');
    number_field(out, "t", t);
    key(out, "ranges");
    array(out, ranges.iter().copied(), range);
    key(out, "points");
    array(out, echo_points(ranges, mounts), |out, (x, y)| {
        array(out, [x, y], range)
    });
    out.push('}');
}

fn laser(out: &mut String, t: f64, ranges: &[f64]) {
    out.push('{');
    stamp_field(out, "timestamp", t);
    str_field(out, "frame_id", ROBOT);
    key(out, "pose");
    pose(out, &Pose::default());
    number_field(out, "start_angle", -LASER_FOV / 2.0);
    number_field(out, "end_angle", LASER_FOV / 2.0);
    key(out, "ranges");
    array(out, ranges.iter().copied(), range);
    out.push_str(",\"intensities\":[]}");
}

/// The bumpers (front then rear segments) and the stall, as `dsh.Contact`.
pub fn contact(out: &mut String, t: f64, bumpers: &[bool], stalled: bool) {
    out.push('{');
    number_field(out, "t", t);
    key(out, "bumpers");
    array(out, bumpers.iter().copied(), |out, b| {
        out.push_str(if b { "true" } else { "false" })
    });
    bool_field(out, "stalled", stalled);
    out.push('}');
}

fn velocity(out: &mut String, t: f64, (v, w): (f64, f64)) {
    out.push('{');
    number_field(out, "t", t);
    number_field(out, "v", v);
    number_field(out, "w", w);
    out.push('}');
}

/// A camera frame as JPEG, written into `jpeg` (a buffer the writer keeps); false when the
/// image cannot be encoded.
pub fn jpeg(jpeg: &mut Vec<u8>, img: &Image, quality: u8) -> bool {
    let (Ok(w), Ok(h)) = (u16::try_from(img.width), u16::try_from(img.height)) else {
        return false;
    };
    jpeg.clear();
    jpeg_encoder::Encoder::new(&mut *jpeg, quality)
        .encode(&img.data, w, h, jpeg_encoder::ColorType::Rgb)
        .is_ok()
}

/// A compressed camera frame, written into `out` (its JPEG bytes through `jpeg`, a buffer the
/// writer keeps); false when the image cannot be encoded.
pub fn image(out: &mut String, jpeg: &mut Vec<u8>, t: f64, img: &Image, quality: u8) -> bool {
    if !self::jpeg(jpeg, img, quality) {
        return false;
    }
    out.push('{');
    stamp_field(out, "timestamp", t);
    str_field(out, "frame_id", ROBOT);
    key(out, "data");
    out.push('"');
    base64(out, jpeg);
    out.push('"');
    str_field(out, "format", "jpeg");
    out.push('}');
    true
}

fn poses(out: &mut String, t: f64, list: &[Pose]) {
    out.push('{');
    stamp_field(out, "timestamp", t);
    str_field(out, "frame_id", MAP);
    key(out, "poses");
    array(out, list, pose);
    out.push('}');
}

/// The messages of one reading (poses, transform, sonar, laser, contact, velocity, others),
/// each written into `buf` and handed to `emit`: one buffer for all, kept by the writer, so a
/// sample allocates nothing here.
pub fn reading(
    t: f64,
    r: &Reading,
    mounts: &[Pose],
    buf: &mut String,
    mut emit: impl FnMut(Topic, &str),
) {
    let mut one = |topic: Topic, write: &mut dyn FnMut(&mut String)| {
        buf.clear();
        write(buf);
        emit(topic, buf);
    };
    match &r.true_pose {
        Some(p) => {
            one(Topic::TruePose, &mut |o| pose_in_frame(o, t, MAP, p));
            one(Topic::Transform, &mut |o| transform(o, t, MAP, p));
        }
        None => one(Topic::Transform, &mut |o| {
            transform(o, t, ODOM, &r.odometry)
        }),
    }
    one(Topic::Odometry, &mut |o| {
        pose_in_frame(o, t, ODOM, &r.odometry)
    });
    one(Topic::Sonar, &mut |o| sonar(o, t, &r.sonar, mounts));
    if let Some(ranges) = &r.laser {
        one(Topic::Laser, &mut |o| laser(o, t, ranges));
    }
    one(Topic::Contact, &mut |o| {
        contact(o, t, &r.bumpers, r.stalled)
    });
    if let Some(command) = r.command {
        one(Topic::Velocity, &mut |o| velocity(o, t, command));
    }
    if !r.others.is_empty() {
        one(Topic::Robots, &mut |o| poses(o, t, &r.others));
    }
}

/// The hierarchy snapshot, written into `out`: each awake schema as `dsh.SchemaInfo`'s fields.
pub fn hierarchy(out: &mut String, t: f64, schemas: &[SchemaInfo]) {
    out.push('{');
    number_field(out, "t", t);
    key(out, "schemas");
    array(out, schemas, |out, s| {
        out.push('{');
        str_field(out, "name", &s.name);
        str_field(out, "kind", s.kind.as_str());
        str_field(out, "state", s.state.as_str());
        key(out, "parent");
        match &s.parent {
            Some(p) => dsh_core::write_json_str(out, p),
            None => out.push_str("null"),
        }
        key(out, "holders");
        array(out, &s.holders, |out, h| dsh_core::write_json_str(out, h));
        number_field(out, "period", s.period.as_secs_f64());
        key(out, "params");
        out.push('{');
        for (i, (k, v)) in s.params.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            dsh_core::write_json_str(out, k);
            out.push(':');
            v.write_json(out);
        }
        out.push('}');
        bool_field(out, "default", s.default);
        key(out, "region");
        match &s.region {
            Some(r) => dsh_core::write_json_str(out, r),
            None => out.push_str("null"),
        }
        bool_field(out, "region_value", s.wants);
        bool_field(out, "faulted", s.faulted);
        let _ = write!(
            out,
            ",\"iterations\":{},\"overruns\":{},\"depth\":{}}}",
            s.iterations, s.overruns, s.depth
        );
    });
    out.push('}');
}

/// The goal (x, y) of a `goal` parameter, when it is one.
pub fn goal_of(value: &Value) -> Option<(f64, f64)> {
    let Value::List(items) = value else {
        return None;
    };
    match &items[..] {
        [x, y] => Some((x.as_f64()?, y.as_f64()?)),
        _ => None,
    }
}

/// The points of a route stimulus: a list of (x, y), or an (n, 2) array.
pub fn route_of(value: &Value) -> Option<Vec<(f64, f64)>> {
    match value {
        Value::List(points) => points.iter().map(goal_of).collect(),
        Value::Array(a) if a.shape.len() == 2 && a.shape[1] == 2 => {
            Some(a.data.chunks(2).map(|p| (p[0], p[1])).collect())
        }
        _ => None,
    }
}

/// navigate's plan: its goal and route, each null when it has none.
pub fn plan(t: f64, goal: Option<(f64, f64)>, route: Option<&[(f64, f64)]>) -> String {
    let point = |out: &mut String, (x, y): (f64, f64)| array(out, [x, y], number);
    let mut out = String::from("{");
    number_field(&mut out, "t", t);
    key(&mut out, "goal");
    match goal {
        Some(g) => point(&mut out, g),
        None => out.push_str("null"),
    }
    key(&mut out, "route");
    match route {
        Some(r) => array(&mut out, r.iter().copied(), point),
        None => out.push_str("null"),
    }
    out.push('}');
    out
}

/// The map as one scene entity: walls as a line list, boxes as cubes.
pub fn map(t: f64, geometry: &MapGeometry) -> String {
    let mut out = String::from("{\"deletions\":[],\"entities\":[{");
    stamp_field(&mut out, "timestamp", t);
    str_field(&mut out, "frame_id", MAP);
    out.push_str(
        ",\"id\":\"map\",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false,\
         \"metadata\":[],\"arrows\":[]",
    );
    key(&mut out, "cubes");
    array(&mut out, &geometry.boxes, |out, corners| {
        let (mut lo, mut hi) = (corners[0], corners[0]);
        for c in corners {
            (lo.x, lo.y, hi.x, hi.y) = (lo.x.min(c.x), lo.y.min(c.y), hi.x.max(c.x), hi.y.max(c.y));
        }
        out.push_str("{\"pose\":");
        pose(
            out,
            &Pose::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, 0.0),
        );
        out.push_str(",\"size\":");
        vector(out, hi.x - lo.x, hi.y - lo.y, 0.5);
        out.push_str(",\"color\":{\"r\":0.6,\"g\":0.45,\"b\":0.3,\"a\":1}}");
    });
    out.push_str(",\"spheres\":[],\"cylinders\":[],\"lines\":[{\"type\":2,\"pose\":");
    pose(&mut out, &Pose::default());
    out.push_str(",\"thickness\":0.05,\"scale_invariant\":false,\"points\":");
    let ends = geometry.lines.iter().flat_map(|&(a, b)| [a, b]);
    array(&mut out, ends, |out, p| vector(out, p.x, p.y, 0.0));
    out.push_str(
        ",\"color\":{\"r\":0.85,\"g\":0.85,\"b\":0.85,\"a\":1},\"colors\":[],\"indices\":[]}],\
         \"triangles\":[],\"texts\":[],\"models\":[]}]}",
    );
    out
}
