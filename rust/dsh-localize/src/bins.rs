//! The particles' KLD bins ((x, y, theta) cells; AMCL's 0.5 m x 0.5 m x 10 degrees), found
//! once per update: resampling counts the bins its draws occupy (a copy is in its source's
//! bin), and the estimate starts from the heaviest, with each bin's weighted sums.
//!
//! The bins are numbered through an open-addressed table of packed keys kept between updates
//! (a `HashMap` built afresh, hashing with SipHash, cost several times more).

use dsh_sim::Pose;

use crate::wide;

/// 1.5 * 2^52 (see `fastmath::round`).
const ROUND: f64 = 6_755_399_441_055_744.0;

/// `floor(v)` for `|v| < 2^51`, as the low bits of an integer, with no branch or conversion
/// (so in a loop that vectorizes).
#[inline(always)]
fn floor_bits(v: f64) -> u64 {
    let t = v + ROUND;
    let r = t - ROUND;
    let bits = t.to_bits().wrapping_sub(ROUND.to_bits());
    bits.wrapping_sub((r > v) as u64)
}

/// The bin holding `p`, packed (21 bits a coordinate).
#[inline(always)]
pub(crate) fn key(p: &Pose, size: &[f64; 3]) -> u64 {
    let q = |v: f64, s: f64| floor_bits(v / s) & 0x1F_FFFF;
    q(p.x, size[0]) | q(p.y, size[1]) << 21 | q(p.theta, size[2]) << 42
}

/// No key: keys have 63 bits.
const EMPTY: u64 = u64::MAX;

/// The bins a weighted particle set occupies.
#[derive(Default)]
pub(crate) struct Binning {
    /// Each particle's bin, numbered 0.. in order of first appearance.
    pub of: Vec<u32>,
    /// Each bin's key, and its weight and weighted sums of x, y and the headings' sine and
    /// cosine (each summed in the particles' order).
    pub keys: Vec<u64>,
    pub sums: Vec<[f64; 5]>,
    /// Keys and bin numbers, open-addressed (linear probing), at least twice as large as
    /// the particle set; and the slots in use.
    slots: Vec<(u64, u32)>,
    used: Vec<u32>,
    /// Each particle's key, while they are numbered.
    particle_keys: Vec<u64>,
}

impl Binning {
    /// The bins of `particles`, weighed by `weights`; `trig` holds each particle's heading's
    /// sine and cosine.
    #[cfg(test)]
    pub fn new(
        particles: &[Pose],
        weights: &[f64],
        trig: &[(f64, f64)],
        size: &[f64; 3],
    ) -> Binning {
        let mut b = Binning::default();
        b.rebuild(particles, weights, trig, size);
        b
    }

    /// The bins of another particle set, reusing this one's memory.
    #[inline(always)]
    pub fn rebuild(
        &mut self,
        particles: &[Pose],
        weights: &[f64],
        trig: &[(f64, f64)],
        size: &[f64; 3],
    ) {
        // The keys first, a loop that vectorizes (compiled into `wide::run`'s copy).
        let mut keys = std::mem::take(&mut self.particle_keys);
        wide::map_into(&mut keys, particles, |p| key(p, size));
        self.number(particles, weights, trig, &keys);
        self.particle_keys = keys;
    }

    /// Numbers the bins of the particles with these keys and sums their weights: a scalar
    /// loop, compiled once (inlined into `wide::run`'s copy, it runs slower).
    #[inline(never)]
    fn number(&mut self, particles: &[Pose], weights: &[f64], trig: &[(f64, f64)], keys: &[u64]) {
        let capacity = (2 * particles.len()).next_power_of_two().max(64);
        if self.slots.len() != capacity {
            self.slots = vec![(EMPTY, 0); capacity];
        } else {
            for &s in &self.used {
                self.slots[s as usize].0 = EMPTY;
            }
        }
        self.used.clear();
        self.keys.clear();
        self.sums.clear();
        self.of.clear();
        let shift = 64 - capacity.trailing_zeros();
        for (((p, &w), &(s, c)), &k) in particles.iter().zip(weights).zip(trig).zip(keys) {
            let id = self.insert(k, shift);
            let sums = &mut self.sums[id as usize];
            for (sum, v) in sums.iter_mut().zip([w, w * p.x, w * p.y, w * s, w * c]) {
                *sum += v;
            }
            self.of.push(id);
        }
    }

