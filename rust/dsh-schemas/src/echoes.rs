//! A memory of sonar echoes, so that what one sonar saw a moment ago still counts.
//!
//! A Pioneer's sonar discs are single rays 20-40 degrees apart (MobileSim's default), and each
//! disc refreshes only every 320 ms: a box corner or a thin leg between two rays is invisible
//! in one scan, yet the rays swept over it as the robot turned or drove up to it. Each new
//! echo is placed in the odometry frame with the pose of the scan that first saw it, and given
//! back in the robot's current frame.
//!
//! It is forgotten by motion, not by time: once the robot has moved `memory` m since it was
//! heard (a turn counts as far as the body's corners swing: [`Odometer`]), or once a new
//! reading's ray passes through where it lay (what made it has gone). A robot that waits
//! keeps what it heard: a box's corner heard once beside the body stays there (a memory of one
//! second forgot it, and the robot turned onto it). A disc that hears anew from where the
//! robot stands replaces what it heard from there: a standing robot's noisy readings of one
//! surface would otherwise pile up, and the nearest of them creep towards the body until the
//! guard held the robot for good (the built-in office's pillar, seed 0).
//!
//! The guard continues the faces of the echoes heard within the last second only
//! ([`ECHO_RECENT`]; [`EchoMemory::recent_from`]): a continued face is a guess from what the
//! rays meet now (a face sliding in towards the way), and pairs among the many echoes a face
//! leaves, heard from many poses, pointed anywhere: off a box's corner into the free floor
//! beside the body, which held a robot sliding past it for good.
//!
//! A disc's latest reading, placed at the current pose, would be wrong by as much as the robot
//! moved since the disc fired (up to 20 cm while turning on the spot), so it is given only for
//! a disc whose last new echo is forgotten; this keeps a detour's obstacle in its place instead
//! of smearing it into the goal's corridor.

use dsh_sim::Pose;

use crate::frames::Frame;
use crate::guard::Point;
use crate::odometer::Odometer;

/// How far (m) the robot moves before it forgets an echo, by default: about a second of driving
/// at gotopoint's speeds, as a memory of a second was (a metre kept so many echoes of one face,
/// heard from so many poses, that the guard's continued faces boxed the robot in beside a box).
pub const ECHO_MEMORY: f64 = 0.5;
/// The echoes heard within this (s) are the recent ones, whose faces the guard continues.
pub const ECHO_RECENT: f64 = 1.0;
/// A ray sees through a remembered echo that lies within this (m) of it, laterally ...
const RAY_HALF_WIDTH: f64 = 0.04;
/// ... and at least this much (m) short of what the ray met: nearer echoes are the same surface.
const SEE_THROUGH_MARGIN: f64 = 0.1;
/// A robot that has stood this long (s) keeps only what it hears from where it stands: the
/// echoes it heard on the way there go (the guard still holds those by the body). A guard
/// that refuses every move of a standing robot would otherwise refuse them for good, since
/// nothing it remembers is ever forgotten without motion (the one-second memory dissolved
/// such a deadlock by forgetting; this does it only for a robot that stays put).
pub const STANDING_PATIENCE: f64 = 3.0;
/// Within this much motion (m) a robot stands.
const STILL: f64 = 0.05;
/// A disc's new echo replaces those it heard within this much motion (m): from the same place.
const SAME_PLACE: f64 = 0.01;

/// One remembered echo: where (odometry frame), by which disc, the way driven then, and when.
#[derive(Clone, Copy, Debug)]
struct Echo {
    at: [f64; 2],
    disc: usize,
    moved: f64,
    time: f64,
}

/// Sonar echoes in the odometry frame, with the way the robot had driven when each was heard.
#[derive(Debug, Default)]
pub struct EchoMemory {
    last_ranges: Vec<f64>,
    /// The way driven when each disc last read something new.
    heard: Vec<Option<f64>>,
    echoes: Vec<Echo>,
    odometer: Odometer,
    recent_from: usize,
    /// The way driven when the robot began to stand, and since when it has stood.
    standing: Option<(f64, f64)>,
}

/// A new reading's ray: its disc's position and heading's sine and cosine (robot frame), and
/// its range.
struct Ray {
    x: f64,
    y: f64,
    sin: f64,
    cos: f64,
    range: f64,
}

impl Ray {
    fn new(mount: &Pose, range: f64) -> Ray {
        let (sin, cos) = mount.theta.sin_cos();
        Ray {
            x: mount.x,
            y: mount.y,
            sin,
            cos,
            range,
        }
    }

    /// Whether it passes through `p` (robot frame) before what it met.
    fn passes_through(&self, [px, py]: Point) -> bool {
        let (s, c) = (self.sin, self.cos);
        let (dx, dy) = (px - self.x, py - self.y);
        let along = dx * c + dy * s;
        let lateral = -dx * s + dy * c;
        along > 0.0 && along < self.range - SEE_THROUGH_MARGIN && lateral.abs() < RAY_HALF_WIDTH
    }
}

