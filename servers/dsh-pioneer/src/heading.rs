//! Heading control for HEAD and DHEAD, as MobileSim does it, so ARIA programs see the turn they
//! see there: the turn rate is proportional to the heading error (1 rad/s per rad), at most the
//! SETRV rate and never below 0.4 °/s, and the turn ends once the error is under 0.017 °.
//!
//! Source: MobileSim's Stage position model (AMRISim `stage/src/model_position.c`,
//! `STG_POSITION_CONTROL_POSITION` for rotation: `desired_vel.a = MAX(head_minimum_speed,
//! MIN(a_error, default_speed.a))`, done at `head_close_enough`), fed by
//! `StageInterface::heading` (HEAD) and `setDefaultRotVel` (SETRV). The rate then reaches the
//! robot through dsh-sim's drive, which ramps it at the SETRA acceleration and deceleration as
//! Stage's `accelerate()` does. So a turn speeds up at the acceleration limit, cruises at the
//! SETRV rate while the error is large, and slows down smoothly as the error shrinks (halving
//! every 0.7 s) instead of braking hard at the last moment.
//!
//! MobileSim runs DHEAD through a relative-progress variant of the same law without the minimum
//! rate (and with a sign slip for negative turns); here DHEAD is a HEAD to the current odometry
//! heading plus the change, which is what the ARCOS manual describes.
use std::f64::consts::{PI, TAU};
use std::time::{Duration, Instant};

use dsh_sim::{Robot, RotCommand};

/// Turn rate per unit of heading error (1/s), Stage's implicit gain.
const GAIN: f64 = 1.0;
/// Slowest turn rate while the heading is not reached (Stage's `head_minimum_speed`, rad/s), so
/// the proportional law does not crawl for ever.
const MIN_RATE: f64 = 0.007;
/// The heading counts as reached within this error (Stage's `head_close_enough`, rad).
const DONE_WITHIN: f64 = 0.0003;
/// How often the rate is recomputed. Between updates the robot turns at most MIN_RATE × period
/// = 0.14 mrad near the end, less than the 0.6 mrad window of DONE_WITHIN, so the turn cannot
/// step over its goal; even a session delayed fourfold lands inside it.
const PERIOD: Duration = Duration::from_millis(20);

/// A heading being turned to, in the odometry frame (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
struct HeadingGoal {
    target: f64,
    /// The rate last commanded, to notice when something else has commanded the robot since.
    commanded: f64,
}

/// An angle in [−π, π), so errors take the shorter way round.
fn normalize_angle(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

/// What the rotational axis should do next for a goal.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Steer {
    /// Turn at this rate (rad/s) and keep the goal.
    Rate(f64),
    /// The heading is reached: stop turning and drop the goal.
    Done,
}

/// MobileSim's law: the turn rate for a heading error (rad), with `max_rate` (rad/s) the SETRV
/// rate.
fn rate_for(error: f64, max_rate: f64) -> Steer {
    let error = normalize_angle(error);
    if error.abs() <= DONE_WITHIN {
        return Steer::Done;
    }
    let max_rate = max_rate.max(MIN_RATE);
    Steer::Rate(error.signum() * (error.abs() * GAIN).clamp(MIN_RATE, max_rate))
}

impl HeadingGoal {
    /// A goal at `target` (rad, odometry frame), not yet commanded.
    fn new(target: f64) -> Self {
        Self {
            target: normalize_angle(target),
            commanded: f64::NAN,
        }
    }

    /// The next step toward the goal from the odometry heading `heading`, remembering the rate.
    fn steer(&mut self, heading: f64, max_rate: f64) -> Steer {
        let step = rate_for(self.target - heading, max_rate);
        if let Steer::Rate(rate) = step {
            self.commanded = rate;
        }
        step
    }

    /// True while the robot's rotational command is still the one this goal gave it; any other
    /// writer of the shared world (a rotation command, a reset, an in-process controller) has
    /// taken the axis over and the goal is void.
    fn still_in_charge(&self, command: RotCommand) -> bool {
        self.commanded.is_nan() || command == RotCommand::Velocity(self.commanded)
    }
}

