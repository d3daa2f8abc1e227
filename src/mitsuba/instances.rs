//! The XML `shapegroup` and `instance` shapes (Mitsuba 3.9.1's `shapegroup.cpp` and
//! `instance.cpp`) as luz's named meshes and `instance` shapes (Embree instances).
//!
//! A `shapegroup` holds `obj` and `ply` shapes, each with its BSDF, `to_world` and mesh flags;
//! it is not rendered itself. Each of its shapes becomes a `[meshes]` entry (its file, its
//! `to_world` as the mesh's transform, `flip_tex_coords`, `face_normals`, `flip_normals`).
//! An `instance` (one nested or referenced `shapegroup`, and its `to_world`) becomes one luz
//! `instance` shape per shape of the group, with that shape's material. As in Mitsuba, a
//! group's shape cannot emit, and groups do not nest.

use std::rc::Rc;

use anyhow::{Result, anyhow, bail};
use glam::DMat4;

use super::plugins::{Cx, Plant, matrix_op};
use super::xml::Obj;
use crate::scene::schema::ShapeDesc;
use crate::scene::shapes;
use crate::scene::shapes::instance::MeshDesc;

/// One shape of a group: its mesh's name and its material.
pub(super) type GroupPart = (String, Option<String>);

impl Cx<'_> {
    /// Reads a `shapegroup` once (by address), registering its shapes as named meshes.
    pub(super) fn shapegroup(&mut self, obj: &Rc<Obj>) -> Result<Vec<GroupPart>> {
        let key = Rc::as_ptr(obj);
        if let Some(parts) = self.groups.get(&key) {
            return Ok(parts.clone());
        }
        let group = obj
            .id
            .clone()
            .unwrap_or_else(|| format!("shapegroup ({})", obj.loc));
        let mut parts = Vec::new();
        for (k, child) in obj.children_tagged("shape").enumerate() {
            let (mut mesh, material) = match self.shape(child)? {
                ShapeDesc::Obj(d) if d.emitter.is_none() => (
                    MeshDesc {
                        file: d.file,
                        transform: d.transform,
                        flip_tex_coords: d.flip_tex_coords,
                        face_normals: d.face_normals,
                        flip_normals: d.flip_normals,
                        compute_normals: d.compute_normals,
                        single_mesh: d.single_mesh,
                    },
                    d.material,
                ),
                ShapeDesc::Ply(d) if d.emitter.is_none() => (
                    MeshDesc {
                        file: d.file,
                        transform: d.transform,
                        flip_tex_coords: d.flip_tex_coords,
                        face_normals: d.face_normals,
                        flip_normals: d.flip_normals,
                        compute_normals: d.compute_normals,
                        single_mesh: false,
                    },
                    d.material,
                ),
                ShapeDesc::Obj(_) | ShapeDesc::Ply(_) => bail!(
                    "{}: shapegroup `{group}`: instancing of emitters is not supported (as in \
                     Mitsuba)",
                    child.loc
                ),
                _ => bail!(
                    "{}: shapegroup `{group}` holds a `{}`: luz instances obj and ply shapes \
                     only",
                    child.loc,
                    child.plugin
                ),
            };
            if self.plant == Plant::GroupTransformIgnored {
                mesh.transform.clear();
            }
            let name = format!("{group}#{k}");
            self.meshes.insert(name.clone(), mesh);
            parts.push((name, material));
        }
        obj.finish()?;
        if parts.is_empty() {
            bail!("{}: shapegroup `{group}` holds no shape", obj.loc);
        }
        self.groups.insert(key, parts.clone());
        Ok(parts)
    }

    /// An `instance`: one luz instance shape per shape of its group, placed by `to_world`.
    pub(super) fn instance(&mut self, obj: &Rc<Obj>) -> Result<Vec<ShapeDesc>> {
        let mut groups = obj.children_tagged("shape");
        let group = groups
            .next()
            .cloned()
            .ok_or_else(|| anyhow!("{}: an instance needs a `shapegroup`", obj.loc))?;
        if groups.next().is_some() || group.plugin != "shapegroup" {
            bail!(
                "{}: an instance takes exactly one `shapegroup` (as in Mitsuba)",
                obj.loc
            );
        }
        let to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        if !to_world.is_finite() || to_world.determinant() == 0.0 {
            bail!("{}: instance: `to_world` is singular", obj.loc);
        }
        obj.finish()?;
        let parts = self.shapegroup(&group)?;
        Ok(parts
            .into_iter()
            .map(|(mesh, material)| {
                ShapeDesc::Instance(shapes::instance::Desc {
                    mesh,
                    material,
                    transform: matrix_op(&to_world),
                })
            })
            .collect())
    }
}
