//! The sonar's measurement update: Thrun's beam model (Probabilistic Robotics table 6.1), a
//! mixture of a hit about the expected range, an unexpected short echo, a miss at the maximum
//! range and a random reading, over the expected ranges of the discs' cones.
//!
//! A specular reflection either never comes back (the reading is the maximum: the `z_max`
//! component) or comes back the long way round (a reading much longer than expected: only
//! `z_rand` explains it); neither ruins a particle that is right, as one ray's Gaussian would.

use dsh_sim::Pose;

use crate::cone::{ConeTable, RAYS};
use crate::config::SonarModel;
use crate::field::{floor_f32, floor_u32, floor_u32_f32, round_u32};
use crate::{fastmath, wide};

/// One sonar reading as the update uses it: the disc's pose in the robot's frame at the time
/// of the update (its mount, moved by the odometry since it fired) and its range (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarBeam {
    pub origin: Pose,
    pub range: f64,
}

/// Readings this close to the maximum range are misses.
const AT_MAX: f64 = 0.01;

/// The mixture's density of reading `z` when `expected` is the nearest surface (both m),
/// with the `z_max` component as a point mass at the maximum (AMCL's `beam` model).
pub(crate) fn mixture(m: &SonarModel, max_range: f64, z: f64, expected: f64) -> f64 {
    let (z, e) = (z.clamp(0.0, max_range), expected.clamp(0.0, max_range));
    let hit = (-(z - e).powi(2) / (2.0 * m.sigma_hit * m.sigma_hit)).exp()
        / (m.sigma_hit * (2.0 * std::f64::consts::PI).sqrt());
    let short = if z <= e && e > 0.0 && m.lambda_short > 0.0 {
        m.lambda_short * (-m.lambda_short * z).exp() / (1.0 - (-m.lambda_short * e).exp())
    } else {
        0.0
    };
    let at_max = if z >= max_range - AT_MAX { 1.0 } else { 0.0 };
    m.z_hit * hit + m.z_short * short + m.z_max * at_max + m.z_rand / max_range
}

/// `ln(p / p_ref)` of the mixture tabulated over reading and expected range (1 cm steps),
/// `p_ref` being a perfect hit's density.
#[derive(Clone, Debug)]
pub(crate) struct BeamTable {
    pub max_range: f64,
    step: f64,
    n: usize,
    log_p: Vec<f32>,
}

impl BeamTable {
    pub fn new(m: &SonarModel, max_range: f64) -> BeamTable {
        let n = ((max_range / 0.01).ceil() as usize + 1).clamp(2, 1001);
        let step = max_range / (n - 1) as f64;
        let reference = mixture(m, max_range, max_range / 2.0, max_range / 2.0);
        let mut log_p = Vec::with_capacity(n * n);
        for i in 0..n {
            // The last row is the maximum reading itself.
            let z = if i == n - 1 {
                max_range
            } else {
                i as f64 * step
            };
            for j in 0..n {
                log_p.push((mixture(m, max_range, z, j as f64 * step) / reference).ln() as f32);
            }
        }
        BeamTable {
            max_range,
            step,
            n,
            log_p,
        }
    }

    fn index(&self, r: f64) -> usize {
        ((r / self.step).round().max(0.0) as usize).min(self.n - 1)
    }

    /// The table's row for reading `z`: its values by expected range.
    fn row(&self, z: f64) -> &[f32] {
        let i = if z >= self.max_range - AT_MAX {
            self.n - 1
        } else {
            self.index(z).min(self.n - 2)
        };
        &self.log_p[i * self.n..(i + 1) * self.n]
    }

    /// `ln(p / p_ref)` of reading `z` when `expected` was expected.
    #[cfg(test)]
    pub fn log_p(&self, z: f64, expected: f64) -> f32 {
        self.row(z)[self.index(expected)]
    }
}

/// The largest f32 below `RAYS`: headings in `RAYS` steps are kept under it.
const BELOW_RAYS: f32 = RAYS as f32 * (1.0 - f32::EPSILON / 2.0);

/// The sonar update's buffers, kept between updates: the particles in grid units (x, y,
/// heading in ray steps, the heading's sine and cosine), and per disc its cell, heading bin
/// and fraction, range pair and step in the beam table; the particles' sums.
#[derive(Default)]
pub(crate) struct Buffers {
    px: Vec<f32>,
    py: Vec<f32>,
    pt: Vec<f32>,
    ps: Vec<f32>,
    pc: Vec<f32>,
    cells: Vec<u32>,
    bins: Vec<u32>,
    fracs: Vec<f32>,
    pairs: Vec<u32>,
    steps: Vec<u32>,
    sums: Vec<f32>,
}

