//! Materials (BSDFs), each with evaluation, sampling and pdf apart, in a local shading frame
//! where the normal is +z. `eval` returns f (without the cosine); the integrator multiplies
//! |cos θi|.

pub mod diffuse;

use glam::{Vec2, Vec3};

use crate::geometry::Rgb;
pub use diffuse::Diffuse;

/// A colour that may vary over the surface.
#[derive(Clone, Debug)]
pub enum Texture {
    Constant(Rgb),
}

impl Texture {
    pub fn eval(&self, _uv: Vec2) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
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
