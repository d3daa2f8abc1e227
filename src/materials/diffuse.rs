//! Lambertian diffuse reflection: f = ρ/π on the side of the normal (both sides with
//! `two_sided`).
//!
//! ```toml
//! [materials.white]
//! type = "diffuse"
//! reflectance = [0.73, 0.73, 0.73]   # or { texture = "wood.png" }
//! two_sided = false
//! ```

use glam::{Vec2, Vec3};

use super::Texture;
use crate::geometry::Rgb;

#[derive(Clone, Debug)]
pub struct Diffuse {
    pub reflectance: Texture,
    pub two_sided: bool,
}

impl Diffuse {
    pub fn eval(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> Rgb {
        let same_side = wo.z * wi.z > 0.0;
        let front = wo.z > 0.0 || self.two_sided;
        if !same_side || !front {
            return Rgb::ZERO;
        }
        self.reflectance.eval(uv) * std::f32::consts::FRAC_1_PI
    }
}
