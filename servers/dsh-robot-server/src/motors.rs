//! Motor arbitration across clients: the last `22`/`23` wins, `24` releases the motors, and the
//! robot stops when no commanding client is left, because the last one disconnected or has been
//! silent past the watchdog.
use std::collections::HashMap;
use std::time::{Duration, Instant};

use dsh_net::server::ClientId;

/// Hardware limits of a Pioneer (the reference's 1800 mm/s and 360 deg/s).
const MAX_V_MM_S: f64 = 1800.0;
const MAX_W_DEG_S: f64 = 360.0;

/// What the robot should do now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// mm/s and deg/s (counter-clockwise positive).
    Drive { v_mm_s: f64, w_deg_s: f64 },
    /// Motors released.
    Limp,
}

/// The arbiter's state.
#[derive(Debug)]
pub struct Motors {
    v_mm_s: f64,
    w_deg_s: f64,
    limp: bool,
    /// Clients that sent a motor command, with the time of their last one.
    commanders: HashMap<ClientId, Instant>,
    watchdog: Duration,
    /// Times the watchdog stopped the robot.
    pub watchdog_stops: u64,
}

impl Motors {
    pub fn new(watchdog: Duration) -> Self {
        Self {
            v_mm_s: 0.0,
            w_deg_s: 0.0,
            limp: false,
            commanders: HashMap::new(),
            watchdog,
            watchdog_stops: 0,
        }
    }

    pub fn drive(&mut self, id: ClientId, v_mm_s: f64, now: Instant) {
        self.v_mm_s = v_mm_s.clamp(-MAX_V_MM_S, MAX_V_MM_S);
        self.command(id, now);
    }

    pub fn steer(&mut self, id: ClientId, w_deg_s: f64, now: Instant) {
        self.w_deg_s = w_deg_s.clamp(-MAX_W_DEG_S, MAX_W_DEG_S);
        self.command(id, now);
    }

    /// Releases the motors until the next motor command.
    pub fn limp(&mut self) {
        self.limp = true;
        self.halt();
    }

    /// A client left: if it was the last commanding one, the robot stops.
    pub fn leave(&mut self, id: ClientId) {
        if self.commanders.remove(&id).is_some() && self.commanders.is_empty() {
            self.halt();
        }
    }

    /// The target at `now`, after applying the watchdog.
    pub fn target(&mut self, now: Instant) -> Target {
        let before = self.commanders.len();
        let watchdog = self.watchdog;
        self.commanders
            .retain(|_, last| now.saturating_duration_since(*last) <= watchdog);
        if before > 0 && self.commanders.is_empty() {
            self.watchdog_stops += 1;
            self.halt();
        }
        if self.limp {
            Target::Limp
        } else {
            Target::Drive {
                v_mm_s: self.v_mm_s,
                w_deg_s: self.w_deg_s,
            }
        }
    }

    fn command(&mut self, id: ClientId, now: Instant) {
        self.limp = false;
        self.commanders.insert(id, now);
    }

    fn halt(&mut self) {
        self.v_mm_s = 0.0;
        self.w_deg_s = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive(v: f64, w: f64) -> Target {
        Target::Drive {
            v_mm_s: v,
            w_deg_s: w,
        }
    }

    #[test]
    fn last_command_wins_across_clients() {
        let t0 = Instant::now();
        let mut m = Motors::new(Duration::from_secs(1));
        m.drive(1, 300.0, t0);
        m.steer(1, 10.0, t0);
        m.drive(2, -100.0, t0);
        assert_eq!(m.target(t0), drive(-100.0, 10.0));
        m.leave(2);
        // Client 1 still commands: the last values stay.
        assert_eq!(m.target(t0), drive(-100.0, 10.0));
        m.leave(1);
        assert_eq!(m.target(t0), drive(0.0, 0.0));
    }

    #[test]
    fn watchdog_stops_a_silent_commander_and_a_new_command_resumes() {
        let t0 = Instant::now();
        let mut m = Motors::new(Duration::from_millis(500));
        m.drive(1, 200.0, t0);
        assert_eq!(m.target(t0 + Duration::from_millis(400)), drive(200.0, 0.0));
        assert_eq!(m.target(t0 + Duration::from_millis(600)), drive(0.0, 0.0));
        assert_eq!(m.watchdog_stops, 1);
        // Stopped stays stopped: the watchdog counts once.
        assert_eq!(m.target(t0 + Duration::from_secs(5)), drive(0.0, 0.0));
        assert_eq!(m.watchdog_stops, 1);
        m.steer(1, -20.0, t0 + Duration::from_secs(6));
        assert_eq!(m.target(t0 + Duration::from_secs(6)), drive(0.0, -20.0));
    }

    #[test]
    fn limp_until_the_next_command_and_limits_clamp() {
        let t0 = Instant::now();
        let mut m = Motors::new(Duration::from_secs(1));
        m.drive(1, 5000.0, t0);
        assert_eq!(m.target(t0), drive(1800.0, 0.0));
        m.limp();
        assert_eq!(m.target(t0), Target::Limp);
        m.steer(3, -1000.0, t0);
        assert_eq!(m.target(t0), drive(0.0, -360.0));
    }
}
