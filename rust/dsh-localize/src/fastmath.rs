//! Cheap math for the filter's per-particle loops.
//!
//! - `sin_cos` and `exp`: fdlibm's kernels (within an epsilon of libm's), written without
//!   branches or calls so that a loop over the particles vectorizes (two lanes of SSE2), where
//!   a loop calling libm makes a call per particle: measured, a thousand headings' sines and
//!   cosines in 3.7 us against 7.1, a thousand exponentials in 2.5 us against 3.5.
//! - `normal`: standard normal samples for the motion model, cheaper than the polar method's
//!   logarithm and square root: the inverse distribution function tabulated at 4096 points
//!   and interpolated, from 32 random bits (the tails beyond 3.67 sigma are cut).

use std::sync::OnceLock;

/// Cells of the tabulated inverse distribution function (12 bits of a sample's 32).
const TABLE: usize = 4096;

/// Standard normal samples from 32 uniform bits each: the inverse distribution function
/// tabulated at the cells' ends and interpolated, the top 12 bits picking the cell and the
/// other 20 the place in it (finer than the interpolation is exact), with no branch or
/// conversion to an integer. The tails are cut where the end cells' middles are (3.67 sigma).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Normal {
    ends: &'static [f64; TABLE + 1],
}

impl Normal {
    pub fn new() -> Normal {
        static ENDS: OnceLock<[f64; TABLE + 1]> = OnceLock::new();
        let ends = ENDS.get_or_init(|| {
            let mut q = [0.0; TABLE + 1];
            for (i, v) in q.iter_mut().enumerate() {
                let p = (i as f64).clamp(0.5, TABLE as f64 - 0.5) / TABLE as f64;
                *v = inverse_normal(p);
            }
            q
        });
        Normal { ends }
    }

    #[inline]
    pub fn sample(&self, bits: u32) -> f64 {
        let j = (bits >> 20) as usize;
        let f = (bits & 0xF_FFFF) as i32 as f64 * (1.0 / (1 << 20) as f64);
        let (lo, hi) = (self.ends[j], self.ends[j + 1]);
        lo + (hi - lo) * f
    }
}

/// `a` in (-pi, pi], as `normalize_angle` gives it (to a rounding), for `|a| < 3 pi`, with no
/// branch (and so in a loop that vectorizes); beyond, a value out of that range.
#[inline(always)]
pub(crate) fn wrap_near(a: f64) -> f64 {
    use std::f64::consts::PI;
    let tau = 2.0 * PI;
    if a > PI {
        a - tau
    } else if a <= -PI {
        a + tau
    } else {
        a
    }
}

/// `normalize_angle(a)`, for the rare angle out of the branch-free paths' range: cold and
/// never inlined, because inlined, its `fmod` (a float remainder, which the compiler takes
/// for plain arithmetic) is hoisted out of the branch and run for every particle.
#[cold]
#[inline(never)]
pub(crate) fn normalize_far(a: f64) -> f64 {
    dsh_sim::geometry::normalize_angle(a)
}

/// 1.5 * 2^52: adding it to an f64 of magnitude below 2^51 rounds it to an integer held in
/// the low bits of the sum's mantissa (no float-to-integer conversion, which SSE2 has only
/// to 32 bits).
const ROUND: f64 = 6_755_399_441_055_744.0;

/// `x` rounded to the nearest integer (`|x| < 2^51`), as a float and as the low bits of an
/// integer.
#[inline(always)]
fn round(x: f64) -> (f64, u64) {
    let t = x + ROUND;
    (t - ROUND, t.to_bits().wrapping_sub(ROUND.to_bits()))
}

/// Beyond this, `sin_cos` leaves the reduction to libm (headings are within a few pi).
const SIN_COS_LIMIT: f64 = 1e5;

