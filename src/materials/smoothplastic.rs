//! Mitsuba 3's `plastic`: a smooth dielectric coating (interior IOR `int_ior`, default
//! polypropylene 1.49, over `ext_ior`, default air) on a diffuse base, with internal
//! scattering between coating and base (Weidlich–Wilkie with Mitsuba's diffuse Fresnel
//! reflectance fit F_dr). Front side only.
//!
//! * specular: delta reflection with weight F(cos θo) (× `specular_reflectance`);
//! * diffuse: f = ρ / (1 − F_dr·k) · (1 − F(cos θo)) (1 − F(cos θi)) / (η² π), with k = 1, or
//!   k = ρ when `nonlinear` (Mitsuba's nonlinear colour shift).
//!
//! The lobe is picked with probability ∝ F·w_s against (1 − F)·(1 − w_s), w_s the mean
//! specular over mean specular plus mean diffuse reflectance.
//!
//! Scene file (`type = "mitsuba_plastic"`): `diffuse_reflectance` (colour value, default 0.5),
//! `specular_reflectance` (default none), `ior` (interior over exterior, default Mitsuba's
//! polypropylene/air), `nonlinear` (default false). The two reflectances, given as RGB, must
//! be in [0, 1] per channel (else refused; an XML scene's are clamped before).
//!
//! ```toml
//! [materials.red]
//! type = "mitsuba_plastic"
//! diffuse_reflectance = [0.6, 0.1, 0.1]
//! ior = 1.49
//! ```

use anyhow::Result;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::ShadingPoint;
use super::mi_microfacet::{fresnel_dielectric, fresnel_diffuse_reflectance};
use super::{
    BsdfSample, BuildMaterial, ColorDesc, Material, Texture, check_ior, default_reflectance,
};
use crate::geometry::Rgb;
use crate::sampling::warp::cosine_hemisphere;
use crate::scene::LoadCtx;

/// Mitsuba's default relative IOR of its plastics: polypropylene over air (`ior.h`).
pub fn default_plastic_ior() -> f32 {
    (1.49f64 / 1.000277) as f32
}

/// A `[materials.NAME]` table of `type = "mitsuba_plastic"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(default = "default_reflectance")]
    pub diffuse_reflectance: ColorDesc,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub specular_reflectance: Option<ColorDesc>,
    #[serde(default = "default_plastic_ior")]
    pub ior: f32,
    #[serde(default)]
    pub nonlinear: bool,
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.diffuse_reflectance.images();
        v.extend(self.specular_reflectance.iter().flat_map(ColorDesc::images));
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        Ok(Material::SmoothPlastic(SmoothPlastic::new(
            super::mesh_attribute::with_mean(
                self.diffuse_reflectance
                    .reflectance("diffuse_reflectance", cx)?,
                "diffuse_reflectance",
            )?,
            self.specular_reflectance
                .as_ref()
                .map(|s| s.reflectance("specular_reflectance", cx))
                .transpose()?
                .map(|t| super::mesh_attribute::with_mean(t, "specular_reflectance"))
                .transpose()?,
            check_ior(self.ior)?,
            self.nonlinear,
        )))
    }
}

#[derive(Clone, Debug)]
pub struct SmoothPlastic {
    pub diffuse: Texture,
    pub specular: Option<Texture>,
    pub eta: f32,
    pub nonlinear: bool,
    fdr_int: f32,
    spec_weight: f32,
}

/// Mitsuba's sampling weight of the specular lobe: mean specular over the sum of means.
pub fn specular_sampling_weight(diffuse: &Texture, specular: &Option<Texture>) -> f32 {
    let d = diffuse.mean().element_sum() / 3.0;
    let s = specular
        .as_ref()
        .map_or(1.0, |s| s.mean().element_sum() / 3.0);
    s / (d + s)
}

impl SmoothPlastic {
    pub fn new(diffuse: Texture, specular: Option<Texture>, eta: f32, nonlinear: bool) -> Self {
        let spec_weight = specular_sampling_weight(&diffuse, &specular);
        SmoothPlastic {
            diffuse,
            specular,
            eta,
            nonlinear,
            fdr_int: fresnel_diffuse_reflectance(1.0 / eta),
            spec_weight,
        }
    }

    fn prob_specular(&self, f_o: f32) -> f32 {
        let ps = f_o * self.spec_weight;
        let pd = (1.0 - f_o) * (1.0 - self.spec_weight);
        ps / (ps + pd)
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let f_o = fresnel_dielectric(wo.z, self.eta).0;
        let f_i = fresnel_dielectric(wi.z, self.eta).0;
        let rho = self.diffuse.eval_at(sp);
        let k = if self.nonlinear {
            rho * self.fdr_int
        } else {
            Rgb::splat(self.fdr_int)
        };
        rho / (Rgb::ONE - k)
            * ((1.0 - f_o) * (1.0 - f_i) / (self.eta * self.eta * std::f32::consts::PI))
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let f_o = fresnel_dielectric(wo.z, self.eta).0;
        (1.0 - self.prob_specular(f_o)) * wi.z / std::f32::consts::PI
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let f_o = fresnel_dielectric(wo.z, self.eta).0;
        let ps = self.prob_specular(f_o);
        if u_lobe < ps {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            let tint = self.specular.as_ref().map_or(Rgb::ONE, |s| s.eval_at(sp));
            return BsdfSample::delta(wi, tint * (f_o / wi.z), ps);
        }
        let wi = cosine_hemisphere(u);
        if wi.z <= 0.0 {
            return None;
        }
        BsdfSample::new(wi, self.eval(wo, wi, sp), self.pdf(wo, wi))
    }
}
