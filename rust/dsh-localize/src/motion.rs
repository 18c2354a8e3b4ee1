//! The motion update: `sample_motion_model_odometry` of Probabilistic Robotics (table 5.6),
//! with AMCL's handling of driving backwards, and the filter's seeded random stream.

use std::f64::consts::PI;

use dsh_sim::Pose;
use dsh_sim::geometry::normalize_angle;
use dsh_sim::rng::Rng;

use crate::config::MotionNoise;
use crate::fastmath;

/// The filter's random numbers: dsh-sim's seeded xoshiro256**, and Gaussian samples from
/// its bits through a tabulated inverse distribution function (`fastmath::Normal`), two
/// from each 64 bits.
///
/// Bulk draws (`pair`, `normals`) take from two streams in turn, seeded apart: each step of
/// a stream waits for the last, and two chains run side by side, where one is the loop's
/// bottleneck.
#[derive(Clone, Debug)]
pub struct Sampler {
    rng: Rng,
    second: Rng,
    normal: fastmath::Normal,
}

impl Sampler {
    pub fn new(seed: u64) -> Sampler {
        Sampler {
            rng: Rng::new(seed),
            second: Rng::new(dsh_sim::rng::mix_seed(&[seed, 2])),
            normal: fastmath::Normal::new(),
        }
    }

    /// 64 random bits.
    pub fn bits(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// Twice 64 random bits, one from each stream.
    #[inline(always)]
    pub fn pair(&mut self) -> (u64, u64) {
        (self.rng.next_u64(), self.second.next_u64())
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.rng.next_f64()
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.rng.uniform(lo, hi)
    }

    /// Uniform in 0..n (n > 0).
    pub fn index(&mut self, n: usize) -> usize {
        ((self.rng.next_u64() >> 11) as f64 * (1.0 / (1_u64 << 53) as f64) * n as f64) as usize
            % n.max(1)
    }

    /// A standard normal sample.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        self.normal.sample((self.rng.next_u64() >> 32) as u32)
    }

    /// Fills `out` with independent standard normal samples.
    #[inline(always)]
    pub fn normals(&mut self, out: &mut [f64]) {
        let mut quads = out.chunks_exact_mut(4);
        for quad in &mut quads {
            let (a, b) = self.pair();
            let halves = [a >> 32, a, b >> 32, b];
            for (z, h) in quad.iter_mut().zip(halves) {
                *z = self.normal.sample(h as u32);
            }
        }
        for z in quads.into_remainder() {
            *z = self.normal();
        }
    }
}

/// An odometry step decomposed as the book does: turn `rot1`, drive `trans`, turn `rot2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryStep {
    pub rot1: f64,
    pub trans: f64,
    pub rot2: f64,
}

impl OdometryStep {
    /// The step from odometry pose `from` to `to`. Below 1 cm of travel the first turn is
    /// taken as zero (the direction of a tiny displacement is noise).
    pub fn between(from: &Pose, to: &Pose) -> OdometryStep {
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let trans = dx.hypot(dy);
        let rot1 = if trans < 0.01 {
            0.0
        } else {
            normalize_angle(dy.atan2(dx) - from.theta)
        };
        let rot2 = normalize_angle(to.theta - from.theta - rot1);
        OdometryStep { rot1, trans, rot2 }
    }

    /// How far the step went (m) and turned (rad), for the update thresholds.
    pub fn size(&self) -> (f64, f64) {
        (self.trans, normalize_angle(self.rot1 + self.rot2).abs())
    }
}

/// The size of a turn for the noise: driving backwards is a half turn plus a small one, and
/// only the small one is noisy (AMCL's `angle_diff(rot, 0)` vs `angle_diff(rot, pi)`).
fn turn_for_noise(rot: f64) -> f64 {
    // `fastmath::wrap_near` where it can (`normalize_angle`'s `fmod` is a slow loop).
    let back = rot - PI;
    let back = if back.abs() < 3.0 * PI {
        fastmath::wrap_near(back)
    } else {
        fastmath::normalize_far(back)
    };
    rot.abs().min(back.abs())
}

/// Particles moved at a time: their samples fit on the stack.
const CHUNK: usize = 64;

