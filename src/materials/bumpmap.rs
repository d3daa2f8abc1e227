//! Mitsuba 3's `bumpmap` (3.9.1's `bumpmap.cpp`): a nested material whose shading normal is
//! tilted by the gradient of a height texture.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `height` | (required) | a `bitmap` (or a constant, which does nothing): its luminance is the height |
//! | `scale` | 1 | multiplies the height's gradient |
//! | `material` | (required) | the nested material's table |
//! | `flip_invalid_normals` | `true` | where the viewer is behind the bumped normal, mirror its tangential part |
//! | `use_shadowing_function` | `true` | the terminator-smoothing shadowing term ([`super::perturbed`]) |
//!
//! As in Mitsuba, with g = scale · ∇h(u, v) (the bilinear lookup's exact gradient,
//! [`super::Bitmap::eval_1_grad`]; zero for `nearest`) and n the shading normal:
//! ∂p/∂u' = ∂p/∂u + n (g.x − n·∂p/∂u), likewise for v, and the bumped normal is
//! normalize(∂p/∂u' × ∂p/∂v'), turned to the geometric normal's side. Its tangent is
//! Mitsuba's too: the world ∂p/∂u made orthogonal to the normal's *local* coordinates (an
//! arbitrary turn about the normal, which only anisotropic nested materials see). Where
//! the bumped normal is degenerate the frame stays unperturbed (Mitsuba: NaN).
//!
//! ```toml
//! [materials.stucco]
//! type = "bumpmap"
//! height = { bitmap = "stucco_height.png", raw = true }
//! scale = 0.5
//! material = { type = "diffuse", reflectance = [0.7, 0.7, 0.65] }
//! ```

use anyhow::{Context, Result, bail};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::normalmap::yes;
use super::perturbed::{Perturbed, frame_about};
use super::{BsdfSample, BuildMaterial, ColorDesc, Material, MaterialDesc, ShadingPoint, Texture};
use crate::geometry::{Frame, Rgb};
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "bumpmap"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    pub height: ColorDesc,
    #[serde(default = "one")]
    pub scale: f32,
    pub material: Box<MaterialDesc>,
    #[serde(default = "yes")]
    pub flip_invalid_normals: bool,
    #[serde(default = "yes")]
    pub use_shadowing_function: bool,
}

fn one() -> f32 {
    1.0
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.height.images();
        v.extend(self.material.desc().images());
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        if !self.scale.is_finite() {
            bail!("field `scale` must be finite, got {}", self.scale);
        }
        let height = self.height.texture(cx).context("in `height`")?;
        if !matches!(height, Texture::Bitmap(_) | Texture::Constant(_)) {
            bail!(
                "field `height` must be a `bitmap` or a constant (the textures with a gradient, as in Mitsuba 3.9.1), got {:?}",
                self.height
            );
        }
        Ok(Material::BumpMap(Box::new(BumpMap {
            height,
            scale: self.scale,
            flip_invalid_normals: self.flip_invalid_normals,
            inner: Perturbed {
                nested: self.material.desc().build(cx).context("in `material`")?,
                shadowing: self.use_shadowing_function,
            },
        })))
    }
}

#[derive(Clone, Debug)]
pub struct BumpMap {
    /// A bitmap or a constant.
    pub height: Texture,
    pub scale: f32,
    pub flip_invalid_normals: bool,
    pub inner: Perturbed,
}

impl BumpMap {
    /// The height's gradient in (u, v), times `scale`.
    fn gradient(&self, sp: &ShadingPoint) -> Vec2 {
        match &self.height {
            Texture::Bitmap(b) => b.eval_1_grad(sp.uv) * self.scale,
            _ => Vec2::ZERO,
        }
    }

    /// The perturbed frame in the unperturbed one's coordinates, for the viewer `wo`.
    pub fn frame(&self, wo: Vec3, sp: &ShadingPoint) -> Frame {
        let g = self.gradient(sp);
        let n = sp.frame.n;
        let dpdu = sp.dpdu + n * (g.x - n.dot(sp.dpdu));
        let dpdv = sp.dpdv + n * (g.y - n.dot(sp.dpdv));
        let mut nb = dpdu.cross(dpdv).normalize_or_zero();
        if nb == Vec3::ZERO || !nb.is_finite() {
            return Frame::from_normal(Vec3::Z);
        }
        if sp.ng.dot(nb) < 0.0 {
            nb = -nb;
        }
        let mut nl = sp.frame.to_local(nb);
        if self.flip_invalid_normals && wo.z * wo.dot(nl) <= 0.0 {
            nl = Vec3::new(-nl.x, -nl.y, nl.z);
        }
        frame_about(nl, sp.dpdu).unwrap_or_else(|| Frame::from_normal(Vec3::Z))
    }

    pub fn eval(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> Rgb {
        self.inner.eval(&self.frame(wo, sp), wo, wi, sp)
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3, sp: &ShadingPoint) -> f32 {
        self.inner.pdf(&self.frame(wo, sp), wo, wi, sp)
    }

    pub fn sample(&self, wo: Vec3, sp: &ShadingPoint, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        self.inner.sample(&self.frame(wo, sp), wo, sp, u_lobe, u)
    }
}
