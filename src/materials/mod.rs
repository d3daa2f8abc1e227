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
//!
//! Mitsuba 3's models, for XML scenes (`src/mitsuba/`), each as Mitsuba 3.9.1 defines it:
//!
//! | Mitsuba plugin | file |
//! |---|---|
//! | `conductor`, `roughconductor` | [`roughconductor`] |
//! | `roughdielectric` | [`roughdielectric`] (`dielectric` maps to [`dielectric`]) |
//! | `plastic` | [`smoothplastic`] |
//! | `roughplastic` | [`roughplastic`] |
//! | `twosided` | [`twosided`] |
//! | `mask` | [`mask`] |
//! | `blendbsdf` | [`blend`] |
//! | `normalmap`, `bumpmap` | [`normalmap`], [`bumpmap`] (their shared frame: [`perturbed`]) |
//! | textures `bitmap`, `checkerboard` | [`textures`] |
//! | texture `mesh_attribute` | [`mesh_attribute`] |

pub mod blend;
pub mod bumpmap;
pub mod color;
pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod mask;
pub mod mesh_attribute;
pub mod mi_microfacet;
pub mod microfacet;
pub mod normalmap;
pub mod perturbed;
pub mod plastic;
pub mod roughconductor;
pub mod roughdielectric;
pub mod roughplastic;
pub mod shading;
pub mod smoothplastic;
pub mod textures;
pub mod thindielectric;
pub mod twosided;

use std::sync::Arc;

