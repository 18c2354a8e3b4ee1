//! The update's AVX2 code, taken where the CPU has it (wheels are built for any x86-64,
//! whose vectors, SSE2's, hold two f64 or four f32): measured on `dsh bench localize`'s
//! update, 223 -> 143 us with the laser, 94 -> 66 us with the sonar.
//!
//! - [`run`] compiles the update a second time for AVX2. The update's loops are written to
//!   vectorize (the headings' sines and cosines, the weights' exponentials, the sensor
//!   models' placements of beams and discs, the estimate's window sums), and with AVX2 each
//!   of their instructions does twice the work. What `run` compiles for AVX2 is its closure
//!   and whatever that reaches through `#[inline(always)]` functions; anything else it
//!   calls is the one copy, as built. Both copies compute the same floats: Rust never fuses
//!   a multiply and an add by itself, and sums over particles are written in explicit lanes
//!   (`fastmath::sum`), not left to the vectors' width (tested: `filter`'s tests).
//! - The table lookups (the likelihood field's steps, the cone table's ranges, the beam
//!   table's rows) by AVX2's gathers (`gather_add`, `gather_pairs`, `gather_sum`,
//!   `sum_bytes`): eight lookups an instruction, where each scalar lookup takes several and
//!   the compiler does not gather by itself. The one explicit SIMD: an index is clamped to
//!   its table before each gather, so that no read leaves the table whatever the indices.

/// `f()`, compiled for AVX2 where the CPU has it (mark `f` `#[inline(always)]`).
#[allow(unsafe_code)]
#[inline(always)]
pub(crate) fn run<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: `avx2` only lets the compiler use AVX2 instructions in it, and the CPU has
        // them (checked just above).
        return unsafe { avx2(f) };
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `out` set to `f` of each of `from`, in a plain loop: compiled into [`run`]'s copy, where
/// `extend` and `collect` would call code compiled once, for SSE2.
#[inline(always)]
pub(crate) fn map_into<T, U: Copy + Default>(out: &mut Vec<U>, from: &[T], f: impl Fn(&T) -> U) {
    // Every item is written below: only a new length needs filling first.
    out.resize(from.len(), U::default());
    for (o, x) in out.iter_mut().zip(from) {
        *o = f(x);
    }
}

/// Whether the CPU has AVX2 (checked once, then read from a cache).
#[inline(always)]
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

/// `out[i] = table[index[i]] + plus[i]` (wrapping), over the slices' common length: through
/// AVX2's gathers where the CPU has them (eight lookups an instruction, where each scalar
/// lookup takes several). Every index must be within the table: the plain loop panics on
/// one that is not, the gathers clamp it (so that no read leaves the table).
#[allow(unsafe_code)]
pub(crate) fn gather_add(table: &[u32], index: &[u32], plus: &[u32], out: &mut [u32]) {
    #[cfg(target_arch = "x86_64")]
    if table.len() <= i32::MAX as usize && has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { x86::gather_add(table, index, plus, out) };
    }
    gather_add_plain(table, index, plus, out);
}

fn gather_add_plain(table: &[u32], index: &[u32], plus: &[u32], out: &mut [u32]) {
    for ((o, &k), &p) in out.iter_mut().zip(index).zip(plus) {
        *o = table[k as usize].wrapping_add(p);
    }
}

/// Each `at[i]` replaced by `table[at[i]] | table[at[i] + 1] << 16`: as `gather_add` (both
/// within the table), four bytes a lookup.
#[allow(unsafe_code)]
pub(crate) fn gather_pairs(table: &[u16], at: &mut [u32]) {
    #[cfg(target_arch = "x86_64")]
    if table.len() <= i32::MAX as usize && has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { x86::gather_pairs(table, at) };
    }
    gather_pairs_plain(table, at);
}

fn gather_pairs_plain(table: &[u16], at: &mut [u32]) {
    for a in at {
        let pair = &table[*a as usize..*a as usize + 2];
        *a = pair[0] as u32 | (pair[1] as u32) << 16;
    }
}

