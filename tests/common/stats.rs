//! Monte Carlo statistics shared by the tests: the mean of an estimator with its standard error,
//! the two-sided normal threshold of a test at level α, and Šidák's per-test level for a family.

use statrs::distribution::{ContinuousCDF, Normal};

/// A Monte Carlo estimate: the sample mean, the standard error of that mean, and the count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub mean: f64,
    pub se: f64,
    pub n: usize,
}

impl Estimate {
    /// |mean − want| within `k` standard errors plus a documented deterministic `bias` bound.
    pub fn agrees(&self, want: f64, k: f64, bias: f64) -> bool {
        (self.mean - want).abs() <= k * self.se + bias
    }

    /// Relative error against `want`.
    pub fn rel(&self, want: f64) -> f64 {
        ((self.mean - want) / want).abs()
    }
}

/// Mean and standard error of the mean (unbiased sample variance over n − 1) of the draws.
pub fn mean_se(xs: impl IntoIterator<Item = f64>) -> Estimate {
    let (mut s, mut s2, mut n) = (0.0, 0.0, 0usize);
    for x in xs {
        s += x;
        s2 += x * x;
        n += 1;
    }
    let mean = s / n.max(1) as f64;
    let var = if n > 1 {
        ((s2 - mean * s) / (n - 1) as f64).max(0.0)
    } else {
        0.0
    };
    Estimate {
        mean,
        se: (var / n.max(1) as f64).sqrt(),
        n,
    }
}

/// [`mean_se`] of `f(0)`, …, `f(n − 1)`.
pub fn mc(n: usize, f: impl FnMut(usize) -> f64) -> Estimate {
    mean_se((0..n).map(f))
}

/// Šidák-corrected per-test level so that `n_tests` independent tests at it reject a correct
/// sampler with overall probability `alpha`: 1 − (1 − α)^(1/n).
pub fn sidak_alpha(alpha: f64, n_tests: usize) -> f64 {
    assert!(n_tests > 0, "a test family needs at least one test");
    1.0 - (1.0 - alpha).powf(1.0 / n_tests as f64)
}

/// The z with P(|Z| > z) = `alpha` for a standard normal Z: a two-sided test of a mean against
/// its expected value rejects at level `alpha` beyond z standard errors.
pub fn z_two_sided(alpha: f64) -> f64 {
    Normal::standard().inverse_cdf(1.0 - 0.5 * alpha)
}
