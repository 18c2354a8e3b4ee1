//! Standard normal samples for the motion model, cheaper than the polar method's logarithm
//! and square root: the inverse distribution function tabulated at 4096 points and
//! interpolated, from 64 random bits (the tails beyond 3.5 sigma are cut). (glibc's `exp` and
//! `sin_cos` beat polynomial versions written here: measured, 3.8 against 5.7 ns.)

use std::sync::OnceLock;

const TABLE: usize = 4096;

/// The standard normal's inverse distribution function at `(i + 0.5) / TABLE`, and one more
/// entry so that interpolation never reads past the end.
fn quantiles() -> &'static [f64; TABLE + 1] {
    static Q: OnceLock<[f64; TABLE + 1]> = OnceLock::new();
    Q.get_or_init(|| {
        let mut q = [0.0; TABLE + 1];
        for (i, v) in q.iter_mut().enumerate() {
            *v = inverse_normal(((i.min(TABLE - 1)) as f64 + 0.5) / TABLE as f64);
        }
        q
    })
}

/// A standard normal sample from 64 uniform bits: the tabulated inverse distribution
/// function, interpolated between the two nearest tabulated points (with no branch: the two
/// halves of the end cells keep the end values).
#[inline]
pub fn normal(bits: u64) -> f64 {
    let q = quantiles();
    // Position in the table, in cells, less the half cell of the first tabulated point.
    // (Signed conversions: one instruction each, where unsigned ones take several.)
    let x = (bits >> 11) as i64 as f64 * (TABLE as f64 / (1u64 << 53) as f64) - 0.5;
    let j = x.max(0.0) as i64;
    let f = (x - j as f64).clamp(0.0, 1.0);
    let j = (j as usize).min(TABLE - 1);
    let (lo, hi) = (q[j], q[j + 1]);
    lo + (hi - lo) * f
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
        let xs: Vec<f64> = (0..200_000).map(|_| normal(r.next_u64())).collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let within = xs.iter().filter(|x| x.abs() < 1.0).count() as f64 / n;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        assert!((within - 0.6827).abs() < 0.005, "{within}");
        assert!((inverse_normal(0.975) - 1.959_964).abs() < 1e-6);
    }
}
