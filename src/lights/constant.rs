//! Constant environment: the same radiance `L` from every direction at infinity.
//!
//! Parameters (scene file):
//! - `radiance = [r, g, b]` (W/(m²·sr)), ≥ 0
//! - `sampling = "uniform"` (default) or `"cosine"` (the scene loader rejects anything else;
//!   the library also maps `Importance` to cosine, the lobe importance sampling would target)
//!
//! ```toml
//! [[lights]]
//! type = "constant"
//! radiance = [0.5, 0.6, 0.8]
//! sampling = "uniform"
//! ```
//!
//! `uniform` samples the sphere (p = 1/4π) and works for any receiver, including points in
//! free space and transmissive surfaces, hence the default; `cosine` samples the hemisphere
//! about `ctx.n` (p = max(cos θ, 0)/π) and falls back to uniform when `ctx.n` is zero.
//! `le(dir)` = L for every direction. Power (pbrt-v4's UniformInfiniteLight):
//! Φ = π · 4π R² · L, R the scene's bounding-sphere radius.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::envmap::EnvSampling;
use super::{EmitterHit, LightSample, LightSampleContext, SceneSphere};
use super::{LightKind, LightSource};
use crate::geometry::{Frame, Rgb};
use crate::sampling::warp::{cosine_hemisphere, uniform_sphere};
use anyhow::Result;
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light};
use crate::scene::{LoadCtx, checks};

/// A `[[lights]]` entry of `type = "constant"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub radiance: [f32; 3],
    /// `uniform` (default) or `cosine`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampling: Option<ConstantSampling>,
}

/// A constant light's `sampling`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ConstantSampling {
    /// Uniform over the sphere.
    #[default]
    Uniform,
    /// Cosine-weighted about the shading normal.
    Cosine,
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn build(&self, cx: &LoadCtx, name: &str) -> Result<Light> {
        let sampling = match cx.sampling(name, "constant", self.sampling)? {
            None | Some(ConstantSampling::Uniform) => EnvSampling::Uniform,
            Some(ConstantSampling::Cosine) => EnvSampling::Cosine,
        };
        checks::emission("radiance", &self.radiance)?;
        let radiance = Vec3::from(self.radiance);
        Ok(Light::Constant(ConstantEnv::new(radiance, sampling)))
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ConstantEnv {
    pub radiance: Rgb,
    cosine: bool,
}

impl ConstantEnv {
    pub fn new(radiance: Rgb, sampling: EnvSampling) -> Self {
        debug_assert!(radiance.is_finite());
        ConstantEnv {
            radiance: radiance.max(Rgb::ZERO),
            cosine: sampling != EnvSampling::Uniform,
        }
    }

    pub fn sampling(&self) -> EnvSampling {
        if self.cosine {
            EnvSampling::Cosine
        } else {
            EnvSampling::Uniform
        }
    }

    fn uses_cosine(&self, ctx: &LightSampleContext) -> bool {
        self.cosine && ctx.n != Vec3::ZERO
    }
}

impl LightSource for ConstantEnv {
    const TYPE_NAME: &'static str = "constant";
    const KIND: LightKind = LightKind::Infinite;

    fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        if self.radiance == Rgb::ZERO {
            return None;
        }
        let (wi, pdf) = if self.uses_cosine(ctx) {
            let n = ctx.n.normalize();
            let wi = Frame::from_normal(n)
                .to_world(cosine_hemisphere(u))
                .normalize();
            (wi, n.dot(wi).max(0.0) / PI)
        } else {
            (uniform_sphere(u), 1.0 / (4.0 * PI))
        };
        if pdf.is_nan() || pdf <= 0.0 {
            return None;
        }
        Some(LightSample::at_infinity(ctx, self.radiance, wi, pdf))
    }

    fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3, _hit: Option<&EmitterHit>) -> f32 {
        if self.radiance == Rgb::ZERO {
            0.0
        } else if self.uses_cosine(ctx) {
            ctx.n.normalize().dot(wi.normalize()).max(0.0) / PI
        } else {
            1.0 / (4.0 * PI)
        }
    }

    fn le(&self, _dir: Vec3) -> Rgb {
        self.radiance
    }

    fn phi(&self, sphere: &SceneSphere) -> Rgb {
        PI * 4.0 * PI * sphere.radius * sphere.radius * self.radiance
    }

    fn strategy_name(&self) -> &'static str {
        self.sampling().name()
    }
}