use anyhow::{Result, bail};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::geometry::Rgb;
use crate::image::{ImageF32, Texture as ImageTexture, Wrap, oiio::srgb_to_linear};
use crate::scene::LoadCtx;
pub use blend::Blend;
pub use bumpmap::BumpMap;
pub use color::{ColorDesc, image_texture};
pub(crate) use color::{default_reflectance, is_srgb_encoded};
pub use conductor::{Conductor, ConductorFresnel, Metal};
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use mask::Mask;
pub use microfacet::TrowbridgeReitz;
pub use normalmap::NormalMap;
pub use plastic::Plastic;
pub use roughconductor::{RoughConductor, Roughness};
pub use roughdielectric::RoughDielectric;
pub use roughplastic::RoughPlastic;
pub use shading::ShadingPoint;
pub use smoothplastic::SmoothPlastic;
pub use textures::{Bitmap, Checkerboard};
pub use thindielectric::ThinDielectric;
pub use twosided::TwoSided;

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
    /// Mitsuba's `bitmap`, on Mitsuba's UVs (see [`textures`]).
    Bitmap(Arc<Bitmap>),
    /// Mitsuba's `checkerboard`.
    Checkerboard(Arc<Checkerboard>),
    /// Mitsuba's `mesh_attribute`: read at a shading point only ([`Texture::eval_at`]).
    MeshAttribute(Arc<mesh_attribute::AttributeTexture>),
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
            Texture::Bitmap(b) => b.eval(uv),
            Texture::InMemory { image, srgb } => {
                let c =
                    Vec3::from(image.bilinear(uv.x, 1.0 - uv.y, Wrap::Periodic, Wrap::Periodic));
                if *srgb { c.map(srgb_to_linear) } else { c }
            }
            Texture::Checkerboard(c) => c.eval(uv),
            Texture::MeshAttribute(a) => a.eval(&ShadingPoint::at(uv)),
        }
    }

    /// A scalar lookup (roughness, opacity) as Mitsuba's `eval_1`: the luminance of the colour,
    /// except for the checkerboard's swapped colours.
    pub fn eval_1(&self, uv: Vec2) -> f32 {
        match self {
            Texture::Checkerboard(c) => c.eval_1(uv),
            _ => textures::mi_luminance(self.eval(uv)),
        }
    }

    /// The colour at a shading point (what materials read).
    #[inline]
    pub fn eval_at(&self, sp: &ShadingPoint) -> Rgb {
        match self {
            Texture::MeshAttribute(a) => a.eval(sp),
            Texture::Checkerboard(c) => c.eval_at(sp),
            _ => self.eval(sp.uv),
        }
    }

    /// The scalar value at a shading point (what materials read).
    #[inline]
    pub fn eval_1_at(&self, sp: &ShadingPoint) -> f32 {
        match self {
            Texture::MeshAttribute(a) => a.eval_1(sp),
            Texture::Checkerboard(c) => c.eval_1_at(sp),
            _ => self.eval_1(sp.uv),
        }
    }

    /// The mean colour over the texture (for lobe sampling weights); image textures (served by
    /// OpenImageIO or from memory) report their centre value.
    pub fn mean(&self) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Image { .. } | Texture::InMemory { .. } => self.eval(Vec2::splat(0.5)),
            Texture::Bitmap(b) => b.mean(),
            Texture::Checkerboard(c) => c.mean(),
            // Mitsuba's has none (its `mean()` throws): the plastics that need one refuse it.
            Texture::MeshAttribute(_) => Rgb::ZERO,
        }
    }

    /// Whether the texture (or one nested in it) is a `mesh_attribute`, which has no mean.
    pub fn reads_mesh_attributes(&self) -> bool {
        match self {
            Texture::MeshAttribute(_) => true,
            Texture::Checkerboard(c) => {
                c.color0.reads_mesh_attributes() || c.color1.reads_mesh_attributes()
            }
            _ => false,
        }
    }

    /// The texture's resolution in texels (Mitsuba's `resolution()`: 1 × 1 for constants
    /// and procedural textures).
    pub fn resolution(&self) -> (usize, usize) {
        match self {
            Texture::Image { image, .. } => (image.width(), image.height()),
            Texture::Bitmap(b) => (b.image.width, b.image.height),
            Texture::InMemory { image, .. } => (image.width, image.height),
            Texture::Constant(_) | Texture::Checkerboard(_) | Texture::MeshAttribute(_) => (1, 1),
        }
    }

    /// Whether two textures are the same object (or equal constants).
    pub fn same_as(&self, other: &Texture) -> bool {
        match (self, other) {
            (Texture::Constant(a), Texture::Constant(b)) => a == b,
            (Texture::Image { image: a, .. }, Texture::Image { image: b, .. }) => Arc::ptr_eq(a, b),
            (Texture::InMemory { image: a, .. }, Texture::InMemory { image: b, .. }) => {
                Arc::ptr_eq(a, b)
            }
            (Texture::Bitmap(a), Texture::Bitmap(b)) => Arc::ptr_eq(a, b),
            (Texture::Checkerboard(a), Texture::Checkerboard(b)) => Arc::ptr_eq(a, b),
            (Texture::MeshAttribute(a), Texture::MeshAttribute(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

fn default_ior() -> f32 {
    1.5
}

/// A GGX roughness parameter: ≥ 0.
fn check_roughness(name: &str, a: f32) -> Result<f32> {
    if a.is_nan() || a < 0.0 {
        bail!("field `{name}` must be ≥ 0, got {a}");
    }
    Ok(a)
}

/// An index of refraction: > 0.
fn check_ior(ior: f32) -> Result<f32> {
    if ior.is_nan() || ior <= 0.0 {
        bail!("field `ior` must be positive, got {ior}");
    }
    Ok(ior)
}

/// What every material type's scene-file `Desc` (one `[materials.NAME]` table, in the type's
/// file) provides to the loader.
pub trait BuildMaterial {
    /// Image files it reads, as written in the scene (for the loader's plan).
    fn images(&self) -> Vec<&str> {
        Vec::new()
    }
    /// Checks the parameters and makes the material.
    fn build(&self, cx: &LoadCtx) -> Result<Material>;
}

/// Registers material types: `"type" => Variant(module)` makes `type = "type"` read
/// `module::Desc`.
macro_rules! material_descs {
    ($($tag:literal => $variant:ident($module:ident)),* $(,)?) => {
        /// One `[materials.NAME]` table: `type` selects the material's `Desc`.
        #[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
        #[serde(tag = "type")]
        pub enum MaterialDesc {
            $(#[serde(rename = $tag)] $variant($module::Desc),)*
        }

        impl MaterialDesc {
            /// The table's parameters.
            pub fn desc(&self) -> &dyn BuildMaterial {
                match self { $(Self::$variant(d) => d,)* }
            }
        }
    };
}

material_descs! {
    "diffuse" => Diffuse(diffuse),
    "conductor" => Conductor(conductor),
    "dielectric" => Dielectric(dielectric),
    "thindielectric" => ThinDielectric(thindielectric),
    "plastic" => Plastic(plastic),
    "mitsuba_conductor" => MitsubaConductor(roughconductor),
    "mitsuba_roughdielectric" => MitsubaRoughDielectric(roughdielectric),
    "mitsuba_plastic" => MitsubaPlastic(smoothplastic),
    "mitsuba_roughplastic" => MitsubaRoughPlastic(roughplastic),
    "twosided" => TwoSided(twosided),
    "mask" => Mask(mask),
    "blend" => Blend(blend),
    "normalmap" => NormalMap(normalmap),
    "bumpmap" => BumpMap(bumpmap),
}

/// The image files of a dielectric's optional `specular_reflectance` and
/// `specular_transmittance` tints.
fn tint_images<'a>(r: &'a Option<ColorDesc>, t: &'a Option<ColorDesc>) -> Vec<&'a str> {
    [r, t]
        .into_iter()
        .flatten()
        .flat_map(ColorDesc::images)
        .collect()
}

/// A dielectric's optional `specular_reflectance` and `specular_transmittance` tints, built.
fn specular_tints(
    r: &Option<ColorDesc>,
    t: &Option<ColorDesc>,
    cx: &LoadCtx,
) -> Result<(Option<Texture>, Option<Texture>)> {
    let tint = |c: &Option<ColorDesc>, field: &str| {
        c.as_ref().map(|c| c.reflectance(field, cx)).transpose()
    };
    Ok((
        tint(r, "specular_reflectance")?,
        tint(t, "specular_transmittance")?,
    ))
}

/// An optional tint at `sp` (1 when absent).
fn eval_tint(t: &Option<Texture>, sp: &ShadingPoint) -> Rgb {
    t.as_ref().map_or(Rgb::ONE, |t| t.eval_at(sp))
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
    ThinDielectric(ThinDielectric),
    Plastic(Plastic),
    RoughConductor(RoughConductor),
    RoughDielectric(RoughDielectric),
    SmoothPlastic(SmoothPlastic),
    RoughPlastic(Box<RoughPlastic>),
    TwoSided(Box<TwoSided>),
    Mask(Box<Mask>),
    Blend(Box<Blend>),
    NormalMap(Box<NormalMap>),
    BumpMap(Box<BumpMap>),
}

impl Material {
    /// BSDF value for local directions `wo`, `wi`; 0 for delta lobes.
    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        match self {
            Material::Diffuse(m) => m.eval(wo, wi, sp),
            Material::Conductor(m) => m.eval(wo, wi),
            Material::Dielectric(_) | Material::ThinDielectric(_) => Rgb::ZERO,
            Material::Plastic(m) => m.eval(wo, wi, sp),
            Material::RoughConductor(m) => m.eval(wo, wi, sp),
            Material::RoughDielectric(m) => m.eval(wo, wi, sp),
            Material::SmoothPlastic(m) => m.eval(wo, wi, sp),
            Material::RoughPlastic(m) => m.eval(wo, wi, sp),
            Material::TwoSided(m) => m.eval(wo, wi, sp),
            Material::Mask(m) => m.eval(wo, wi, sp),
            Material::Blend(m) => m.eval(wo, wi, sp),
            Material::NormalMap(m) => m.eval(wo, wi, sp),
            Material::BumpMap(m) => m.eval(wo, wi, sp),
        }
    }

    /// Solid-angle density of [`Material::sample`] producing `wi`; 0 for delta lobes.
    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        match self {
            Material::Diffuse(m) => m.pdf(wo, wi),
            Material::Conductor(m) => m.pdf(wo, wi),
            Material::Dielectric(_) | Material::ThinDielectric(_) => 0.0,
            Material::Plastic(m) => m.pdf(wo, wi, sp),
            Material::RoughConductor(m) => m.pdf(wo, wi, sp),
            Material::RoughDielectric(m) => m.pdf(wo, wi, sp),
            Material::SmoothPlastic(m) => m.pdf(wo, wi),
            Material::RoughPlastic(m) => m.pdf(wo, wi),
            Material::TwoSided(m) => m.pdf(wo, wi, sp),
            Material::Mask(m) => m.pdf(wo, wi, sp),
            Material::Blend(m) => m.pdf(wo, wi, sp),
            Material::NormalMap(m) => m.pdf(wo, wi, sp),
            Material::BumpMap(m) => m.pdf(wo, wi, sp),
        }
    }

    /// Samples `wi` given `wo`: `u_lobe` picks a lobe, `u` the direction within it.
    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match self {
            Material::Diffuse(m) => m.sample(wo, sp, u),
            Material::Conductor(m) => m.sample(wo, u),
            Material::Dielectric(m) => m.sample(wo, u_lobe),
            Material::ThinDielectric(m) => m.sample(wo, sp, u_lobe),
            Material::Plastic(m) => m.sample(wo, sp, u_lobe, u),
            Material::RoughConductor(m) => m.sample(wo, sp, u),
            Material::RoughDielectric(m) => m.sample(wo, sp, u_lobe, u),
            Material::SmoothPlastic(m) => m.sample(wo, sp, u_lobe, u),
            Material::RoughPlastic(m) => m.sample(wo, sp, u_lobe, u),
            Material::TwoSided(m) => m.sample(wo, sp, u_lobe, u),
            Material::Mask(m) => m.sample(wo, sp, u_lobe, u),
            Material::Blend(m) => m.sample(wo, sp, u_lobe, u),
            Material::NormalMap(m) => m.sample(wo, sp, u_lobe, u),
            Material::BumpMap(m) => m.sample(wo, sp, u_lobe, u),
        }
    }

    /// True when the material is anisotropic in the tangent plane, so that the shading frame
    /// must follow the surface's ∂p/∂u (as Mitsuba's) rather than an arbitrary tangent.
    pub fn needs_tangent_frame(&self) -> bool {
        match self {
            Material::RoughConductor(m) => m.rough.as_ref().is_some_and(|r| r.anisotropic()),
            Material::RoughDielectric(m) => m.rough.anisotropic(),
            Material::TwoSided(m) => m.front.needs_tangent_frame() || m.back.needs_tangent_frame(),
            Material::Mask(m) => m.nested.needs_tangent_frame(),
            Material::Blend(m) => m.first.needs_tangent_frame() || m.second.needs_tangent_frame(),
            // The map's normal is in the ∂p/∂u frame, and a bump reads the differentials.
            Material::NormalMap(_) | Material::BumpMap(_) => true,
            _ => false,
        }
    }

    /// True if every lobe is a delta (smooth glass, or a conductor with α below
    /// [`microfacet::SMOOTH_ALPHA`]): `eval` and `pdf` are then always 0, so light sampling is
    /// useless there.
    pub fn is_delta(&self) -> bool {
        match self {
            Material::Diffuse(_) | Material::Plastic(_) => false,
            Material::Conductor(m) => m.distrib.effectively_smooth(),
            Material::Dielectric(_) | Material::ThinDielectric(_) => true,
            Material::RoughConductor(m) => m.is_delta(),
            Material::RoughDielectric(_)
            | Material::SmoothPlastic(_)
            | Material::RoughPlastic(_) => false,
            Material::TwoSided(m) => m.front.is_delta() && m.back.is_delta(),
            Material::Mask(m) => m.nested.is_delta(),
            Material::Blend(m) => m.first.is_delta() && m.second.is_delta(),
            Material::NormalMap(m) => m.inner.nested.is_delta(),
            Material::BumpMap(m) => m.inner.nested.is_delta(),
        }
    }

    /// A rough reflectance colour (for denoiser albedo buffers or path-guiding heuristics).
    pub fn albedo_hint(&self, sp: &ShadingPoint) -> Rgb {
        match self {
            Material::Diffuse(m) => m.reflectance.eval_at(sp),
            Material::Conductor(m) => m.fresnel.eval(1.0),
            Material::Dielectric(_) => Rgb::ONE,
            Material::ThinDielectric(m) => eval_tint(&m.specular_transmittance, sp),
            Material::Plastic(m) => m.reflectance.eval_at(sp),
            Material::RoughConductor(m) => m.eta.map(|_| 1.0),
            Material::RoughDielectric(_) => Rgb::ONE,
            Material::SmoothPlastic(m) => m.diffuse.eval_at(sp),
            Material::RoughPlastic(m) => m.diffuse.eval_at(sp),
            Material::TwoSided(m) => m.front.albedo_hint(sp),
            Material::Mask(m) => m.nested.albedo_hint(sp),
            Material::NormalMap(m) => m.inner.nested.albedo_hint(sp),
            Material::BumpMap(m) => m.inner.nested.albedo_hint(sp),
            Material::Blend(m) => {
                let w = m.w(sp);
                m.first.albedo_hint(sp) * (1.0 - w) + m.second.albedo_hint(sp) * w
            }
        }
    }
}

#[cfg(test)]
mod desc_tests;
