//! A short memory of sonar echoes, so that what one sonar saw a moment ago still counts.
//!
//! A Pioneer's sonar discs are single rays 20-40 degrees apart (MobileSim's default), and each
//! disc refreshes only every 320 ms: a box corner or a thin leg between two rays is invisible
//! in one scan, yet the rays swept over it as the robot turned or drove up to it. Each new
//! echo is placed in the odometry frame with the pose of the scan that first saw it, and given
//! back in the robot's current frame for `memory` seconds. A disc's latest reading, placed at
//! the current pose, would be wrong by as much as the robot moved since the disc fired (up to
//! 20 cm while turning on the spot), so it is given only for a disc that has not fired anything
//! new within `memory` (a robot standing still, with noiseless readings); this keeps a detour's
//! obstacle in its place instead of smearing it into the goal's corridor.

use std::collections::VecDeque;

/// Echoes in the odometry frame with the time they were heard.
#[derive(Debug, Default)]
pub struct EchoMemory {
    last_ranges: Vec<f64>,
    heard: Vec<Option<f64>>,
    echoes: VecDeque<(f64, [f64; 2])>,
}

impl EchoMemory {
    /// Takes one scan: `points` are its echo points (robot frame, None without an echo) and
    /// `ranges` the readings they came from, one per disc (a reading that differs from the
    /// disc's previous one is new: the simulator's and a real sonar's noise make a repeated
    /// reading a stale one). Returns the remembered echoes younger than `memory` s, oldest
    /// first, then the scan's points of the discs with nothing new within `memory`, in the
    /// robot frame at `pose` ([x, y, theta], odometry).
    pub fn update(
        &mut self,
        now: f64,
        pose: [f64; 3],
        ranges: &[f64],
        points: &[Option<[f64; 2]>],
        memory: f64,
    ) -> Vec<[f64; 2]> {
        let [x, y, theta] = pose;
        let (s, c) = theta.sin_cos();
        while self.echoes.front().is_some_and(|&(t, _)| now - t > memory) {
            self.echoes.pop_front();
        }
        self.heard.resize(ranges.len(), None);
        for (i, (&r, p)) in ranges.iter().zip(points).enumerate() {
            if self.last_ranges.get(i).is_some_and(|&last| last == r) {
                continue;
            }
            self.heard[i] = Some(now);
            if let (true, Some([px, py])) = (memory > 0.0, p) {
                self.echoes
                    .push_back((now, [x + c * px - s * py, y + s * px + c * py]));
            }
        }
        self.last_ranges.clear();
        self.last_ranges.extend_from_slice(ranges);
        let mut out: Vec<[f64; 2]> = (self.echoes.iter())
            .map(|&(_, [wx, wy])| {
                let (dx, dy) = (wx - x, wy - y);
                [c * dx + s * dy, -s * dx + c * dy]
            })
            .collect();
        let quiet = |h: &Option<f64>| memory <= 0.0 || h.is_none_or(|t| now - t > memory);
        out.extend(
            (points.iter().zip(&self.heard))
                .filter(|(_, h)| quiet(h))
                .filter_map(|(p, _)| *p),
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_echo_stays_in_view_after_the_robot_turned_away_and_expires() {
        let mut m = EchoMemory::default();
        // An echo 1 m ahead, heard at t = 0 from the origin.
        let out = m.update(0.0, [0.0, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 1.0);
        assert_eq!(out, vec![[1.0, 0.0]]);
        // Turned left by 90 degrees, no echo now: the remembered one is on the right.
        let out = m.update(
            0.5,
            [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            &[5.0],
            &[None],
            1.0,
        );
        assert_eq!(out.len(), 1);
        assert!(out[0][0].abs() < 1e-12 && (out[0][1] + 1.0).abs() < 1e-12);
        // Older than the memory: gone.
        assert!(
            m.update(1.2, [0.0, 0.0, 0.0], &[5.0], &[None], 1.0)
                .is_empty()
        );
    }

    #[test]
    fn a_stale_reading_stays_where_it_was_heard() {
        let mut m = EchoMemory::default();
        m.update(0.0, [0.0, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 1.0);
        // The same reading again (stale) after driving 0.2 m: where it was heard, 0.8 m ahead.
        let out = m.update(0.1, [0.2, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 1.0);
        assert_eq!(out.len(), 1);
        assert!((out[0][0] - 0.8).abs() < 1e-12);
        // Nothing new for longer than the memory (standing still): the latest reading counts.
        let out = m.update(1.5, [0.2, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 1.0);
        assert_eq!(out, vec![[1.0, 0.0]]);
        // No memory: the scan alone.
        let mut m = EchoMemory::default();
        m.update(0.0, [0.0, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 0.0);
        assert_eq!(
            m.update(0.1, [0.0; 3], &[2.0], &[Some([2.0, 0.0])], 0.0),
            vec![[2.0, 0.0]]
        );
    }
}
