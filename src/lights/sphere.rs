//! Sphere light: a sphere whose surface emits a uniform radiance `L` outwards (a diffuse
//! emitter; nothing is emitted into the sphere's inside).
//!
//! Parameters (scene file): a `sphere` shape (`center`, `radius`, its `transform`) with an
//! `[shapes.emitter]` table:
//! - `emission = [r, g, b]`: emitted radiance L (W/(m²·sr)) of every surface point, outwards
//! - `emission_scale = 1.0` multiplies it
//! - `sampling = "solid_angle"` (default) or `"area"` ([`SphereSampling`]); `name`
//!
//! ```toml
//! [[shapes]]
//! type = "sphere"
//! center = [0.0, 1.5, 0.0]
//! radius = 0.1
//! [shapes.emitter]
//! emission = [20.0, 20.0, 20.0]
//! sampling = "solid_angle"
//! ```
//!
//! Strategies, both returning a solid-angle pdf at the shading point:
//! - `area`: a uniform point on the whole sphere, density 1/A per area, converted to solid angle
//!   `p = d²/(A·|cos θ_o|)` (d the distance to the point, θ_o between its normal and `-wi`).
//!   Points on the far side are returned too (the sphere is also geometry and the shadow ray
//!   blocks them); points whose emitting side faces away from the shading point carry zero
//!   radiance but keep their density.
//! - `solid_angle`: uniform in the cone the sphere subtends, `sin θmax = r/d_c` (d_c the
//!   distance to the centre), `1 − cos θ = ξ₀(1 − cos θmax)`, `φ = 2πξ₁`, `p = 1/(2π(1 − cos θmax))`,
//!   with `1 − cos θmax` from `sin² θmax` without cancellation (a series below sin²(1.5°)), so
//!   r/d_c = 1e-7 still gives a finite, correct pdf in f32. The point on the sphere is found
//!   through the central angle α (pbrt-v4's `Sphere::Sample(ctx)`), relative to the centre and
//!   in f64. From a point on or inside the sphere (d_c ≤ r(1 + 1e-4)) it falls back to `area`,
//!   and so does `pdf_li`.
//!
//! Power: Φ = π·L·A = 4π²r²·L (one-sided diffuse emission).

use clap::ValueEnum;
use glam::{DVec3, Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI as PI64;

use super::{EmitterHit, LightSample, LightSampleContext, SceneSphere};
use super::{LightKind, LightSource};
use crate::geometry::{Frame, Rgb};
use crate::sampling::warp::{
    one_minus_cos_from_sin2, uniform_cone_pdf_stable, uniform_cone_stable, uniform_sphere,
};

/// Shading points closer to the centre than `r·(1 + INSIDE_MARGIN)` sample by area.
pub const INSIDE_MARGIN: f64 = 1e-4;

/// How [`SphereLight::sample_li`] picks points.
/// Deserialises from its scene name (`serde(rename_all = "snake_case")`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum SphereSampling {
    /// Uniform over the sphere's area (scene name `"area"`).
    Area,
    /// Uniform over the subtended cone (scene name `"solid_angle"`).
    #[default]
    SolidAngle,
}

