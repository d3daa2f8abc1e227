//! Mitsuba 3's `conductor` and `roughconductor`: a metal with complex IOR η + ik per RGB
//! channel (unpolarised Fresnel), optionally tinted by `specular_reflectance`.
//!
//! * `roughconductor`: Beckmann (default) or GGX microfacets with α (default 0.1) or
//!   anisotropic α_u/α_v, each a constant or a texture; separable Smith masking
//!   G1(wo)·G1(wi); visible-normal sampling (see [`super::mi_microfacet`]).
//!   f = F(wo·h) D(h) G1(wo, h) G1(wi, h) / (4 cos θo cos θi), one-sided (front only).
//! * `conductor` (`rough = None`): a delta mirror with weight F(cos θo).
//!
//! Defaults as Mitsuba's: without `material` or `eta`, η = 0 and k = 1 (a perfect mirror).
//!
//! Scene file (`type = "mitsuba_conductor"`; an XML `conductor`/`roughconductor` loads into
//! it, spectra already converted to RGB):
//!
//! * `eta = [r, g, b]` (default 0), `k = [r, g, b]` (default 1): the complex IOR, ≥ 0;
//! * `specular_reflectance`: a colour value (tint on the Fresnel term, default none; as RGB in
//!   [0, 1] per channel);
//! * `roughness = { distribution = "beckmann" | "ggx", alpha = A }` or with `alpha_u`/`alpha_v`
//!   ([`RoughnessDesc`], α colour values read as scalars, default α = 0.1); without
//!   `roughness`, the smooth `conductor`.
//!
//! ```toml
//! [materials.gold]
//! type = "mitsuba_conductor"
//! eta = [0.143, 0.374, 1.442]
//! k = [3.983, 2.385, 1.603]
//! roughness = { distribution = "ggx", alpha_u = [0.05, 0.05, 0.05], alpha_v = [0.3, 0.3, 0.3] }
//! ```

use anyhow::{Result, bail};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::mi_microfacet::{Microfacet, MicrofacetKind, fresnel_conductor, reflect};
use super::{BsdfSample, BuildMaterial, ColorDesc, Material, Texture, check_roughness};
use crate::geometry::Rgb;
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "mitsuba_conductor"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default)]
    pub eta: [f32; 3],
    #[serde(default = "one3")]
    pub k: [f32; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_reflectance: Option<ColorDesc>,
    /// Absent: Mitsuba's smooth `conductor`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness: Option<RoughnessDesc>,
}

fn one3() -> [f32; 3] {
    [1.0; 3]
}

/// Microfacet roughness: `distribution` (`beckmann`, default, or `ggx`) and `alpha` (default
/// 0.1) or both of `alpha_u`, `alpha_v`; each α a colour value read as a scalar (luminance).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone, Default)]
#[serde(deny_unknown_fields)]
pub struct RoughnessDesc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distribution: Option<MicrofacetKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha: Option<ColorDesc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_u: Option<ColorDesc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_v: Option<ColorDesc>,
}

impl RoughnessDesc {
    pub fn images(&self) -> Vec<&str> {
        [&self.alpha, &self.alpha_u, &self.alpha_v]
            .into_iter()
            .flatten()
            .flat_map(ColorDesc::images)
            .collect()
    }

    pub fn build(&self, cx: &LoadCtx) -> Result<Roughness> {
        let kind = self.distribution.unwrap_or_default();
        let alpha = |c: &ColorDesc, name: &str| -> Result<Texture> {
            if let ColorDesc::Rgb(a) = c {
                for v in a {
                    check_roughness(name, *v)?;
                }
            }
            c.scalar_texture(cx)
        };
        let (alpha_u, alpha_v) = match (&self.alpha, &self.alpha_u, &self.alpha_v) {
            (Some(a), None, None) => {
                let a = alpha(a, "alpha")?;
                (a.clone(), a)
            }
            (None, None, None) => {
                let a = Texture::Constant(Rgb::splat(0.1));
                (a.clone(), a)
            }
            (None, Some(u), Some(v)) => (alpha(u, "alpha_u")?, alpha(v, "alpha_v")?),
            _ => bail!("give either `alpha` or both `alpha_u` and `alpha_v`"),
        };
        Ok(Roughness {
            kind,
            alpha_u,
            alpha_v,
        })
    }
}

