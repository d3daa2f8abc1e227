//! Mitsuba 3's `mesh_attribute` texture: a mesh's per-vertex or per-face values, read where a
//! material is evaluated (`src/textures/mesh_attribute.cpp`, `Mesh::eval_attribute*` of
//! Mitsuba 3.9.1).
//!
//! | parameter | TOML | meaning |
//! |---|---|---|
//! | `name` | `mesh_attribute = "vertex_color"` | the attribute: it starts with `vertex_` or `face_` |
//! | `scale` | `scale = 0.5` | factor on the value (default 1) |
//!
//! ```toml
//! reflectance = { mesh_attribute = "vertex_color", scale = 0.5 }
//! weight = { mesh_attribute = "face_w" }
//! ```
//!
//! A `vertex_` attribute is interpolated over the hit triangle with its barycentrics,
//! b0 v0 + b1 v1 + b2 v2 with b0 = 1 − b1 − b2; a `face_` attribute is the hit triangle's
//! value (a polygon that luz fan-triangulates gives each of its triangles its value). A colour
//! lookup of a 1-channel attribute is that value on every channel, of a 3-channel one its RGB;
//! a scalar lookup (roughness, opacity, blend weight) takes 1-channel attributes only, as
//! Mitsuba's `eval_attribute_1`.
//!
//! luz interpolates with the barycentrics of the hit itself (Embree's), which are Mitsuba's
//! `barycentric_coordinates` (a least-squares fit of the hit point in the triangle) on a plain
//! mesh. On a mesh placed by an `instance` Mitsuba 3.9.1 fits the world-space hit point to the
//! object-space triangle, so its vertex attributes there are off unless the instance's
//! transform is the identity (measured: up to 2.1 apart in a 32 × 32 render of one translated
//! instance); luz keeps the true barycentrics.
//!
//! Attributes come from PLY files (`src/scene/ply/attributes.rs` says which properties form
//! which attribute); a mesh keeps only those that the scene's materials read. Refused at load
//! (each error names the shape, the material and the attribute): an attribute the shape's
//! mesh does not have (or a shape that is not a mesh), a name without the prefix, an attribute
//! of 4 channels (a colour with alpha), a 3-channel attribute read as a scalar, a
//! `mesh_attribute` anywhere but in a material (a light's emission, a spot's texture), and as
//! a plastic's diffuse or specular reflectance (Mitsuba's plastics take those textures' mean,
//! which a mesh attribute has not).

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::{ShadingPoint, Texture};
use crate::geometry::Rgb;
use crate::scene::LoadCtx;

/// A `mesh_attribute` colour value (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct MeshAttributeDesc {
    pub mesh_attribute: String,
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub scale: f32,
}

fn one() -> f32 {
    1.0
}

fn is_one(v: &f32) -> bool {
    *v == 1.0
}

impl MeshAttributeDesc {
    /// The texture; the use is recorded in `cx` (refused outside a material).
    pub fn texture(&self, cx: &LoadCtx) -> Result<Texture> {
        let name = &self.mesh_attribute;
        if !(name.starts_with("vertex_") || name.starts_with("face_")) {
            bail!(
                "field `mesh_attribute` is \"{name}\": a mesh attribute's name starts with \
                 `vertex_` or `face_`"
            );
        }
        if !self.scale.is_finite() {
            bail!(
                "mesh_attribute \"{name}\": field `scale` is {}: it must be finite",
                self.scale
            );
        }
        cx.use_mesh_attribute(name)?;
        Ok(Texture::MeshAttribute(std::sync::Arc::new(
            AttributeTexture {
                name: name.clone(),
                scale: self.scale,
            },
        )))
    }
}

/// Whether an attribute has a value per vertex or per triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AttributeKind {
    Vertex,
    Face,
}

/// One attribute of a mesh: `channels` values per vertex, or per triangle (a polygon's value
/// repeated for each triangle made from it), in `data`.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshAttribute {
    pub name: String,
    pub kind: AttributeKind,
    pub channels: usize,
    pub data: Vec<f32>,
}

