//! The particles' KLD bins ((x, y, theta) cells; AMCL's 0.5 m x 0.5 m x 10 degrees), found
//! once per update: resampling counts the bins its draws occupy (a copy is in its source's
//! bin), and the estimate starts from the heaviest.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use dsh_sim::Pose;

/// A multiplicative hash for packed bin keys (the default SipHash is several times slower,
/// and nothing here is adversarial).
#[derive(Default)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ *b as u64).wrapping_mul(0x100_0000_01B3);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (v ^ (v >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

pub type KeyMap<V> = HashMap<u64, V, BuildHasherDefault<KeyHasher>>;

/// `floor(v)` as an integer, without a call into libm.
fn floor(v: f64) -> i64 {
    let i = v as i64;
    if (i as f64) > v { i - 1 } else { i }
}

/// The bin holding `p`, packed (21 bits a coordinate).
pub fn key(p: &Pose, size: &[f64; 3]) -> u64 {
    let q = |v: f64, s: f64| (floor(v / s) & 0x1F_FFFF) as u64;
    q(p.x, size[0]) | q(p.y, size[1]) << 21 | q(p.theta, size[2]) << 42
}

/// The bins a weighted particle set occupies.
pub struct Binning {
    /// Each particle's bin, numbered 0.. in order of first appearance.
    pub of: Vec<u32>,
    /// Each bin's key and total weight.
    pub keys: Vec<u64>,
    pub weight: Vec<f64>,
    index: KeyMap<u32>,
}

impl Binning {
    pub fn new(particles: &[Pose], weights: &[f64], size: &[f64; 3]) -> Binning {
        let mut index: KeyMap<u32> =
            HashMap::with_capacity_and_hasher(particles.len().min(1 << 16), Default::default());
        let (mut of, mut keys, mut weight) = (Vec::with_capacity(particles.len()), vec![], vec![]);
        for (p, &w) in particles.iter().zip(weights) {
            let k = key(p, size);
            let next = keys.len() as u32;
            let id = *index.entry(k).or_insert(next);
            if id == next {
                keys.push(k);
                weight.push(0.0);
            }
            weight[id as usize] += w;
            of.push(id);
        }
        Binning {
            of,
            keys,
            weight,
            index,
        }
    }

    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// The bin with this key, if a particle is in it.
    pub fn find(&self, key: u64) -> Option<u32> {
        self.index.get(&key).copied()
    }

    /// The `n` heaviest bins, heaviest first (ties by key, so that no hash order shows).
    pub fn heaviest(&self, n: usize) -> Vec<u32> {
        let mut ids: Vec<u32> = (0..self.len() as u32).collect();
        ids.sort_unstable_by(|&a, &b| {
            let (a, b) = (a as usize, b as usize);
            (self.weight[b].total_cmp(&self.weight[a])).then(self.keys[a].cmp(&self.keys[b]))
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
        let b = Binning::new(&ps, &[0.4, 0.3, 0.2, 0.1], &size);
        assert_eq!(b.of, [0, 0, 1, 2]);
        assert!((b.weight[0] - 0.7).abs() < 1e-12);
        assert_eq!(b.heaviest(2), [0, 1]);
        assert_eq!(b.find(key(&Pose::new(0.3, 0.3, 0.1), &size)), Some(0));
        assert_eq!(b.find(key(&Pose::new(3.0, 0.3, 0.1), &size)), None);
    }
}
