//! `ply` shape: one triangle mesh from a Stanford PLY file (ASCII or binary, `.gz` too; the
//! reader is `src/scene/ply.rs`), with its normals and UVs when the file has them.
//!
//! Parameters: `file` (relative to the scene file), `flip_tex_coords` (v ← 1 − v, default
//! false), `face_normals` (ignore the file's normals, default false), `material`, `transform`,
//! `emitter` (an area light, `src/lights/area.rs`). The mesh keeps the file's vertex and face
//! attributes that the scene's materials read (`mesh_attribute` textures,
//! `src/materials/mesh_attribute.rs`). The reader checks the counts the header claims before
//! it allocates (`src/scene/ply.rs`); every vertex, after the transforms, must lie within the
//! coordinate range.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use glam::{Mat4, Vec3};
use rayon::prelude::*;

use super::{BuildShape, Built, plan_mesh};
use crate::geometry::TriangleBuffers;
use crate::materials::mesh_attribute::MeshAttributes;
use crate::scene::{LoadCtx, Mesh, Plan, checks, ply, transform};

shape_desc! {
    /// A `[[shapes]]` entry of `type = "ply"`.
    {
        pub file: String,
        /// v ← 1 − v on every texture coordinate.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        pub flip_tex_coords: bool,
        /// Flat shading: ignore the file's vertex normals.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        pub face_normals: bool,
        /// Without normals in the file (and without `face_normals`), compute vertex normals
        /// as Mitsuba 3 does (Thürmer and Wüthrich's angle weighting, after the transform);
        /// the XML import sets it, as Mitsuba always smooths such meshes. Default false: flat.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        pub compute_normals: bool,
    }
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, cx: &LoadCtx) {
        plan_mesh(plan, cx, self.emitter.as_ref());
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        let m = super::placement(cx, &self.transform, what)?;
        let path = cx.open(&self.file);
        let mesh = load_ply(&path, &m, &cx.mesh_attributes)
            .with_context(|| format!("{what}: PLY file {}", path.display()))?;
        let mesh = super::finished(
            mesh,
            self.flip_tex_coords,
            self.face_normals,
            self.compute_normals,
            self.flip_normals,
        )?;
        super::one_mesh(mesh, self.emitter.as_ref(), &self.material, what, cx)
    }
}

/// Loads a PLY file as one mesh transformed by `m` (in place: positions and normals are the
/// arrays the parser filled, handed on without a copy), with those of its attributes that
/// are named in `attributes`.
pub fn load_ply(path: &Path, m: &Mat4, attributes: &[String]) -> Result<Mesh> {
    if !path.exists() {
        bail!("file not found");
    }
    let ply::PlyMesh {
        mut positions,
        indices,
        normals,
        uvs,
        attributes,
        attribute_names,
    } = ply::read_with(path, attributes)?;
    if indices.is_empty() {
        bail!("the file has no faces");
    }
    if *m != Mat4::IDENTITY {
        positions
            .par_iter_mut()
            .for_each(|p| *p = m.transform_point3(Vec3::from(*p)).to_array());
        if let Some((i, p)) = positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
        {
            bail!("vertex {i} is not finite after the transform ({p:?})");
        }
    }
    checks::positions("the mesh", &positions)?;
    let normals = normals.map(|mut n| {
        let nm = transform::normal_matrix(m);
        n.par_iter_mut()
            .for_each(|v| *v = (nm * *v).normalize_or_zero());
        n
    });
    let tris = Arc::new(TriangleBuffers::new(positions, indices)?);
    Ok(Mesh {
        tris,
        normals,
        uvs: uvs.map(Arc::from),
        attributes: MeshAttributes {
            kept: attributes,
            in_file: attribute_names,
        },
    })
}
