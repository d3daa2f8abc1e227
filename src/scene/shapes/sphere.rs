//! `sphere` shape: an analytic sphere (Embree user geometry intersected in f64), placed by
//! its `transform` (similarities only); with an `[shapes.emitter]` it is a sphere light
//! (`src/lights/sphere.rs`).
//!
//! Parameters: `center = [0, 0, 0]`, `radius = 1`, `uv = "luz"` (texture coordinates in world
//! axes, y up) or `"mitsuba"` (Mitsuba's: z up in the sphere's own frame, which `transform`
//! rotates), `material`, `transform`, `emitter`. The
//! centre and radius after every transform must lie within the coordinate range
//! (`crate::limits`).

use anyhow::{Context, Result, bail};
use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{BuildShape, Built, Geom, MaterialRef, Part};
use crate::geometry::SphereGeom;
use crate::lights::area::EmitterDesc;
use crate::lights::{Light, SphereLight, SphereSampling};
use crate::materials::ColorDesc;
use crate::scene::{LoadCtx, Plan, checks, transform};

shape_desc! {
    /// A `[[shapes]]` entry of `type = "sphere"`.
    {
        #[serde(default)]
        pub center: [f32; 3],
        #[serde(default = "default_radius")]
        pub radius: f32,
        /// Texture coordinates: `luz` (default; world axes, y up) or `mitsuba` (Mitsuba's
        /// sphere: z up in the sphere's own frame, which its `transform` rotates).
        #[serde(default, skip_serializing_if = "UvParam::is_luz")]
        pub uv: UvParam,
    }
}

/// A sphere's parameterisation, by name (see [`SphereUv`](crate::scene::SphereUv)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UvParam {
    #[default]
    Luz,
    Mitsuba,
}

impl UvParam {
    pub fn is_luz(&self) -> bool {
        *self == UvParam::Luz
    }
}

fn default_radius() -> f32 {
    1.0
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, _cx: &LoadCtx) {
        plan.spheres += 1;
        if self.emitter.is_some() {
            plan.count_light("sphere");
        }
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        if self.flip_normals {
            bail!("{what}: `flip_normals` is for meshes (a sphere cannot be turned inside out)");
        }
        let m = super::placement(cx, &self.transform, what)?;
        let center = m.transform_point3(Vec3::from(self.center));
        // A sphere stays a sphere under similarity transforms only.
        let scale = transform::uniform_scale(&m)
            .with_context(|| format!("{what}: a sphere's transform"))?;
        let radius = self.radius * scale;
        if radius.is_nan() || radius <= 0.0 {
            bail!("{what}: field `radius` must be positive, got {radius}");
        }
        let (c, r) = (
            "center (after the transforms)",
            "radius (after the transforms)",
        );
        checks::point(c, center).context(what.to_string())?;
        checks::length(r, radius).context(what.to_string())?;
        let light = match &self.emitter {
            None => None,
            Some(e) => Some(sphere_light(e, center, radius, cx, what)?),
        };
        Ok(Built {
            parts: vec![Part {
                name: what.to_string(),
                geom: Geom::Sphere(
                    SphereGeom { center, radius },
                    self.parameterisation(&m, scale),
                ),
                material: MaterialRef::Named(self.material.clone()),
                light,
            }],
            materials: Vec::new(),
        })
    }
}

impl Desc {
    /// The texture parameterisation; for Mitsuba's, the inverse of the placement's rotation
    /// (`scale` is its uniform scale; the transpose of a rotation is its inverse).
    fn parameterisation(&self, m: &glam::Mat4, scale: f32) -> crate::scene::SphereUv {
        match self.uv {
            UvParam::Luz => crate::scene::SphereUv::Luz,
            UvParam::Mitsuba => {
                let r = glam::Mat3::from_mat4(*m) * (1.0 / scale);
                crate::scene::SphereUv::Mitsuba(r.transpose())
            }
        }
    }
}

fn sphere_light(
    e: &EmitterDesc,
    center: Vec3,
    radius: f32,
    cx: &LoadCtx,
    what: &str,
) -> Result<(Light, String)> {
    let ColorDesc::Rgb(c) = &e.emission else {
        bail!("{what}: textured emission needs a mesh (quad or obj), not a sphere");
    };
    let name = e.name.clone().unwrap_or_else(|| what.to_string());
    let scene = e.sampling.as_ref().map(crate::settings::narrow).transpose();
    let scene = scene.with_context(|| format!("{what}: field `emitter.sampling` of a sphere"))?;
    let sampling = cx
        .sampling(&name, "sphere", scene)
        .context(what.to_string())?;
    let sampling = sampling.unwrap_or(SphereSampling::SolidAngle);
    if e.two_sided {
        bail!("{what}: a sphere light emits outwards only (`two_sided` is for meshes)");
    }
    e.check().context(what.to_string())?;
    let radiance = Vec3::from(*c) * e.emission_scale;
    let light = SphereLight::new(center, radius, radiance, sampling);
    Ok((Light::Sphere(light), name))
}
