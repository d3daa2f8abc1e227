//! What Mitsuba 3's `bumpmap` and `normalmap` share: a nested material evaluated in a
//! perturbed shading frame, given in the coordinates of the unperturbed one (3.9.1's
//! `bumpmap.cpp` and `normalmap.cpp`).
//!
//! - A direction counts only where it lies on the same side of both frames' normals (the
//!   light's, or the sampled, direction `wi`; the viewer's is not checked, as in Mitsuba).
//! - With `use_shadowing_function` the value is times the shadowing term of Conty Estevez et
//!   al. 2019 (`normalmap_helpers.h`), which smooths the terminator of a tilted normal.
//! - luz's materials return f without the cosine, and the integrator multiplies by
//!   |cos θi| in the unperturbed frame. Mitsuba's nested value carries the cosine in the
//!   perturbed frame, so the value here is f_nested · |cos θi'| / |cos θi|. Sampled
//!   throughputs are then the nested material's own, times the shadowing term.

use glam::{Vec2, Vec3};

use super::{BsdfSample, Material, ShadingPoint};
use crate::geometry::{Frame, Rgb};

/// A nested material in a perturbed frame.
#[derive(Clone, Debug)]
pub struct Perturbed {
    pub nested: Material,
    /// Mitsuba's `use_shadowing_function`.
    pub shadowing: bool,
}

/// The shadowing term for the perturbed normal `n` and the direction `wi`, both in the
/// unperturbed frame (Mitsuba's `eval_shadow_terminator`).
pub fn shadow_terminator(n: Vec3, wi: Vec3) -> f32 {
    let alpha2 = (0.125 * tan_theta_2(n)).min(1.0);
    2.0 / (1.0 + (1.0 + alpha2 * tan_theta_2(wi)).sqrt())
}

fn tan_theta_2(v: Vec3) -> f32 {
    (1.0 - v.z * v.z).max(0.0) / (v.z * v.z)
}

impl Perturbed {
    /// The shading point the nested material sees: the perturbed frame, in world space.
    fn nested_point<'a>(sp: &ShadingPoint<'a>, pf: &Frame) -> ShadingPoint<'a> {
        ShadingPoint {
            frame: Frame {
                s: sp.frame.to_world(pf.s),
                t: sp.frame.to_world(pf.t),
                n: sp.frame.to_world(pf.n),
            },
            ..*sp
        }
    }

    /// The shadowing term and the cosine ratio |cos θi'| / |cos θi| that turn the nested
    /// value into luz's f in the unperturbed frame; `None` where `wi` lies on different
    /// sides of the two normals.
    fn factors(&self, pf: &Frame, wi: Vec3, wi_p: Vec3) -> Option<(f32, f32)> {
        if wi.z * wi_p.z <= 0.0 {
            return None;
        }
        let shadow = if self.shadowing {
            shadow_terminator(pf.n, wi)
        } else {
            1.0
        };
        Some((shadow, (wi_p.z / wi.z).abs()))
    }

    pub fn eval(&self, pf: &Frame, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        let wi_p = pf.to_local(wi);
        let Some((shadow, ratio)) = self.factors(pf, wi, wi_p) else {
            return Rgb::ZERO;
        };
        let f = self
            .nested
            .eval(pf.to_local(wo), wi_p, &Self::nested_point(sp, pf));
        f * (shadow * ratio)
    }

    pub fn pdf(&self, pf: &Frame, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        let wi_p = pf.to_local(wi);
        if wi.z * wi_p.z <= 0.0 {
            return 0.0;
        }
        self.nested
            .pdf(pf.to_local(wo), wi_p, &Self::nested_point(sp, pf))
    }

    pub fn sample(
        &self,
        pf: &Frame,
        wo: Vec3,
        sp: &ShadingPoint,
        u_lobe: f32,
        u: Vec2,
    ) -> Option<BsdfSample> {
        let s = self
            .nested
            .sample(pf.to_local(wo), &Self::nested_point(sp, pf), u_lobe, u)?;
        let wi = pf.to_world(s.wi);
        let (shadow, ratio) = self.factors(pf, wi, s.wi)?;
        Some(BsdfSample {
            wi,
            f: s.f * (shadow * ratio),
            pdf: s.pdf,
            delta: s.delta,
            weight: s.weight * shadow,
        })
    }
}

/// The frame about the unit normal `n` whose tangent is `t` made orthogonal to it (Mitsuba's
/// Gram–Schmidt step), or any frame about `n` where that vanishes; `None` where `n` is not a
/// usable normal (zero or not finite).
pub fn frame_about(n: Vec3, t: Vec3) -> Option<Frame> {
    let n = n.normalize_or_zero();
    if n == Vec3::ZERO {
        return None;
    }
    let s = (t - n * n.dot(t)).normalize_or_zero();
    if s == Vec3::ZERO {
        return Some(Frame::from_normal(n));
    }
    Some(Frame {
        s,
        t: n.cross(s),
        n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shadowing_is_one_for_the_unperturbed_normal_and_falls_towards_grazing() {
        assert_eq!(shadow_terminator(Vec3::Z, Vec3::new(0.6, 0.0, 0.8)), 1.0);
        let n = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
        let steep = shadow_terminator(n, Vec3::new(0.99, 0.0, 0.141));
        let high = shadow_terminator(n, Vec3::new(0.1, 0.0, 0.995));
        assert!(steep < high && high < 1.0 && steep > 0.0, "{steep} {high}");
    }

    #[test]
    fn frames_about_bad_normals_are_refused() {
        assert!(frame_about(Vec3::ZERO, Vec3::X).is_none());
        assert!(frame_about(Vec3::splat(f32::NAN), Vec3::X).is_none());
        let f = frame_about(Vec3::X, Vec3::X).unwrap();
        assert!(f.s.dot(Vec3::X).abs() < 1e-6 && f.n == Vec3::X);
    }
}
