//! What the filter publishes: the pose estimate (the weighted mean of the main cluster of
//! particles, with a circular mean for the heading), its covariance and a confidence.

use dsh_sim::Pose;

use super::bins::Binning;
use super::fastmath;

/// The filter's belief after an update, in the map frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub pose: Pose,
    /// Covariance of (x, y, theta) over the main cluster (m^2, m rad, rad^2), row-major.
    pub covariance: [[f64; 3]; 3],
    /// In [0, 1]: the share of the particles' weight within `CLUSTER` of the pose, times
    /// `min(1, min(fit, w_fast) / w_slow)` (see [`crate::localize::Diagnostics`]): it falls
    /// as soon as the readings fit worse than they used to, and comes back once they have
    /// fitted well for a while.
    pub confidence: f64,
    /// The odometry pose at that update: `Mcl::pose_at` carries the estimate along by the
    /// odometry since.
    pub odometry: Pose,
}

impl Default for Estimate {
    fn default() -> Self {
        Estimate {
            pose: Pose::default(),
            covariance: [[0.0; 3]; 3],
            confidence: 0.0,
            odometry: Pose::default(),
        }
    }
}

/// The window around the pose that makes the main cluster: 0.5 m and 0.5 rad.
pub const CLUSTER: (f64, f64) = (0.5, 0.5);

/// The particles with their heading's sine and cosine, computed once.
struct Cloud<'a> {
    particles: &'a [Pose],
    weights: &'a [f64],
    sin_cos: &'a [(f64, f64)],
}

/// A window's centre: position, and heading as a unit vector.
#[derive(Clone, Copy)]
struct Centre {
    x: f64,
    y: f64,
    s: f64,
    c: f64,
}

impl Centre {
    fn pose(&self) -> Pose {
        Pose::new(self.x, self.y, self.s.atan2(self.c))
    }
}

/// The centre of weighted sums `[w, w x, w y, w sin, w cos]`, and their weight.
fn centre_of([sw, sx, sy, ss, sc]: [f64; 5]) -> Option<(Centre, f64)> {
    let norm = ss.hypot(sc);
    (sw > 0.0).then(|| {
        let (s, c) = if norm > 0.0 {
            (ss / norm, sc / norm)
        } else {
            (0.0, 1.0)
        };
        let centre = Centre {
            x: sx / sw,
            y: sy / sw,
            s,
            c,
        };
        (centre, sw)
    })
}

impl Cloud<'_> {
    /// Whether centre `a` lies in the window around `b`.
    fn centre_within(&self, a: &Centre, b: &Centre) -> bool {
        let (dx, dy) = (a.x - b.x, a.y - b.y);
        dx * dx + dy * dy <= CLUSTER.0 * CLUSTER.0 && a.c * b.c + a.s * b.s >= CLUSTER.1.cos()
    }

    /// Sums over the particles of `N` terms each (`terms` of a particle, its weight and its
    /// heading's sine and cosine; it may note something in the particle's flag), in four
    /// lanes (particle 4k + j into lane j), so that four particles at a time vectorize.
    #[inline(always)]
    fn sums<const N: usize>(
        &self,
        flags: &mut Vec<bool>,
        terms: impl Fn(&Pose, f64, (f64, f64), &mut bool) -> [f64; N],
    ) -> [f64; N] {
        flags.resize(self.particles.len(), false);
        let mut lanes = [[0.0; 4]; N];
        let quads = (self.particles.chunks_exact(4))
            .zip(self.weights.chunks_exact(4))
            .zip(self.sin_cos.chunks_exact(4).zip(flags.chunks_exact_mut(4)));
        for ((p, w), (t, f)) in quads {
            for j in 0..4 {
                let v = terms(&p[j], w[j], t[j], &mut f[j]);
                for (lane, v) in lanes.iter_mut().zip(v) {
                    lane[j] += v;
                }
            }
        }
        let done = self.particles.len() / 4 * 4;
        let rest = (self.particles[done..].iter())
            .zip(&self.weights[done..])
            .zip(self.sin_cos[done..].iter().zip(&mut flags[done..]));
        for ((p, &w), (&t, f)) in rest {
            for (lane, v) in lanes.iter_mut().zip(terms(p, w, t, f)) {
                lane[0] += v;
            }
        }
        lanes.map(|l| (l[0] + l[2]) + (l[1] + l[3]))
    }

    /// Weighted mean (circular in theta) of the particles in the window around `c`, and
    /// their weight; `inside` is set to which they are. (The particles outside add zeros,
    /// with no branch: the sums are those of the particles inside.)
    #[inline(always)]
    fn window_mean(&self, c: &Centre, inside: &mut Vec<bool>) -> Option<(Centre, f64)> {
        let (r2, cos_max) = (CLUSTER.0 * CLUSTER.0, CLUSTER.1.cos());
        centre_of(self.sums(inside, |p, w, (s, cos), k| {
            let (dx, dy) = (p.x - c.x, p.y - c.y);
            *k = (dx * dx + dy * dy <= r2) & (cos * c.c + s * c.s >= cos_max);
            let w = fastmath::masked(w, *k);
            [w, w * p.x, w * p.y, w * s, w * cos]
        }))
    }
}