impl MeshAttribute {
    /// The value's first three channels (a 1-channel value on all three) at `sp`, whose
    /// triangle has the vertex indices `tri`.
    fn value(&self, tri: [u32; 3], sp: &ShadingPoint) -> Rgb {
        let c = self.channels;
        let at = |i: usize| -> Rgb {
            let v = &self.data[i * c..i * c + c];
            if c == 1 {
                Rgb::splat(v[0])
            } else {
                Rgb::new(v[0], v[1], v[2])
            }
        };
        match self.kind {
            AttributeKind::Face => at(sp.prim as usize),
            AttributeKind::Vertex => {
                let (b1, b2) = (sp.bary.x, sp.bary.y);
                let b0 = 1.0 - b1 - b2;
                let [v0, v1, v2] = tri.map(|i| at(i as usize));
                // Mitsuba's fmadd(v0, b0, fmadd(v1, b1, v2 * b2)), unfused.
                v0 * b0 + (v1 * b1 + v2 * b2)
            }
        }
    }
}

/// A mesh's attributes: those the scene's materials read, and the names of all its file has
/// (for messages).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshAttributes {
    pub kept: Vec<MeshAttribute>,
    pub in_file: Vec<String>,
}

/// The attributes of the mesh a shading point is on, and its triangles' vertex indices.
#[derive(Clone, Copy, Debug)]
pub struct HitAttributes<'a> {
    pub attributes: &'a [MeshAttribute],
    pub indices: &'a [[u32; 3]],
}

/// A `mesh_attribute` texture: the attribute `name` of the hit mesh, times `scale`.
#[derive(Clone, Debug)]
pub struct AttributeTexture {
    pub name: String,
    pub scale: f32,
}

impl AttributeTexture {
    fn lookup(&self, sp: &ShadingPoint) -> Option<Rgb> {
        let hit = sp.attributes?;
        let a = hit.attributes.iter().find(|a| a.name == self.name)?;
        Some(a.value(hit.indices[sp.prim as usize], sp))
    }

    /// Mitsuba's `eval`: the attribute times `scale`. (0 where the point is on no mesh with
    /// the attribute, which the load's checks leave to points made without a mesh.)
    pub fn eval(&self, sp: &ShadingPoint) -> Rgb {
        self.lookup(sp).map_or(Rgb::ZERO, |v| v * self.scale)
    }

    /// Mitsuba's `eval_1` (a 1-channel attribute: the load refuses others here).
    pub fn eval_1(&self, sp: &ShadingPoint) -> f32 {
        self.lookup(sp).map_or(0.0, |v| v.x * self.scale)
    }
}

/// How a material reads one mesh attribute (recorded at its build).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AttributeUse {
    pub name: String,
    pub lookup: Lookup,
}

/// The lookup a texture serves, as Mitsuba names them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lookup {
    /// `eval`: a colour (a 1-channel attribute is a grey).
    #[default]
    Colour,
    /// `eval_1`: a roughness, opacity or weight (1 channel only).
    Scalar,
    /// `eval_3`: a normal map's vector (3 channels only).
    Vector,
}

/// Checks that a mesh with `attributes` has every attribute `uses` reads, in a form Mitsuba
/// evaluates; `material` names the material for the message.
pub fn check_uses(
    uses: &[AttributeUse],
    attributes: &MeshAttributes,
    material: &str,
) -> Result<()> {
    for u in uses {
        let Some(a) = attributes.kept.iter().find(|a| a.name == u.name) else {
            let have = &attributes.in_file;
            bail!(
                "material `{material}` reads the mesh attribute \"{}\", which this mesh does not \
                 have (its attributes: {}; attributes come from PLY files)",
                u.name,
                if have.is_empty() {
                    "none".to_string()
                } else {
                    have.join(", ")
                }
            );
        };
        if a.channels != 1 && a.channels != 3 {
            bail!(
                "material `{material}` reads the mesh attribute \"{}\", which has {} channels: \
                 Mitsuba evaluates attributes of 1 or 3 channels (a colour with alpha has 4)",
                u.name,
                a.channels
            );
        }
        if u.lookup == Lookup::Vector && a.channels != 3 {
            bail!(
                "material `{material}` reads the mesh attribute \"{}\" as a normal map, but it has \
                 {} channels: Mitsuba's eval_attribute_3 takes 3-channel attributes only",
                u.name,
                a.channels
            );
        }
        if u.lookup == Lookup::Scalar && a.channels != 1 {
            bail!(
                "material `{material}` reads the mesh attribute \"{}\" as a scalar (a roughness, \
                 opacity or weight), but it has {} channels: Mitsuba's eval_attribute_1 takes \
                 1-channel attributes only",
                u.name,
                a.channels
            );
        }
    }
    Ok(())
}

