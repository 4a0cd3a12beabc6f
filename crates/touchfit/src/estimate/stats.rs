//! Statistics of fit residuals: the sample standard deviation and the widening of
//! least-squares sigmas for serially correlated residuals (AR(1)).

/// The factor `sqrt(n / n_eff)` by which serially correlated residuals widen a
/// least-squares standard deviation, with `n_eff = n (1 - rho) / (1 + rho)` for the lag-1
/// autocorrelation `rho` of the residuals (an AR(1) model; negative `rho` is taken as 0, so
/// the factor is at least 1).
#[must_use]
pub fn ar1_widening(residuals: &[f64]) -> f64 {
    let n = residuals.len();
    if n < 3 {
        return 1.0;
    }
    let m = residuals.iter().sum::<f64>() / n as f64;
    let c0: f64 = residuals.iter().map(|r| (r - m).powi(2)).sum();
    if c0 <= 0.0 {
        return 1.0;
    }
    let c1: f64 = residuals.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
    let rho = (c1 / c0).clamp(0.0, 0.999);
    ((1.0 + rho) / (1.0 - rho)).sqrt()
}

/// The sample standard deviation (n - 1 in the denominator); 0 for fewer than two values.
#[must_use]
pub fn std_dev(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::{ar1_widening, std_dev};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// Series of an AR(1) process with coefficient `rho` and unit innovations.
    fn ar1(rng: &mut rand_chacha::ChaCha8Rng, n: usize, rho: f64) -> Vec<f64> {
        let e = Normal::new(0.0, 1.0).unwrap();
        let mut x = e.sample(rng) / (1.0 - rho * rho).sqrt();
        (0..n)
            .map(|_| {
                x = rho * x + e.sample(rng);
                x
            })
            .collect()
    }

    #[test]
    fn ar1_widening_makes_the_sigma_of_a_mean_match_its_spread() {
        // The independent truth: the spread of the sample mean over many seeded series.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for rho in [0.0, 0.5, 0.9] {
            let (n, trials) = (400, 400);
            let mut means = Vec::new();
            let mut predicted = 0.0;
            for _ in 0..trials {
                let x = ar1(&mut rng, n, rho);
                let m = x.iter().sum::<f64>() / n as f64;
                let sd = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
                predicted += sd / (n as f64).sqrt() * ar1_widening(&x) / f64::from(trials);
                means.push(m);
            }
            let mm = means.iter().sum::<f64>() / f64::from(trials);
            let spread = (means.iter().map(|v| (v - mm).powi(2)).sum::<f64>()
                / f64::from(trials - 1))
            .sqrt();
            let ratio = predicted / spread;
            assert!(
                (0.85..1.15).contains(&ratio),
                "rho {rho}: predicted {predicted}, observed {spread}"
            );
        }
    }

    #[test]
    fn ar1_widening_is_one_for_short_constant_or_anticorrelated_series() {
        assert_eq!(ar1_widening(&[1.0, 2.0]), 1.0);
        assert_eq!(ar1_widening(&[3.0; 10]), 1.0);
        let alternating: Vec<f64> = (0..50)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert_eq!(ar1_widening(&alternating), 1.0);
    }

    #[test]
    fn std_dev_by_hand() {
        assert_eq!(std_dev(&[]), 0.0);
        assert_eq!(std_dev(&[4.0]), 0.0);
        // Mean 5, squared deviations 9 + 1 + 1 + 9 = 20 over n - 1 = 3.
        assert!((std_dev(&[2.0, 4.0, 6.0, 8.0]) - (20.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }
}