impl SphereSampling {
    pub fn from_name(name: &str) -> Option<Self> {
        <Self as clap::ValueEnum>::from_str(name, false).ok()
    }
    pub fn name(self) -> &'static str {
        match self {
            SphereSampling::Area => "area",
            SphereSampling::SolidAngle => "solid_angle",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct SphereLight {
    pub center: Vec3,
    pub radius: f32,
    /// Emitted radiance L, outwards.
    pub radiance: Rgb,
    pub sampling: SphereSampling,
}

impl SphereLight {
    pub fn new(center: Vec3, radius: f32, radiance: Rgb, sampling: SphereSampling) -> Self {
        debug_assert!(center.is_finite() && radiance.is_finite());
        debug_assert!(
            radius > 0.0 && radius.is_finite(),
            "sphere radius must be > 0"
        );
        SphereLight {
            center,
            radius,
            radiance,
            sampling,
        }
    }

    /// Surface area 4πr² (f64: tiny radii square below f32's normal range otherwise).
    pub fn area(&self) -> f64 {
        4.0 * PI64 * (self.radius as f64).powi(2)
    }

    /// True when `p` is on or inside the sphere (`d_c ≤ r(1 + 1e-4)`): area sampling is used.
    pub fn is_inside(&self, p: Vec3) -> bool {
        let d = (self.center.as_dvec3() - p.as_dvec3()).length();
        d <= self.radius as f64 * (1.0 + INSIDE_MARGIN)
    }

    /// First intersection (t > 0) of the ray `p + t·w` with the sphere, in f64 relative to the
    /// centre (the discriminant as r² − |perpendicular offset|², without cancellation for far
    /// shading points). The normal is outward; `prim` is 0.
    pub fn first_hit(&self, p: Vec3, w: Vec3) -> Option<EmitterHit> {
        let r = self.radius as f64;
        let oc = p.as_dvec3() - self.center.as_dvec3();
        let w = w.as_dvec3().normalize();
        let b = oc.dot(w);
        let perp = oc - b * w;
        let disc = r * r - perp.length_squared();
        if disc < 0.0 || !disc.is_finite() {
            return None;
        }
        let c = oc.length_squared() - r * r;
        let q = -(b + disc.sqrt().copysign(b));
        let (mut t0, mut t1) = (q, if q != 0.0 { c / q } else { 0.0 });
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let t = if t0 > 0.0 { t0 } else { t1 };
        if t <= 0.0 {
            return None;
        }
        let n = (oc + t * w).normalize();
        Some(EmitterHit {
            p: (self.center.as_dvec3() + r * n).as_vec3(),
            n: n.as_vec3(),
            prim: 0,
        })
    }

    fn sample_area(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        let n = uniform_sphere(u);
        let r = self.radius as f64;
        // Relative to the centre: p_light − p = (c − p) + r·n̂, in f64 (the same arithmetic as
        // `pdf_li`, which matters where |cos θ_o| is tiny and the pdf ill-conditioned).
        let nd = n.as_dvec3().normalize();
        let v = (self.center.as_dvec3() - ctx.p.as_dvec3()) + r * nd;
        let d2 = v.length_squared();
        if d2 == 0.0 {
            return None;
        }
        let dist = d2.sqrt();
        let wi = v / dist;
        let cos_o = -nd.dot(wi);
        let pdf = d2 / (self.area() * cos_o.abs());
        if !pdf.is_finite() || pdf <= 0.0 || pdf > f32::MAX as f64 {
            return None;
        }
        Some(LightSample {
            radiance: if cos_o > 0.0 {
                self.radiance
            } else {
                Rgb::ZERO
            },
            wi: wi.as_vec3(),
            pdf: pdf as f32,
            dist: dist as f32,
            p_light: self.center + self.radius * n,
            n_light: n,
            delta: false,
        })
    }

    /// `(unit axis towards the centre, d_c, sin² θmax)` in f64.
    fn cone_of(&self, p: Vec3) -> (DVec3, f64, f64) {
        let to_c = self.center.as_dvec3() - p.as_dvec3();
        let dc = to_c.length();
        let s = self.radius as f64 / dc;
        (to_c / dc, dc, s * s)
    }

    fn sample_cone(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        let (axis, dc, sin2_max) = self.cone_of(ctx.p);
        let omc_max = one_minus_cos_from_sin2(sin2_max.min(1.0) as f32);
        if omc_max <= 0.0 {
            return None;
        }
        let pdf = uniform_cone_pdf_stable(omc_max);
        let cone = uniform_cone_stable(u, omc_max);
        let frame = Frame::from_normal(axis.as_vec3());
        // Central angle α between the sampled point's normal and the direction back to the
        // shading point: cos α = sin²θ/sin θmax + cos θ·√(1 − sin²θ/sin²θmax).
        let t = cone.one_minus_cos_theta as f64;
        let sin2 = t * (2.0 - t);
        let sin_max = sin2_max.sqrt();
        let q = (sin2 / sin2_max).clamp(0.0, 1.0);
        let cos_a = (sin2 / sin_max + (1.0 - t) * (1.0 - q).sqrt()).clamp(-1.0, 1.0);
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let (sp, cp) = (std::f32::consts::TAU * u.y).sin_cos();
        // Same azimuth as the direction, on the near side (n·axis = −cos α).
        let n_local = DVec3::new(sin_a * cp as f64, sin_a * sp as f64, -cos_a);
        let r = self.radius as f64;
        let dist = ((dc - r * cos_a).powi(2) + (r * sin_a).powi(2)).sqrt();
        let n_light = frame.to_world(n_local.as_vec3()).normalize();
        let wi = frame.to_world(cone.dir);
        Some(LightSample {
            radiance: self.radiance,
            wi,
            pdf,
            dist: dist as f32,
            p_light: self.center + self.radius * n_light,
            n_light,
            delta: false,
        })
    }
}

impl LightSource for SphereLight {
    const TYPE_NAME: &'static str = "sphere";
    const KIND: LightKind = LightKind::Area;

    fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        if self.sampling == SphereSampling::Area || self.is_inside(ctx.p) {
            self.sample_area(ctx, u)
        } else {
            self.sample_cone(ctx, u)
        }
    }

    /// Solid-angle density of `sample_li` for `wi` from `ctx.p`. `hit` is the FIRST intersection
    /// of the ray `ctx.p + t·wi` with the sphere (computed here, in f64, when `None`).
    /// - `solid_angle` (outside): `1/(2π(1 − cos θmax))` if the ray meets the sphere, else 0.
    /// - `area` (or inside): `d²/(A·|cos θ_o|)` at that first hit, the density of sampling that
    ///   very point (taken as `center + r·hit.n`, so pass the hit's outward normal). From outside, uniform area sampling also reaches the far-side point along
    ///   the same ray; this is not added in: the far point is blocked, so the integrator's MIS
    ///   weight concerns the near one only.
    fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3, hit: Option<&EmitterHit>) -> f32 {
        if self.sampling == SphereSampling::Area || self.is_inside(ctx.p) {
            let h = match hit {
                Some(h) => *h,
                None => match self.first_hit(ctx.p, wi) {
                    Some(h) => h,
                    None => return 0.0,
                },
            };
            // The point rebuilt from the hit's normal on the exact sphere, relative to the
            // centre in f64 as in the sampler: the f32 `hit.p` alone leaves |cos θ_o| inexact
            // at grazing angles.
            let n = h.n.as_dvec3().normalize();
            let v = (self.center.as_dvec3() - ctx.p.as_dvec3()) + self.radius as f64 * n;
            let d2 = v.length_squared();
            let cos_o = n.dot(v / d2.sqrt()).abs();
            let pdf = d2 / (self.area() * cos_o);
            if pdf.is_finite() { pdf as f32 } else { 0.0 }
        } else {
            let (axis, _dc, sin2_max) = self.cone_of(ctx.p);
            if hit.is_none() {
                // Does the ray meet the sphere? Perpendicular offset of the centre, in f64.
                let w = wi.as_dvec3().normalize();
                let along = axis.dot(w);
                let perp2 = (axis - along * w).length_squared();
                if along <= 0.0 || perp2 > sin2_max {
                    return 0.0;
                }
            }
            uniform_cone_pdf_stable(one_minus_cos_from_sin2(sin2_max.min(1.0) as f32))
        }
    }

