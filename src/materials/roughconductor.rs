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

use glam::{Vec2, Vec3};

use super::mi_microfacet::{Microfacet, MicrofacetKind, fresnel_conductor, reflect};
use super::{BsdfSample, Texture};
use crate::geometry::Rgb;

/// Roughness of a rough conductor or dielectric: scalar textures for α_u and α_v.
#[derive(Clone, Debug)]
pub struct Roughness {
    pub kind: MicrofacetKind,
    pub alpha_u: Texture,
    pub alpha_v: Texture,
}

impl Roughness {
    pub fn at(&self, uv: Vec2) -> Microfacet {
        Microfacet::new(self.kind, self.alpha_u.eval_1(uv), self.alpha_v.eval_1(uv))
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
    fn fresnel(&self, cos: f32, uv: Vec2) -> Rgb {
        let f = Rgb::new(
            fresnel_conductor(cos, self.eta.x, self.k.x),
            fresnel_conductor(cos, self.eta.y, self.k.y),
            fresnel_conductor(cos, self.eta.z, self.k.z),
        );
        match &self.specular {
            Some(s) => f * s.eval(uv),
            None => f,
        }
    }

    pub fn is_delta(&self) -> bool {
        self.rough.is_none()
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> Rgb {
        let Some(rough) = &self.rough else {
            return Rgb::ZERO;
        };
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let h = (wo + wi).normalize();
        let distr = rough.at(uv);
        let d = distr.d(h);
        if d == 0.0 {
            return Rgb::ZERO;
        }
        let g = distr.g(wo, wi, h);
        self.fresnel(wo.dot(h), uv) * (d * g / (4.0 * wo.z * wi.z))
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> f32 {
        let Some(rough) = &self.rough else {
            return 0.0;
        };
        let m = (wo + wi).normalize();
        if wo.z <= 0.0 || wi.z <= 0.0 || wo.dot(m) <= 0.0 || wi.dot(m) <= 0.0 {
            return 0.0;
        }
        let distr = rough.at(uv);
        distr.d(m) * distr.g1_exact(wo, m) / (4.0 * wo.z)
    }

    pub fn sample(&self, wo: Vec3, uv: Vec2, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let Some(rough) = &self.rough else {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return BsdfSample::delta(wi, self.fresnel(wo.z, uv) / wo.z, 1.0);
        };
        let (m, _) = rough.at(uv).sample(wo, u);
        let wi = reflect(wo, m);
        if wi.z <= 0.0 {
            return None;
        }
        BsdfSample::new(wi, self.eval(wo, wi, uv), self.pdf(wo, wi, uv))
    }
}