/// A session's HEAD/DHEAD turn: the goal, if any, and when its rate is next recomputed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Turn {
    goal: Option<HeadingGoal>,
    next: Instant,
}

impl Turn {
    /// No turn.
    pub(crate) fn idle(now: Instant) -> Self {
        Self {
            goal: None,
            next: now,
        }
    }

    /// Starts turning `robot` to `target` (rad, odometry frame), commanding the first rate now.
    pub(crate) fn start(&mut self, robot: &mut Robot, target: f64, now: Instant) {
        self.goal = Some(HeadingGoal::new(target));
        self.next = now;
        self.update(robot, now);
    }

    /// Drops the goal: another set-point has the rotational axis now (ARCOS keeps one per axis).
    pub(crate) fn cancel(&mut self) {
        self.goal = None;
    }

    /// When the rate is next due, while turning.
    pub(crate) fn deadline(&self) -> Option<Instant> {
        self.goal.map(|_| self.next)
    }

    /// Takes the turn away (the watchdog's stop), leaving none; [`Turn::resume`] gives it back.
    pub(crate) fn suspend(&mut self, now: Instant) -> Turn {
        std::mem::replace(self, Turn::idle(now))
    }

    /// Goes on with a suspended turn from `now`.
    pub(crate) fn resume(&mut self, held: Turn, now: Instant) {
        *self = Turn { next: now, ..held };
    }

    /// Recomputes the rate when it is due; ends the turn at the goal, or when something else
    /// has commanded the robot's rotation since.
    pub(crate) fn update(&mut self, robot: &mut Robot, now: Instant) {
        let Some(goal) = self.goal.as_mut() else {
            return;
        };
        if now < self.next {
            return;
        }
        self.next = now + PERIOD;
        if !goal.still_in_charge(robot.commands().1) {
            self.goal = None;
            return;
        }
        match goal.steer(robot.odometry().theta, robot.limits().max_rot_vel) {
            // The rates are finite, so dsh-sim's "not finite" error cannot occur.
            Steer::Rate(rate) => robot.set_rot_velocity(rate).unwrap_or(()),
            Steer::Done => {
                self.goal = None;
                robot.set_rot_velocity(0.0).unwrap_or(());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_is_proportional_between_the_minimum_and_the_setrv_rate() {
        let max = 1.0;
        assert_eq!(rate_for(2.0, max), Steer::Rate(1.0));
        assert_eq!(rate_for(-0.5, max), Steer::Rate(-0.5));
        assert_eq!(rate_for(0.001, max), Steer::Rate(MIN_RATE));
        assert_eq!(rate_for(-0.001, max), Steer::Rate(-MIN_RATE));
        assert_eq!(rate_for(0.0002, max), Steer::Done);
        // The shorter way round: 350° ahead is 10° behind.
        match rate_for(350f64.to_radians(), max) {
            Steer::Rate(rate) => assert!((rate + 10f64.to_radians()).abs() < 1e-12),
            Steer::Done => panic!("not done"),
        }
    }

    #[test]
    fn a_simulated_turn_eases_in_without_overshoot() {
        // The law at PERIOD against a plant that follows the commanded rate at once: the error
        // never changes sign and the turn ends.
        let mut goal = HeadingGoal::new(1.5);
        let (mut heading, dt) = (0.0_f64, PERIOD.as_secs_f64());
        for _ in 0..10_000 {
            match goal.steer(heading, 1.0) {
                Steer::Rate(rate) => heading += rate * dt,
                Steer::Done => break,
            }
            assert!(heading <= 1.5 + DONE_WITHIN, "overshoot to {heading}");
        }
        assert!((heading - 1.5).abs() <= DONE_WITHIN);
    }

    #[test]
    fn another_writer_voids_the_goal() {
        let mut goal = HeadingGoal::new(1.0);
        assert!(goal.still_in_charge(RotCommand::Velocity(0.0)));
        let Steer::Rate(rate) = goal.steer(0.0, 1.0) else {
            panic!("turns")
        };
        assert!(goal.still_in_charge(RotCommand::Velocity(rate)));
        assert!(!goal.still_in_charge(RotCommand::Velocity(0.0)));
        assert!(!goal.still_in_charge(RotCommand::Heading(1.0)));
    }
}
