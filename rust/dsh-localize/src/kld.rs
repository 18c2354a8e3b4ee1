//! Resampling with an adaptive particle count: KLD sampling (Fox, "Adapting the sample size in
//! particle filters through KLD-sampling", IJRR 2003; Probabilistic Robotics table 8.4), with
//! augmented MCL's random particles mixed in.

use std::collections::HashSet;

use dsh_sim::Pose;

use crate::bins::{Binning, key};
use crate::config::Kld;
use crate::motion::Sampler;
use crate::{fastmath, wide};

/// Particles needed for `k` occupied bins so that the KL distance stays under `epsilon` with
/// the confidence whose normal quantile is `z` (the Wilson-Hilferty approximation of the
/// chi-square quantile).
pub(crate) fn kld_bound(k: usize, epsilon: f64, z: f64) -> usize {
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
/// takes log n unpredictable branches. A draw takes one 64-bit random number: the column
/// from its high half, whether to keep it from its low half, with no branch.
#[derive(Default)]
struct Alias {
    /// Column i is kept (rather than its alias taken) with probability `shares[i]` (its
    /// share of a full column, once built).
    shares: Vec<f64>,
    alias: Vec<u32>,
    /// The small and large columns as the table is built: two stacks in one buffer, small
    /// from the front, large from the back.
    stacks: Vec<u32>,
}

impl Alias {
    /// A scalar loop mostly, compiled once (inlined into a larger function, it has the
    /// buffers' pointers reloaded at every step).
    #[inline(never)]
    fn build(&mut self, weights: &[f64]) {
        let n = weights.len();
        let total = fastmath::sum(weights);
        let scale = if total > 0.0 { n as f64 / total } else { 0.0 };
        if total > 0.0 {
            wide::map_into(&mut self.shares, weights, |w| w * scale);
        } else {
            self.shares.clear();
            self.shares.resize(n, 1.0);
        }
        self.alias.clear();
        self.alias.resize(n, 0);
        self.stacks.clear();
        self.stacks.resize(n, 0);
        let (shares, alias, stacks) = (
            &mut self.shares[..],
            &mut self.alias[..],
            &mut self.stacks[..],
        );
        for (i, a) in alias.iter_mut().enumerate() {
            *a = i as u32;
        }
        // Each column written to both stacks and counted in one: no branch.
        let (mut small, mut large) = (0, 0);
        for (i, &k) in shares.iter().enumerate() {
            let is_small = k < 1.0;
            stacks[small] = i as u32;
            stacks[n - 1 - large] = i as u32;
            small += is_small as usize;
            large += !is_small as usize;
        }
        // The top large column gives to the top small ones until it is small itself (its
        // share kept in a register meanwhile), then is the next small one.
        'fill: while large > 0 {
            let l = stacks[n - large];
            let mut share = shares[l as usize];
            loop {
                if small == 0 {
                    shares[l as usize] = share;
                    break 'fill;
                }
                small -= 1;
                let s = stacks[small] as usize;
                alias[s] = l;
                share -= 1.0 - shares[s];
                if share < 1.0 {
                    break;
                }
            }
            shares[l as usize] = share;
            large -= 1;
            stacks[small] = l;
            small += 1;
        }
        // What is left is full, up to rounding.
        for &i in stacks[..small].iter().chain(&stacks[n - large..]) {
            shares[i as usize] = 1.0;
        }
    }

    #[inline]
    fn draw(&self, s: &mut Sampler) -> usize {
        self.pick(s.bits())
    }

    /// The index 64 random bits draw.
    #[inline]
    fn pick(&self, bits: u64) -> usize {
        let i = (((bits >> 32) * self.shares.len() as u64) >> 32) as usize;
        let (share, alias) = (self.shares[i], self.alias[i] as usize);
        let u = (bits as u32) as f64 * (1.0 / (1u64 << 32) as f64);
        if u < share { i } else { alias }
    }
}

/// Resampling's buffers, kept between updates.
#[derive(Default)]
pub(crate) struct Resampler {
    alias: Alias,
    /// The particles' bins hit so far.
    seen: Vec<bool>,
}

impl Resampler {
    /// Draws a new particle set into `out`: each draw is a random particle (`random`) with
    /// probability `inject`, else a copy of a particle chosen by weight; draws stop when
    /// there are at least `min` and as many as the KLD bound asks for the bins hit so far,
    /// or `max`. `bins` are the particles' (a copy is in its source's bin).
    /// `weights` are normalized; `injected[i]` tells whether `out[i]` was drawn at random.
    /// Returns the number of bins the new set occupies.
    #[allow(clippy::too_many_arguments)]
    pub fn resample(
        &mut self,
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
        self.alias.build(weights);
        let alias = &self.alias;
        out.clear();
        injected.clear();
        // The bins hit so far: the particles' by number, others (random draws) by key.
        let seen = &mut self.seen;
        seen.clear();
        seen.resize(bins.len(), false);
        let mut others: HashSet<u64> = HashSet::new();
        let mut occupied = 0;
        // Never below `min`.
        let mut bound = min;
        if inject <= 0.0 && !particles.is_empty() {
            let occupied = copies(alias, particles, &bins.of, seen, out, (min, max), kld, s);
            injected.resize(out.len(), false);
            return occupied;
        }
        while out.len() < max.min(bound) {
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
}

/// `Resampler::resample` with nothing injected: copies only, drawn by `alias`, `of` the
/// particles' bins. Compiled alone, with the random stream and the output in registers (in a
/// larger function, they are stored and loaded again at every draw).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn copies(
    alias: &Alias,
    particles: &[Pose],
    of: &[u32],
    seen: &mut [bool],
    out: &mut Vec<Pose>,
    (min, max): (usize, usize),
    kld: &Kld,
    s: &mut Sampler,
) -> usize {
    let (mut rng, mut picks) = (s.clone(), std::mem::take(out));
    let (mut occupied, mut bound) = (0, min);
    // Two draws a round, from the sampler's two streams (the second unused if the first
    // was the last).
    'draws: loop {
        let (a, b) = rng.pair();
        for bits in [a, b] {
            if picks.len() >= max.min(bound) {
                break 'draws;
            }
            let i = alias.pick(bits);
            if !std::mem::replace(&mut seen[of[i] as usize], true) {
                occupied += 1;
                bound = kld_bound(occupied, kld.epsilon, kld.z).max(min);
            }
            picks.push(particles[i]);
        }
    }
    (*s, *out) = (rng, picks);
    occupied
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trig(ps: &[Pose]) -> Vec<(f64, f64)> {
        ps.iter().map(|p| p.theta.sin_cos()).collect()
    }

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
        Resampler::default().resample(
            &tight,
            &w,
            &Binning::new(&tight, &w, &trig(&tight), &kld.bin),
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
        Resampler::default().resample(
            &tight,
            &w,
            &Binning::new(&tight, &w, &trig(&tight), &kld.bin),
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
        let mut a = Alias::default();
        a.build(&w);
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
        Resampler::default().resample(
            &ps,
            &[0.9, 0.1],
            &Binning::new(&ps, &[0.9, 0.1], &trig(&ps), &Kld::default().bin),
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
