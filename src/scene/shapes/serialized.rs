//! `serialized` shape: one mesh of a Mitsuba `.serialized` file (the reader is
//! `src/scene/serialized.rs`), as Mitsuba 3.9.1's `serialized.cpp` loads it.
//!
//! | field | default | |
//! |---|---|---|
//! | `file` | | relative to the scene file |
//! | `shape_index` | `0` | which mesh of the file |
//! | `face_normals` | `false` | flat shading: the file's normals dropped, none computed |
//! | `flip_normals` | `false` | winding and normals reversed |
//! | `material`, `transform`, `emitter` | | an emitter makes an area light |
//!
//! Positions are transformed, normals by the inverse transpose and normalised, texture
//! coordinates kept. Without normals in the file (and without `face_normals`) vertex normals
//! are computed as Mitsuba computes them (angle-weighted face normals, on the transformed
//! positions). Every vertex, after the transforms, must lie within the coordinate range.

use std::sync::Arc;

use anyhow::{Context, Result, bail};
use glam::{Vec2, Vec3};

use super::{BuildShape, Built, plan_mesh};
use crate::geometry::TriangleBuffers;
use crate::scene::{LoadCtx, Mesh, Plan, checks, serialized, transform};

shape_desc! {
    /// A `[[shapes]]` entry of `type = "serialized"`.
    {
        pub file: String,
        #[serde(default, skip_serializing_if = "is_zero")]
        pub shape_index: u32,
        /// Flat shading: the file's vertex normals are dropped and none are computed.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        pub face_normals: bool,
    }
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, cx: &LoadCtx) {
        plan_mesh(plan, cx, self.emitter.as_ref());
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        let m = super::placement(cx, &self.transform, what)?;
        let path = cx.open(&self.file);
        let context = || format!("{what}: serialized file {}", path.display());
        if !path.exists() {
            bail!("{}: file not found", context());
        }
        let s = serialized::read(&path, self.shape_index).with_context(context)?;
        if s.faces.is_empty() {
            bail!("{}: mesh {} has no faces", context(), self.shape_index);
        }
        let positions: Vec<[f32; 3]> = s
            .positions
            .iter()
            .map(|p| m.transform_point3(Vec3::from(*p)).to_array())
            .collect();
        checks::positions(&format!("{}: the mesh", context()), &positions)?;
        let nm = transform::normal_matrix(&m);
        let normals = match (self.face_normals, &s.normals) {
            (true, _) => None,
            (false, Some(n)) => Some(
                n.iter()
                    .map(|v| (nm * Vec3::from(*v)).normalize_or_zero())
                    .collect(),
            ),
            (false, None) => Some(serialized::vertex_normals(&positions, &s.faces)),
        };
        let uvs = s
            .texcoords
            .map(|t| t.iter().map(|&c| Vec2::from(c)).collect::<Arc<[Vec2]>>());
        let tris = TriangleBuffers::new(positions, s.faces).with_context(context)?;
        let mesh = Mesh {
            attributes: Default::default(),
            tris: Arc::new(tris),
            normals,
            uvs,
        };
        let mesh = super::flipped(mesh, self.flip_normals)?;
        super::one_mesh(mesh, self.emitter.as_ref(), &self.material, what, cx)
    }
}
