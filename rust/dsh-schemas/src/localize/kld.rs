//! Resampling with an adaptive particle count: KLD sampling (Fox, "Adapting the sample size in
//! particle filters through KLD-sampling", IJRR 2003; Probabilistic Robotics table 8.4), with
//! augmented MCL's random particles mixed in.

use std::collections::HashSet;
use std::hash::BuildHasherDefault;

use dsh_sim::Pose;

use super::bins::{Binning, KeyHasher, key};
use super::config::Kld;
use super::motion::Sampler;

/// Particles needed for `k` occupied bins so that the KL distance stays under `epsilon` with
/// the confidence whose normal quantile is `z` (the Wilson-Hilferty approximation of the
/// chi-square quantile).
pub fn kld_bound(k: usize, epsilon: f64, z: f64) -> usize {
    if k <= 1 {
        return 1;
    }
    let k1 = (k - 1) as f64;
    let a = 2.0 / (9.0 * k1);
    let n = k1 / (2.0 * epsilon) * (1.0 - a + a.sqrt() * z).powi(3);
    n.ceil().min(usize::MAX as f64 / 2.0) as usize
}

/// Walker's alias method (as Vose builds it): after O(n) work, draws an index with
/// probability proportional to its weight in O(1), where a search of the cumulative weights
/// takes log n unpredictable branches.
struct Alias {
    /// Chance of keeping column i rather than taking its alias.
    keep: Vec<f64>,
    alias: Vec<u32>,
}

