//! A short memory of sonar echoes, so that what one sonar saw a moment ago still counts.
//!
//! A Pioneer's sonar discs are single rays 20-40 degrees apart (MobileSim's default), and each
//! disc refreshes only every 320 ms: a box corner or a thin leg between two rays is invisible
//! in one scan, yet the rays swept over it as the robot turned or drove up to it. Remembering
//! the new echoes of the last second in the odometry frame, and giving them back in the robot's
//! current frame with the latest scan, keeps such an obstacle in view, and keeps an obstacle in
//! the goal's corridor from dropping out of it for one cycle (which made a detour chatter).

use std::collections::VecDeque;

/// Echoes in the odometry frame with the time they were heard.
#[derive(Debug, Default)]
pub struct EchoMemory {
    last_ranges: Vec<f64>,
    echoes: VecDeque<(f64, [f64; 2])>,
}

impl EchoMemory {
    /// Takes one scan: `points` are its echo points (robot frame) and `ranges` the readings
    /// they came from, one per disc (a reading that differs from the disc's previous one is a
    /// new echo: the simulator's and a real sonar's noise make a repeated reading a stale one).
    /// Returns the scan's points followed by the remembered echoes younger than `memory` s,
    /// in the robot frame at `pose` ([x, y, theta], odometry).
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
        let mut out: Vec<[f64; 2]> = points.iter().flatten().copied().collect();
        // The remembered echoes, older than this scan, back in the robot frame.
        out.extend(self.echoes.iter().map(|&(_, [wx, wy])| {
            let (dx, dy) = (wx - x, wy - y);
            [c * dx + s * dy, -s * dx + c * dy]
        }));
        if memory > 0.0 {
            for (i, (&r, p)) in ranges.iter().zip(points).enumerate() {
                let new = self.last_ranges.get(i).is_none_or(|&last| last != r);
                if let (true, Some([px, py])) = (new, p) {
                    self.echoes
                        .push_back((now, [x + c * px - s * py, y + s * px + c * py]));
                }
            }
        }
        self.last_ranges.clear();
        self.last_ranges.extend_from_slice(ranges);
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
    fn a_repeated_reading_is_not_remembered_twice() {
        let mut m = EchoMemory::default();
        m.update(0.0, [0.0, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 1.0);
        // The same reading again (stale) after driving 0.2 m: this scan's point and one memory.
        let out = m.update(0.1, [0.2, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 1.0);
        assert_eq!(out.len(), 2);
        assert!((out[1][0] - 0.8).abs() < 1e-12);
        // No memory: the scan alone.
        let mut m = EchoMemory::default();
        m.update(0.0, [0.0, 0.0, 0.0], &[1.0], &[Some([1.0, 0.0])], 0.0);
        assert_eq!(
            m.update(0.1, [0.0; 3], &[2.0], &[Some([2.0, 0.0])], 0.0)
                .len(),
            1
        );
    }
}