    /// Emitted radiance of the surface point `hit` towards `w`: L on the outer side, else 0.
    fn l(&self, hit: &EmitterHit, w: Vec3) -> Rgb {
        if hit.n.dot(w) > 0.0 {
            self.radiance
        } else {
            Rgb::ZERO
        }
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        (self.radiance.as_dvec3() * (PI64 * self.area())).as_vec3()
    }

    fn bounds(&self) -> Option<super::LightBounds> {
        let phi =
            crate::geometry::luminance((self.radiance.as_dvec3() * (PI64 * self.area())).as_vec3());
        let r = Vec3::splat(self.radius);
        Some(super::LightBounds::omni(
            self.center - r,
            self.center + r,
            phi,
        ))
    }

    fn strategy_name(&self) -> &'static str {
        self.sampling.name()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx(p: Vec3) -> LightSampleContext {
        LightSampleContext { p, n: Vec3::ZERO }
    }

    #[test]
    fn tiny_cone_at_r_over_d_1e_7_is_finite_and_correct() {
        // The centre at the origin so p_light is representable to f32 precision of r (a centre
        // at 1e7 has an ulp of 1 = r: no f32 point could be closer than that).
        let l = SphereLight::new(Vec3::ZERO, 1.0, Rgb::ONE, SphereSampling::SolidAngle);
        let c = ctx(Vec3::new(0.0, 0.0, -1e7));
        let want = 1.0 / (2.0 * PI64 * 0.5e-14);
        for u in [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 0.25),
            Vec2::new(0.999, 0.9),
        ] {
            let s = l.sample_li(&c, u).unwrap();
            assert!(
                s.pdf.is_finite() && ((s.pdf as f64 - want) / want).abs() < 1e-5,
                "{}",
                s.pdf
            );
            // The point lies on the sphere, on the near side, ~d_c − r away.
            let off = (s.p_light.as_dvec3() - l.center.as_dvec3()).length();
            assert!((off - 1.0).abs() < 1e-5, "{off}");
            assert!(s.n_light.z < 0.0);
            assert!((s.dist as f64 - (1e7 - 1.0)).abs() < 2.0, "{}", s.dist);
            let p = l.pdf_li(&c, s.wi, None);
            assert!(p > 0.0 && ((p - s.pdf) / s.pdf).abs() < 1e-6);
        }
    }

    #[test]
    fn inside_falls_back_to_area() {
        let l = SphereLight::new(Vec3::ZERO, 2.0, Rgb::ONE, SphereSampling::SolidAngle);
        let c = ctx(Vec3::new(0.5, 0.0, 0.0));
        assert!(l.is_inside(c.p));
        let s = l.sample_li(&c, Vec2::new(0.3, 0.7)).unwrap();
        // From inside the emitting side faces away: zero radiance, a proper area density.
        assert_eq!(s.radiance, Rgb::ZERO);
        assert!((s.p_light.length() - 2.0).abs() < 1e-5);
        let p = l.pdf_li(&c, s.wi, None);
        assert!(((p - s.pdf) / s.pdf).abs() < 1e-4, "{p} vs {}", s.pdf);
        // On the surface too.
        assert!(l.is_inside(Vec3::new(2.0, 0.0, 0.0)));
    }

    #[test]
    fn first_hit_is_the_near_side() {
        let l = SphereLight::new(
            Vec3::new(0.0, 0.0, 10.0),
            1.0,
            Rgb::ONE,
            SphereSampling::Area,
        );
        let h = l.first_hit(Vec3::ZERO, Vec3::Z).unwrap();
        assert!((h.p.z - 9.0).abs() < 1e-6 && h.n.z < -0.999);
        assert!(l.first_hit(Vec3::ZERO, -Vec3::Z).is_none());
        assert!(l.first_hit(Vec3::ZERO, Vec3::X).is_none());
    }
}