impl Alias {
    fn new(weights: &[f64]) -> Alias {
        let n = weights.len();
        let total: f64 = weights.iter().sum();
        let scale = if total > 0.0 { n as f64 / total } else { 0.0 };
        let mut keep: Vec<f64> = weights.iter().map(|w| w * scale).collect();
        if total <= 0.0 {
            keep.iter_mut().for_each(|k| *k = 1.0);
        }
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let (mut small, mut large): (Vec<u32>, Vec<u32>) =
            (0..n as u32).partition(|&i| keep[i as usize] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            alias[s as usize] = l;
            keep[l as usize] -= 1.0 - keep[s as usize];
            if keep[l as usize] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What is left is full, up to rounding.
        for i in small.into_iter().chain(large) {
            keep[i as usize] = 1.0;
        }
        Alias { keep, alias }
    }

    fn draw(&self, s: &mut Sampler) -> usize {
        let u = s.uniform() * self.keep.len() as f64;
        let i = (u as usize).min(self.keep.len() - 1);
        if u - (i as f64) < self.keep[i] {
            i
        } else {
            self.alias[i] as usize
        }
    }
}

/// Draws a new particle set into `out`: each draw is a random particle (`random`) with
/// probability `inject`, else a copy of a particle chosen by weight; draws stop when there
/// are at least `min` and as many as the KLD bound asks for the bins hit so far, or `max`.
/// `bins` are the particles' (a copy is in its source's bin).
/// `weights` are normalized; `injected[i]` tells whether `out[i]` was drawn at random.
/// Returns the number of bins the new set occupies.
#[allow(clippy::too_many_arguments)]
pub fn resample(
    particles: &[Pose],
    weights: &[f64],
    bins: &Binning,
    out: &mut Vec<Pose>,
    injected: &mut Vec<bool>,
    (min, max): (usize, usize),
    kld: &Kld,
    inject: f64,
    random: &mut dyn FnMut(&mut Sampler) -> Pose,
    s: &mut Sampler,
) -> usize {
    let alias = Alias::new(weights);
    out.clear();
    injected.clear();
    // The bins hit so far: the particles' by number, others (random draws) by key.
    let mut seen = vec![false; bins.len()];
    let mut others: HashSet<u64, BuildHasherDefault<KeyHasher>> = HashSet::default();
    let mut occupied = 0;
    let mut bound = min;
    while out.len() < max && (out.len() < bound || out.len() < min) {
        let at_random = inject > 0.0 && s.uniform() < inject || particles.is_empty();
        let (p, bin) = if at_random {
            let p = random(s);
            (p, bins.find(key(&p, &kld.bin)).ok_or(p))
        } else {
            let i = alias.draw(s);
            (particles[i], Ok(bins.of[i]))
        };
        let new = match bin {
            Ok(b) => !std::mem::replace(&mut seen[b as usize], true),
            Err(p) => others.insert(key(&p, &kld.bin)),
        };
        if new {
            occupied += 1;
            bound = kld_bound(occupied, kld.epsilon, kld.z).max(min);
        }
        injected.push(at_random);
        out.push(p);
    }
    occupied
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_grows_with_the_bins_as_fox_tabulates() {
        // Epsilon 0.05 and delta 0.01: 66 particles for two bins (the chi-square quantile
        // with one degree of freedom, 6.63, over 2 epsilon), then about linear in k.
        let b2 = kld_bound(2, 0.05, 2.326);
        assert!((64..=67).contains(&b2), "{b2}");
        let b100 = kld_bound(100, 0.05, 2.326);
        let b200 = kld_bound(200, 0.05, 2.326);
        assert!(
            b100 > 1000 && b200 as f64 > 1.8 * b100 as f64,
            "{b100} {b200}"
        );
        assert_eq!(kld_bound(1, 0.05, 2.326), 1);
    }

    #[test]
    fn a_converged_set_shrinks_to_the_minimum_and_a_spread_one_grows() {
        let kld = Kld::default();
        let mut s = Sampler::new(1);
        let tight: Vec<Pose> = (0..1000)
            .map(|i| Pose::new(0.1 + 1e-4 * i as f64, 0.1, 0.05))
            .collect();
        let w = vec![1.0 / 1000.0; 1000];
        let mut out = Vec::new();
        let mut never = |_: &mut Sampler| -> Pose { unreachable!() };
        resample(
            &tight,
            &w,
            &Binning::new(&tight, &w, &kld.bin),
            &mut out,
            &mut vec![],
            (100, 5000),
            &kld,
            0.0,
            &mut never,
            &mut s,
        );
        assert_eq!(out.len(), 100);
        let mut anywhere =
            |s: &mut Sampler| Pose::new(s.range(0.0, 20.0), s.range(0.0, 20.0), s.range(-3.1, 3.1));
        resample(
            &tight,
            &w,
            &Binning::new(&tight, &w, &kld.bin),
            &mut out,
            &mut vec![],
            (100, 5000),
            &kld,
            1.0,
            &mut anywhere,
            &mut s,
        );
        assert_eq!(
            out.len(),
            5000,
            "random everywhere fills every bin there is"
        );
    }

    #[test]
    fn the_alias_table_draws_by_weight() {
        let w = [0.5, 0.0, 0.2, 0.3];
        let a = Alias::new(&w);
        let mut s = Sampler::new(9);
        let mut counts = [0usize; 4];
        for _ in 0..100_000 {
            counts[a.draw(&mut s)] += 1;
        }
        for (c, w) in counts.iter().zip(w) {
            assert!((*c as f64 / 100_000.0 - w).abs() < 0.01, "{counts:?}");
        }
    }

    #[test]
    fn copies_follow_the_weights() {
        let ps = [Pose::new(0.0, 0.0, 0.0), Pose::new(5.0, 0.0, 0.0)];
        let mut s = Sampler::new(4);
        let mut out = Vec::new();
        let mut never = |_: &mut Sampler| -> Pose { unreachable!() };
        resample(
            &ps,
            &[0.9, 0.1],
            &Binning::new(&ps, &[0.9, 0.1], &Kld::default().bin),
            &mut out,
            &mut vec![],
            (2000, 2000),
            &Kld::default(),
            0.0,
            &mut never,
            &mut s,
        );
        let far = out.iter().filter(|p| p.x > 1.0).count();
        assert!((150..250).contains(&far), "{far}");
    }
}
