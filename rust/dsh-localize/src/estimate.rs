//! What the filter publishes: the pose estimate (the weighted mean of the main cluster of
//! particles, with a circular mean for the heading), its covariance and a confidence.

use dsh_sim::Pose;

use crate::bins::Binning;
use crate::{fastmath, wide};

/// The filter's belief after an update, in the map frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub pose: Pose,
    /// Covariance of (x, y, theta) over the main cluster (m^2, m rad, rad^2), row-major.
    pub covariance: [[f64; 3]; 3],
    /// In [0, 1]: the share of the particles' weight within `CLUSTER` of the pose, times
    /// `min(1, min(fit, w_fast) / w_slow)` (see [`crate::Diagnostics`]): it falls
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
pub(crate) const CLUSTER: (f64, f64) = (0.5, 0.5);

/// The particles as columns (position, heading, its sine and cosine; and their weights):
/// the window's passes over columns vectorize, where over the particles' structs they do not.
struct Cloud<'a> {
    x: Vec<f64>,
    y: Vec<f64>,
    theta: Vec<f64>,
    s: Vec<f64>,
    c: Vec<f64>,
    w: &'a [f64],
}

/// The totals of running sums kept in four lanes (item 4k + j into lane j, so that four items
/// at a time vectorize, where one running sum is a chain of additions).
#[inline(always)]
fn totals<const N: usize>(lanes: [[f64; 4]; N]) -> [f64; N] {
    lanes.map(|l| (l[0] + l[2]) + (l[1] + l[3]))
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

impl<'a> Cloud<'a> {
    /// The columns of `particles` and `trig` (their headings' sines and cosines).
    #[inline(always)]
    fn new(particles: &[Pose], trig: &[(f64, f64)], weights: &'a [f64]) -> Cloud<'a> {
        let n = particles.len().min(trig.len()).min(weights.len());
        let mut cloud = Cloud {
            x: Vec::new(),
            y: Vec::new(),
            theta: Vec::new(),
            s: Vec::new(),
            c: Vec::new(),
            w: &weights[..n],
        };
        let (particles, trig) = (&particles[..n], &trig[..n]);
        wide::map_into(&mut cloud.x, particles, |p| p.x);
        wide::map_into(&mut cloud.y, particles, |p| p.y);
        wide::map_into(&mut cloud.theta, particles, |p| p.theta);
        wide::map_into(&mut cloud.s, trig, |t| t.0);
        wide::map_into(&mut cloud.c, trig, |t| t.1);
        cloud
    }

    /// Whether centre `a` lies in the window around `b`.
    fn centre_within(&self, a: &Centre, b: &Centre) -> bool {
        let (dx, dy) = (a.x - b.x, a.y - b.y);
        dx * dx + dy * dy <= CLUSTER.0 * CLUSTER.0 && a.c * b.c + a.s * b.s >= CLUSTER.1.cos()
    }

    /// The weight `w` of a particle at (x, y) heading (s, cos) if it is in the window around
    /// `c`, else 0 (with no branch).
    #[inline(always)]
    fn inside(c: &Centre, x: f64, y: f64, s: f64, cos: f64, w: f64) -> f64 {
        let (r2, cos_max) = (CLUSTER.0 * CLUSTER.0, CLUSTER.1.cos());
        let (dx, dy) = (x - c.x, y - c.y);
        let within = (dx * dx + dy * dy <= r2) & (cos * c.c + s * c.s >= cos_max);
        fastmath::masked(w, within)
    }

    /// Sets `inside` to the particles' weights in the window around `c` (0 outside).
    #[inline(always)]
    fn window(&self, c: &Centre, inside: &mut Vec<f64>) {
        inside.resize(self.w.len(), 0.0);
        let columns = (self.x.iter().zip(&self.y)).zip(self.s.iter().zip(&self.c));
        for ((((&x, &y), (&s, &cos)), &w), o) in columns.zip(self.w).zip(inside.iter_mut()) {
            *o = Cloud::inside(c, x, y, s, cos, w);
        }
    }

    /// Weighted mean (circular in theta) of the particles in the window around `c`, and
    /// their weight; `inside` is set as `window` sets it.
    #[inline(always)]
    fn window_mean(&self, c: &Centre, inside: &mut Vec<f64>) -> Option<(Centre, f64)> {
        self.window(c, inside);
        let [sx, sy, ss, sc] = [&self.x, &self.y, &self.s, &self.c].map(|v| products(inside, v));
        centre_of([fastmath::sum(inside), sx, sy, ss, sc])
    }
}

/// The sum of `w[i] * v[i]`, four items at a time (fixed-size chunks: no bounds checks),
/// each into its lane of the running sums, so that the loop vectorizes.
#[inline(always)]
fn products(w: &[f64], v: &[f64]) -> f64 {
    let n = w.len().min(v.len());
    let mut lanes = [[0.0; 4]];
    for (w, v) in (w[..n].as_chunks::<4>().0.iter()).zip(v[..n].as_chunks::<4>().0) {
        for j in 0..4 {
            lanes[0][j] += w[j] * v[j];
        }
    }
    let rest: f64 = (n / 4 * 4..n).map(|i| w[i] * v[i]).sum();
    totals(lanes)[0] + rest
}

/// The six distinct sums of `w[i]` times the products of the deviations from `pose` of
/// `(x, y, theta)[i]`, in one pass, as `products` does one. (The filter keeps headings in
/// (-pi, pi]: the deviations in heading are within 2 pi.)
#[inline(always)]
fn moments(w: &[f64], [x, y, t]: [&[f64]; 3], pose: &Pose) -> [f64; 6] {
    let n = w.len();
    let (x, y, t) = (&x[..n], &y[..n], &t[..n]);
    let deviations = |x: f64, y: f64, t: f64| {
        let dt = fastmath::wrap_near(t - pose.theta);
        (x - pose.x, y - pose.y, dt)
    };
    let mut lanes = [[0.0; 4]; 6];
    let quads = (w.as_chunks::<4>().0.iter().zip(x.as_chunks::<4>().0))
        .zip(y.as_chunks::<4>().0.iter().zip(t.as_chunks::<4>().0));
    for ((w, x), (y, t)) in quads {
        for j in 0..4 {
            let (dx, dy, dt) = deviations(x[j], y[j], t[j]);
            let (wx, wy, wt) = (w[j] * dx, w[j] * dy, w[j] * dt);
            lanes[0][j] += wx * dx;
            lanes[1][j] += wx * dy;
            lanes[2][j] += wx * dt;
            lanes[3][j] += wy * dy;
            lanes[4][j] += wy * dt;
            lanes[5][j] += wt * dt;
        }
    }
    for i in n / 4 * 4..n {
        let (dx, dy, dt) = deviations(x[i], y[i], t[i]);
        let (wx, wy, wt) = (w[i] * dx, w[i] * dy, w[i] * dt);
        let terms = [wx * dx, wx * dy, wx * dt, wy * dy, wy * dt, wt * dt];
        for (lane, v) in lanes.iter_mut().zip(terms) {
            lane[0] += v;
        }
    }
    totals(lanes)
}

/// The estimate of a weighted particle set (`weights` normalized, `bins` theirs): a window
/// (`CLUSTER`) is moved to the weighted mean of the particles in it, up to three times (it
/// stops once it holds the same particles as the last time: the mean would not move), from
/// the weighted means of the five heaviest bins, and the window holding the most weight
/// wins. A cloud with one mode gets its plain weighted mean; one with several, the mean of
/// the heaviest rather than a point between them.
/// `trig` holds each particle's heading's sine and cosine.
#[inline(always)]
pub(crate) fn estimate(
    particles: &[Pose],
    trig: &[(f64, f64)],
    weights: &[f64],
    bins: &Binning,
    fit: f64,
    odometry: Pose,
) -> Estimate {
    let cloud = Cloud::new(particles, trig, weights);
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
            // The same weights inside as the last time: the same sums from now on.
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
        // The six distinct sums of products of the deviations, weighted (0 outside the
        // window), divided once.
        cloud.window(&centre, &mut inside);
        let columns = [&cloud.x[..], &cloud.y, &cloud.theta];
        let [xx, xy, xt, yy, yt, tt] = moments(&inside, columns, &pose).map(|s| s / mass);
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
