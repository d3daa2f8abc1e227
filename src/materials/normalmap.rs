//! Mitsuba 3's `normalmap` (3.9.1's `normalmap.cpp`): a nested material whose shading normal
//! is read from a texture.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `normalmap` | (required) | colour c (a bitmap, an image or a constant); the normal is 2c − 1 in the shading frame (x along ∂p/∂u) |
//! | `material` | (required) | the nested material's table |
//! | `flip_invalid_normals` | `true` | where the viewer is behind the mapped normal, mirror its tangential part |
//! | `use_shadowing_function` | `true` | the terminator-smoothing shadowing term ([`super::perturbed`]) |
//!
//! The perturbed frame is Mitsuba's: n = normalize(2c − 1), its tangent (1, 0, 0) made
//! orthogonal to n. A texel that gives no usable normal (c = ½ in every channel) leaves the
//! frame unperturbed, where Mitsuba would produce NaN. Normal maps are usually 8-bit images
//! stored without sRGB encoding: give them `raw = true`.
//!
//! ```toml
//! [materials.tiles]
//! type = "normalmap"
//! normalmap = { bitmap = "tiles_normal.png", raw = true }
//! material = { type = "diffuse", reflectance = [0.6, 0.5, 0.4] }
//! ```

use anyhow::{Context, Result, bail};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::perturbed::{Perturbed, frame_about};
use super::{BsdfSample, BuildMaterial, ColorDesc, Material, MaterialDesc, ShadingPoint, Texture};
use crate::geometry::{Frame, Rgb};
use crate::scene::LoadCtx;

/// A `[materials.NAME]` table of `type = "normalmap"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    pub normalmap: ColorDesc,
    pub material: Box<MaterialDesc>,
    #[serde(default = "yes")]
    pub flip_invalid_normals: bool,
    #[serde(default = "yes")]
    pub use_shadowing_function: bool,
}

pub fn yes() -> bool {
    true
}

impl BuildMaterial for Desc {
    fn images(&self) -> Vec<&str> {
        let mut v = self.normalmap.images();
        v.extend(self.material.desc().images());
        v
    }

    fn build(&self, cx: &LoadCtx) -> Result<Material> {
        let normals = cx
            .vector_lookups(|| self.normalmap.texture(cx))
            .context("in `normalmap`")?;
        if matches!(normals, Texture::Checkerboard(_)) {
            bail!(
                "field `normalmap` cannot be a checkerboard (Mitsuba 3.9.1's has no colour lookup for normals, `eval_3`)"
            );
        }
        Ok(Material::NormalMap(Box::new(NormalMap {
            normals,
            flip_invalid_normals: self.flip_invalid_normals,
            inner: Perturbed {
                nested: self.material.desc().build(cx).context("in `material`")?,
                shadowing: self.use_shadowing_function,
            },
        })))
    }
}

#[derive(Clone, Debug)]
pub struct NormalMap {
    pub normals: Texture,
    pub flip_invalid_normals: bool,
    pub inner: Perturbed,
}

impl NormalMap {
    /// The perturbed frame in the unperturbed one's coordinates, for the viewer `wo`.
    pub fn frame(&self, wo: Vec3, sp: &ShadingPoint) -> Frame {
        let mut n = self.normals.eval_at(sp) * 2.0 - Vec3::ONE;
        if self.flip_invalid_normals && wo.z * wo.dot(n) <= 0.0 {
            n = Vec3::new(-n.x, -n.y, n.z);
        }
        frame_about(n, Vec3::X).unwrap_or_else(|| Frame::from_normal(Vec3::Z))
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
