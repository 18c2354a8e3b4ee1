//! Schemas by name: the maps every `wake`, `stimulus` and `state_of` looks a name up in.
//!
//! std's SipHash guards a map against keys chosen to collide, which costs more than the rest of
//! such a lookup; a pool's names are its own schemas', so a plain multiply-rotate hash (after
//! rustc's FxHasher for its own tables) serves.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::trace::Name;

/// A schema's id by its name.
pub(crate) type ByName = HashMap<Name, usize, BuildHasherDefault<NameHasher>>;

/// FxHash: each word rotated in and multiplied by a constant of mixed bits.
#[derive(Default)]
pub(crate) struct NameHasher(u64);

const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl NameHasher {
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(SEED);
    }
}

impl Hasher for NameHasher {
    fn write(&mut self, bytes: &[u8]) {
        let mut words = bytes.chunks_exact(8);
        for w in &mut words {
            self.add(u64::from_le_bytes(w.try_into().expect("8 bytes")));
        }
        let rest = words.remainder();
        if !rest.is_empty() {
            let mut last = [0u8; 8];
            last[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(last));
        }
    }

    fn write_u8(&mut self, byte: u8) {
        self.add(u64::from(byte));
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_differ_hash_apart_and_are_found() {
        let names = [
            "gotopoint",
            "gotopoin",
            "advance",
            "followwall",
            "stop",
            "a",
            "b",
            "",
        ];
        let hash = |s: &str| {
            let mut h = NameHasher::default();
            h.write(s.as_bytes());
            h.write_u8(0xff); // as str's Hash ends a string
            h.finish()
        };
        let hashes: std::collections::HashSet<u64> = names.iter().map(|n| hash(n)).collect();
        assert_eq!(hashes.len(), names.len());
        let map: ByName = names
            .iter()
            .enumerate()
            .map(|(i, n)| (Name::from(*n), i))
            .collect();
        for (i, n) in names.iter().enumerate() {
            assert_eq!(map.get(*n), Some(&i));
        }
        assert_eq!(map.get("gotopoint2"), None);
    }
}
