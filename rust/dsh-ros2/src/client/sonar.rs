//! A ROS 2 robot's sonar: `sensor_msgs/Range` messages on `sonar`, one per disc reading, each
//! in its disc's frame (as `dsh serve --ros2` publishes them), and the discs' mounts from
//! `tf_static` (`base_link` -> each frame). A disc is known once both have come; the ring is
//! ordered by frame name, numbers by value (`sonar_2` before `sonar_10`).
use std::cmp::Ordering;
use std::collections::BTreeMap;

use dsh_ros2_msgs::{Range, TfMessage};

/// The frame the mounts are given in.
const BASE: &str = "base_link";

/// One disc: where it is on the robot (x, y, heading) and its latest range (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    pub mount: [f64; 3],
    pub range: f64,
}

#[derive(Default)]
pub(super) struct Ring {
    mounts: BTreeMap<String, [f64; 3]>,
    ranges: BTreeMap<String, f64>,
}

impl Ring {
    /// Takes the mounts under `base_link` of a `tf_static` message.
    pub fn mounts(&mut self, m: &TfMessage) {
        for t in m.transforms.iter().filter(|t| t.header.frame_id == BASE) {
            let (v, q) = (&t.transform.translation, &t.transform.rotation);
            if [v.x, v.y, q.yaw()].iter().all(|c| c.is_finite()) {
                self.mounts
                    .insert(t.child_frame_id.clone(), [v.x, v.y, q.yaw()]);
            }
        }
    }

    /// Takes one reading; false (dropped) for one with no frame or a range that is NaN. No
    /// echo (`inf`, or past `max_range`) reads `max_range`, as a Pioneer's sonar does.
    pub fn reading(&mut self, m: &Range) -> bool {
        let (r, max) = (f64::from(m.range), f64::from(m.max_range));
        if m.header.frame_id.is_empty() || r.is_nan() {
            return false;
        }
        let r = if r > max || r.is_infinite() { max } else { r };
        self.ranges.insert(m.header.frame_id.clone(), r);
        true
    }

    /// The known discs, in frame order.
    pub fn discs(&self) -> Vec<Disc> {
        let mut known: Vec<(&String, Disc)> = (self.ranges.iter())
            .filter_map(|(frame, &range)| {
                let mount = *self.mounts.get(frame)?;
                Some((frame, Disc { mount, range }))
            })
            .collect();
        known.sort_by(|a, b| natural(a.0, b.0));
        known.into_iter().map(|(_, d)| d).collect()
    }
}

/// Names in natural order: digit runs by value.
fn natural(a: &str, b: &str) -> Ordering {
    let key = |s: &str| {
        let digits = s.trim_end_matches(|c: char| c.is_ascii_digit());
        let number = s[digits.len()..].parse::<u64>().unwrap_or(0);
        (digits.to_owned(), number, s.to_owned())
    };
    key(a).cmp(&key(b))
}

#[cfg(test)]
mod tests {
    use dsh_ros2_msgs::{Header, Transform, TransformStamped};

    use super::*;

    fn range(frame: &str, r: f32) -> Range {
        Range {
            header: Header {
                frame_id: frame.into(),
                ..Header::default()
            },
            max_range: 5.0,
            range: r,
            ..Range::default()
        }
    }

    #[test]
    fn a_disc_is_known_once_its_mount_and_a_reading_came_in_frame_order() {
        let mut ring = Ring::default();
        let mount = |frame: &str, x: f64, theta: f64| TransformStamped {
            header: Header {
                frame_id: BASE.into(),
                ..Header::default()
            },
            child_frame_id: frame.into(),
            transform: Transform::planar(x, 0.0, theta),
        };
        ring.mounts(&TfMessage {
            transforms: vec![mount("sonar_10", 0.1, 1.0), mount("sonar_2", 0.2, -1.0)],
        });
        assert!(ring.reading(&range("sonar_10", 1.5)));
        assert!(ring.reading(&range("sonar_2", f32::INFINITY)));
        assert!(
            ring.reading(&range("sonar_7", 1.0)),
            "kept, though not placed yet"
        );
        assert!(!ring.reading(&range("sonar_3", f32::NAN)));
        let discs = ring.discs();
        assert_eq!(discs.len(), 2, "sonar_7 has no mount");
        assert_eq!(
            discs[0].range, 5.0,
            "sonar_2 first; no echo reads max_range"
        );
        assert!((discs[0].mount[2] + 1.0).abs() < 1e-9);
        assert_eq!(discs[1].range, 1.5);
    }
}