/// The estimate of a weighted particle set (`weights` normalized, `bins` theirs): a window
/// (`CLUSTER`) is moved to the weighted mean of the particles in it, up to three times (it
/// stops once it holds the same particles as the last time: the mean would not move), from
/// the weighted means of the five heaviest bins, and the window holding the most weight
/// wins. A cloud with one mode gets its plain weighted mean; one with several, the mean of
/// the heaviest rather than a point between them.
/// `trig` holds each particle's heading's sine and cosine.
#[inline(always)]
pub fn estimate(
    particles: &[Pose],
    trig: &[(f64, f64)],
    weights: &[f64],
    bins: &Binning,
    fit: f64,
    odometry: Pose,
) -> Estimate {
    let cloud = Cloud {
        particles,
        weights,
        sin_cos: trig,
    };
    let mut best: Option<(Centre, f64)> = None;
    let (mut inside, mut before) = (Vec::new(), Vec::new());
    for bin in bins.heaviest(5) {
        let Some((mut centre, _)) = centre_of(bins.sums[bin as usize]) else {
            continue;
        };
        // A seed in the window already found climbs to the same place.
        if let Some((b, _)) = &best
            && cloud.centre_within(&centre, b)
        {
            continue;
        }
        let mut mass = 0.0;
        before.clear();
        for _ in 0..3 {
            // An empty window stays where it is.
            let Some((c, m)) = cloud.window_mean(&centre, &mut inside) else {
                break;
            };
            (centre, mass) = (c, m);
            if inside == before {
                break;
            }
            std::mem::swap(&mut inside, &mut before);
        }
        if best.is_none_or(|(_, m)| mass > m) {
            best = Some((centre, mass));
        }
    }
    let Some((centre, mass)) = best else {
        return Estimate {
            odometry,
            ..Estimate::default()
        };
    };
    let pose = centre.pose();
    let mut cov = [[0.0; 3]; 3];
    if mass > 0.0 {
        // The six distinct sums, divided once. (The filter keeps headings in (-pi, pi].)
        let (r2, cos_max) = (CLUSTER.0 * CLUSTER.0, CLUSTER.1.cos());
        let sums = cloud.sums(&mut inside, |p, w, (s, cos), _| {
            let (dx, dy) = (p.x - pose.x, p.y - pose.y);
            let within = (dx * dx + dy * dy <= r2) & (cos * centre.c + s * centre.s >= cos_max);
            let w = fastmath::masked(w, within);
            let dt = fastmath::wrap_near(p.theta - pose.theta);
            let terms = [dx * dx, dx * dy, dx * dt, dy * dy, dy * dt, dt * dt];
            terms.map(|t| w * t)
        });
        let [xx, xy, xt, yy, yt, tt] = sums.map(|s| s / mass);
        cov = [[xx, xy, xt], [xy, yy, yt], [xt, yt, tt]];
    }
    Estimate {
        pose,
        covariance: cov,
        confidence: (mass * fit.clamp(0.0, 1.0)).clamp(0.0, 1.0),
        odometry,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bins(ps: &[Pose], w: &[f64]) -> Binning {
        Binning::new(ps, w, &trig(ps), &[0.5, 0.5, 10f64.to_radians()])
    }

    fn trig(ps: &[Pose]) -> Vec<(f64, f64)> {
        ps.iter().map(|p| p.theta.sin_cos()).collect()
    }

    #[test]
    fn one_mode_gives_its_weighted_circular_mean() {
        let ps = [Pose::new(1.0, 2.0, 3.1), Pose::new(1.2, 2.0, -3.1)];
        let e = estimate(
            &ps,
            &trig(&ps),
            &[0.5, 0.5],
            &bins(&ps, &[0.5, 0.5]),
            1.0,
            Pose::default(),
        );
        assert!((e.pose.x - 1.1).abs() < 1e-12 && (e.pose.y - 2.0).abs() < 1e-12);
        assert!(
            (e.pose.theta.abs() - std::f64::consts::PI).abs() < 1e-9,
            "{}",
            e.pose.theta
        );
        assert!((e.covariance[0][0] - 0.01).abs() < 1e-12);
        let off = std::f64::consts::PI - 3.1;
        assert!(
            (e.covariance[2][2] - off * off).abs() < 1e-9,
            "wrapped: {}",
            e.covariance[2][2]
        );
        assert!((e.confidence - 1.0).abs() < 1e-12);
    }

    #[test]
    fn two_modes_give_the_heavier_one_and_a_lower_confidence() {
        let mut ps = vec![Pose::new(0.1, 0.1, 0.0); 60];
        ps.extend(vec![Pose::new(5.1, 0.1, 0.0); 40]);
        let w = vec![0.01; 100];
        let e = estimate(&ps, &trig(&ps), &w, &bins(&ps, &w), 1.0, Pose::default());
        assert!((e.pose.x - 0.1).abs() < 1e-9);
        assert!((e.confidence - 0.6).abs() < 1e-9);
        assert!(
            estimate(&ps, &trig(&ps), &w, &bins(&ps, &w), 0.5, Pose::default()).confidence < 0.31
        );
    }
}
