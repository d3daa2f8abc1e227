//! Reference renders: the same integral as the renders they judge (same integrator, max depth
//! and light sampling), with a robust strategy (MIS) and a seed stream disjoint from any user
//! render, and their own noise floor, recorded in the EXR metadata.
//!
//! A render `a` compared against a reference `r` of the true image `I` has expected squared
//! error E[(a − r)²] = Var(a) + Var(r) + bias²: the reference's own variance of the mean is a
//! floor under every measured error. [`NoiseFloor`] estimates it from the film's per-pixel
//! standard errors, so a curve that flattens near it is read as "reference too noisy", not as
//! bias.

use crate::film::Film;
use crate::integrator::Strategy;
use crate::render::RenderSettings;
use crate::sampling::SamplerKind;
use crate::sampling::rng::hash;

/// "reference" in ASCII: folded into the seed so reference streams never coincide with a
/// user render's (whose seeds are small integers).
const REFERENCE_TAG: u64 = 0x7265_6665_7265_6e63;

/// The seed a reference render with user seed `seed` uses.
pub fn reference_seed(seed: u64) -> u64 {
    hash(&[REFERENCE_TAG, seed])
}

/// Turns render settings into reference settings: MIS, independent samples and the reference
/// seed stream. Independent, because the noise floor is estimated from per-pixel sample
/// variances, which measure the error of the mean only for independent samples (for Sobol
/// points they overstate it).
pub fn reference_settings(mut settings: RenderSettings) -> RenderSettings {
    settings.integrator.strategy = Strategy::Mis;
    settings.integrator.sampler = SamplerKind::Independent;
    settings.seed = reference_seed(settings.seed);
    settings
}

/// The reference's own estimated error, from the per-pixel standard errors of its mean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseFloor {
    /// Mean over pixels and channels of the variance of the pixel mean, σ²/n.
    pub mean_var: f64,
    /// Mean over pixels and channels of (σ²/n) / (m² + ε): the relMSE the reference's own noise
    /// adds to every measured relMSE (m the pixel mean).
    pub relmse: f64,
}

pub fn noise_floor(film: &Film, epsilon: f64) -> NoiseFloor {
    let (mut var, mut rel) = (0.0, 0.0);
    for i in 0..film.sum.len() {
        let v = film.variance(i) / film.count[i].max(1) as f64;
        let m = film.mean(i);
        var += v.element_sum();
        rel += (v / (m * m + epsilon)).element_sum();
    }
    let n = (3 * film.sum.len()).max(1) as f64;
    NoiseFloor {
        mean_var: var / n,
        relmse: rel / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Rgb;

    #[test]
    fn floor_of_known_samples() {
        let mut film = Film::new(1, 1);
        // Samples 0 and 2: mean 1, unbiased variance 2, variance of the mean 1.
        film.add(0, Rgb::splat(0.0));
        film.add(0, Rgb::splat(2.0));
        let f = noise_floor(&film, 0.0);
        assert!((f.mean_var - 1.0).abs() < 1e-12);
        assert!((f.relmse - 1.0).abs() < 1e-12);
        assert_ne!(reference_seed(0), 0);
        assert_ne!(reference_seed(0), reference_seed(1));
    }
}