/// `t` as it is, unless it reads a mesh attribute: a plastic's `field` whose mean Mitsuba
/// takes for its lobe sampling weight (a mesh attribute has none; Mitsuba 3.9.1 throws).
pub fn with_mean(t: Texture, field: &str) -> Result<Texture> {
    if t.reads_mesh_attributes() {
        bail!(
            "field `{field}` reads a mesh attribute: a plastic weighs its lobes by the mean of \
             `{field}`, which a mesh attribute has not (Mitsuba 3.9.1 refuses it too)"
        );
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn mesh() -> (Vec<MeshAttribute>, Vec<[u32; 3]>) {
        let attrs = vec![
            MeshAttribute {
                name: "vertex_color".into(),
                kind: AttributeKind::Vertex,
                channels: 3,
                data: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.5, 0.5],
            },
            MeshAttribute {
                name: "vertex_w".into(),
                kind: AttributeKind::Vertex,
                channels: 1,
                data: vec![0.0, 1.0, 2.0, 3.0],
            },
            MeshAttribute {
                name: "face_w".into(),
                kind: AttributeKind::Face,
                channels: 1,
                data: vec![0.25, 0.75],
            },
        ];
        (attrs, vec![[0, 1, 2], [3, 2, 1]])
    }

    fn texture(name: &str, scale: f32) -> AttributeTexture {
        AttributeTexture {
            name: name.into(),
            scale,
        }
    }

    #[test]
    fn vertex_attributes_interpolate_and_face_attributes_are_per_triangle() {
        let (attributes, indices) = mesh();
        let mut sp = ShadingPoint::at(Vec2::ZERO);
        sp.attributes = Some(HitAttributes {
            attributes: &attributes,
            indices: &indices,
        });
        sp.prim = 1;
        sp.bary = Vec2::new(0.25, 0.5);
        // Triangle 1 is vertices (3, 2, 1): b0 = 0.25 on vertex 3, b1 on 2, b2 on 1.
        let c = texture("vertex_color", 2.0).eval(&sp);
        let want = (Rgb::splat(0.5) * 0.25 + Rgb::Z * 0.25 + Rgb::Y * 0.5) * 2.0;
        assert!((c - want).abs().max_element() < 1e-6, "{c} vs {want}");
        let w = texture("vertex_w", 1.0);
        assert!((w.eval_1(&sp) - (3.0 * 0.25 + 2.0 * 0.25 + 0.5)).abs() < 1e-6);
        assert_eq!(w.eval(&sp), Rgb::splat(w.eval_1(&sp)));
        assert_eq!(texture("face_w", 0.5).eval_1(&sp), 0.375);
        sp.prim = 0;
        assert_eq!(texture("face_w", 1.0).eval(&sp), Rgb::splat(0.25));
        // At a vertex the value is the vertex's.
        sp.bary = Vec2::new(1.0, 0.0);
        assert_eq!(texture("vertex_color", 1.0).eval(&sp), Rgb::Y);
    }

    #[test]
    fn uses_are_checked_against_the_mesh() {
        let (kept, _) = mesh();
        let mut attributes = MeshAttributes {
            in_file: vec![
                "vertex_color".into(),
                "vertex_w".into(),
                "face_w".into(),
                "face_q".into(),
            ],
            kept,
        };
        let ok = |n: &str, scalar| AttributeUse {
            name: n.into(),
            lookup: if scalar {
                Lookup::Scalar
            } else {
                Lookup::Colour
            },
        };
        let both = [ok("vertex_color", false), ok("face_w", true)];
        assert!(check_uses(&both, &attributes, "m").is_ok());
        let e = check_uses(&[ok("face_color", false)], &attributes, "m").unwrap_err();
        let want = "material `m` reads the mesh attribute \"face_color\", which this mesh does \
                    not have (its attributes: vertex_color, vertex_w, face_w, face_q;";
        assert!(format!("{e}").contains(want), "{e}");
        let e = check_uses(&[ok("vertex_color", true)], &attributes, "m").unwrap_err();
        assert!(format!("{e}").contains("as a scalar"), "{e}");
        attributes.kept[0].channels = 4;
        let e = check_uses(&[ok("vertex_color", false)], &attributes, "m").unwrap_err();
        assert!(format!("{e}").contains("4 channels"), "{e}");
        let vector = AttributeUse {
            name: "face_w".into(),
            lookup: Lookup::Vector,
        };
        let e = check_uses(&[vector], &attributes, "m").unwrap_err();
        assert!(format!("{e}").contains("as a normal map"), "{e}");
        let none = MeshAttributes::default();
        let e = check_uses(&[ok("vertex_w", false)], &none, "m").unwrap_err();
        assert!(format!("{e}").contains("(its attributes: none;"), "{e}");
    }
}