/// `sums[i] += table[index[i]]`: as `gather_add`.
#[allow(unsafe_code)]
pub(crate) fn gather_sum(table: &[f32], index: &[u32], sums: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if table.len() <= i32::MAX as usize && has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { x86::gather_sum(table, index, sums) };
    }
    gather_sum_plain(table, index, sums);
}

fn gather_sum_plain(table: &[f32], index: &[u32], sums: &mut [f32]) {
    for (s, &k) in sums.iter_mut().zip(index) {
        *s += table[k as usize];
    }
}

/// The sum of `table[index[i]]`: as `gather_add`, four bytes a lookup (the low one kept), so
/// the table must have three bytes of padding after the entries indexed (the gathers clamp
/// an index to `table.len() - 4`).
#[allow(unsafe_code)]
pub(crate) fn sum_bytes(table: &[u8], index: &[u32]) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if table.len() <= i32::MAX as usize && has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { x86::sum_bytes(table, index) };
    }
    sum_bytes_plain(table, index)
}

fn sum_bytes_plain(table: &[u8], index: &[u32]) -> u32 {
    index.iter().map(|&k| table[k as usize] as u32).sum()
}

/// The gathers. Every index is clamped to its table before it is used (so a lookup never
/// leaves the table, whatever the indices), and every vector load and store is of eight
/// items below the shortest slice's length; the rest is done as the plain code does.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    use std::arch::x86_64::*;

    /// The number of items the slices have in common, and the eight-item blocks of it.
    fn blocks(lengths: &[usize]) -> (usize, usize) {
        let n = lengths.iter().copied().min().unwrap_or(0);
        (n, n / 8)
    }

    #[target_feature(enable = "avx2")]
    pub fn gather_add(table: &[u32], index: &[u32], plus: &[u32], out: &mut [u32]) {
        let (n, blocks) = blocks(&[index.len(), plus.len(), out.len()]);
        let last = _mm256_set1_epi32((table.len() - 1) as i32);
        for b in 0..blocks {
            let at = 8 * b;
            // SAFETY: `at + 8 <= n`, within each slice; the gather's indices are at most
            // `table.len() - 1` (unsigned minimum), and `table.len() <= i32::MAX`, so they
            // are non-negative as i32 and every element read is in the table.
            unsafe {
                let k = _mm256_loadu_si256(index.as_ptr().add(at).cast());
                let k = _mm256_min_epu32(k, last);
                let v = _mm256_i32gather_epi32::<4>(table.as_ptr().cast(), k);
                let p = _mm256_loadu_si256(plus.as_ptr().add(at).cast());
                _mm256_storeu_si256(out.as_mut_ptr().add(at).cast(), _mm256_add_epi32(v, p));
            }
        }
        let rest = 8 * blocks..n;
        super::gather_add_plain(
            table,
            &index[rest.clone()],
            &plus[rest.clone()],
            &mut out[rest],
        );
    }

    #[target_feature(enable = "avx2")]
    pub fn gather_pairs(table: &[u16], at: &mut [u32]) {
        let blocks = at.len() / 8;
        let last = _mm256_set1_epi32((table.len() - 2) as i32);
        for b in 0..blocks {
            // SAFETY: as in `gather_add`; each index is at most `table.len() - 2`, so the
            // four bytes read at twice it (two u16) are in the table.
            unsafe {
                let p = at.as_mut_ptr().add(8 * b).cast();
                let k = _mm256_min_epu32(_mm256_loadu_si256(p), last);
                let v = _mm256_i32gather_epi32::<2>(table.as_ptr().cast(), k);
                _mm256_storeu_si256(p, v);
            }
        }
        super::gather_pairs_plain(table, &mut at[8 * blocks..]);
    }

    #[target_feature(enable = "avx2")]
    pub fn sum_bytes(table: &[u8], index: &[u32]) -> u32 {
        let blocks = index.len() / 8;
        let last = _mm256_set1_epi32((table.len() - 4) as i32);
        let mut sum = _mm256_setzero_si256();
        for b in 0..blocks {
            // SAFETY: as in `gather_add`; each index is at most `table.len() - 4`, so the
            // four bytes read at it are in the table.
            unsafe {
                let k = _mm256_loadu_si256(index.as_ptr().add(8 * b).cast());
                let k = _mm256_min_epu32(k, last);
                let v = _mm256_i32gather_epi32::<1>(table.as_ptr().cast(), k);
                sum = _mm256_add_epi32(sum, _mm256_and_si256(v, _mm256_set1_epi32(0xFF)));
            }
        }
        let mut lanes = [0u32; 8];
        // SAFETY: `lanes` holds eight u32.
        unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast(), sum) };
        lanes.iter().sum::<u32>() + super::sum_bytes_plain(table, &index[8 * blocks..])
    }

    #[target_feature(enable = "avx2")]
    pub fn gather_sum(table: &[f32], index: &[u32], sums: &mut [f32]) {
        let (n, blocks) = blocks(&[index.len(), sums.len()]);
        let last = _mm256_set1_epi32((table.len() - 1) as i32);
        for b in 0..blocks {
            let at = 8 * b;
            // SAFETY: as in `gather_add`.
            unsafe {
                let k = _mm256_loadu_si256(index.as_ptr().add(at).cast());
                let k = _mm256_min_epu32(k, last);
                let v = _mm256_i32gather_ps::<4>(table.as_ptr(), k);
                let s = _mm256_loadu_ps(sums.as_ptr().add(at));
                _mm256_storeu_ps(sums.as_mut_ptr().add(at), _mm256_add_ps(s, v));
            }
        }
        let rest = 8 * blocks..n;
        super::gather_sum_plain(table, &index[rest.clone()], &mut sums[rest]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gathers_read_what_plain_lookups_read() {
        let mut r = dsh_sim::rng::Rng::new(11);
        let table: Vec<u32> = (0..1000).map(|_| r.next_u64() as u32).collect();
        let halves: Vec<u16> = (0..1000).map(|_| r.next_u64() as u16).collect();
        let floats: Vec<f32> = (0..1000).map(|_| r.next_f64() as f32).collect();
        let bytes: Vec<u8> = (0..1000).map(|_| r.next_u64() as u8).collect();
        // A length that is not a multiple of eight.
        let index: Vec<u32> = (0..1003).map(|_| (r.next_u64() % 997) as u32).collect();
        let plus: Vec<u32> = (0..1003).map(|_| r.next_u64() as u32).collect();
        let (mut a, mut b) = (vec![0; 1003], vec![0; 1003]);
        gather_add(&table, &index, &plus, &mut a);
        gather_add_plain(&table, &index, &plus, &mut b);
        assert_eq!(a, b);
        assert_eq!(a[0], table[index[0] as usize].wrapping_add(plus[0]));
        let (mut a, mut b) = (index.clone(), index.clone());
        gather_pairs(&halves, &mut a);
        gather_pairs_plain(&halves, &mut b);
        assert_eq!(a, b);
        let j = index[5] as usize;
        assert_eq!(a[5], halves[j] as u32 | (halves[j + 1] as u32) << 16);
        let (mut a, mut b) = (vec![1.0; 1003], vec![1.0; 1003]);
        gather_sum(&floats, &index, &mut a);
        gather_sum_plain(&floats, &index, &mut b);
        assert_eq!(a, b);
        let sum: u32 = index.iter().map(|&k| bytes[k as usize] as u32).sum();
        let sums = (sum_bytes(&bytes, &index), sum_bytes_plain(&bytes, &index));
        assert_eq!(sums, (sum, sum));
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_gathers_never_read_past_the_table() {
        if !has_avx2() {
            return;
        }
        let table: Vec<u32> = (0..20).collect();
        let far = [5, 19, 20, 1_000_000, u32::MAX, 0, 3, 7];
        let mut out = [0; 8];
        gather_add(&table, &far, &[0; 8], &mut out);
        assert_eq!(out, [5, 19, 19, 19, 19, 0, 3, 7]);
        let bytes = [1u8, 2, 3, 4, 5, 6, 7, 8, 9, 10];
        // The last index a four-byte read may take is 6.
        assert_eq!(sum_bytes(&bytes, &[9, 9, 9, 9, 9, 9, 9, u32::MAX]), 8 * 7);
    }
}
