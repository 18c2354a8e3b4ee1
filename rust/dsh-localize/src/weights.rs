//! Importance weights: the measurement fit that augmented MCL averages, and the new weights,
//! tempered when the likelihood is too sharp for the particle set.

use crate::fastmath::{self, sum};
use crate::wide;

/// The mean over particles of their per-beam geometric-mean likelihood (relative to a perfect
/// reading, so in (0, 1]), leaving out the particles drawn at random in the last resampling:
/// they are candidates, and counting their fit would keep injecting more. The per-beam mean
/// stays in a usable range whatever the number of beams (the product of 181 likelihoods
/// does not). `scratch` is any buffer, reused.
#[inline(always)]
pub(crate) fn tracked_fit(
    log_likelihood: &[f64],
    injected: &[bool],
    beams: usize,
    scratch: &mut Vec<f64>,
) -> f64 {
    let per_beam = 1.0 / beams.max(1) as f64;
    wide::map_into(scratch, log_likelihood, |l| fastmath::exp(l * per_beam));
    let count = injected.iter().filter(|&&fresh| !fresh).count();
    if count == 0 {
        return sum(scratch) / log_likelihood.len().max(1) as f64;
    }
    for (e, &fresh) in scratch.iter_mut().zip(injected) {
        *e = fastmath::masked(*e, !fresh);
    }
    sum(scratch) / count as f64
}

/// Multiplies `weights` by the likelihood and normalizes them; when that would leave fewer
/// than `min_effective * n` effective particles (`1 / sum w^2`), the likelihood is raised to
/// the power in (0, 1) that leaves about that many (within 3%, or the power within 1/256;
/// found by regula falsi, Illinois variant, tried first at `guess`, the last update's power:
/// two or three tries then, five or six from nothing). Returns the power. `scratch` is any
/// buffer, reused.
///
/// With equal weights (a flat prior, as after every resampling) the effective count falls
/// as the power rises, so `guess` is tried before the full likelihood: within 3% of the
/// count asked for, it is taken with no other try (even where the full likelihood would
/// leave a little more, up to those 3%).
#[inline(always)]
pub(crate) fn update(
    weights: &mut [f64],
    log_likelihood: &[f64],
    min_effective: f64,
    guess: f64,
    scratch: &mut Vec<f64>,
) -> f64 {
    if weights.is_empty() {
        return 1.0;
    }
    // Equal weights are a constant prior, which cancels.
    let equal = weights.iter().all(|&w| w == weights[0]);
    let prior = if equal {
        Prior::Flat(max(log_likelihood))
    } else {
        Prior::Logs(weights.iter().map(|w| w.ln()).collect())
    };
    let target = (min_effective * weights.len() as f64).max(1.0);
    let mut t = Powers {
        prior,
        log_likelihood,
        scratch,
        held: None,
    };
    let mut g = |beta: f64| (t.effective(beta) / target).ln();
    // With equal weights, none is tempered away at power 0.
    let flat_g0 = (weights.len() as f64 / target).ln();
    let beta = if equal && flat_g0 > 0.0 && guess > 0.0 && guess < 1.0 {
        let g_guess = g(guess);
        if g_guess.abs() < 0.03 {
            guess
        } else if g_guess < 0.0 {
            falsi(&mut g, (0.0, flat_g0), (guess, g_guess))
        } else {
            match g(1.0) {
                g1 if g1 >= 0.0 => 1.0,
                g1 => falsi(&mut g, (guess, g_guess), (1.0, g1)),
            }
        }
    } else {
        match g(1.0) {
            g1 if g1 >= 0.0 => 1.0,
            g1 => {
                let g0 = if equal { flat_g0 } else { g(0.0) };
                let (mut lo, mut hi) = ((0.0, g0), (1.0, g1));
                if g0 > 0.0 && guess > 0.0 && guess < 1.0 {
                    match g(guess) {
                        g_guess if g_guess.abs() < 0.03 => (lo, hi) = ((guess, 0.0), (guess, 0.0)),
                        g_guess if g_guess > 0.0 => lo = (guess, g_guess),
                        g_guess => hi = (guess, g_guess),
                    }
                }
                if lo.0 == hi.0 {
                    lo.0
                } else if lo.1 > 0.0 {
                    falsi(&mut g, lo, hi)
                } else {
                    0.0
                }
            }
        }
    };
    t.normalize(beta, weights);
    beta
}

