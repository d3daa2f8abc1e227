//! Shapes: one file per `[[shapes]]` type, each with its `Desc` (parameters, checks, `build`).
//! A shape's `build` returns its [`Part`]s (an OBJ has one per object) with their geometry,
//! material and area light; the loader adds them to the Embree scene in order.
//!
//! | `type` | file | geometry |
//! |---|---|---|
//! | `sphere` | [`sphere`] | an analytic sphere (f64 user geometry), optionally a sphere light |
//! | `disk` | [`disk`] | Mitsuba's analytic disk (f64 user geometry), optionally a shape light |
//! | `cylinder` | [`cylinder`] | Mitsuba's analytic open cylinder (likewise) |
//! | `quad` | [`quad`] | two triangles, UVs over [0,1]² |
//! | `ply` | [`ply`] | one triangle mesh from a PLY file |
//! | `serialized` | [`serialized`] | one mesh of a Mitsuba `.serialized` file |
//! | `obj` | [`obj`] | one mesh per OBJ object, MTL materials and emission |
//! | `instance` | [`instance`] | a placement of a named mesh (`[meshes.NAME]`) |

/// Declares a shape file's `Desc`: its own fields, then the three that every geometric shape
/// has, with one serde policy (an unknown field is an error). Serde's `flatten` would share
/// them as a struct, but it cannot be combined with `deny_unknown_fields`.
macro_rules! shape_desc {
    ($(#[$doc:meta])* { $($fields:tt)* }) => {
        $(#[$doc])*
        #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct Desc {
            $($fields)*
            /// The `[materials.NAME]` it uses (for an OBJ: instead of every MTL material).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub material: Option<String>,
            /// Applied in order, before the scene's own (`world`, `rebase`).
            #[serde(default, skip_serializing_if = "Vec::is_empty")]
            pub transform: Vec<$crate::scene::schema::TransformOp>,
            /// Makes the shape an emitter: an area light, a sphere light for `sphere`, a shape
            /// light for `disk` and `cylinder`; for an OBJ every object, instead of its MTL
            /// emission.
            #[serde(skip_serializing_if = "Option::is_none")]
            pub emitter: Option<$crate::lights::area::EmitterDesc>,
            /// Turns the surface inside out: the triangles' winding (and so the side an area
            /// light emits from) and the shading normals reversed; a disk's or cylinder's
            /// normal reversed. Not for spheres.
            #[serde(default, skip_serializing_if = "std::ops::Not::not")]
            pub flip_normals: bool,
        }
    };
}

pub mod cylinder;
pub mod disk;
pub mod instance;
pub mod obj;
pub mod ply;
pub mod quad;
pub mod serialized;
pub mod sphere;

use anyhow::Result;
use glam::Mat4;
use serde::{Deserialize, Serialize};

use super::{LoadCtx, Mesh, Plan};
use crate::geometry::SphereGeom;
use crate::lights::{Light, LightSource};
use crate::materials::Material;

/// What one shape entry makes.
#[derive(Default)]
pub struct Built {
    pub parts: Vec<Part>,
    /// Materials the shape brings (an OBJ's MTL), referenced by [`MaterialRef::Own`].
    pub materials: Vec<Material>,
}

/// One piece of geometry with its material and, if it emits, its light and the light's name.
pub struct Part {
    pub name: String,
    pub geom: Geom,
    pub material: MaterialRef,
    pub light: Option<(Light, String)>,
}

pub enum Geom {
    Mesh(Mesh),
    Sphere(SphereGeom, super::SphereUv),
    /// A disk or a cylinder.
    Analytic(crate::geometry::Analytic),
    /// A placement of the named mesh `mesh` (loaded once, by the loader).
    Instance {
        mesh: String,
        to_world: Mat4,
    },
}

pub enum MaterialRef {
    /// A `[materials.NAME]` by name; `None` is the default grey.
    Named(Option<String>),
    /// Index into [`Built::materials`].
    Own(usize),
}

/// What every shape type's scene-file `Desc` provides to the loader.
pub trait BuildShape {
    /// Counts the shape (and its emitter and images) into the plan.
    fn plan(&self, plan: &mut Plan, cx: &LoadCtx);
    /// Checks the parameters, reads its files through `cx` and makes the parts; `what` is
    /// the entry's place (`shapes[i]`), for messages and default names.
    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built>;
}

/// Registers shape types: `"type" => Variant(module)` makes `type = "type"` read
/// `module::Desc`.
macro_rules! shape_descs {
    ($($tag:literal => $variant:ident($module:ident)),* $(,)?) => {
        /// One `[[shapes]]` entry: `type` selects the shape's `Desc`.
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "type")]
        pub enum ShapeDesc {
            $(#[serde(rename = $tag)] $variant($module::Desc),)*
        }

        impl ShapeDesc {
            /// The entry's parameters.
            pub fn desc(&self) -> &dyn BuildShape {
                match self { $(Self::$variant(d) => d,)* }
            }
        }
    };
}

shape_descs! {
    "obj" => Obj(obj),
    "ply" => Ply(ply),
    "instance" => Instance(instance),
    "sphere" => Sphere(sphere),
    "quad" => Quad(quad),
    "disk" => Disk(disk),
    "cylinder" => Cylinder(cylinder),
    "serialized" => Serialized(serialized),
}

/// A shape's placement in the world: its `transform` (checked), then the whole-scene
/// transform (`world`, `rebase`), as for every shape.
fn placement(cx: &LoadCtx, ops: &[crate::scene::schema::TransformOp], what: &str) -> Result<Mat4> {
    use anyhow::Context;
    super::transform::check(ops, "transform").context(what.to_string())?;
    Ok(cx.world * super::transform::compose(ops))
}

