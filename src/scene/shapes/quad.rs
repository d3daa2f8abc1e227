//! `quad` shape: a planar quad as two triangles, `vertices` in order around it (default the
//! rectangle [-1,1]² at z = 0 facing +z, Mitsuba's `rectangle`), UVs (0,0), (1,0), (1,1),
//! (0,1) at the four vertices.
//!
//! Parameters: `vertices`, `material`, `transform`, `emitter` (an area light,
//! `src/lights/area.rs`).

use std::sync::Arc;

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::{BuildShape, Built, Geom, MaterialRef, Part, plan_mesh};
use crate::geometry::TriangleBuffers;
use crate::lights::area::EmitterDesc;
use crate::scene::schema::TransformOp;
use crate::scene::{LoadCtx, Mesh, Plan, checks, transform};

/// A `[[shapes]]` entry of `type = "quad"`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vertices: Option<[[f32; 3]; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub transform: Vec<TransformOp>,
    /// Makes the shape an area light.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emitter: Option<EmitterDesc>,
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
        transform::check(&self.transform, "transform").context(what.to_string())?;
        let m = cx.world * transform::compose(&self.transform);
        let pos: Vec<[f32; 3]> = v
            .iter()
            .map(|p| m.transform_point3(Vec3::from(*p)).to_array())
            .collect();
        checks::positions(&format!("{what}: the quad (after the transforms)"), &pos)?;
        let uvs: Arc<[Vec2]> = Arc::new([
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ]);
        let tris = Arc::new(TriangleBuffers::new(pos, vec![[0, 1, 2], [0, 2, 3]])?);
        let mesh = Mesh {
            tris,
            normals: None,
            uvs: Some(uvs),
        };
        let light = match &self.emitter {
            Some(e) => Some(e.area_light(&mesh.tris, &mesh.uvs, what, cx)?),
            None => None,
        };
        Ok(Built {
            parts: vec![Part {
                name: what.to_string(),
                geom: Geom::Mesh(mesh),
                material: MaterialRef::Named(self.material.clone()),
                light,
            }],
            materials: Vec::new(),
        })
    }
}