/// The power where `g` (the log of the effective count over the count asked for) is about 0,
/// between `lo` (power and `g` there, positive) and `hi` (negative): regula falsi, Illinois
/// variant; never fewer effective particles than asked for when it stops on the interval's
/// width.
fn falsi(
    g: &mut impl FnMut(f64) -> f64,
    (mut lo, mut g_lo): (f64, f64),
    (mut hi, mut g_hi): (f64, f64),
) -> f64 {
    let mut side = 0;
    let mut beta = lo;
    for _ in 0..20 {
        let b = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
        let g_b = g(b);
        if g_b.abs() < 0.03 {
            return b;
        }
        if hi - lo < 1.0 / 256.0 {
            return lo;
        }
        if g_b > 0.0 {
            (lo, g_lo) = (b, g_b);
            beta = lo;
            if side == 1 {
                g_hi /= 2.0;
            }
            side = 1;
        } else {
            (hi, g_hi) = (b, g_b);
            if side == -1 {
                g_lo /= 2.0;
            }
            side = -1;
        }
    }
    beta
}

/// The largest of `xs` (minus infinity for none).
fn max(xs: &[f64]) -> f64 {
    xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The log-weights before the update.
enum Prior {
    /// All equal: none, with the likelihood's largest log.
    Flat(f64),
    Logs(Vec<f64>),
}

impl Prior {
    /// Fills `out` with the weights `prior + beta * log_likelihood` (logs), shifted so that
    /// the largest is 1.
    #[inline(always)]
    fn weights(&self, log_likelihood: &[f64], beta: f64, out: &mut [f64]) {
        match self {
            // Rounding is monotonic: the largest product is the product of the largest.
            Prior::Flat(top) => {
                let top = beta * top;
                for (o, l) in out.iter_mut().zip(log_likelihood) {
                    *o = fastmath::exp(beta * l - top);
                }
            }
            Prior::Logs(prior) => {
                let logs = prior.iter().zip(log_likelihood).map(|(p, l)| p + beta * l);
                let top = logs.clone().fold(f64::NEG_INFINITY, f64::max);
                for (o, v) in out.iter_mut().zip(logs) {
                    *o = fastmath::exp(v - top);
                }
            }
        }
    }
}

/// The weights at one power after another, the last kept (the power found is mostly the
/// last tried: its weights are then not computed again).
struct Powers<'a> {
    prior: Prior,
    log_likelihood: &'a [f64],
    scratch: &'a mut Vec<f64>,
    /// The power whose weights `scratch` holds, and their sum.
    held: Option<(f64, f64)>,
}

impl Powers<'_> {
    /// The effective sample size of the weights at power `beta`.
    #[inline(always)]
    fn effective(&mut self, beta: f64) -> f64 {
        self.scratch.resize(self.log_likelihood.len(), 0.0);
        self.prior.weights(self.log_likelihood, beta, self.scratch);
        let (total, squares) = fastmath::sum_and_squares(self.scratch);
        self.held = Some((beta, total));
        total * total / squares
    }

    /// Sets `weights` to the weights at power `beta`, normalized.
    #[inline(always)]
    fn normalize(&self, beta: f64, weights: &mut [f64]) {
        let total = match self.held {
            Some((b, total)) if b == beta => {
                weights.copy_from_slice(self.scratch);
                total
            }
            _ => {
                self.prior.weights(self.log_likelihood, beta, weights);
                sum(weights)
            }
        };
        for w in weights.iter_mut() {
            *w /= total;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mild_likelihood_is_applied_whole_and_a_sharp_one_tempered() {
        let mut w = vec![0.25; 4];
        assert_eq!(
            update(&mut w, &[0.0, -0.1, -0.2, -0.3], 0.5, 1.0, &mut vec![]),
            1.0
        );
        assert!(w[0] > w[1] && w[2] > w[3] && (w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let mut w = vec![0.25; 4];
        let beta = update(&mut w, &[0.0, -50.0, -100.0, -150.0], 0.5, 1.0, &mut vec![]);
        let mut again = vec![0.25; 4];
        assert!(
            (update(
                &mut again,
                &[0.0, -50.0, -100.0, -150.0],
                0.5,
                beta,
                &mut vec![]
            ) - beta)
                .abs()
                < 1e-12
        );
        assert!(beta > 0.0 && beta < 0.1, "{beta}");
        let ess = 1.0 / w.iter().map(|w| w * w).sum::<f64>();
        assert!((1.9..2.4).contains(&ess), "{ess}");
    }

    #[test]
    fn the_fit_leaves_out_the_particles_just_injected() {
        let l = [0.0, 0.0, -100.0];
        assert!((tracked_fit(&l, &[false, false, true], 10, &mut vec![]) - 1.0).abs() < 1e-12);
        assert!(tracked_fit(&l, &[false; 3], 10, &mut vec![]) < 0.7);
        assert!(
            (tracked_fit(&l, &[true; 3], 10, &mut vec![])
                - tracked_fit(&l, &[false; 3], 10, &mut vec![]))
            .abs()
                < 1e-12
        );
    }
}