    /// The number of the bin with key `k`, a new one if there is none yet.
    #[inline]
    fn insert(&mut self, k: u64, shift: u32) -> u32 {
        let mask = self.slots.len() - 1;
        let mut s = (k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> shift) as usize;
        loop {
            let (key, id) = self.slots[s];
            if key == k {
                return id;
            }
            if key == EMPTY {
                let id = self.keys.len() as u32;
                self.slots[s] = (k, id);
                self.used.push(s as u32);
                self.keys.push(k);
                self.sums.push([0.0; 5]);
                return id;
            }
            s = (s + 1) & mask;
        }
    }

    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn weight(&self, bin: u32) -> f64 {
        self.sums[bin as usize][0]
    }

    /// The bin with this key, if a particle is in it.
    pub fn find(&self, k: u64) -> Option<u32> {
        let mask = self.slots.len().checked_sub(1)?;
        let shift = 64 - self.slots.len().trailing_zeros();
        let mut s = (k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> shift) as usize;
        loop {
            match self.slots[s] {
                (key, id) if key == k => return Some(id),
                (EMPTY, _) => return None,
                _ => s = (s + 1) & mask,
            }
        }
    }

    /// The `n` heaviest bins, heaviest first (ties by key, so that no hash order shows).
    pub fn heaviest(&self, n: usize) -> Vec<u32> {
        let mut ids: Vec<u32> = (0..self.len() as u32).collect();
        ids.sort_unstable_by(|&a, &b| {
            (self.weight(b).total_cmp(&self.weight(a)))
                .then(self.keys[a as usize].cmp(&self.keys[b as usize]))
        });
        ids.truncate(n);
        ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn particles_in_one_cell_share_a_bin_and_its_weight() {
        let size = [0.5, 0.5, 10f64.to_radians()];
        let ps = [
            Pose::new(0.1, 0.1, 0.01),
            Pose::new(0.4, 0.2, 0.05),
            Pose::new(-0.1, 0.1, 0.01),
            Pose::new(0.1, 0.1, -0.01),
        ];
        let trig: Vec<_> = ps.iter().map(|p| p.theta.sin_cos()).collect();
        let mut b = Binning::new(&ps, &[0.4, 0.3, 0.2, 0.1], &trig, &size);
        assert_eq!(b.of, [0, 0, 1, 2]);
        assert!((b.weight(0) - 0.7).abs() < 1e-12);
        assert!((b.sums[0][1] - (0.4 * 0.1 + 0.3 * 0.4)).abs() < 1e-12);
        assert_eq!(b.heaviest(2), [0, 1]);
        assert_eq!(b.find(key(&Pose::new(0.3, 0.3, 0.1), &size)), Some(0));
        assert_eq!(b.find(key(&Pose::new(3.0, 0.3, 0.1), &size)), None);
        // Rebuilt for other particles, it forgets the first ones' bins.
        b.rebuild(&ps[2..], &[0.5, 0.5], &trig[2..], &size);
        assert_eq!((b.of.as_slice(), b.len()), ([0, 1].as_slice(), 2));
        assert_eq!(b.find(key(&ps[0], &size)), None);
        assert_eq!(b.find(key(&ps[3], &size)), Some(1));
    }

    #[test]
    fn keys_floor_each_coordinate() {
        let size = [0.5, 0.5, 0.25];
        let k = key(&Pose::new(-0.01, 1.0, -1.0), &size);
        assert_eq!(k & 0x1F_FFFF, 0x1F_FFFF, "floor(-0.02) = -1");
        assert_eq!(k >> 21 & 0x1F_FFFF, 2, "an exact multiple is its own bin");
        assert_eq!(k >> 42, 0x1F_FFFC, "floor(-4) = -4");
    }
}
