//! The XML `<shape>` plugins (`obj`, `ply`, `serialized`, `rectangle`, `sphere`, `cube`,
//! `disk`, `cylinder`) with their BSDF,
//! area emitter, `to_world` and `flip_normals`, as luz shape descriptions.

use std::rc::Rc;

use anyhow::{Result, anyhow, bail};
use std::f64::consts::PI;

use glam::{DMat4, DVec3};

use super::plugins::{Cx, Plant, Range, matrix_op};
use super::xml::Obj;
use crate::lights::area::EmitterDesc;
use crate::materials::{self, ColorDesc, MaterialDesc};
use crate::scene::schema::ShapeDesc;
use crate::scene::shapes;

impl Cx<'_> {
    /// A `<shape>`: `obj`, `ply` (meshes from files), `rectangle`, `sphere`, `disk` or
    /// `cylinder`, with its BSDF, area emitter and `to_world`.
    pub(super) fn shape(&mut self, obj: &Rc<Obj>) -> Result<ShapeDesc> {
        let kind = obj.plugin.as_str();
        if matches!(kind, "disk" | "cylinder") {
            return self.disk_or_cylinder(obj);
        }
        if kind == "serialized" {
            return self.serialized(obj);
        }
        if !matches!(kind, "obj" | "ply" | "rectangle" | "sphere") {
            bail!(
                "{}: shape \"{kind}\" is not supported (luz reads obj, ply, serialized, rectangle, \
                 sphere, cube, disk, cylinder)",
                obj.loc
            );
        }
        let mut to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        if kind == "sphere" {
            // Mitsuba's sphere is to_world · translate(center) · scale(radius) of the unit one.
            let c = obj.vector("center")?.unwrap_or(DVec3::ZERO);
            let r = obj.float_or("radius", 1.0)?;
            if !(r.is_finite() && r > 0.0) {
                bail!("{}: sphere: `radius` must be positive, got {r}", obj.loc);
            }
            to_world = to_world * DMat4::from_translation(c) * DMat4::from_scale(DVec3::splat(r));
        }
        check_to_world(obj, kind, &to_world)?;
        let flip_normals = self.flip_normals(obj)?;
        if flip_normals && kind == "sphere" {
            bail!(
                "{}: sphere: `flip_normals` = true is not supported",
                obj.loc
            );
        }
        let file = match kind {
            "rectangle" | "sphere" => None,
            _ => {
                let name = obj
                    .string("filename")?
                    .ok_or_else(|| anyhow!("{}: {kind} needs `filename`", obj.loc))?;
                Some(self.resolve(obj, &obj.loc, &name)?)
            }
        };
        // Mitsuba's defaults: an OBJ's v is flipped, a PLY's is not.
        let flip_tex_coords = match kind {
            "rectangle" | "sphere" => false,
            _ => obj.bool_or("flip_tex_coords", kind == "obj")?,
        };
        let mut face_normals = kind != "sphere" && obj.bool_or("face_normals", false)?;
        let (material, emitter) = self.shape_surface(obj)?;
        obj.finish()?;
        let (mut flip_tex_coords, mut to_world) = (flip_tex_coords, to_world);
        match (self.plant, kind) {
            (Plant::PlyFlags, "ply") => {
                (face_normals, flip_tex_coords) = (!face_normals, !flip_tex_coords);
            }
            (Plant::RectangleFlip, "rectangle") => {
                to_world *= DMat4::from_rotation_x(std::f64::consts::PI);
            }
            _ => {}
        }
        let transform = matrix_op(&to_world);
        Ok(match (kind, file) {
            ("obj", Some(file)) => ShapeDesc::Obj(shapes::obj::Desc {
                file,
                material,
                emission_from_ka: false,
                transform,
                emitter,
                mtl: false,
                flip_tex_coords,
                face_normals,
                // Mitsuba 3.9.1 computes vertex normals for a mesh without them
                // (`mesh.cpp`: `from_packed` → `compute_normals`).
                compute_normals: !face_normals && self.plant != Plant::NormalsNotComputed,
                // Mitsuba's obj.cpp reads the file as one mesh, whatever its groups.
                single_mesh: true,
                flip_normals,
            }),
            (_, Some(file)) => ShapeDesc::Ply(shapes::ply::Desc {
                file,
                flip_tex_coords,
                face_normals,
                compute_normals: !face_normals && self.plant != Plant::NormalsNotComputed,
                material,
                transform,
                emitter,
                flip_normals,
            }),
            ("sphere", None) => ShapeDesc::Sphere(shapes::sphere::Desc {
                center: [0.0; 3],
                radius: 1.0,
                uv: if self.plant == Plant::SphereLuzUv {
                    shapes::sphere::UvParam::Luz
                } else {
                    shapes::sphere::UvParam::Mitsuba
                },
                material,
                transform,
                emitter,
                flip_normals,
            }),
            // Mitsuba's rectangle: [−1, 1]² in z = 0, normal +z, uv = ((x + 1)/2, (y + 1)/2),
            // which is luz's default quad.
            _ => ShapeDesc::Quad(shapes::quad::Desc {
                vertices: None,
                uvs: None,
                material,
                transform,
                emitter,
                flip_normals,
            }),
        })
    }

    /// Mitsuba's `disk` (`disk.cpp`: the unit disk in z = 0 under `to_world`) or `cylinder`
    /// (`cylinder.cpp`: `radius` = 1, `p0` = (0, 0, 0), `p1` = (0, 0, 1), under `to_world`),
    /// with `flip_normals`, BSDF and area emitter.
    fn disk_or_cylinder(&mut self, obj: &Rc<Obj>) -> Result<ShapeDesc> {
        let kind = obj.plugin.as_str();
        let mut to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        check_to_world(obj, kind, &to_world)?;
        let cylinder = if kind == "cylinder" {
            let r = obj.float_or("radius", 1.0)?;
            if !(r.is_finite() && r > 0.0) {
                bail!("{}: cylinder: `radius` must be positive, got {r}", obj.loc);
            }
            let p0 = obj.vector("p0")?.unwrap_or(DVec3::ZERO);
            let p1 = obj.vector("p1")?.unwrap_or(DVec3::Z);
            if !(p0.is_finite() && p1.is_finite()) || p0.as_vec3() == p1.as_vec3() {
                bail!(
                    "{}: cylinder: `p0` {p0} and `p1` {p1} must be finite and differ",
                    obj.loc
                );
            }
            Some((p0, p1, r))
        } else {
            None
        };
        let flip_normals = self.flip_normals(obj)?;
        let (material, emitter) = self.shape_surface(obj)?;
        obj.finish()?;
        if (self.plant, kind) == (Plant::DiskTurned, "disk") {
            to_world *= DMat4::from_rotation_x(PI);
        }
        let transform = matrix_op(&to_world);
        Ok(match cylinder {
            None => ShapeDesc::Disk(shapes::disk::Desc {
                center: [0.0; 3],
                radius: 1.0,
                material,
                transform,
                emitter,
                flip_normals,
            }),
            Some((p0, p1, r)) => {
                let transform = if self.plant == Plant::CylinderTurned {
                    let turn = DMat4::from_axis_angle((p1 - p0).normalize(), 0.5 * PI);
                    let about_p0 =
                        DMat4::from_translation(p0) * turn * DMat4::from_translation(-p0);
                    matrix_op(&(to_world * about_p0))
                } else {
                    transform
                };
                ShapeDesc::Cylinder(shapes::cylinder::Desc {
                    p0: p0.as_vec3().to_array(),
                    p1: p1.as_vec3().to_array(),
                    radius: r as f32,
                    material,
                    transform,
                    emitter,
                    flip_normals,
                })
            }
        })
    }

    /// Mitsuba's `serialized` (`serialized.cpp`): `filename`, `shape_index` 0, `face_normals`
    /// false, `flip_normals`, `to_world`, BSDF and area emitter.
    fn serialized(&mut self, obj: &Rc<Obj>) -> Result<ShapeDesc> {
        let to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        check_to_world(obj, "serialized", &to_world)?;
        let name = obj
            .string("filename")?
            .ok_or_else(|| anyhow!("{}: serialized needs `filename`", obj.loc))?;
        let file = self.resolve(obj, &obj.loc, &name)?;
        let index = obj.int("shape_index")?.unwrap_or(0);
        let Ok(shape_index) = u32::try_from(index) else {
            bail!(
                "{}: serialized: `shape_index` must be ≥ 0 (and below 2^32), got {index}",
                obj.loc
            );
        };
        let face_normals = obj.bool_or("face_normals", false)?;
        let flip_normals = self.flip_normals(obj)?;
        let (material, emitter) = self.shape_surface(obj)?;
        obj.finish()?;
        Ok(ShapeDesc::Serialized(shapes::serialized::Desc {
            file,
            shape_index,
            face_normals: face_normals != (self.plant == Plant::SerializedFaceNormals),
            material,
            transform: matrix_op(&to_world),
            emitter,
            flip_normals,
        }))
    }

    /// A shape's `flip_normals` (default false).
    fn flip_normals(&self, obj: &Obj) -> Result<bool> {
        Ok(obj.bool_or("flip_normals", false)? && self.plant != Plant::FlipIgnored)
    }

    /// A shape's material and area emitter. Mitsuba gives an emitting shape without a BSDF a
    /// black diffuse one (`shape.cpp`): it emits and reflects nothing.
    fn shape_surface(&mut self, obj: &Rc<Obj>) -> Result<(Option<String>, Option<EmitterDesc>)> {
        let emitter = self.shape_emitter(obj)?;
        let material = match self.shape_bsdf(obj)? {
            None if emitter.is_some() => Some(self.black_bsdf()),
            m => m,
        };
        Ok((material, emitter))
    }

    /// The black diffuse BSDF Mitsuba gives emitters without one, registered once.
    fn black_bsdf(&mut self) -> String {
        let name = "black (Mitsuba's default for emitting shapes)".to_string();
        self.materials.entry(name.clone()).or_insert_with(|| {
            MaterialDesc::Diffuse(materials::diffuse::Desc {
                reflectance: ColorDesc::Rgb([0.0; 3]),
                two_sided: false,
            })
        });
        name
    }

    /// Mitsuba's `cube` ([−1, 1]³, `cube.cpp`) as six luz quads: face s has the corners
    /// `CUBE_CORNERS[s]`, uv (0, 1), (1, 1), (1, 0), (0, 0), and the triangles {0, 1, 2},
    /// {0, 2, 3}, which are Mitsuba's with its diagonal (corner c sits at ±1 on each axis, bit k
    /// of c choosing the sign of axis k).
    pub(super) fn cube(&mut self, obj: &Rc<Obj>) -> Result<Vec<ShapeDesc>> {
        let to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        check_to_world(obj, "cube", &to_world)?;
        let flip_normals = self.flip_normals(obj)?;
        let (material, emitter) = self.shape_surface(obj)?;
        obj.finish()?;
        let corner = |c: u32| [1, 2, 4].map(|bit| if c & bit != 0 { 1.0f32 } else { -1.0 });
        Ok(CUBE_CORNERS
            .iter()
            .map(|face| {
                ShapeDesc::Quad(shapes::quad::Desc {
                    vertices: Some(face.map(corner)),
                    uvs: Some(if self.plant == Plant::CubeUvTurn {
                        [[1.0, 1.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]
                    } else {
                        [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]
                    }),
                    material: material.clone(),
                    transform: matrix_op(&to_world),
                    emitter: emitter.clone(),
                    flip_normals,
                })
            })
            .collect())
    }

    /// A shape's BSDF (none: Mitsuba's default, diffuse 0.5, which is luz's default grey).
    fn shape_bsdf(&mut self, obj: &Rc<Obj>) -> Result<Option<String>> {
        let bsdfs: Vec<Rc<Obj>> = obj.children_tagged("bsdf").cloned().collect();
        match bsdfs.as_slice() {
            [] => Ok(None),
            [b] => Ok(Some(self.bsdf(b)?)),
            _ => bail!("{}: a shape takes one BSDF", obj.loc),
        }
    }

    /// A shape's `area` emitter, if it has one.
    fn shape_emitter(&mut self, obj: &Rc<Obj>) -> Result<Option<EmitterDesc>> {
        let emitters: Vec<Rc<Obj>> = obj.children_tagged("emitter").cloned().collect();
        let e = match emitters.as_slice() {
            [] => return Ok(None),
            [e] => e,
            _ => bail!("{}: a shape takes one emitter", obj.loc),
        };
        if e.plugin != "area" {
            bail!(
                "{}: a shape's emitter must be \"area\", got \"{}\"",
                e.loc,
                e.plugin
            );
        }
        let radiance = self.constant(e, "radiance", Range::Emitter, 1.0)?;
        e.finish()?;
        Ok(Some(EmitterDesc {
            emission: ColorDesc::Rgb(radiance),
            emission_scale: match self.plant {
                Plant::AreaRadianceScale(s) => s,
                _ => 1.0,
            },
            two_sided: false,
            name: None,
            sampling: None,
        }))
    }
}

/// The corners of each face of Mitsuba's cube, in its vertex order (`cube.cpp`).
const CUBE_CORNERS: [[u32; 4]; 6] = [
    [1, 5, 4, 0],
    [3, 2, 6, 7],
    [1, 3, 7, 5],
    [5, 7, 6, 4],
    [4, 6, 2, 0],
    [3, 1, 0, 2],
];

/// A shape's `to_world` must be finite and invertible.
fn check_to_world(obj: &Obj, kind: &str, to_world: &DMat4) -> Result<()> {
    let m = to_world.as_mat4();
    if !m.is_finite() || m.determinant() == 0.0 {
        bail!("{}: {kind}: `to_world` is singular or not finite", obj.loc);
    }
    Ok(())
}
