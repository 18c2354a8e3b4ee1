//! Checks of a [`LocalizeConfig`]: every number finite and in its range, so that a bad
//! parameter from Python is a clear error and never a panic or a NaN pose.

use crate::config::{LocalizeConfig, Start};

impl LocalizeConfig {
    /// An error naming the first setting that makes no sense.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{what} must be a positive number, not {v}"))
            }
        };
        let non_negative = |what: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{what} must be a non-negative number, not {v}"))
            }
        };
        if self.min_particles == 0 || self.min_particles > self.max_particles {
            return Err(format!(
                "particles must satisfy 1 <= min <= max, not min {} max {}",
                self.min_particles, self.max_particles
            ));
        }
        if self.max_particles > 1_000_000 {
            return Err(format!(
                "at most 1000000 particles, not {}",
                self.max_particles
            ));
        }
        if let Start::Pose { pose, spread } = self.start {
            for v in [pose.x, pose.y, pose.theta] {
                if !v.is_finite() {
                    return Err(format!("the initial pose must be finite, not {v}"));
                }
            }
            for s in spread {
                non_negative("the initial spread", s)?;
            }
        }
        for a in self.motion.alpha {
            non_negative("a motion alpha", a)?;
        }
        let l = &self.laser;
        positive("laser sigma_hit", l.sigma_hit)?;
        positive("laser max_distance", l.max_distance)?;
        positive("laser max range", l.scanner.max_range)?;
        non_negative("laser z_hit", l.z_hit)?;
        positive("laser z_rand", l.z_rand)?;
        if l.max_beams == 0 || l.scanner.readings == 0 {
            return Err("the laser needs at least one beam".into());
        }
        let s = &self.sonar;
        positive("sonar max_range", s.max_range)?;
        if let Some(c) = s.cone {
            non_negative("sonar cone width", c.width)?;
            if c.width > std::f64::consts::PI || c.rays > 10_000 {
                return Err(format!(
                    "a sonar cone of {} rad and {} rays makes no sense",
                    c.width, c.rays
                ));
            }
        }
        positive("sonar sigma_hit", s.sigma_hit)?;
        for (what, v) in [
            ("sonar z_hit", s.z_hit),
            ("sonar z_short", s.z_short),
            ("sonar z_max", s.z_max),
            ("sonar lambda_short", s.lambda_short),
            ("sonar max_age", s.max_age),
        ] {
            non_negative(what, v)?;
        }
        positive("sonar z_rand", s.z_rand)?;
        positive("sonar table_resolution", s.table_resolution)?;
        positive("kld epsilon", self.kld.epsilon)?;
        non_negative("kld z", self.kld.z)?;
        for b in self.kld.bin {
            positive("a kld bin size", b)?;
        }
        for (what, v) in [
            ("recovery alpha_slow", self.recovery.alpha_slow),
            ("recovery alpha_fast", self.recovery.alpha_fast),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{what} must be within [0, 1], not {v}"));
            }
        }
        if !(self.recovery.tolerance > 0.0 && self.recovery.tolerance <= 1.0) {
            return Err(format!(
                "recovery tolerance must be within (0, 1], not {}",
                self.recovery.tolerance
            ));
        }
        if self.recovery.candidates == 0 || self.recovery.candidates > 1000 {
            return Err(format!(
                "recovery candidates must be within 1..=1000, not {}",
                self.recovery.candidates
            ));
        }
        non_negative("update_min_d", self.update_min_d)?;
        non_negative("update_min_a", self.update_min_a)?;
        if self.resample_interval == 0 {
            return Err("resample_interval must be at least 1".into());
        }
        if !(0.0..=1.0).contains(&self.min_effective) {
            return Err(format!(
                "min_effective must be within [0, 1], not {}",
                self.min_effective
            ));
        }
        positive("field_resolution", self.field_resolution)?;
        non_negative("clearance", self.clearance)?;
        Ok(())
    }
}