/// `(sin x, cos x)`, within an ulp of libm's for `|x| <= SIN_COS_LIMIT` (garbage beyond:
/// `sin_cos_fix` puts it right). fdlibm's reduction by pi/2 in three parts and its kernels
/// on [-pi/4, pi/4], the quadrant applied by swapping and sign bits.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    const PIO2_1: f64 = 1.570_796_326_734_125_6; // the first 33 bits of pi/2
    const PIO2_2: f64 = 6.077_100_506_303_966e-11; // the next 33 bits
    const PIO2_3: f64 = 2.022_266_248_711_166_5e-21; // the next
    const S: [f64; 6] = [
        -1.666_666_666_666_663_2e-1,
        8.333_333_333_322_49e-3,
        -1.984_126_982_985_795e-4,
        2.755_731_370_707_007e-6,
        -2.505_076_025_340_686_3e-8,
        1.589_690_995_211_55e-10,
    ];
    const C: [f64; 6] = [
        4.166_666_666_666_66e-2,
        -1.388_888_888_887_411e-3,
        2.480_158_728_947_673e-5,
        -2.755_731_435_139_066_3e-7,
        2.087_572_321_298_175e-9,
        -1.135_964_755_778_819_5e-11,
    ];
    let (k, q) = round(x * std::f64::consts::FRAC_2_PI);
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let poly_s = S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])));
    let s = r + z * r * (S[0] + z * poly_s);
    let poly_c = z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * poly_c);
    // Quadrant q: (s, c), (c, -s), (-s, -c), (-c, s).
    let swap = 0u64.wrapping_sub(q & 1);
    let (s, c) = (s.to_bits(), c.to_bits());
    let sin = (c & swap) | (s & !swap);
    let cos = (s & swap) | (c & !swap);
    let sin = sin ^ ((q & 2) << 62);
    let cos = cos ^ ((q.wrapping_add(1) & 2) << 62); // q is any u64 beyond the range
    (f64::from_bits(sin), f64::from_bits(cos))
}

/// Whether `sin_cos(a)` is right (`a` finite and within its range).
#[inline]
pub(crate) fn sin_cos_covers(a: f64) -> bool {
    a.abs() <= SIN_COS_LIMIT
}

/// Recomputes with libm the entries of `out` (`sin_cos` of `angles`) whose angle is beyond
/// `sin_cos`'s range: a pass apart, so that the loop filling `out` has no branch.
pub(crate) fn sin_cos_fix(angles: impl Iterator<Item = f64>, out: &mut [(f64, f64)]) {
    for (a, o) in angles.zip(out) {
        if !sin_cos_covers(a) {
            *o = a.sin_cos();
        }
    }
}

/// `e^x` within an ulp of libm's, 0 below -708 (where libm's is below 4e-308) and infinite
/// above 709 (libm's: above 709.78). fdlibm's: `x = k ln 2 + r`, a rational approximation of `e^r` on
/// [-ln 2 / 2, ln 2 / 2], scaled by `2^k` through the exponent bits.
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const P: [f64; 5] = [
        1.666_666_666_666_660_2e-1,
        -2.777_777_777_701_559_3e-3,
        6.613_756_321_437_934e-5,
        -1.653_390_220_546_525_2e-6,
        4.138_136_797_057_238_5e-8,
    ];
    let xc = x.clamp(-708.0, 709.0);
    let (k, bits) = round(xc * std::f64::consts::LOG2_E);
    let hi = xc - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let z = r * r;
    let c = r - z * (P[0] + z * (P[1] + z * (P[2] + z * (P[3] + z * P[4]))));
    let y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    let e = (y * f64::from_bits(bits.wrapping_add(1023) << 52)).to_bits();
    // The ends as masks (a branch or a select here is made a branch, which does not
    // vectorize); NaN stays NaN.
    let mask = |b: bool| 0u64.wrapping_sub(b as u64);
    let (low, high) = (mask(x < -708.0), mask(x > 709.0));
    f64::from_bits((e & !low & !high) | (f64::INFINITY.to_bits() & high))
}

/// `v` if `keep`, else 0, through a bit mask: a select between floats is often made a
/// branch, which stops a loop from vectorizing (or mispredicts).
#[inline(always)]
pub(crate) fn masked(v: f64, keep: bool) -> f64 {
    f64::from_bits(v.to_bits() & 0u64.wrapping_sub(keep as u64))
}

