//! Importance weights: the measurement fit that augmented MCL averages, and the new weights,
//! tempered when the likelihood is too sharp for the particle set.

/// The mean over particles of their per-beam geometric-mean likelihood (relative to a perfect
/// reading, so in (0, 1]), leaving out the particles drawn at random in the last resampling:
/// they are candidates, and counting their fit would keep injecting more. The per-beam mean
/// stays in a usable range whatever the number of beams (the product of 181 likelihoods
/// does not).
pub fn tracked_fit(log_likelihood: &[f64], injected: &[bool], beams: usize) -> f64 {
    let per_beam = 1.0 / beams.max(1) as f64;
    let (mut sum, mut count) = (0.0, 0usize);
    for (l, &fresh) in log_likelihood.iter().zip(injected) {
        if !fresh {
            sum += (l * per_beam).exp();
            count += 1;
        }
    }
    if count == 0 {
        sum = log_likelihood.iter().map(|l| (l * per_beam).exp()).sum();
        count = log_likelihood.len();
    }
    sum / count.max(1) as f64
}

/// Multiplies `weights` by the likelihood and normalizes them; when that would leave fewer
/// than `min_effective * n` effective particles (`1 / sum w^2`), the likelihood is raised to
/// the power in (0, 1) that leaves about that many (within 3%, or the power within 1/256;
/// found by regula falsi, Illinois variant, tried first at `guess`, the last update's power:
/// two or three tries then, five or six from nothing). Returns the power.
pub fn update(weights: &mut [f64], log_likelihood: &[f64], min_effective: f64, guess: f64) -> f64 {
    // Equal weights (just resampled, as mostly) are a constant prior, which cancels.
    let equal = weights.iter().all(|&w| w == weights[0]);
    let prior: Vec<f64> = if equal {
        vec![0.0; weights.len()]
    } else {
        weights.iter().map(|w| w.ln()).collect()
    };
    let target = (min_effective * weights.len() as f64).max(1.0);
    let ess = |beta: f64| effective(&prior, log_likelihood, beta);
    let g = |beta: f64| (ess(beta) / target).ln();
    let mut beta = 1.0;
    let (mut hi, mut g_hi) = (1.0, g(1.0));
    if g_hi < 0.0 {
        // With equal weights, none is tempered away at power 0.
        let g0 = if equal {
            (weights.len() as f64 / target).ln()
        } else {
            g(0.0)
        };
        let (mut lo, mut g_lo) = (0.0, g0);
        beta = 0.0;
        if g_lo > 0.0 && guess > 0.0 && guess < 1.0 {
            let g_guess = g(guess);
            if g_guess.abs() < 0.03 {
                normalize(&prior, log_likelihood, guess, weights);
                return guess;
            }
            if g_guess > 0.0 {
                (lo, g_lo) = (guess, g_guess);
            } else {
                (hi, g_hi) = (guess, g_guess);
            }
        }
        if g_lo > 0.0 {
            let mut side = 0;
            beta = lo;
            for _ in 0..20 {
                let b = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
                let g_b = g(b);
                if g_b.abs() < 0.03 {
                    beta = b;
                    break;
                }
                if hi - lo < 1.0 / 256.0 {
                    // Never fewer effective particles than asked for.
                    beta = lo;
                    break;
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
        }
    }
    normalize(&prior, log_likelihood, beta, weights);
    beta
}

/// The largest of `prior + beta * log_likelihood`, for shifting the exponentials.
fn top(prior: &[f64], log_likelihood: &[f64], beta: f64) -> f64 {
    (prior.iter().zip(log_likelihood))
        .map(|(p, l)| p + beta * l)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The effective sample size of the weights `prior + beta * log_likelihood` (logs).
fn effective(prior: &[f64], log_likelihood: &[f64], beta: f64) -> f64 {
    let top = top(prior, log_likelihood, beta);
    let (mut sum, mut squares) = (0.0, 0.0);
    for (p, l) in prior.iter().zip(log_likelihood) {
        let w = (p + beta * l - top).exp();
        sum += w;
        squares += w * w;
    }
    sum * sum / squares
}

/// Sets `weights` to `prior + beta * log_likelihood` (logs), normalized.
fn normalize(prior: &[f64], log_likelihood: &[f64], beta: f64, weights: &mut [f64]) {
    let top = top(prior, log_likelihood, beta);
    let mut total = 0.0;
    for ((w, p), l) in weights.iter_mut().zip(prior).zip(log_likelihood) {
        *w = (p + beta * l - top).exp();
        total += *w;
    }
    for w in weights.iter_mut() {
        *w /= total;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mild_likelihood_is_applied_whole_and_a_sharp_one_tempered() {
        let mut w = vec![0.25; 4];
        assert_eq!(update(&mut w, &[0.0, -0.1, -0.2, -0.3], 0.5, 1.0), 1.0);
        assert!(w[0] > w[1] && w[2] > w[3] && (w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let mut w = vec![0.25; 4];
        let beta = update(&mut w, &[0.0, -50.0, -100.0, -150.0], 0.5, 1.0);
        let mut again = vec![0.25; 4];
        assert!(
            (update(&mut again, &[0.0, -50.0, -100.0, -150.0], 0.5, beta) - beta).abs() < 1e-12
        );
        assert!(beta > 0.0 && beta < 0.1, "{beta}");
        let ess = 1.0 / w.iter().map(|w| w * w).sum::<f64>();
        assert!((1.9..2.4).contains(&ess), "{ess}");
    }

    #[test]
    fn the_fit_leaves_out_the_particles_just_injected() {
        let l = [0.0, 0.0, -100.0];
        assert!((tracked_fit(&l, &[false, false, true], 10) - 1.0).abs() < 1e-12);
        assert!(tracked_fit(&l, &[false; 3], 10) < 0.7);
        assert!((tracked_fit(&l, &[true; 3], 10) - tracked_fit(&l, &[false; 3], 10)).abs() < 1e-12);
    }
}
