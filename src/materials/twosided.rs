//! Mitsuba 3's `twosided`: a one-sided material on both faces. Seen from the back (cos θo < 0)
//! both directions are mirrored to the front and the back material (by default the front
//! one) is evaluated there, so light never crosses the surface.

use glam::{Vec2, Vec3};

use super::{BsdfSample, Material};
use crate::geometry::Rgb;

#[derive(Clone, Debug)]
pub struct TwoSided {
    pub front: Material,
    pub back: Material,
}

fn flip(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl TwoSided {
    pub fn eval(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> Rgb {
        if wo.z >= 0.0 {
            self.front.eval(wo, wi, uv)
        } else {
            self.back.eval(flip(wo), flip(wi), uv)
        }
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> f32 {
        if wo.z >= 0.0 {
            self.front.pdf(wo, wi, uv)
        } else {
            self.back.pdf(flip(wo), flip(wi), uv)
        }
    }

    pub fn sample(&self, wo: Vec3, uv: Vec2, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z >= 0.0 {
            return self.front.sample(wo, uv, u_lobe, u);
        }
        let mut s = self.back.sample(flip(wo), uv, u_lobe, u)?;
        s.wi = flip(s.wi);
        Some(s)
    }
}
