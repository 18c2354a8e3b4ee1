//! What the filter publishes: the pose estimate (the weighted mean of the main cluster of
//! particles, with a circular mean for the heading), its covariance and a confidence.

use std::collections::HashMap;

use dsh_sim::Pose;
use dsh_sim::geometry::normalize_angle;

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

fn within(p: &Pose, c: &Pose) -> bool {
    (p.x - c.x).hypot(p.y - c.y) <= CLUSTER.0
        && normalize_angle(p.theta - c.theta).abs() <= CLUSTER.1
}

/// Weighted mean (circular in theta) of the particles `keep` accepts, and their weight.
fn mean(particles: &[Pose], weights: &[f64], keep: impl Fn(&Pose) -> bool) -> Option<(Pose, f64)> {
    let (mut sw, mut sx, mut sy, mut ss, mut sc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, &w) in particles.iter().zip(weights) {
        if keep(p) {
            sw += w;
            sx += w * p.x;
            sy += w * p.y;
            let (s, c) = p.theta.sin_cos();
            ss += w * s;
            sc += w * c;
        }
    }
    (sw > 0.0).then(|| (Pose::new(sx / sw, sy / sw, ss.atan2(sc)), sw))
}

/// The estimate of a weighted particle set (`weights` normalized): a window (`CLUSTER`) is
/// moved to the weighted mean of the particles in it, three times, from the weighted means
/// of the five heaviest 0.5 m x 0.5 m x 30 degree bins, and the window holding the most
/// weight wins. A cloud with one mode gets its plain weighted mean; one with several, the
/// mean of the heaviest rather than a point between them.
pub fn estimate(particles: &[Pose], weights: &[f64], fit: f64, odometry: Pose) -> Estimate {
    let mut bins: HashMap<(i64, i64, i64), f64> = HashMap::new();
    let bin = |p: &Pose| {
        (
            (p.x / 0.5).floor() as i64,
            (p.y / 0.5).floor() as i64,
            (p.theta / 30f64.to_radians()).floor() as i64,
        )
    };
    for (p, &w) in particles.iter().zip(weights) {
        *bins.entry(bin(p)).or_default() += w;
    }
    let mut heaviest: Vec<((i64, i64, i64), f64)> = bins.into_iter().collect();
    // Ties broken by the bin, so that the hash map's order never shows.
    heaviest.sort_unstable_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut best: Option<(Pose, f64)> = None;
    for (key, _) in heaviest.iter().take(5) {
        let Some((mut centre, _)) = mean(particles, weights, |p| bin(p) == *key) else {
            continue;
        };
        let mut mass = 0.0;
        for _ in 0..3 {
            if let Some((c, m)) = mean(particles, weights, |p| within(p, &centre)) {
                (centre, mass) = (c, m);
            }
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
    let mut cov = [[0.0; 3]; 3];
    if mass > 0.0 {
        for (p, &w) in particles.iter().zip(weights) {
            if within(p, &centre) {
                let d = [
                    p.x - centre.x,
                    p.y - centre.y,
                    normalize_angle(p.theta - centre.theta),
                ];
                for i in 0..3 {
                    for j in 0..3 {
                        cov[i][j] += w * d[i] * d[j] / mass;
                    }
                }
            }
        }
    }
    Estimate {
        pose: centre,
        covariance: cov,
        confidence: (mass * fit.clamp(0.0, 1.0)).clamp(0.0, 1.0),
        odometry,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_mode_gives_its_weighted_circular_mean() {
        let ps = [Pose::new(1.0, 2.0, 3.1), Pose::new(1.2, 2.0, -3.1)];
        let e = estimate(&ps, &[0.5, 0.5], 1.0, Pose::default());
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
        let e = estimate(&ps, &w, 1.0, Pose::default());
        assert!((e.pose.x - 0.1).abs() < 1e-9);
        assert!((e.confidence - 0.6).abs() < 1e-9);
        assert!(estimate(&ps, &w, 0.5, Pose::default()).confidence < 0.31);
    }
}
