//! Readings stay continuous across reconnections. Tags keep growing: a stream whose tags go
//! back (a restarted server numbers from 1 again) continues from the last tag given out. The
//! encoders' odometry and time keep going: when the time goes back, the server's odometry
//! restarted (a restarted robot server opens a new session with the Pioneer, which starts its
//! odometry from zero), so the new readings are re-anchored at the last pose given out, and the
//! time goes on from the last time plus the wall time between. A reconnection to the same
//! server (a link cut) needs neither: its odometry and tags went on meanwhile.
use std::time::Instant;

use super::otos::Encoders;

/// One stream's tags: the last one the server sent, and the offset added to it.
#[derive(Debug, Clone, Copy, Default)]
struct Tags {
    last_raw: u64,
    offset: u64,
}

/// A rigid transform of the odometry frame, mm and degrees.
#[derive(Debug, Clone, Copy)]
struct Anchor {
    x: f64,
    y: f64,
    theta_deg: f64,
    time_offset_us: i128,
}

impl Anchor {
    fn apply(&self, (x, y, th, t): Encoders) -> Encoders {
        let (s, c) = self.theta_deg.to_radians().sin_cos();
        let theta = (self.theta_deg + th + 180.0).rem_euclid(360.0) - 180.0;
        let time = u64::try_from((i128::from(t) + self.time_offset_us).max(0)).unwrap_or(0);
        (self.x + c * x - s * y, self.y + s * x + c * y, theta, time)
    }

    /// The anchor that takes `raw` to `last`, with the time going on `gap_us` after `last`'s.
    fn between(last: Encoders, raw: Encoders, gap_us: u64) -> Anchor {
        let theta_deg = last.2 - raw.2;
        let (s, c) = theta_deg.to_radians().sin_cos();
        Anchor {
            x: last.0 - (c * raw.0 - s * raw.1),
            y: last.1 - (s * raw.0 + c * raw.1),
            theta_deg,
            time_offset_us: i128::from(last.3) + i128::from(gap_us) - i128::from(raw.3),
        }
    }
}

/// The streams' tags and the odometry's anchor.
#[derive(Debug, Default)]
pub(crate) struct Continuity {
    tags: [Tags; 5],
    anchor: Option<Anchor>,
    /// The last encoders given out and when they arrived; the last raw time.
    last: Option<(Encoders, Instant, u64)>,
    /// Times the odometry restarted and was re-anchored.
    pub(crate) reanchored: u64,
}

/// Index of a stream in [`Continuity`]'s tags.
#[derive(Debug, Clone, Copy)]
pub(crate) enum TagStream {
    Sonar = 0,
    Encoders = 1,
    Bumpers = 2,
    Battery = 3,
    Laser = 4,
}

impl Continuity {
    /// The tag to give out for `raw`, a tag of `stream` as the server sent it.
    pub(crate) fn tag(&mut self, stream: TagStream, raw: u64) -> u64 {
        let t = &mut self.tags[stream as usize];
        if raw <= t.last_raw && t.last_raw > 0 {
            // Numbering restarted: go on from the last tag given out.
            t.offset += t.last_raw;
        }
        t.last_raw = raw;
        raw + t.offset
    }

    /// The encoders to give out for `raw`, as the server sent them.
    pub(crate) fn encoders(&mut self, raw: Encoders, now: Instant) -> Encoders {
        if let Some((last, at, last_raw_time)) = self.last
            && raw.3 < last_raw_time
        {
            let gap = u64::try_from(now.duration_since(at).as_micros()).unwrap_or(u64::MAX);
            self.anchor = Some(Anchor::between(last, raw, gap));
            self.reanchored += 1;
        }
        let out = self.anchor.map_or(raw, |a| a.apply(raw));
        self.last = Some((out, now, raw.3));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_go_on_growing_when_the_numbering_restarts() {
        let mut c = Continuity::default();
        let out: Vec<u64> = [5, 6, 7, 1, 2, 1]
            .iter()
            .map(|&t| c.tag(TagStream::Sonar, t))
            .collect();
        assert_eq!(out, [5, 6, 7, 8, 9, 10]);
        assert_eq!(c.tag(TagStream::Laser, 3), 3, "streams apart");
    }

    #[test]
    fn odometry_that_restarts_is_re_anchored_at_the_last_pose() {
        let mut c = Continuity::default();
        let t0 = Instant::now();
        assert_eq!(
            c.encoders((100.0, 0.0, 90.0, 5_000_000), t0),
            (100.0, 0.0, 90.0, 5_000_000)
        );
        // The same server after a cut: unchanged.
        let same = c.encoders((100.0, 50.0, 90.0, 8_000_000), t0);
        assert_eq!(same, (100.0, 50.0, 90.0, 8_000_000));
        // A restarted server: its frame starts at zero, facing its zero.
        let later = t0 + std::time::Duration::from_secs(3);
        let (x, y, th, t) = c.encoders((0.0, 0.0, 0.0, 1_000), later);
        assert!((x - 100.0).abs() < 1e-9 && (y - 50.0).abs() < 1e-9 && (th - 90.0).abs() < 1e-9);
        assert_eq!(t, 11_000_000, "the time goes on by the gap");
        // Moving 10 mm forward in the new frame is moving along +y (heading 90°) in ours.
        let (x, y, th, _) = c.encoders((10.0, 0.0, 0.0, 101_000), later);
        assert!((x - 100.0).abs() < 1e-9 && (y - 60.0).abs() < 1e-9 && (th - 90.0).abs() < 1e-9);
        assert_eq!(c.reanchored, 1);
    }
}