/// Moves every particle by `step`, each with its own sampled error.
///
/// A chunk of particles at a time: their samples first (the random stream is sequential),
/// then the moves, a loop with no branch or call, which vectorizes (`fastmath::sin_cos`,
/// `fastmath::wrap_near`), then the rare heading that needs `normalize_angle` after all.
#[inline(always)]
pub(crate) fn sample_motion(
    particles: &mut [Pose],
    step: &OdometryStep,
    noise: &MotionNoise,
    s: &mut Sampler,
) {
    let [a1, a2, a3, a4] = noise.alpha;
    let r1 = turn_for_noise(step.rot1);
    let r2 = turn_for_noise(step.rot2);
    let t2 = step.trans * step.trans;
    let sd_rot1 = (a1 * r1 * r1 + a2 * t2).sqrt();
    let sd_trans = (a3 * t2 + a4 * (r1 * r1 + r2 * r2)).sqrt();
    let sd_rot2 = (a1 * r2 * r2 + a2 * t2).sqrt();
    let mut normals = [0.0; 3 * CHUNK];
    // Per particle: the heading it drives along, the distance (then the move along x, and
    // along y), the second turn (then the heading it ends with, unwrapped).
    let (mut along, mut trans, mut turn) = ([0.0; CHUNK], [0.0; CHUNK], [0.0; CHUNK]);
    let mut dy = [0.0; CHUNK];
    for chunk in particles.chunks_mut(CHUNK) {
        let n = chunk.len();
        s.normals(&mut normals[..3 * n]);
        let samples = (chunk.iter().zip(normals.chunks_exact(3)))
            .zip(along.iter_mut().zip(trans.iter_mut().zip(&mut turn)));
        for ((p, z), (a, (d, t))) in samples {
            *a = p.theta + (step.rot1 - sd_rot1 * z[0]);
            *d = step.trans - sd_trans * z[1];
            *t = step.rot2 - sd_rot2 * z[2];
        }
        // Beyond `sin_cos`'s range (absurd headings) the direction is reduced first.
        for a in &mut along[..n] {
            if !fastmath::sin_cos_covers(*a) {
                *a = fastmath::normalize_far(*a);
            }
        }
        // The moves, in the columns (a loop that vectorizes), then onto the particles.
        let columns = (along.iter().zip(&mut trans)).zip(turn.iter_mut().zip(&mut dy));
        for ((&a, d), (t, y)) in columns {
            let (sin, cos) = fastmath::sin_cos(a);
            (*d, *y) = (*d * cos, *d * sin);
            *t += a;
        }
        let moves = (chunk.iter_mut().zip(&trans)).zip(dy.iter().zip(&turn));
        for ((p, &dx), (&dy, &t)) in moves {
            p.x += dx;
            p.y += dy;
            p.theta = fastmath::wrap_near(t);
        }
        for (p, &t) in chunk.iter_mut().zip(&turn) {
            if !(p.theta > -PI && p.theta <= PI) {
                p.theta = fastmath::normalize_far(t);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_free_motion_replays_the_odometry_step_in_the_particle_frame() {
        let from = Pose::new(1.0, 2.0, 0.5);
        let to = Pose::new(1.3, 2.4, 1.1);
        let step = OdometryStep::between(&from, &to);
        // A particle rotated and shifted from the odometry frame moves the same way locally.
        let mut ps = [Pose::new(-3.0, 0.0, 0.5 + 1.0)];
        sample_motion(
            &mut ps,
            &step,
            &MotionNoise { alpha: [0.0; 4] },
            &mut Sampler::new(1),
        );
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let (s, c) = 1.0f64.sin_cos();
        assert!((ps[0].x - (-3.0 + c * dx - s * dy)).abs() < 1e-12);
        assert!((ps[0].y - (s * dx + c * dy)).abs() < 1e-12);
        assert!((ps[0].theta - normalize_angle(1.1 + 1.0)).abs() < 1e-12);
    }

    #[test]
    fn driving_backwards_is_not_a_half_turn_of_noise() {
        let step = OdometryStep::between(&Pose::new(0.0, 0.0, 0.0), &Pose::new(-0.5, 0.0, 0.0));
        assert!((step.rot1.abs() - PI).abs() < 1e-12);
        assert!(turn_for_noise(step.rot1) < 1e-12);
        let mut ps = vec![Pose::default(); 2000];
        let noise = MotionNoise {
            alpha: [0.1, 0.0, 0.0, 0.1],
        };
        sample_motion(&mut ps, &step, &noise, &mut Sampler::new(2));
        let spread = ps.iter().map(|p| p.theta.abs()).fold(0.0, f64::max);
        assert!(spread < 0.01, "heading spread {spread}");
        let mean_x = ps.iter().map(|p| p.x).sum::<f64>() / ps.len() as f64;
        assert!((mean_x + 0.5).abs() < 0.01, "mean x {mean_x}");
    }

    #[test]
    fn the_spread_grows_with_the_alphas_as_the_book_says() {
        let step = OdometryStep {
            rot1: 0.0,
            trans: 1.0,
            rot2: 0.0,
        };
        let noise = MotionNoise {
            alpha: [0.0, 0.0, 0.04, 0.0],
        };
        let mut ps = vec![Pose::default(); 20000];
        sample_motion(&mut ps, &step, &noise, &mut Sampler::new(3));
        let n = ps.len() as f64;
        let mean = ps.iter().map(|p| p.x).sum::<f64>() / n;
        let sd = (ps.iter().map(|p| (p.x - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(
            (mean - 1.0).abs() < 0.01 && (sd - 0.2).abs() < 0.01,
            "{mean} {sd}"
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_samples() {
        let (mut a, mut b) = (Sampler::new(7), Sampler::new(7));
        let xa: Vec<f64> = (0..10).map(|_| a.normal()).collect();
        let xb: Vec<f64> = (0..10).map(|_| b.normal()).collect();
        assert_eq!(xa, xb);
        assert!((0..1000).all(|_| a.index(7) < 7));
    }
}