/// The sum of `xs`, in four running sums (a loop that vectorizes, where one running sum is a
/// chain of additions, each waiting for the last).
#[inline(always)]
pub(crate) fn sum(xs: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let mut quads = xs.chunks_exact(4);
    for q in &mut quads {
        for (l, x) in lanes.iter_mut().zip(q) {
            *l += x;
        }
    }
    let rest: f64 = quads.remainder().iter().sum();
    (lanes[0] + lanes[2]) + (lanes[1] + lanes[3]) + rest
}

/// The sum of `xs` and the sum of their squares, in four running sums each.
#[inline(always)]
pub(crate) fn sum_and_squares(xs: &[f64]) -> (f64, f64) {
    let (mut lanes, mut squares) = ([0.0; 4], [0.0; 4]);
    let mut quads = xs.chunks_exact(4);
    for q in &mut quads {
        for ((l, s), x) in lanes.iter_mut().zip(&mut squares).zip(q) {
            *l += x;
            *s += x * x;
        }
    }
    let rest = quads.remainder();
    let total = (lanes[0] + lanes[2]) + (lanes[1] + lanes[3]) + rest.iter().sum::<f64>();
    let squares = (squares[0] + squares[2])
        + (squares[1] + squares[3])
        + rest.iter().map(|x| x * x).sum::<f64>();
    (total, squares)
}

/// Acklam's rational approximation of the standard normal's inverse distribution function
/// (relative error below 1.2e-9), for 0 < p < 1.
fn inverse_normal(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_samples_have_the_moments_of_a_standard_normal() {
        let mut r = dsh_sim::rng::Rng::new(3);
        let normal = Normal::new();
        let xs: Vec<f64> = (0..200_000)
            .map(|_| normal.sample(r.next_u64() as u32))
            .collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let within = xs.iter().filter(|x| x.abs() < 1.0).count() as f64 / n;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        assert!((within - 0.6827).abs() < 0.005, "{within}");
        let extremes = [0, u32::MAX].map(|b| normal.sample(b));
        assert!((extremes[0] + 3.668).abs() < 0.001 && (extremes[1] - 3.668).abs() < 0.001);
        assert!((inverse_normal(0.975) - 1.959_964).abs() < 1e-6);
    }

    /// How many units in the last place `a` is from `b`.
    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (b.abs().max(f64::MIN_POSITIVE) * f64::EPSILON)
    }

    #[test]
    fn sin_cos_is_libms_to_an_ulp_and_libms_beyond_its_range() {
        let mut r = dsh_sim::rng::Rng::new(5);
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = match i % 3 {
                0 => r.uniform(-std::f64::consts::PI, std::f64::consts::PI),
                1 => r.uniform(-30.0, 30.0),
                _ => r.uniform(-1e-3, 1e-3),
            };
            let ((s, c), (ls, lc)) = (sin_cos(x), x.sin_cos());
            // Relative to 1 near the zeros, where both are a rounding away from 0.
            worst = worst.max(ulps(s, ls).min((s - ls).abs() / f64::EPSILON));
            worst = worst.max(ulps(c, lc).min((c - lc).abs() / f64::EPSILON));
        }
        assert!(worst <= 1.0, "{worst} ulps");
        for x in [
            0.0,
            -0.0,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            -3.0,
        ] {
            let ((s, c), (ls, lc)) = (sin_cos(x), x.sin_cos());
            assert!(
                (s - ls).abs() <= f64::EPSILON && (c - lc).abs() <= f64::EPSILON,
                "{x}"
            );
        }
        let far = [1e7, f64::NAN, 0.5];
        let mut out: Vec<(f64, f64)> = far.iter().map(|&a| sin_cos(a)).collect();
        sin_cos_fix(far.iter().copied(), &mut out);
        assert_eq!(out[0], 1e7f64.sin_cos());
        assert!(out[1].0.is_nan() && out[2] == sin_cos(0.5));
    }

    #[test]
    fn exp_is_libms_to_an_ulp_and_saturates_as_it_does() {
        let mut r = dsh_sim::rng::Rng::new(6);
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = match i % 3 {
                0 => r.uniform(-700.0, 700.0),
                1 => r.uniform(-5.0, 0.0),
                _ => r.uniform(-1e-6, 1e-6),
            };
            worst = worst.max(ulps(exp(x), x.exp()));
        }
        assert!(worst <= 1.0, "{worst} ulps");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-750.0), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
    }
}
