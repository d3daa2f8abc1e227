//! Line-segment light: a thin, isotropically emitting segment (a neon tube seen from afar).
//!
//! Parameters (scene file):
//! - `p0 = [x, y, z]`, `p1 = [x, y, z]`: the endpoints (distinct after `world`, within the
//!   coordinate range)
//! - `intensity = [r, g, b]`: intensity per unit length I (W/(sr·m)), ≥ 0
//! - `sampling = "angle"` (default) or `"uniform"` ([`LineSampling`])
//!
//! ```toml
//! [[lights]]
//! type = "line"
//! p0 = [-0.5, 1.9, 0.0]
//! p1 = [0.5, 1.9, 0.0]
//! intensity = [4.0, 4.0, 4.0]
//! sampling = "angle"
//! ```
//!
//! Each element dl emits I·dl (W/sr) isotropically, so a point at distance r(l) whose normal
//! makes the angle θ_i with the direction to the element receives E = ∫ I cos θ_i / r² dl.
//! No ray can hit a segment, so it is a delta light for MIS: `is_delta()`, `pdf_li` = 0.
//!
//! **What a sample carries.** A point x(l) is drawn with a density `p_len(l)` per unit length;
//! the returned `LightSample` has `delta = true`, `pdf = 1`, and the per-length density folded
//! into `radiance = I / (r² · p_len)`, so the integrator's usual `f · |cos θ_i| · radiance / pdf`
//! is an unbiased estimate of the segment's contribution:
//! - `uniform`: `p_len = 1/length`, `radiance = I·length/r²`;
//! - `angle`: the point on the infinite line is parametrised by its angle θ from the foot of
//!   the perpendicular (distance h): l = l_foot + h·tan θ, θ uniform in [θ₀, θ₁] (the segment's
//!   ends), so `p_len = (h/r²)/(θ₁ − θ₀)` and `radiance = I·(θ₁ − θ₀)/h`.
//!
//! When the shading point is (nearly) on the line's extension — h < 1e-3 × its distance to the
//! segment along the line, or θ₁ − θ₀ < 1e-12 — the angle map is ill-conditioned and `angle`
//! falls back to `uniform` (as does [`LineLight::pdf_t`]). A point on the segment itself gets
//! no sample. Power: Φ = I·length·4π.

use clap::ValueEnum;
use glam::{DVec3, Vec2, Vec3};
use std::f32::consts::PI;

use super::{LightKind, LightSource};
use super::{LightSample, LightSampleContext, SceneSphere};
use crate::geometry::Rgb;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light};
use crate::scene::{LoadCtx, checks};

/// A `[[lights]]` entry of `type = "line"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub p0: [f32; 3],
    pub p1: [f32; 3],
    /// Intensity per unit length, W/(sr·m), emitted isotropically.
    pub intensity: [f32; 3],
    /// `angle` (default) or `uniform`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampling: Option<LineSampling>,
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn build(&self, cx: &LoadCtx, name: &str) -> Result<Light> {
        let sampling = cx.sampling(name, "line", self.sampling)?;
        let sampling = sampling.unwrap_or(LineSampling::Angle);
        checks::emission("intensity", &self.intensity)?;
        let p0 = cx.world.transform_point3(Vec3::from(self.p0));
        let p1 = cx.world.transform_point3(Vec3::from(self.p1));
        checks::point("p0", p0)?;
        checks::point("p1", p1)?;
        // Compared after the transform: a huge translation can merge distinct endpoints.
        if p0 == p1 {
            bail!("the line light's endpoints coincide");
        }
        Ok(Light::Line(LineLight::new(
            p0,
            p1,
            Vec3::from(self.intensity),
            sampling,
        )))
    }
}

/// How [`LineLight::sample_li`] picks points on the segment.
/// Deserialises from its scene name (`serde(rename_all = "snake_case")`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum LineSampling {
    /// Uniform in length (scene name `"uniform"`).
    Uniform,
    /// Uniform in the angle subtended at the shading point (scene name `"angle"`).
    #[default]
    Angle,
}