/// Checks that every channel of an RGB parameter is finite and ≥ 0.
pub(super) fn check_non_negative(name: &str, c: [f32; 3]) -> Result<Rgb> {
    if c.iter().any(|v| !v.is_finite() || *v < 0.0) {
        bail!("field `{name}` must be finite and ≥ 0, got {c:?}");
    }
    Ok(Rgb::from(c))
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self.roughness.iter().flat_map(|r| r.images()).collect();
        v.extend(self.specular_reflectance.iter().flat_map(ColorDesc::images));
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        Ok(Material::RoughConductor(RoughConductor {
            rough: self.roughness.as_ref().map(|r| r.build(cx)).transpose()?,
            eta: check_non_negative("eta", self.eta)?,
            k: check_non_negative("k", self.k)?,
            specular: self
                .specular_reflectance
                .as_ref()
                .map(|s| s.reflectance("specular_reflectance", cx))
                .transpose()?,
        }))
    }
}

/// Roughness of a rough conductor or dielectric: scalar textures for α_u and α_v.
#[derive(Clone, Debug)]
pub struct Roughness {
    pub kind: MicrofacetKind,
    pub alpha_u: Texture,
    pub alpha_v: Texture,
}

impl Roughness {
    pub fn at(&self, sp: &ShadingPoint) -> Microfacet {
        Microfacet::new(
            self.kind,
            self.alpha_u.eval_1_at(sp),
            self.alpha_v.eval_1_at(sp),
        )
    }

    /// True when α_u and α_v may differ (the shading frame's tangent then matters).
    pub fn anisotropic(&self) -> bool {
        !self.alpha_u.same_as(&self.alpha_v)
    }
}

#[derive(Clone, Debug)]
pub struct RoughConductor {
    /// `None`: Mitsuba's smooth `conductor`.
    pub rough: Option<Roughness>,
    pub eta: Rgb,
    pub k: Rgb,
    pub specular: Option<Texture>,
}

impl RoughConductor {
    fn fresnel(&self, cos: f32, sp: &ShadingPoint) -> Rgb {
        let f = Rgb::new(
            fresnel_conductor(cos, self.eta.x, self.k.x),
            fresnel_conductor(cos, self.eta.y, self.k.y),
            fresnel_conductor(cos, self.eta.z, self.k.z),
        );
        match &self.specular {
            Some(s) => f * s.eval_at(sp),
            None => f,
        }
    }

    pub fn is_delta(&self) -> bool {
        self.rough.is_none()
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        let Some(rough) = &self.rough else {
            return Rgb::ZERO;
        };
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let h = (wo + wi).normalize();
        let distr = rough.at(sp);
        let d = distr.d(h);
        if d == 0.0 {
            return Rgb::ZERO;
        }
        let g = distr.g(wo, wi, h);
        self.fresnel(wo.dot(h), sp) * (d * g / (4.0 * wo.z * wi.z))
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        let Some(rough) = &self.rough else {
            return 0.0;
        };
        let m = (wo + wi).normalize();
        if wo.z <= 0.0 || wi.z <= 0.0 || wo.dot(m) <= 0.0 || wi.dot(m) <= 0.0 {
            return 0.0;
        }
        let distr = rough.at(sp);
        distr.d(m) * distr.g1_exact(wo, m) / (4.0 * wo.z)
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let Some(rough) = &self.rough else {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return BsdfSample::delta(wi, self.fresnel(wo.z, sp) / wo.z, 1.0);
        };
        let (m, _) = rough.at(sp).sample(wo, u);
        let wi = reflect(wo, m);
        if wi.z <= 0.0 {
            return None;
        }
        BsdfSample::new(wi, self.eval(wo, wi, sp), self.pdf(wo, wi, sp))
    }
}
