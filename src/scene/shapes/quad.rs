//! `quad` shape: a planar quad as two triangles, `vertices` in order around it (default the
//! rectangle [-1,1]² at z = 0 facing +z, Mitsuba's `rectangle`), UVs (0,0), (1,0), (1,1),
//! (0,1) at the four vertices.
//!
//! Parameters: `vertices`, `material`, `transform`, `emitter` (an area light,
//! `src/lights/area.rs`).

use std::sync::Arc;

use anyhow::{Result, bail};
use glam::{Vec2, Vec3};

use super::{BuildShape, Built, plan_mesh};
use crate::geometry::TriangleBuffers;
use crate::scene::{LoadCtx, Mesh, Plan, checks};

shape_desc! {
    /// A `[[shapes]]` entry of `type = "quad"`.
    {
        #[serde(skip_serializing_if = "Option::is_none")]
        pub vertices: Option<[[f32; 3]; 4]>,
        /// Texture coordinates of the four vertices (default (0,0), (1,0), (1,1), (0,1)).
        #[serde(skip_serializing_if = "Option::is_none")]
        pub uvs: Option<[[f32; 2]; 4]>,
    }
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, cx: &LoadCtx) {
        plan_mesh(plan, cx, self.emitter.as_ref());
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        let v = self.vertices.unwrap_or([
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ]);
        let m = super::placement(cx, &self.transform, what)?;
        let pos: Vec<[f32; 3]> = v
            .iter()
            .map(|p| m.transform_point3(Vec3::from(*p)).to_array())
            .collect();
        checks::positions(&format!("{what}: the quad (after the transforms)"), &pos)?;
        let t = self
            .uvs
            .unwrap_or([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        if t.iter().flatten().any(|c| !c.is_finite()) {
            bail!("{what}: field `uvs` must be finite, got {t:?}");
        }
        let uvs: Arc<[Vec2]> = t.iter().map(|&c| Vec2::from(c)).collect();
        let tris = Arc::new(TriangleBuffers::new(pos, vec![[0, 1, 2], [0, 2, 3]])?);
        let mesh = Mesh {
            attributes: Default::default(),
            tris,
            normals: None,
            uvs: Some(uvs),
        };
        let mesh = super::flipped(mesh, self.flip_normals)?;
        super::one_mesh(mesh, self.emitter.as_ref(), &self.material, what, cx)
    }
}
