//! Sonar: ray modes, the firmware's firing schedule (one disc per array every cycle) and the
//! per-robot record of readings with sequence numbers so consumers can ask for fresh ones only.

/// How one sonar reading is computed from rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SonarMode {
    /// One ray along the disc's axis (MobileSim's default "single" projection).
    Single,
    /// The closest of `rays` rays spread evenly over `fov` radians (MobileSim's "closest").
    Cone {
        /// Number of rays (at least 1).
        rays: usize,
        /// Full cone width (rad).
        fov: f64,
    },
    /// One ray along the axis whose echo is lost (the maximum range is reported) when it meets
    /// a surface more obliquely than `max_incidence` radians from the surface normal: a crude
    /// specular-reflection model. The threshold is not sourced anywhere; tune it.
    Specular {
        /// Largest angle between the ray and the surface normal that still returns an echo.
        max_incidence: f64,
    },
}

/// When discs fire.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SonarTiming {
    /// Each array fires its next disc every `cycle` seconds, all arrays at once (the Pioneer
    /// firmware; 0.04 s by default, 0.002..0.12 s allowed as by SONAR_CYCLE), so a disc of an
    /// 8-disc array is refreshed every 8 cycles.
    Firmware {
        /// Seconds between two firings of an array.
        cycle: f64,
    },
    /// Every disc fires on every step (MobileSim's behaviour).
    EveryStep,
}

/// Sonar settings shared by all robots of a world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarConfig {
    /// Ray mode.
    pub mode: SonarMode,
    /// Firing schedule.
    pub timing: SonarTiming,
    /// Half-width of the uniform range noise (m); MobileSim uses 0.0005.
    pub noise: f64,
}

impl Default for SonarConfig {
    fn default() -> Self {
        Self {
            mode: SonarMode::Single,
            timing: SonarTiming::Firmware { cycle: 0.04 },
            noise: 0.0005,
        }
    }
}

/// One sonar reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarReading {
    /// Disc index (0..16 on a Pioneer).
    pub disc: usize,
    /// Range from the transducer (m), clipped to the model's limits; the maximum when nothing
    /// was hit.
    pub range: f64,
    /// Simulated time of the firing (s).
    pub time: f64,
    /// Sequence number, increasing over all readings of one robot (starts at 1).
    pub seq: u64,
}

/// A consumer's position in a robot's reading sequence; start from `SonarCursor::default()`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SonarCursor(pub u64);

/// The latest reading of each disc of one robot, and the firing counter.
#[derive(Clone, Debug)]
pub(crate) struct SonarState {
    latest: Vec<Option<SonarReading>>,
    last_seq: u64,
    firings_done: u64,
}

impl SonarState {
    pub(crate) fn new(discs: usize) -> Self {
        Self {
            latest: vec![None; discs],
            last_seq: 0,
            firings_done: 0,
        }
    }

    pub(crate) fn latest(&self) -> &[Option<SonarReading>] {
        &self.latest
    }

    pub(crate) fn record(&mut self, disc: usize, range: f64, time: f64) {
        self.last_seq += 1;
        if let Some(slot) = self.latest.get_mut(disc) {
            *slot = Some(SonarReading {
                disc,
                range,
                time,
                seq: self.last_seq,
            });
        }
    }

    /// Readings newer than `cursor`, in disc order, and moves the cursor past them. A disc that
    /// fired twice since then appears once, with its newer range (as ARIA keeps the last).
    pub(crate) fn fresh_since(&self, cursor: &mut SonarCursor) -> Vec<SonarReading> {
        let out = self
            .latest
            .iter()
            .flatten()
            .filter(|r| r.seq > cursor.0)
            .copied()
            .collect();
        cursor.0 = self.last_seq;
        out
    }

    /// The firings due up to time `t_end`: `(firing time, disc)` pairs in firing order.
    pub(crate) fn due(
        &mut self,
        timing: SonarTiming,
        arrays: &[Vec<usize>],
        t_end: f64,
    ) -> Vec<(f64, usize)> {
        let mut out = Vec::new();
        match timing {
            SonarTiming::EveryStep => {
                out.extend(arrays.iter().flatten().map(|&d| (t_end, d)));
            }
            SonarTiming::Firmware { cycle } => {
                // Counting firings (not accumulating time) keeps the schedule exact over long runs.
                let due_total = ((t_end + 1e-9) / cycle).floor().max(0.0) as u64;
                while self.firings_done < due_total {
                    self.firings_done += 1;
                    let k = self.firings_done;
                    for array in arrays.iter().filter(|a| !a.is_empty()) {
                        out.push((
                            k as f64 * cycle,
                            array[((k - 1) % array.len() as u64) as usize],
                        ));
                    }
                }
            }
        }
        out
    }
}

/// Ray directions (relative to the disc axis) used by `mode`.
pub(crate) fn ray_offsets(mode: SonarMode) -> Vec<f64> {
    match mode {
        SonarMode::Single | SonarMode::Specular { .. } => vec![0.0],
        SonarMode::Cone { rays, fov } => {
            let n = rays.max(1);
            if n == 1 {
                return vec![0.0];
            }
            (0..n)
                .map(|i| -fov / 2.0 + fov * i as f64 / (n - 1) as f64)
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn firmware_timing_fires_one_disc_per_array_each_cycle() {
        let arrays = vec![(0..8).collect::<Vec<_>>(), (8..16).collect()];
        let mut s = SonarState::new(16);
        let timing = SonarTiming::Firmware { cycle: 0.04 };
        assert!(s.due(timing, &arrays, 0.039).is_empty());
        let first = s.due(timing, &arrays, 0.1);
        assert_eq!(
            first.iter().map(|f| f.1).collect::<Vec<_>>(),
            vec![0, 8, 1, 9]
        );
        // A full disc cycle is 8 firings of 40 ms: disc 0 comes back at 0.36 s.
        let later = s.due(timing, &arrays, 0.36);
        assert_eq!(later.last().map(|f| f.1), Some(8));
        assert!((later.last().unwrap().0 - 0.36).abs() < 1e-9);
    }

    #[test]
    fn fresh_readings_are_reported_once_per_cursor() {
        let mut s = SonarState::new(4);
        let (mut a, mut b) = (SonarCursor::default(), SonarCursor::default());
        s.record(1, 2.0, 0.04);
        s.record(2, 3.0, 0.04);
        assert_eq!(s.fresh_since(&mut a).len(), 2);
        assert!(s.fresh_since(&mut a).is_empty());
        s.record(1, 2.5, 0.08);
        let fresh = s.fresh_since(&mut a);
        assert_eq!(fresh.len(), 1);
        assert_eq!(fresh[0].range, 2.5);
        assert_eq!(
            s.fresh_since(&mut b).len(),
            2,
            "an independent cursor sees both discs"
        );
    }
}
