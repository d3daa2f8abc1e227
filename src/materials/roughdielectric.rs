//! Mitsuba 3's `roughdielectric`: a rough interface between two dielectrics (Walter et al.
//! 2007) with Beckmann (default) or GGX microfacets, α (default 0.1) or α_u/α_v (constants or
//! textures), separable Smith masking, visible-normal sampling, and the radiance scaling
//! 1/η² of transmitted light. `eta` is the interior IOR over the exterior one; `wo` below the
//! surface means light leaves the interior.
//!
//! Reflection f = F D G / (4 |cos θo| |cos θi|); transmission
//! f = |(1 − F) D G η'² (wo·m)(wi·m)| / (|cos θo| |cos θi| (wo·m + η' wi·m)²) · (1/η')², where
//! η' is η seen from `wo`'s side. The lobe is picked with probability F.
//!
//! Scene file (`type = "mitsuba_roughdielectric"`): `ior` (interior over exterior, default
//! Mitsuba's bk7/air; ≠ 1), `roughness` (as the conductor's, default Beckmann α = 0.1),
//! `specular_reflectance`, `specular_transmittance` (colour values, default none; as RGB in
//! [0, 1] per channel).
//!
//! ```toml
//! [materials.frosted]
//! type = "mitsuba_roughdielectric"
//! ior = 1.5
//! roughness = { distribution = "ggx", alpha = [0.2, 0.2, 0.2] }
//! ```

use anyhow::{Result, bail};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::mi_microfacet::{fresnel_dielectric, reflect, refract};
use super::roughconductor::{Roughness, RoughnessDesc};
use super::{BsdfSample, BuildMaterial, ColorDesc, Material, Texture, check_ior};
use crate::geometry::Rgb;
use crate::scene::LoadCtx;

/// Mitsuba's default relative IOR of its dielectrics: bk7 over air (`ior.h`).
pub fn default_mitsuba_ior() -> f32 {
    (1.5046f64 / 1.000277) as f32
}

/// A `[materials.NAME]` table of `type = "mitsuba_roughdielectric"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "default_mitsuba_ior")]
    pub ior: f32,
    #[serde(default)]
    pub roughness: RoughnessDesc,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_reflectance: Option<ColorDesc>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_transmittance: Option<ColorDesc>,
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.roughness.images();
        v.extend(super::tint_images(
            &self.specular_reflectance,
            &self.specular_transmittance,
        ));
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        let eta = check_ior(self.ior)?;
        if eta == 1.0 {
            bail!("field `ior` must differ from 1 (no interface)");
        }
        let (specular_reflectance, specular_transmittance) =
            super::specular_tints(&self.specular_reflectance, &self.specular_transmittance, cx)?;
        Ok(Material::RoughDielectric(RoughDielectric {
            rough: self.roughness.build(cx)?,
            eta,
            specular_reflectance,
            specular_transmittance,
        }))
    }
}

#[derive(Clone, Debug)]
pub struct RoughDielectric {
    pub rough: Roughness,
    pub eta: f32,
    pub specular_reflectance: Option<Texture>,
    pub specular_transmittance: Option<Texture>,
}

use super::eval_tint as tint;

impl RoughDielectric {
    /// The half vector of `wo`, `wi` on the +z side, whether they reflect, and η seen from `wo`.
    fn half(&self, wo: Vec3, wi: Vec3) -> (Vec3, bool, f32) {
        let reflect = wo.z * wi.z > 0.0;
        let eta = if wo.z > 0.0 { self.eta } else { 1.0 / self.eta };
        let m = (wo + wi * if reflect { 1.0 } else { eta }).normalize();
        (if m.z < 0.0 { -m } else { m }, reflect, eta)
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        if wo.z == 0.0 || wi.z == 0.0 {
            return Rgb::ZERO;
        }
        let (m, reflect, eta) = self.half(wo, wi);
        if !m.is_finite() {
            return Rgb::ZERO;
        }
        let distr = self.rough.at(sp);
        let d = distr.d(m);
        let g = distr.g(wo, wi, m);
        let f = fresnel_dielectric(wo.dot(m), self.eta).0;
        let (co, ci) = (wo.z.abs(), wi.z.abs());
        if reflect {
            tint(&self.specular_reflectance, sp) * (f * d * g / (4.0 * co * ci))
        } else {
            let (om, im) = (wo.dot(m), wi.dot(m));
            let denom = om + eta * im;
            let v = ((1.0 - f) * d * g * eta * eta * om * im / (co * denom * denom)).abs()
                / (eta * eta)
                / ci;
            tint(&self.specular_transmittance, sp) * v
        }
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        if wo.z == 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        let (m, reflect, eta) = self.half(wo, wi);
        if !m.is_finite() || wo.dot(m) * wo.z <= 0.0 || wi.dot(m) * wi.z <= 0.0 {
            return 0.0;
        }
        let dwh = if reflect {
            1.0 / (4.0 * wi.dot(m))
        } else {
            let denom = wo.dot(m) + eta * wi.dot(m);
            eta * eta * wi.dot(m) / (denom * denom)
        };
        let up = if wo.z < 0.0 { -wo } else { wo };
        let f = fresnel_dielectric(wo.dot(m), self.eta).0;
        let p = self.rough.at(sp).pdf(up, m) * if reflect { f } else { 1.0 - f };
        let r = p * dwh.abs();
        if r.is_finite() { r } else { 0.0 }
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let up = if wo.z < 0.0 { -wo } else { wo };
        let (m, pdf_m) = self.rough.at(sp).sample(up, u);
        if pdf_m.is_nan() || pdf_m <= 0.0 {
            return None;
        }
        let (f, cos_t, _, eta_ti) = fresnel_dielectric(wo.dot(m), self.eta);
        let wi = if u_lobe <= f {
            let wi = reflect(wo, m);
            if wi.z * wo.z <= 0.0 {
                return None;
            }
            wi
        } else {
            let wi = refract(wo, m, cos_t, eta_ti);
            if wi.z * wo.z >= 0.0 {
                return None;
            }
            wi
        };
        BsdfSample::new(wi, self.eval(wo, wi, sp), self.pdf(wo, wi, sp))
    }
}
