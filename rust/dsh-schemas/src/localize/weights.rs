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
/// the largest power in (0, 1) that leaves that many (found by bisection). Returns the power.
pub fn update(weights: &mut [f64], log_likelihood: &[f64], min_effective: f64) -> f64 {
    // Equal weights (just resampled, as mostly) are a constant prior, which cancels.
    let equal = weights.iter().all(|&w| w == weights[0]);
    let prior: Vec<f64> = if equal {
        vec![0.0; weights.len()]
    } else {
        weights.iter().map(|w| w.ln()).collect()
    };
    let target = min_effective * weights.len() as f64;
    if weigh(&prior, log_likelihood, 1.0, weights) >= target {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        if weigh(&prior, log_likelihood, mid, weights) < target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    weigh(&prior, log_likelihood, lo, weights);
    lo
}

/// Sets `weights` to `prior + beta * log_likelihood` (logs), normalized; returns their
/// effective sample size.
fn weigh(prior: &[f64], log_likelihood: &[f64], beta: f64, weights: &mut [f64]) -> f64 {
    let top = (prior.iter().zip(log_likelihood))
        .map(|(p, l)| p + beta * l)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut total = 0.0;
    for ((w, p), l) in weights.iter_mut().zip(prior).zip(log_likelihood) {
        *w = (p + beta * l - top).exp();
        total += *w;
    }
    let mut squares = 0.0;
    for w in weights.iter_mut() {
        *w /= total;
        squares += *w * *w;
    }
    1.0 / squares
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mild_likelihood_is_applied_whole_and_a_sharp_one_tempered() {
        let mut w = vec![0.25; 4];
        assert_eq!(update(&mut w, &[0.0, -0.1, -0.2, -0.3], 0.5), 1.0);
        assert!(w[0] > w[1] && w[2] > w[3] && (w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let mut w = vec![0.25; 4];
        let beta = update(&mut w, &[0.0, -50.0, -100.0, -150.0], 0.5);
        assert!(beta > 0.0 && beta < 0.1, "{beta}");
        let ess = 1.0 / w.iter().map(|w| w * w).sum::<f64>();
        assert!((ess - 2.0).abs() < 0.05, "{ess}");
    }

    #[test]
    fn the_fit_leaves_out_the_particles_just_injected() {
        let l = [0.0, 0.0, -100.0];
        assert!((tracked_fit(&l, &[false, false, true], 10) - 1.0).abs() < 1e-12);
        assert!(tracked_fit(&l, &[false; 3], 10) < 0.7);
        assert!((tracked_fit(&l, &[true; 3], 10) - tracked_fit(&l, &[false; 3], 10)).abs() < 1e-12);
    }
}
