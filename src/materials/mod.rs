//! Materials (BSDFs), each with evaluation, sampling and pdf apart, in a local shading frame
//! where the normal is +z. `eval` returns f (without the cosine); the integrator multiplies
//! |cos θi|.

pub mod diffuse;

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::geometry::Rgb;
use crate::image::{Texture as ImageTexture, oiio::srgb_to_linear};
pub use diffuse::Diffuse;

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
}

impl Texture {
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Image { image, srgb } => {
                let c = Vec3::from(image.lookup(uv.x, 1.0 - uv.y));
                if *srgb { c.map(srgb_to_linear) } else { c }
            }
        }
    }
}

#[derive(Clone, Debug)]
pub enum Material {
    Diffuse(Diffuse),
}

impl Material {
    /// BSDF value for local directions `wo`, `wi` (both pointing away from the surface).
    pub fn eval(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> Rgb {
        match self {
            Material::Diffuse(m) => m.eval(wo, wi, uv),
        }
    }
}
