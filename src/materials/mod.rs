//! Materials (BSDFs), each with evaluation, sampling and pdf side by side, in a local shading
//! frame where the normal is +z. Directions `wo`, `wi` both point away from the surface.
//!
//! * `eval` returns f (without the cosine; the integrator multiplies |cos θi|), 0 for delta
//!   lobes.
//! * `pdf` is the solid-angle density with which `sample` produces `wi`, 0 for delta lobes.
//! * `sample` returns a [`BsdfSample`] or `None` (the sampled direction is invalid, e.g. below
//!   the horizon for a reflection lobe). Samplers never return a zero pdf.
//!
//! | material | file | lobes |
//! |---|---|---|
//! | `diffuse` | [`diffuse`] | Lambertian, cosine-hemisphere sampling |
//! | `conductor` | [`conductor`] | GGX reflection, visible-normal sampling, complex/Schlick Fresnel |
//! | `dielectric` | [`dielectric`] | smooth glass: delta reflection + delta refraction |
//! | `plastic` | [`plastic`] | GGX dielectric coating over a Lambertian base |

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod microfacet;
pub mod plastic;

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::geometry::Rgb;
use crate::image::{ImageF32, Texture as ImageTexture, Wrap, oiio::srgb_to_linear};
pub use conductor::{Conductor, ConductorFresnel, Metal};
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use microfacet::TrowbridgeReitz;
pub use plastic::Plastic;

/// A colour that may vary over the surface.
#[derive(Clone, Debug)]
pub enum Texture {
    Constant(Rgb),
    /// An image on the shape's UVs (v up, so the image's top row is at v = 1), bilinearly
    /// filtered by OpenImageIO. 8-bit formats are sRGB-encoded and decoded to linear here.
    Image {
        image: Arc<ImageTexture>,
        srgb: bool,
    },
    /// The same image held in memory, after bad texels were cleaned (Rust bilinear, same
    /// convention as `Image`): OpenImageIO's filter would spread a bad texel to its neighbours.
    InMemory {
        image: Arc<ImageF32>,
        srgb: bool,
    },
}

impl Texture {
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Image { image, srgb } => {
                let c = Vec3::from(image.lookup(uv.x, 1.0 - uv.y));
                if *srgb { c.map(srgb_to_linear) } else { c }
            }
            Texture::InMemory { image, srgb } => {
                let c =
                    Vec3::from(image.bilinear(uv.x, 1.0 - uv.y, Wrap::Periodic, Wrap::Periodic));
                if *srgb { c.map(srgb_to_linear) } else { c }
            }
        }
    }
}

/// One sampled direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Sampled incident direction, local frame, unit length.
    pub wi: Vec3,
    /// BSDF value f(wo, wi). For a delta lobe it includes the delta's 1/|cos θi| (and the lobe's
    /// Fresnel weight), so `f·|cos θi|/pdf` is still the path throughput.
    pub f: Rgb,
    /// Solid-angle density of `wi`; for a delta lobe the discrete probability of having chosen
    /// that lobe (1 for a lone mirror, R or T for glass).
    pub pdf: f32,
    /// True for specular (delta) lobes: `eval`/`pdf` return 0 for this `wi`, and MIS with light
    /// sampling must not be applied.
    pub delta: bool,
    /// Throughput `f·|cos θi|/pdf`.
    pub weight: Rgb,
}

impl BsdfSample {
    /// A non-delta sample; `None` when the density is not positive and finite.
    pub fn new(wi: Vec3, f: Rgb, pdf: f32) -> Option<BsdfSample> {
        if !(pdf > 0.0 && pdf.is_finite() && f.is_finite()) {
            return None;
        }
        Some(BsdfSample {
            wi,
            f,
            pdf,
            delta: false,
            weight: f * (wi.z.abs() / pdf),
        })
    }

    /// A delta-lobe sample chosen with discrete probability `prob`.
    pub fn delta(wi: Vec3, f: Rgb, prob: f32) -> Option<BsdfSample> {
        if prob.is_nan() || prob <= 0.0 || !f.is_finite() {
            return None;
        }
        Some(BsdfSample {
            wi,
            f,
            pdf: prob,
            delta: true,
            weight: f * (wi.z.abs() / prob),
        })
    }
}

#[derive(Clone, Debug)]
pub enum Material {
    Diffuse(Diffuse),
    Conductor(Conductor),
    Dielectric(Dielectric),
    Plastic(Plastic),
}

impl Material {
    /// BSDF value for local directions `wo`, `wi`; 0 for delta lobes.
    pub fn eval(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> Rgb {
        match self {
            Material::Diffuse(m) => m.eval(wo, wi, uv),
            Material::Conductor(m) => m.eval(wo, wi),
            Material::Dielectric(_) => Rgb::ZERO,
            Material::Plastic(m) => m.eval(wo, wi, uv),
        }
    }

    /// Solid-angle density of [`Material::sample`] producing `wi`; 0 for delta lobes.
    pub fn pdf(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> f32 {
        match self {
            Material::Diffuse(m) => m.pdf(wo, wi),
            Material::Conductor(m) => m.pdf(wo, wi),
            Material::Dielectric(_) => 0.0,
            Material::Plastic(m) => m.pdf(wo, wi, uv),
        }
    }

    /// Samples `wi` given `wo`: `u_lobe` picks a lobe, `u` the direction within it.
    pub fn sample(&self, wo: Vec3, uv: Vec2, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match self {
            Material::Diffuse(m) => m.sample(wo, uv, u),
            Material::Conductor(m) => m.sample(wo, u),
            Material::Dielectric(m) => m.sample(wo, u_lobe),
            Material::Plastic(m) => m.sample(wo, uv, u_lobe, u),
        }
    }

    /// True if every lobe is a delta (smooth glass, or a conductor with α below
    /// [`microfacet::SMOOTH_ALPHA`]): `eval` and `pdf` are then always 0, so light sampling is
    /// useless there.
    pub fn is_delta(&self) -> bool {
        match self {
            Material::Diffuse(_) | Material::Plastic(_) => false,
            Material::Conductor(m) => m.distrib.effectively_smooth(),
            Material::Dielectric(_) => true,
        }
    }

    /// A rough reflectance colour (for denoiser albedo buffers or path-guiding heuristics).
    pub fn albedo_hint(&self, uv: Vec2) -> Rgb {
        match self {
            Material::Diffuse(m) => m.reflectance.eval(uv),
            Material::Conductor(m) => m.fresnel.eval(1.0),
            Material::Dielectric(_) => Rgb::ONE,
            Material::Plastic(m) => m.reflectance.eval(uv),
        }
    }
}