impl EchoMemory {
    /// Takes one scan: `points` are its echo points (robot frame, None without an echo) and
    /// `ranges` the readings they came from, one per disc at `mounts` (a reading that differs
    /// from the disc's previous one is new: the simulator's and a real sonar's noise make a
    /// repeated reading a stale one). Returns the remembered echoes (oldest first), then the
    /// scan's points of the discs whose last new echo is forgotten, in the robot frame at
    /// `pose` ([x, y, theta], odometry). `memory` is how far (m) the robot moves before it
    /// forgets an echo; 0 remembers nothing. `now` (s) dates the echoes heard now.
    pub fn update(
        &mut self,
        now: f64,
        pose: [f64; 3],
        ranges: &[f64],
        mounts: &[Pose],
        points: &[Option<Point>],
        memory: f64,
    ) -> Vec<Point> {
        let moved = self.odometer.advance(pose);
        let frame = Frame::new(pose);
        // Standing: within `STILL` of motion (a followwall that rocks its heading a hundredth
        // of a radian at a time, blocked, stands as much as one that does not move).
        let (from, since) = match self.standing {
            Some((from, since)) if moved - from < STILL => (from, since),
            _ => (moved, now),
        };
        self.standing = Some((from, since));
        if now - since >= STANDING_PATIENCE {
            self.echoes.retain(|e| e.moved >= from);
        }
        let new: Vec<bool> = (ranges.iter().enumerate())
            .map(|(i, r)| self.last_ranges.get(i) != Some(r))
            .collect();
        // Each new reading's ray, its heading's sine and cosine once (not once an echo).
        let rays: Vec<Ray> = (ranges.iter().zip(mounts).zip(&new))
            .filter(|&(_, &is_new)| is_new)
            .map(|((&r, m), _)| Ray::new(m, r))
            .collect();
        // A disc with a new echo forgets its own from about the same place (one pass for
        // them all: each disc's new echo is its only one heard here, so none forgets it).
        let renews = |disc: usize| {
            memory > 0.0
                && new.get(disc) == Some(&true)
                && points.get(disc).is_some_and(Option::is_some)
        };
        self.echoes.retain(|e| {
            let p = frame.to_robot(e.at);
            moved - e.moved <= memory
                && !rays.iter().any(|ray| ray.passes_through(p))
                && !(renews(e.disc) && moved - e.moved < SAME_PLACE)
        });
        self.heard.resize(ranges.len(), None);
        for (disc, p) in points.iter().enumerate().filter(|&(i, _)| new[i]) {
            self.heard[disc] = Some(moved);
            if let (true, Some(p)) = (memory > 0.0, p) {
                let at = frame.from_robot(*p);
                let time = now;
                self.echoes.push(Echo {
                    at,
                    disc,
                    moved,
                    time,
                });
            }
        }
        self.last_ranges.clear();
        self.last_ranges.extend_from_slice(ranges);
        let mut out: Vec<Point> = self.echoes.iter().map(|e| frame.to_robot(e.at)).collect();
        // The echoes are in the order they were heard.
        self.recent_from = (self.echoes.iter())
            .filter(|e| now - e.time > ECHO_RECENT)
            .count();
        let quiet = |h: &Option<f64>| memory <= 0.0 || h.is_none_or(|m| moved - m > memory);
        out.extend(
            (points.iter().zip(&self.heard))
                .filter(|(_, h)| quiet(h))
                .filter_map(|(p, _)| *p),
        );
        out
    }

    /// Where, in the points the last update gave, those heard within the last [`ECHO_RECENT`]
    /// s begin (the scan's points after the remembered echoes count as recent).
    pub fn recent_from(&self) -> usize {
        self.recent_from
    }