/// A loaded mesh with a shape's `flip_tex_coords` (v ← 1 − v), `face_normals` (shading
/// normals dropped) or `compute_normals` (Mitsuba's vertex normals where the file has none),
/// and `flip_normals` ([`flipped`]) applied, in that order.
fn finished(
    mut mesh: Mesh,
    flip_tex_coords: bool,
    face_normals: bool,
    compute_normals: bool,
    flip: bool,
) -> Result<Mesh> {
    if flip_tex_coords && let Some(uv) = &mesh.uvs {
        mesh.uvs = Some(uv.iter().map(|t| glam::Vec2::new(t.x, 1.0 - t.y)).collect());
    }
    if face_normals {
        mesh.normals = None;
    } else if compute_normals && mesh.normals.is_none() {
        let n =
            crate::scene::serialized::vertex_normals(mesh.tris.positions(), mesh.tris.indices());
        mesh.normals = Some(n);
    }
    flipped(mesh, flip)
}

/// `mesh` turned inside out when `flip`: every triangle's winding and every shading normal
/// reversed (the positions and UVs stay).
fn flipped(mesh: Mesh, flip: bool) -> Result<Mesh> {
    if !flip {
        return Ok(mesh);
    }
    let idx = mesh
        .tris
        .indices()
        .iter()
        .map(|&[a, b, c]| [a, c, b])
        .collect();
    let tris = crate::geometry::TriangleBuffers::new(mesh.tris.positions().to_vec(), idx)?;
    Ok(Mesh {
        tris: std::sync::Arc::new(tris),
        normals: mesh.normals.map(|n| n.into_iter().map(|v| -v).collect()),
        uvs: mesh.uvs,
        attributes: mesh.attributes,
    })
}

/// What a shape of one mesh makes: one part, with its area light when it has an emitter.
fn one_mesh(
    mesh: Mesh,
    emitter: Option<&crate::lights::area::EmitterDesc>,
    material: &Option<String>,
    what: &str,
    cx: &LoadCtx,
) -> Result<Built> {
    let light = match emitter {
        Some(e) => Some(e.area_light(&mesh.tris, &mesh.uvs, what, cx)?),
        None => None,
    };
    Ok(Built {
        parts: vec![Part {
            name: what.to_string(),
            geom: Geom::Mesh(mesh),
            material: MaterialRef::Named(material.clone()),
            light,
        }],
        materials: Vec::new(),
    })
}

/// Counts a mesh shape and its emitter (an area light, perhaps textured) into the plan.
fn plan_mesh(plan: &mut Plan, cx: &LoadCtx, emitter: Option<&crate::lights::area::EmitterDesc>) {
    plan.meshes += 1;
    if let Some(e) = emitter {
        for t in e.emission.images() {
            plan.images.push(cx.resolve(t));
        }
        plan.count_light("area");
    }
}

fn one() -> f32 {
    1.0
}

fn is_one(v: &f32) -> bool {
    *v == 1.0
}

fn is_origin(p: &[f32; 3]) -> bool {
    *p == [0.0; 3]
}

/// A field that must be finite and > 0.
fn positive(what: &str, field: &str, v: f32) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        anyhow::bail!("{what}: field `{field}` must be finite and > 0, got {v}");
    }
    Ok(())
}

/// Counts a disk or cylinder and its shape light into the plan.
fn plan_analytic(plan: &mut Plan, emitter: Option<&crate::lights::area::EmitterDesc>) {
    plan.analytic += 1;
    if emitter.is_some() {
        plan.count_light(crate::lights::ShapeLight::TYPE_NAME);
    }
}

/// What a disk or cylinder makes: one part, with its shape light when it has an emitter. The
/// box holding it (after every transform) must lie within the coordinate range.
fn analytic(
    geom: crate::geometry::Analytic,
    emitter: Option<&crate::lights::area::EmitterDesc>,
    material: &Option<String>,
    cx: &LoadCtx,
    what: &str,
) -> Result<Built> {
    use anyhow::Context;
    let (lo, hi) = geom.bounds();
    let field = format!("the {}'s bounding box (after the transforms)", geom.name());
    for corner in [lo, hi] {
        super::checks::point(&field, corner.as_vec3()).context(what.to_string())?;
    }
    let light = match emitter {
        Some(e) => Some(shape_light(e, geom, cx, what)?),
        None => None,
    };
    Ok(Built {
        parts: vec![Part {
            name: what.to_string(),
            geom: Geom::Analytic(geom),
            material: MaterialRef::Named(material.clone()),
            light,
        }],
        materials: Vec::new(),
    })
}

/// The shape light of a disk or cylinder and its name (the emitter's, else `what`).
fn shape_light(
    e: &crate::lights::area::EmitterDesc,
    geom: crate::geometry::Analytic,
    cx: &LoadCtx,
    what: &str,
) -> Result<(Light, String)> {
    use crate::lights::{ShapeLight, ShapeSampling};
    use anyhow::Context;
    let shape = geom.name();
    let crate::materials::ColorDesc::Rgb(c) = &e.emission else {
        anyhow::bail!("{what}: textured emission needs a mesh (quad or obj), not a {shape}");
    };
    e.check().context(what.to_string())?;
    let name = e.name.clone().unwrap_or_else(|| what.to_string());
    let scene = e.sampling.as_ref().map(crate::settings::narrow).transpose();
    let scene = scene.with_context(|| format!("{what}: field `emitter.sampling` of a {shape}"))?;
    let _: ShapeSampling = cx
        .sampling(&name, ShapeLight::TYPE_NAME, scene)
        .context(what.to_string())?
        .unwrap_or_default();
    let radiance = glam::Vec3::from(*c) * e.emission_scale;
    let light = ShapeLight::new(geom, radiance, e.two_sided);
    Ok((Light::Shape(light), name))
}