impl LineSampling {
    pub fn from_name(name: &str) -> Option<Self> {
        <Self as clap::ValueEnum>::from_str(name, false).ok()
    }
    pub fn name(self) -> &'static str {
        match self {
            LineSampling::Uniform => "uniform",
            LineSampling::Angle => "angle",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct LineLight {
    pub p0: Vec3,
    pub p1: Vec3,
    /// Intensity per unit length, W/(sr·m).
    pub intensity: Rgb,
    pub sampling: LineSampling,
}

/// The shading point relative to the line, in f64 and length units along it from `p0`.
#[derive(Clone, Copy, Debug)]
struct Geom {
    len: f64,
    /// Foot of the perpendicular, as a length along the line from `p0`.
    foot: f64,
    /// Distance from the line.
    h: f64,
    /// Angles of `p0` and `p1` from the perpendicular, when the angle map is used.
    angles: Option<(f64, f64)>,
}

impl LineLight {
    pub fn new(p0: Vec3, p1: Vec3, intensity: Rgb, sampling: LineSampling) -> Self {
        debug_assert!(p0.is_finite() && p1.is_finite() && intensity.is_finite());
        debug_assert!(p0 != p1, "line light needs two distinct endpoints");
        LineLight {
            p0,
            p1,
            intensity,
            sampling,
        }
    }

    pub fn length(&self) -> f64 {
        (self.p1.as_dvec3() - self.p0.as_dvec3()).length()
    }

    fn geom(&self, p: Vec3) -> Geom {
        let (a, b) = (self.p0.as_dvec3(), self.p1.as_dvec3());
        let len = (b - a).length();
        let dir = (b - a) / len;
        let d = p.as_dvec3() - a;
        let foot = d.dot(dir);
        let h = (d - foot * dir).length();
        let beyond = if foot < 0.0 {
            -foot
        } else if foot > len {
            foot - len
        } else {
            0.0
        };
        let mut angles = None;
        if self.sampling == LineSampling::Angle && h > 0.0 && h >= 1e-3 * beyond {
            let (t0, t1) = ((-foot).atan2(h), (len - foot).atan2(h));
            if t1 - t0 > 1e-12 {
                angles = Some((t0, t1));
            }
        }
        Geom {
            len,
            foot,
            h,
            angles,
        }
    }

    /// Whether `p` lies on the segment (h ≤ 1e-9·length with the foot inside): no sample.
    fn on_segment(g: &Geom) -> bool {
        g.h <= 1e-9 * g.len && (0.0..=g.len).contains(&g.foot)
    }

    fn pdf_t_of(g: &Geom, t: f64) -> f64 {
        if !(0.0..=1.0).contains(&t) {
            return 0.0;
        }
        match g.angles {
            Some((t0, t1)) => {
                let x = t * g.len - g.foot;
                g.len * g.h / ((g.h * g.h + x * x) * (t1 - t0))
            }
            None => 1.0,
        }
    }

    /// Samples the parameter `t ∈ [0, 1]` (x = p0 + t·(p1 − p0)) as seen from `p`, with its
    /// density per unit `t` (`= length · p_len`). For tests and for `sample_li`.
    pub fn sample_t(&self, p: Vec3, u: f32) -> Option<(f64, f64)> {
        let g = self.geom(p);
        if Self::on_segment(&g) {
            return None;
        }
        let t = match g.angles {
            Some((t0, t1)) => {
                let theta = t0 + u as f64 * (t1 - t0);
                ((g.foot + g.h * theta.tan()) / g.len).clamp(0.0, 1.0)
            }
            None => u as f64,
        };
        Some((t, Self::pdf_t_of(&g, t)))
    }

    /// Density per unit `t` with which [`LineLight::sample_t`] returns `t` from `p`.
    pub fn pdf_t(&self, p: Vec3, t: f64) -> f64 {
        let g = self.geom(p);
        if Self::on_segment(&g) {
            0.0
        } else {
            Self::pdf_t_of(&g, t)
        }
    }
}

impl LightSource for LineLight {
    const TYPE_NAME: &'static str = "line";
    const KIND: LightKind = LightKind::DeltaLine;

    fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        let (t, pdf_t) = self.sample_t(ctx.p, u.x)?;
        let (a, b) = (self.p0.as_dvec3(), self.p1.as_dvec3());
        let x: DVec3 = a + t * (b - a);
        let v = x - ctx.p.as_dvec3();
        let r2 = v.length_squared();
        if r2 == 0.0 || pdf_t <= 0.0 {
            return None;
        }
        let r = r2.sqrt();
        // radiance / pdf = I / (r² p_len), p_len = pdf_t / length.
        let w = self.length() / (r2 * pdf_t);
        let radiance = (self.intensity.as_dvec3() * w).as_vec3();
        if !radiance.is_finite() {
            return None;
        }
        Some(LightSample {
            radiance,
            wi: (v / r).as_vec3(),
            pdf: 1.0,
            dist: r as f32,
            p_light: x.as_vec3(),
            n_light: Vec3::ZERO,
            delta: true,
        })
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        self.intensity * (self.length() as f32 * 4.0 * PI)
    }

    fn bounds(&self) -> Option<super::LightBounds> {
        let phi = crate::geometry::luminance(self.intensity * (self.length() as f32 * 4.0 * PI));
        let (lo, hi) = (self.p0.min(self.p1), self.p0.max(self.p1));
        Some(super::LightBounds::omni(lo, hi, phi))
    }

    fn strategy_name(&self) -> &'static str {
        self.sampling.name()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_the_extension_and_near_the_line_no_nan() {
        let l = LineLight::new(Vec3::ZERO, Vec3::X, Rgb::ONE, LineSampling::Angle);
        let pts = [
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(-3.0, 1e-9, 0.0),
            Vec3::new(2.0, 1e-30, 0.0),
            Vec3::new(0.5, 1e-12, 0.0),
            Vec3::new(0.5, 1e-6, 0.0),
        ];
        for p in pts {
            for u in [0.0, 0.3, 0.999_999] {
                let c = LightSampleContext { p, n: Vec3::Y };
                if let Some(s) = l.sample_li(&c, Vec2::new(u, 0.5)) {
                    assert!(
                        s.radiance.is_finite() && s.wi.is_finite() && s.dist > 0.0,
                        "{p} {s:?}"
                    );
                }
                if let Some((t, pdf)) = l.sample_t(p, u) {
                    assert!((0.0..=1.0).contains(&t) && pdf.is_finite() && pdf > 0.0);
                }
            }
        }
        // On the segment: nothing.
        assert!(l.sample_t(Vec3::new(0.5, 0.0, 0.0), 0.5).is_none());
    }
}
