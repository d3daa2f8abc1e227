//! `instance` shape: a placement of a named mesh (`[meshes.NAME]`, a PLY or OBJ file) through
//! an Embree instance: the mesh's data and BVH are stored once however many instances there
//! are. The loader loads each named mesh on its first use ([`MeshDesc::load`]).
//!
//! Parameters: `mesh` (the name), `material`, `transform` (the instance's, object to world).
//! `[meshes.NAME]`: `file`, `transform` (applied to the mesh's own vertices first), and as on
//! `obj`/`ply` shapes `flip_tex_coords` (v ← 1 − v), `face_normals` (drop the file's shading
//! normals) and `flip_normals` (turn the triangles over), all false by default.

use std::path::Path;

use anyhow::{Context, Result, bail};
use glam::Mat4;
use serde::{Deserialize, Serialize};

use super::{BuildShape, Built, Geom, MaterialRef, Part};
use crate::scene::obj::load_obj;
use crate::scene::schema::TransformOp;
use crate::scene::{LoadCtx, Mesh, Plan, transform};

/// A `[[shapes]]` entry of `type = "instance"`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    pub mesh: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub transform: Vec<TransformOp>,
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, _cx: &LoadCtx) {
        plan.instances += 1;
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        let m = super::placement(cx, &self.transform, what)?;
        if !m.is_finite() || m.determinant() == 0.0 {
            bail!("{what}: the instance transform is singular or not finite");
        }
        Ok(Built {
            parts: vec![Part {
                name: format!("{what} ({})", self.mesh),
                geom: Geom::Instance {
                    mesh: self.mesh.clone(),
                    to_world: m,
                },
                material: MaterialRef::Named(self.material.clone()),
                light: None,
            }],
            materials: Vec::new(),
        })
    }
}

/// A named mesh (`[meshes.NAME]`): a PLY or OBJ file (all OBJ objects together), stored once
/// and placed by `instance` shapes.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDesc {
    pub file: String,
    /// Applied to the mesh's own vertices (its object space), before any instance transform.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub transform: Vec<TransformOp>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub flip_tex_coords: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub face_normals: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub flip_normals: bool,
    /// As on `obj` and `ply` shapes: Mitsuba's vertex normals where the file has none.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub compute_normals: bool,
    /// As on `obj` shapes: the whole OBJ as one mesh.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub single_mesh: bool,
}

impl MeshDesc {
    /// Loads the mesh `name` (its file read through `cx`).
    pub fn load(&self, name: &str, cx: &LoadCtx) -> Result<Vec<Mesh>> {
        transform::check(&self.transform, &format!("meshes.{name}.transform"))?;
        let path = cx.open(&self.file);
        let m = transform::compose(&self.transform);
        let meshes = load_mesh_file(&path, &m, self.single_mesh, cx)
            .with_context(|| format!("mesh `{name}`: file {}", path.display()))?;
        meshes
            .into_iter()
            .map(|m| {
                super::finished(
                    m,
                    self.flip_tex_coords,
                    self.face_normals,
                    self.compute_normals,
                    self.flip_normals,
                )
            })
            .collect()
    }
}

/// Loads a mesh file by extension: `.ply` / `.ply.gz` as one mesh, `.obj` as one mesh per
/// object, or as one mesh with `single_mesh` (MTL materials ignored: an instance's
/// `material` applies).
pub fn load_mesh_file(path: &Path, m: &Mat4, single_mesh: bool, cx: &LoadCtx) -> Result<Vec<Mesh>> {
    let name = path.to_string_lossy().to_ascii_lowercase();
    if name.ends_with(".ply") || name.ends_with(".ply.gz") {
        Ok(vec![super::ply::load_ply(path, m, &cx.mesh_attributes)?])
    } else if name.ends_with(".obj") {
        let objs = load_obj(path, m, false, false, single_mesh, cx)?;
        Ok(objs.objects.into_iter().map(|o| o.mesh).collect())
    } else {
        bail!("unknown mesh format (expected .ply, .ply.gz or .obj)")
    }
}
