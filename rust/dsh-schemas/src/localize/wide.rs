//! The update compiled a second time, for AVX2, and that copy taken where the CPU has it.
//!
//! Wheels are built for any x86-64, whose vectors (SSE2) hold two f64 or four f32. The
//! update's loops are written to vectorize (the headings' sines and cosines, the weights'
//! exponentials, the sensor models' placements of beams and discs), and with AVX2 each of
//! their instructions does twice the work: measured on `dsh bench localize`'s update, 224 ->
//! 176 us with the laser, 96 -> 89 us with the sonar (whose lookups are scalar either way).
//!
//! What [`run`] compiles for AVX2 is its closure and whatever that reaches through
//! `#[inline(always)]` functions (the update's loops are); anything else it calls is the one
//! copy, as built. Both copies compute the same floats: Rust never fuses a multiply and an add
//! by itself, and sums over particles are written in explicit lanes (`fastmath::sum`), not
//! left to the vectors' width (tested: `filter`'s tests).

/// `f()`, compiled for AVX2 where the CPU has it (mark `f` `#[inline(always)]`).
#[allow(unsafe_code)]
#[inline(always)]
pub fn run<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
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
pub fn map_into<T, U: Copy + Default>(out: &mut Vec<U>, from: &[T], f: impl Fn(&T) -> U) {
    out.clear();
    out.resize(from.len(), U::default());
    for (o, x) in out.iter_mut().zip(from) {
        *o = f(x);
    }
}
