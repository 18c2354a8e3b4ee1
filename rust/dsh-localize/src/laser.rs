//! The laser's measurement update: each used beam's end point, placed by a particle, is looked
//! up in the likelihood field (Probabilistic Robotics table 6.3, as AMCL's
//! `likelihood_field`); readings at the scanner's maximum range are skipped.

use dsh_sim::Pose;

use crate::field::{LikelihoodField, floor_f32, floor_u32 as cell_index};
use crate::wide;

/// The end points of the beams an update uses, in the scanner's frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaserBeams {
    pub mount: Pose,
    pub ends: Vec<[f64; 2]>,
}

impl LaserBeams {
    /// Up to `max_beams` readings of a scan (`ranges[k]` at bearing `start + k * step` in the
    /// scanner at `mount`), evenly spread over it; readings that are not finite, not
    /// positive, or at `max_range` or beyond (nothing seen) are left out.
    pub fn select(
        mount: Pose,
        start: f64,
        step: f64,
        ranges: &[f64],
        max_range: f64,
        max_beams: usize,
    ) -> LaserBeams {
        let n = ranges.len();
        let used = max_beams.min(n).max(1);
        let stride = if used > 1 {
            (n - 1) as f64 / (used - 1) as f64
        } else {
            0.0
        };
        let mut ends = Vec::with_capacity(used);
        let mut last = usize::MAX;
        for b in 0..used {
            let k = ((b as f64 * stride).round() as usize).min(n.saturating_sub(1));
            if k == last || n == 0 {
                continue;
            }
            last = k;
            let r = ranges[k];
            if r.is_finite() && r > 0.0 && r < max_range {
                let (s, c) = (start + step * k as f64).sin_cos();
                ends.push([r * c, r * s]);
            }
        }
        LaserBeams { mount, ends }
    }
}

/// Adds each particle's log-likelihood `sum ln(p / p_max)` over the beams to `out`.
///
/// For each particle, first every beam's cell (arithmetic only, which vectorizes), then the
/// lookups. The grid's border cells are at least `max_distance` from every wall (the grid
/// covers the map grown by it), so an end point off the grid reads the same as the border:
/// clamped to it, with no test. The cell number is computed in f32 (`row * width + x`, exact
/// below 2^22, then floored: `floor_u32`): SSE2 has no 32-bit integer multiply, and emulating
/// it cost more than the rest (a grid of 2^22 cells or more takes the integer way).
///
/// `trig` holds each particle's heading's sine and cosine.
#[inline(always)]
pub(crate) fn log_likelihoods(
    field: &LikelihoodField,
    particles: &[Pose],
    trig: &[(f64, f64)],
    beams: &LaserBeams,
    out: &mut [f64],
) {
    let f = field.frame;
    let inv = 1.0 / f.res;
    let (w, h) = (f.width as f32, f.height as f32);
    // The largest coordinates that stay in the last column and row.
    let (w_max, h_max) = (w - 0.75, h - 0.75);
    let width = f.width as u32;
    let m = beams.mount;
    let (ms, mc) = m.theta.sin_cos();
    let table = field.padded_steps();
    let (bx, by): (Vec<f32>, Vec<f32>) = beams
        .ends
        .iter()
        .map(|&[x, y]| (x as f32, y as f32))
        .unzip();
    let mut cells = vec![0u32; bx.len()];
    let in_f32 = field.steps().len() < 1 << 22;
    for ((p, &(s, c)), o) in particles.iter().zip(trig).zip(out.iter_mut()) {
        // The scanner's pose, in grid units from the grid's corner.
        let sx = ((p.x + c * m.x - s * m.y - f.x0) * inv) as f32;
        let sy = ((p.y + s * m.x + c * m.y - f.y0) * inv) as f32;
        let ss = ((s * mc + c * ms) * inv) as f32;
        let cs = ((c * mc - s * ms) * inv) as f32;
        for ((cell, &x), &y) in cells.iter_mut().zip(&bx).zip(&by) {
            let gx = (sx + cs * x - ss * y).clamp(0.0, w_max);
            let gy = (sy + ss * x + cs * y).clamp(0.0, h_max);
            *cell = if in_f32 {
                cell_index(floor_f32(gy) * w + gx)
            } else {
                cell_index(gy)
                    .wrapping_mul(width)
                    .wrapping_add(cell_index(gx))
            };
        }
        // In steps of the table: integers, summed exactly.
        *o += wide::sum_bytes(table, &cells) as f64 * field.step as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::DistanceField;
    use dsh_sim::geometry::{Aabb, Segment, Vec2};

    #[test]
    fn beams_are_subsampled_evenly_and_misses_dropped() {
        let mut ranges = vec![2.0; 181];
        ranges[90] = 32.767;
        let all = LaserBeams::select(Pose::default(), -1.5, 0.01, &ranges, 32.767, 1000);
        assert_eq!(all.ends.len(), 180);
        let few = LaserBeams::select(Pose::default(), -1.5, 0.01, &ranges, 32.767, 5);
        assert_eq!(
            few.ends.len(),
            4,
            "0, 45, 135, 180: the middle one is a miss"
        );
        assert!((few.ends[0][0] - 2.0 * 1.5f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn the_true_pose_fits_a_wall_better_than_a_shifted_one() {
        let wall = [Segment::new(Vec2::new(3.0, -5.0), Vec2::new(3.0, 5.0))];
        let mut b = Aabb::empty();
        b.union(&wall[0].aabb());
        b.include(Vec2::new(0.0, 0.0));
        let d = DistanceField::build(&wall, &b, 0.05, 2.0).unwrap();
        let field = LikelihoodField::new(&d, 0.2, 0.95, 0.05, 32.0);
        // A scanner 0.5 m ahead of the centre sees the wall 2.5 m ahead, +-0.5 rad.
        let mount = Pose::new(0.5, 0.0, 0.0);
        let ranges: Vec<f64> = (0..11)
            .map(|k| 2.5 / (-0.5 + 0.1 * k as f64).cos())
            .collect();
        let beams = LaserBeams::select(mount, -0.5, 0.1, &ranges, 32.0, 11);
        let ps = [
            Pose::new(0.0, 0.0, 0.0),
            Pose::new(0.3, 0.0, 0.0),
            Pose::new(0.0, 0.0, 0.2),
        ];
        let mut out = [0.0; 3];
        let trig: Vec<_> = ps.iter().map(|p| p.theta.sin_cos()).collect();
        log_likelihoods(&field, &ps, &trig, &beams, &mut out);
        assert!(out[0] > -0.5, "{out:?}");
        assert!(out[1] < out[0] - 1.0 && out[2] < out[0] - 1.0, "{out:?}");
    }
}