/// Adds each particle's log-likelihood of `beams` to `out`: beam by beam over all the
/// particles (one disc's cells of the cone table stay in the cache), first the discs' cells
/// and headings (arithmetic only, which vectorizes), then the cone table's ranges
/// (`ConeTable::range_pairs`), the interpolation (arithmetic again) and the lookups of the
/// beam table's row (`wide::gather_sum`): short loops, where one loop doing it all runs out
/// of registers, and the lookups by AVX2's gathers where the CPU has them.
///
/// Cells are numbered in f32 (`row * width + column`, exact below 2^22 cells: SSE2 has no
/// 32-bit integer multiply); headings are kept in [0, `RAYS`) by a subtraction, with no
/// integer division. `trig` holds each particle's heading's sine and cosine; `buffers` are
/// any, reused.
#[inline(always)]
pub(crate) fn log_likelihoods(
    table: &BeamTable,
    cones: &mut ConeTable,
    particles: &[Pose],
    trig: &[(f64, f64)],
    beams: &[SonarBeam],
    out: &mut [f64],
    buffers: &mut Buffers,
) {
    use std::f64::consts::{PI, TAU};
    let n = particles.len();
    let f = cones.frame();
    let inv_res = 1.0 / f.res;
    let (w, h) = (f.width as f32, f.height as f32);
    let width = f.width as u32;
    let off = f.cells() as u32;
    let in_f32 = f.cells() < 1 << 22;
    let per_ray = RAYS as f64 / TAU;
    // The particles in grid units, and their headings in ray steps within [0, RAYS) (the
    // headings are in (-pi, pi], but for the odd one set from outside).
    let Buffers {
        px,
        py,
        pt,
        ps,
        pc,
        cells,
        bins,
        fracs,
        pairs,
        steps,
        sums,
    } = buffers;
    wide::map_into(px, particles, |p| ((p.x - f.x0) * inv_res) as f32);
    wide::map_into(py, particles, |p| ((p.y - f.y0) * inv_res) as f32);
    // A heading in (-pi, pi] in ray steps, in [0, RAYS).
    let ray = |a: f64| {
        ((if a < 0.0 { a + TAU } else { a }) * per_ray).clamp(0.0, BELOW_RAYS as f64) as f32
    };
    wide::map_into(pt, particles, |p| ray(p.theta));
    for (t, p) in pt.iter_mut().zip(particles) {
        if !(p.theta > -PI && p.theta <= PI) {
            *t = ray(fastmath::normalize_far(p.theta));
        }
    }
    wide::map_into(ps, trig, |&(s, _)| s as f32);
    wide::map_into(pc, trig, |&(_, c)| c as f32);
    // All written before they are read, but the sums.
    for v in [&mut *cells, &mut *bins, &mut *pairs, &mut *steps] {
        v.resize(n, 0);
    }
    fracs.resize(n, 0.0);
    sums.clear();
    sums.resize(n, 0.0);
    // Expected ranges (mm) in steps of the beam table.
    let per_step = (0.001 / table.step) as f32;
    let last = (table.n - 1) as f32;
    for b in beams {
        let row = table.row(b.range);
        let m = b.origin;
        let (mx, my) = ((m.x * inv_res) as f32, (m.y * inv_res) as f32);
        let mt = ray(if m.theta > -PI && m.theta <= PI {
            m.theta
        } else {
            fastmath::normalize_far(m.theta)
        });
        let places = (px.iter().zip(py.iter()))
            .zip(pt.iter().zip(ps.iter().zip(pc.iter())))
            .zip(cells.iter_mut().zip(bins.iter_mut().zip(fracs.iter_mut())));
        for (((&x, &y), (&t, (&s, &c))), (cell, (bin, frac))) in places {
            let x = x + c * mx - s * my;
            let y = y + s * mx + c * my;
            let inside = (x >= 0.0) & (y >= 0.0) & (x < w) & (y < h);
            let k = if in_f32 {
                // Both floors first: the sum is an exact integer (below 2^22).
                round_u32(floor_f32(y) * w + floor_f32(x))
            } else {
                floor_u32(y).wrapping_mul(width).wrapping_add(floor_u32(x))
            };
            *cell = if inside { k } else { off };
            let t = t + mt;
            let t = if t >= RAYS as f32 { t - RAYS as f32 } else { t };
            // (`min` as a comparison: `f32::min`'s care for NaN costs three instructions.)
            let t = if t > BELOW_RAYS { BELOW_RAYS } else { t };
            // An exact integer may come out one less, with a fraction of 1: the same range.
            let whole;
            (*bin, whole) = floor_u32_f32(t);
            *frac = t - whole;
        }
        cones.range_pairs(cells, bins, pairs);
        // The expected range, interpolated, in steps of the beam table.
        for ((at, &pair), &t) in steps.iter_mut().zip(pairs.iter()).zip(fracs.iter()) {
            let (r0, r1) = ((pair & 0xFFFF) as i32 as f32, (pair >> 16) as i32 as f32);
            let step = (r0 + (r1 - r0) * t) * per_step;
            let step = if step > last { last } else { step };
            *at = round_u32(step);
        }
        wide::gather_sum(row, steps, sums);
    }
    for (o, &s) in out.iter_mut().zip(sums.iter()) {
        *o += s as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hit_is_likeliest_near_the_expected_range() {
        let m = SonarModel::default();
        let t = BeamTable::new(&m, 5.0);
        assert!(t.log_p(2.0, 2.0) > t.log_p(2.3, 2.0));
        assert!(t.log_p(2.0, 2.0) > t.log_p(1.7, 2.0));
        // Short echoes (something unmapped in front) are likelier than equally long ones.
        assert!(t.log_p(1.0, 2.0) > t.log_p(3.0, 2.0));
        assert!(
            (t.log_p(2.0, 2.0)
                - (mixture(&m, 5.0, 2.0, 2.0) / mixture(&m, 5.0, 2.5, 2.5)).ln() as f32)
                .abs()
                < 1e-3
        );
    }

    #[test]
    fn a_specular_miss_costs_a_right_particle_little() {
        let m = SonarModel::default();
        let t = BeamTable::new(&m, 5.0);
        // Expected 1.5 m, heard nothing: the max component, far better than a hit's tail.
        let miss = t.log_p(5.0, 1.5);
        let hit_tail = (m.z_hit * (-(3.5f64).powi(2) / (2.0 * 0.0225)).exp()).ln() as f32;
        assert!(miss > hit_tail + 50.0);
        assert!(miss > -4.0 && miss < 0.0, "{miss}");
        // A long way round (4 m heard, 1.5 expected): only the random component.
        assert!((t.log_p(4.0, 1.5) - t.log_p(4.2, 1.5)).abs() < 0.01);
        // Nothing expected and nothing heard is a fine fit.
        assert!(t.log_p(5.0, 5.0) > miss);
    }
}