    /// How many echoes it remembers.
    pub fn len(&self) -> usize {
        self.echoes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.echoes.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const AHEAD: Pose = Pose {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    #[test]
    fn a_new_echo_stays_in_view_after_the_robot_turned_away_until_it_drove_on() {
        let mut m = EchoMemory::default();
        // An echo 1 m ahead, heard from the origin.
        let out = m.update(0.0, [0.0; 3], &[1.0], &[AHEAD], &[Some([1.0, 0.0])], 1.0);
        assert_eq!(out, vec![[1.0, 0.0]]);
        // Turned left by 90 degrees, nothing heard now: the remembered one is on the right,
        // for as long as the robot stands there.
        let left = [0.0, 0.0, FRAC_PI_2];
        for _ in 0..100 {
            let out = m.update(0.0, left, &[5.0], &[AHEAD], &[None], 1.0);
            assert_eq!(out.len(), 1);
            assert!(out[0][0].abs() < 1e-12 && (out[0][1] + 1.0).abs() < 1e-12);
        }
        // Driven 0.5 m on (the turn counted 0.52 m): forgotten.
        let on = [0.0, 0.5, FRAC_PI_2];
        assert!(m.update(0.0, on, &[5.0], &[AHEAD], &[None], 1.0).is_empty());
    }

    #[test]
    fn what_a_new_reading_sees_through_is_forgotten() {
        let mut m = EchoMemory::default();
        m.update(0.0, [0.0; 3], &[1.0], &[AHEAD], &[Some([1.0, 0.0])], 1.0);
        // Driven 5 cm back, the same ray meets something 3 m away: what was at 1 m has gone.
        let back = [-0.05, 0.0, 0.0];
        let out = m.update(0.0, back, &[3.0], &[AHEAD], &[Some([3.0, 0.0])], 1.0);
        assert_eq!(out, vec![[3.0, 0.0]]);
        // A ray 10 cm beside it does not see through it.
        let mut m = EchoMemory::default();
        let beside = Pose::new(0.0, 0.1, 0.0);
        let discs = [AHEAD, beside];
        m.update(
            0.0,
            [0.0; 3],
            &[1.0, 1.0],
            &discs,
            &[Some([1.0, 0.0]), None],
            1.0,
        );
        let (ranges, scan) = ([1.0, 3.0], [Some([1.0, 0.0]), Some([3.0, 0.1])]);
        assert_eq!(m.update(0.0, back, &ranges, &discs, &scan, 1.0).len(), 2);
    }

    #[test]
    fn a_standing_robot_keeps_one_echo_a_disc_however_noisy_its_readings() {
        let mut m = EchoMemory::default();
        for k in 0..500 {
            let r = 1.0 - 0.001 * f64::from(k % 7); // noise: every reading is new
            let out = m.update(0.0, [0.0; 3], &[r], &[AHEAD], &[Some([r, 0.0])], 1.0);
            assert_eq!(out, vec![[r, 0.0]], "the latest reading only");
        }
        assert_eq!(m.len(), 1);
    }

    #[test]
    fn the_echoes_of_the_last_second_are_the_recent_ones() {
        let mut m = EchoMemory::default();
        let discs = [AHEAD, Pose::new(0.0, 0.0, FRAC_PI_2)];
        let (ahead, left) = (Some([1.0, 0.0]), Some([0.0, 1.0]));
        m.update(0.0, [0.0; 3], &[1.0, 5.0], &discs, &[ahead, None], 1.0);
        m.update(0.5, [0.0; 3], &[1.0, 1.0], &discs, &[ahead, left], 1.0);
        assert_eq!(m.recent_from(), 0);
        // Standing there: both kept; the first is over a second old.
        let out = m.update(1.2, [0.0; 3], &[1.0, 1.0], &discs, &[ahead, left], 1.0);
        assert_eq!((out.len(), m.recent_from()), (2, 1));
    }

    #[test]
    fn a_robot_that_stays_put_keeps_only_what_it_hears_from_there() {
        let mut m = EchoMemory::default();
        let discs = [AHEAD, Pose::new(0.0, 0.0, FRAC_PI_2)];
        // Heard on the way: 1 m to the left, then the robot drove 0.3 m on and stopped.
        m.update(
            0.0,
            [0.0; 3],
            &[5.0, 1.0],
            &discs,
            &[None, Some([0.0, 1.0])],
            1.0,
        );
        let here = [0.3, 0.0, 0.0];
        for k in 1..30 {
            let t = 0.1 * f64::from(k);
            let out = m.update(t, here, &[2.0, 5.0], &discs, &[Some([2.0, 0.0]), None], 1.0);
            assert_eq!(out.len(), 2, "kept while it waits a moment ({t} s)");
        }
        let out = m.update(
            3.2,
            here,
            &[2.0, 5.0],
            &discs,
            &[Some([2.0, 0.0]), None],
            1.0,
        );
        assert_eq!(
            out.len(),
            1,
            "after 3 s standing, only what it hears from here"
        );
        assert!((out[0][0] - 2.0).abs() < 1e-9 && out[0][1].abs() < 1e-9);
    }

    #[test]
    fn a_stale_reading_stays_where_it_was_heard() {
        let mut m = EchoMemory::default();
        m.update(0.0, [0.0; 3], &[1.0], &[AHEAD], &[Some([1.0, 0.0])], 1.0);
        // The same reading again (stale) after driving 0.2 m: where it was heard, 0.8 m ahead.
        let out = m.update(
            0.0,
            [0.2, 0.0, 0.0],
            &[1.0],
            &[AHEAD],
            &[Some([1.0, 0.0])],
            1.0,
        );
        assert_eq!(out.len(), 1);
        assert!((out[0][0] - 0.8).abs() < 1e-12);
        // No memory: the scan alone.
        let mut m = EchoMemory::default();
        m.update(0.0, [0.0; 3], &[1.0], &[AHEAD], &[Some([1.0, 0.0])], 0.0);
        let out = m.update(0.0, [0.0; 3], &[2.0], &[AHEAD], &[Some([2.0, 0.0])], 0.0);
        assert_eq!(out, vec![[2.0, 0.0]]);
    }
}
