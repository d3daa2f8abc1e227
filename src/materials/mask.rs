//! Mitsuba 3's `mask`: a nested material with an `opacity` (a scalar texture, clamped to
//! [0, 1], default 0.5). With probability 1 − opacity a sampled ray passes straight through:
//! a *null* interaction, a delta event with weight 1 that is a path vertex (it counts toward
//! the maximum depth, as in Mitsuba). Evaluation and density are the nested material's times
//! the opacity. Shadow rays stop at masked surfaces whatever the opacity, as Mitsuba's
//! visibility test does (it does not look at materials), so the expectation matches Mitsuba's.

use glam::{Vec2, Vec3};

use super::{BsdfSample, Material, Texture};
use crate::geometry::Rgb;

#[derive(Clone, Debug)]
pub struct Mask {
    pub opacity: Texture,
    pub nested: Material,
}

impl Mask {
    pub fn opacity(&self, uv: Vec2) -> f32 {
        let o = self.opacity.eval_1(uv);
        if o.is_nan() { 0.0 } else { o.clamp(0.0, 1.0) }
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> Rgb {
        self.nested.eval(wo, wi, uv) * self.opacity(uv)
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, uv: Vec2) -> f32 {
        self.nested.pdf(wo, wi, uv) * self.opacity(uv)
    }

    pub fn sample(&self, wo: Vec3, uv: Vec2, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let op = self.opacity(uv);
        if u_lobe < op {
            let mut s = self.nested.sample(wo, uv, u_lobe / op, u)?;
            s.f *= op;
            s.pdf *= op;
            return Some(s);
        }
        let pass = 1.0 - op;
        Some(BsdfSample {
            wi: -wo,
            f: Rgb::splat(pass / wo.z.abs().max(1e-8)),
            pdf: pass,
            delta: true,
            weight: Rgb::ONE,
        })
    }
}
