//! Where a material is evaluated: the hit's texture coordinates, the triangle and barycentrics
//! that mesh attributes interpolate with, and the differential geometry that bump and normal
//! maps perturb (Mitsuba's `SurfaceInteraction` fields that its BSDFs read).

use glam::{Vec2, Vec3};

use crate::geometry::Frame;

#[derive(Clone, Copy, Debug)]
pub struct ShadingPoint<'a> {
    pub uv: Vec2,
    /// The hit triangle (0 for other shapes).
    pub prim: u32,
    /// Barycentrics (b1, b2) of the hit in `prim` (Embree's u, v).
    pub bary: Vec2,
    /// World ∂p/∂u and ∂p/∂v (Mitsuba's `dp_du`, `dp_dv`): filled only where the material
    /// needs its tangent frame ([`super::Material::needs_tangent_frame`]), zero elsewhere.
    pub dpdu: Vec3,
    pub dpdv: Vec3,
    /// World geometric normal, as the shape orients it.
    pub ng: Vec3,
    /// The unperturbed shading frame (world) that the material's local directions are in.
    pub frame: Frame,
    /// The hit mesh's attributes, for `mesh_attribute` textures: filled only in scenes whose
    /// materials read some ([`crate::scene::Scene::shading_point`]), `None` elsewhere.
    pub attributes: Option<super::mesh_attribute::HitAttributes<'a>>,
}

impl ShadingPoint<'_> {
    /// A point known only by its texture coordinates, in the frame of its own local axes
    /// (what material tests and texture-only callers use).
    pub const fn at(uv: Vec2) -> ShadingPoint<'static> {
        ShadingPoint {
            uv,
            prim: 0,
            bary: Vec2::ZERO,
            dpdu: Vec3::X,
            dpdv: Vec3::Y,
            ng: Vec3::Z,
            frame: Frame {
                s: Vec3::X,
                t: Vec3::Y,
                n: Vec3::Z,
            },
            attributes: None,
        }
    }
}
