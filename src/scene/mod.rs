//! Scene loading: TOML (serde) → a plan of what the scene needs → shapes, materials, lights and
//! the Embree scene. Only what the plan lists is built.
//!
//! This module holds the loaded scene's types and ray queries; the loader is split by concern:
//! [`overrides`] (the one TOML parse and `--set`), [`load`] (plan and build), [`settings`]
//! (camera, integrator, BVH options), [`shapes`] (one file per shape type), [`obj`] and
//! [`ply`] (mesh files), [`schema`] (the scene-wide tables) and [`transform`]. Each light,
//! material and shape type reads its own entry: a `Desc` in its file, built through the
//! [`LoadCtx`] ([`ctx`]), which records every file the load opens.

pub mod checks;
pub mod ctx;
pub mod load;
pub mod obj;
pub mod overrides;
pub mod patch;
pub mod ply;
pub mod schema;
pub mod serialized;
pub mod settings;
pub mod shapes;
pub mod transform;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use glam::{Mat3, Mat4, Vec2, Vec3};

/// Embree's packet width and lane masks, for the batched core (which reaches Embree only
/// through the scene).
pub use crate::accel::embree::packet;
use crate::accel::embree::{self, BuildOptions};
use crate::camera::Camera;
use crate::geometry::{Analytic, SphereGeom, TriangleBuffers};
use crate::geometry::{Frame, Ray};
use crate::lights::selection::LightSelector;
use crate::lights::{Light, LightSampling, SceneSphere};
use crate::materials::mesh_attribute::HitAttributes;
use crate::materials::{Material, ShadingPoint};
use crate::settings::{IntegratorKind, PathSettings};

pub use ctx::{LoadCtx, SceneImage, TexelRange};
pub use obj::{ObjObject, alpha_from_phong};
pub use overrides::parse;
pub use patch::ScenePatch;
pub use settings::build_options;
pub use shapes::instance::load_mesh_file;
pub use shapes::ply::load_ply;

/// A triangle mesh: positions and indices shared with Embree, optional shading normals and UVs.
pub struct Mesh {
    pub tris: Arc<TriangleBuffers>,
    pub normals: Option<Vec<Vec3>>,
    /// Shared with the mesh's area light, if it emits.
    pub uvs: Option<Arc<[Vec2]>>,
    /// Vertex and face attributes (PLY), those the scene's materials read; face values per
    /// triangle.
    pub attributes: crate::materials::mesh_attribute::MeshAttributes,
}

pub enum ShapeGeom {
    Mesh(Mesh),
    Sphere(SphereGeom, SphereUv),
    /// A disk or a cylinder.
    Analytic(Analytic),
    /// A placement of a named mesh group (stored once, in its own Embree scene); the hit's
    /// `geom_id` indexes `meshes`.
    Instance(Instance),
}

/// How a sphere's surface is parameterised (its texture coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SphereUv {
    /// luz's: u = atan2(n.x, −n.z) / 2π, v = acos(n.y) / π, in world axes (y up).
    Luz,
    /// Mitsuba's: u = atan2(l.y, l.x) / 2π, v = acos(l.z) / π, with l = R⁻¹ n the normal in the
    /// sphere's own frame (this matrix is R⁻¹, R the rotation of its transform).
    Mitsuba(glam::Mat3),
}

impl SphereUv {
    /// The texture coordinates of the unit normal `n`.
    pub fn uv(self, n: Vec3) -> Vec2 {
        use std::f32::consts::FRAC_1_PI;
        match self {
            SphereUv::Luz => Vec2::new(
                (n.x.atan2(-n.z) * 0.5 * FRAC_1_PI).rem_euclid(1.0),
                n.y.clamp(-1.0, 1.0).acos() * FRAC_1_PI,
            ),
            SphereUv::Mitsuba(to_local) => {
                let l = to_local * n;
                Vec2::new(
                    (l.y.atan2(l.x) * 0.5 * FRAC_1_PI).rem_euclid(1.0),
                    l.z.clamp(-1.0, 1.0).acos() * FRAC_1_PI,
                )
            }
        }
    }
}

impl SphereUv {
    /// ∂p/∂u and ∂p/∂v at the unit normal `n` of a sphere of radius `r` (Mitsuba's
    /// `sphere.cpp` for its parameterisation; the same derivation for luz's), in world space.
    /// At the poles ∂p/∂v is Mitsuba's fixed (1, 0, 0) in the sphere's frame.
    pub fn differentials(self, n: Vec3, r: f32) -> (Vec3, Vec3) {
        use std::f32::consts::{PI, TAU};
        match self {
            SphereUv::Luz => {
                // n = (sin θ sin φ, cos θ, −sin θ cos φ) with (u, v) = (φ / 2π, θ / π).
                let rd = n.x.hypot(n.z);
                let dv = if rd == 0.0 {
                    Vec3::X
                } else {
                    Vec3::new(n.y * n.x / rd, -rd, n.y * n.z / rd)
                };
                (Vec3::new(-n.z, 0.0, n.x) * (TAU * r), dv * (PI * r))
            }
            SphereUv::Mitsuba(to_local) => {
                let l = to_local * n;
                let rd = l.x.hypot(l.y);
                let dv = if rd == 0.0 {
                    Vec3::X
                } else {
                    Vec3::new(l.z * l.x / rd, l.z * l.y / rd, -rd)
                };
                let to_world = to_local.transpose();
                (
                    to_world * Vec3::new(-l.y, l.x, 0.0) * (TAU * r),
                    to_world * dv * (PI * r),
                )
            }
        }
    }
}

/// One placement of a named mesh.
pub struct Instance {
    pub name: String,
    pub meshes: Arc<Vec<Mesh>>,
    pub to_world: Mat4,
    /// Inverse transpose of `to_world`'s linear part (for normals).
    pub normal_matrix: Mat3,
}

/// Sizes and times of a load, for `-v` and `luz bench`.
#[derive(Clone, Debug, Default)]
pub struct LoadStats {
    /// Reading and parsing mesh files (seconds).
    pub parse_s: f64,
    /// Embree BVH build (`rtcCommitScene` of the top scene and instanced scenes, seconds).
    pub build_s: f64,
    /// Bytes in our triangle arrays (positions with padding, indices), each stored mesh once.
    pub mesh_bytes: u64,
    /// Bytes in shading normals and UVs.
    pub attribute_bytes: u64,
    /// Triangles stored (each named mesh once).
    pub stored_triangles: u64,
    /// Triangles in the scene counting every instance.
    pub instanced_triangles: u64,
}

pub struct Shape {
    pub name: String,
    pub geom: ShapeGeom,
    pub material: usize,
    /// The area light this shape's emission belongs to.
    pub light: Option<usize>,
}

/// What a scene needs, decided before anything heavy is built.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Plan {
    pub meshes: usize,
    /// `instance` shapes (placements of named meshes).
    pub instances: usize,
    pub triangles: usize,
    pub spheres: usize,
    /// Disks and cylinders.
    pub analytic: usize,
    pub lights_by_type: Vec<(String, usize)>,
    /// Image files referenced (textures, environment maps): OpenImageIO loads only if non-empty.
    pub images: Vec<PathBuf>,
}

impl Plan {
    /// Counts one light of type `ty`.
    pub fn count_light(&mut self, ty: &str) {
        match self.lights_by_type.iter_mut().find(|(t, _)| t == ty) {
            Some((_, n)) => *n += 1,
            None => self.lights_by_type.push((ty.to_string(), 1)),
        }
    }
}

/// A loaded scene, ready to render.
pub struct Scene {
    pub path: PathBuf,
    pub camera: Camera,
    pub spp: Option<u32>,
    pub output: Option<PathBuf>,
    pub jitter: bool,
    /// Filter importance sampling of the pixel filter; `None` for the box filter, whose
    /// samples are the jittered points themselves (weight 1).
    pub filter: Option<Arc<crate::sampling::filter::FilterSampler>>,
    /// `film.crop`: the window of the image that is rendered and written.
    pub crop: Option<[u32; 4]>,
    /// AOV layers to write (`film.aovs`).
    pub aovs: crate::film::aov::Aovs,
    pub seed: Option<u64>,
    pub shapes: Vec<Shape>,
    pub materials: Vec<Material>,
    /// Whether a material reads mesh attributes: only then does a shading point look up
    /// the hit mesh's.
    pub reads_mesh_attributes: bool,
    pub lights: Vec<Light>,
    pub light_names: Vec<String>,
    /// Lights seen by rays that escape the scene (environment maps).
    pub infinite_lights: Vec<usize>,
    /// Whether a ray can reach any emission (a non-delta light): if not, a path's last ray,
    /// traced only for the emission it finds, is not traced.
    pub emission_reachable: bool,
    pub selector: LightSelector,
    pub integrator: PathSettings,
    pub integrator_kind: IntegratorKind,
    pub accel: embree::Scene,
    pub sphere: SceneSphere,
    pub plan: Plan,
    /// What loading built and what it skipped, for `-v`.
    pub log: Vec<String>,
    pub stats: LoadStats,
    /// Every file the load read (mesh files, MTL files, textures, environment maps), in the
    /// order it first opened them: what the scene hash covers besides the scene itself.
    pub files: Vec<PathBuf>,
    /// The scene as the loader read it (every entry after overrides and defaults), in a
    /// canonical text form: what the scene hash covers besides the files.
    pub resolved: String,
}

/// Local geometry at a ray hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    pub p: Vec3,
    /// Bound on the absolute error of each coordinate of `p` (0 where `p` is reprojected onto
    /// the exact surface): rays leaving `p` are offset past it.
    pub p_err: f32,
    /// Unit geometric normal, as the shape orients it (not flipped towards the ray).
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    pub uv: Vec2,
    pub shape: usize,
    pub prim: u32,
    /// Barycentrics (b1, b2) of the hit in `prim` (0 on other shapes).
    pub bary: Vec2,
    /// The mesh hit within an instance (`inst.meshes[mesh]`, Embree's geometry ID); 0 on
    /// other shapes.
    pub mesh: u32,
    pub t: f32,
}

/// Loading options that come from the command line.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `path.to.field=value` overrides applied to the TOML before it is interpreted.
    pub overrides: Vec<String>,
    /// The flags that set scene fields, applied after `overrides`.
    pub patch: ScenePatch,
    /// `SELECTOR=STRATEGY`: a light's name or a light type, and its sampling strategy.
    pub light_sampling: Vec<LightSampling>,
    pub build: BuildOptions,
    /// Render threads (0: one per core): Embree's device is configured for as many.
    pub threads: usize,
    /// `-D name=value`: parameters of a Mitsuba XML scene (`$name`), over its `<default>`s.
    pub defines: Vec<String>,
}

impl Scene {
    pub fn load(path: &Path, opts: &LoadOptions) -> Result<Scene> {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
        {
            return crate::mitsuba::load(path, opts, crate::mitsuba::Plant::None);
        }
        if !opts.defines.is_empty() {
            bail!("-D applies to Mitsuba XML scenes; use --set for TOML scenes");
        }
        let text = crate::limits::read_text(path)
            .with_context(|| format!("cannot read scene file {}", path.display()))?;
        let mut file = parse(&text, &opts.overrides)
            .with_context(|| format!("in scene file {}", path.display()))?;
        opts.patch.apply(&mut file);
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        load::build(path, &base, file, &[], opts)
            .with_context(|| format!("in scene file {}", path.display()))
    }

    /// Builds a scene from its description, as a TOML file deserialises into it, made by
    /// another front end (the Mitsuba XML import) from the scene file `path`: relative paths
    /// in `file` resolve against `path`'s folder, and `read` lists the files the front end
    /// read, which the scene hash covers with those the build opens.
    pub fn from_desc(
        path: &Path,
        file: schema::SceneFile,
        read: &[PathBuf],
        opts: &LoadOptions,
    ) -> Result<Scene> {
        let base = path.parent().unwrap_or(Path::new("."));
        load::build(path, base, file, read, opts)
    }

    /// Closest surface hit along the ray, in world space (hits through an instance are
    /// transformed from the mesh's object space).
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceHit> {
        let hit = self.accel.intersect(ray)?;
        Some(self.surface_hit(ray, &hit))
    }

    /// Embree's closest hit along the ray, to be made a [`SurfaceHit`] by
    /// [`Self::surface_hit`] (the batched core's single-ray query).
    pub fn embree_hit(&self, ray: &Ray) -> Option<embree::Hit> {
        self.accel.intersect(ray)
    }

    /// Embree's closest hits for the `live` lanes of a packet (see [`packet`] for what a
    /// lane's answer depends on), each to be made a [`SurfaceHit`] by [`Self::surface_hit`]
    /// when its path reaches it.
    pub fn intersect8(
        &self,
        rays: &[Ray; packet::WIDTH],
        live: packet::LaneMask,
        coherent: bool,
    ) -> [Option<embree::Hit>; packet::WIDTH] {
        self.accel.intersect8(rays, live, coherent)
    }

    /// The world-space surface hit of Embree's `hit` along `ray` (what [`Self::intersect`]
    /// returns).
    #[inline]
    pub fn surface_hit(&self, ray: &Ray, hit: &embree::Hit) -> SurfaceHit {
        let direct = hit.inst_id == embree::INVALID_ID;
        let shape = if direct { hit.geom_id } else { hit.inst_id } as usize;
        match &self.shapes[shape].geom {
            ShapeGeom::Mesh(mesh) => {
                let (p, p_err) = ray_point(ray, hit.t);
                let ng = hit.ng.normalize_or_zero();
                let (ns, uv) = mesh_shading(mesh, hit, ng);
                SurfaceHit {
                    p,
                    p_err,
                    ng,
                    ns,
                    uv,
                    shape,
                    prim: hit.prim_id,
                    bary: Vec2::new(hit.u, hit.v),
                    mesh: 0,
                    t: hit.t,
                }
            }
            ShapeGeom::Instance(inst) => {
                // Embree's t is along the world ray and its Ng in the mesh's object space.
                let (p, p_err) = ray_point(ray, hit.t);
                let mesh = &inst.meshes[hit.geom_id as usize];
                let (ns, uv) = mesh_shading(mesh, hit, hit.ng.normalize_or_zero());
                SurfaceHit {
                    p,
                    p_err,
                    ng: (inst.normal_matrix * hit.ng).normalize_or_zero(),
                    ns: (inst.normal_matrix * ns).normalize_or_zero(),
                    uv,
                    shape,
                    prim: hit.prim_id,
                    bary: Vec2::new(hit.u, hit.v),
                    mesh: hit.geom_id,
                    t: hit.t,
                }
            }
            ShapeGeom::Sphere(s, param) => {
                let p64 = ray.o.as_dvec3() + ray.d.as_dvec3() * hit.t as f64;
                let n64 = (p64 - s.center.as_dvec3()).normalize();
                // Reproject onto the sphere so the point's error is relative to the radius.
                let p = (s.center.as_dvec3() + n64 * s.radius as f64).as_vec3();
                let n = n64.as_vec3();
                let uv = param.uv(n);
                SurfaceHit {
                    p,
                    p_err: 0.0,
                    ng: n,
                    ns: n,
                    uv,
                    shape,
                    prim: 0,
                    bary: Vec2::ZERO,
                    mesh: 0,
                    t: hit.t,
                }
            }
            ShapeGeom::Analytic(a) => {
                let s = a.surface(ray.o.as_dvec3() + ray.d.as_dvec3() * hit.t as f64);
                SurfaceHit {
                    p: s.p,
                    p_err: 0.0,
                    ng: s.n,
                    ns: s.n,
                    uv: s.uv,
                    shape,
                    prim: 0,
                    bary: Vec2::ZERO,
                    mesh: 0,
                    t: hit.t,
                }
            }
        }
    }

    /// Every triangle of the scene in world space (instances expanded), as one flat list of
    /// positions and indices: what `luz bvh-check` gives both BVHs. Spheres, disks and
    /// cylinders are left out.
    pub fn world_triangles(&self) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
        let mut pos = Vec::new();
        let mut idx = Vec::new();
        let mut push = |m: &Mesh, xf: Option<&Mat4>| {
            let base = pos.len() as u32;
            pos.extend(m.tris.positions().iter().map(|p| match xf {
                Some(x) => x.transform_point3(Vec3::from(*p)).to_array(),
                None => *p,
            }));
            idx.extend(
                m.tris
                    .indices()
                    .iter()
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
        };
        for s in &self.shapes {
            match &s.geom {
                ShapeGeom::Mesh(m) => push(m, None),
                ShapeGeom::Instance(inst) => {
                    for m in inst.meshes.iter() {
                        push(m, Some(&inst.to_world));
                    }
                }
                ShapeGeom::Sphere(..) | ShapeGeom::Analytic(_) => {}
            }
        }
        (pos, idx)
    }

    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    /// [`Self::occluded`] for the `live` lanes of a packet: the lanes blocked.
    pub fn occluded8(
        &self,
        rays: &[Ray; packet::WIDTH],
        live: packet::LaneMask,
    ) -> packet::LaneMask {
        self.accel.occluded8(rays, live)
    }

    /// Mitsuba's ∂p/∂u and ∂p/∂v at `hit`, in world space (its `dp_du`, `dp_dv`): on a mesh
    /// from the triangle's UVs (a tangent pair about the face normal where they are
    /// degenerate) or, without UVs, its edges p1 − p0 and p2 − p0 (the barycentric
    /// parameterisation); on spheres, disks and cylinders from their parameterisation.
    pub fn differentials(&self, hit: &SurfaceHit) -> (Vec3, Vec3) {
        match &self.shapes[hit.shape].geom {
            ShapeGeom::Mesh(mesh) => mesh_differentials(mesh, hit.prim).unwrap_or_else(|| {
                let f = Frame::from_normal(hit.ng);
                (f.s, f.t)
            }),
            ShapeGeom::Instance(inst) => {
                let mesh = &inst.meshes[hit.mesh as usize];
                match mesh_differentials(mesh, hit.prim) {
                    Some((u, v)) => (
                        inst.to_world.transform_vector3(u),
                        inst.to_world.transform_vector3(v),
                    ),
                    None => {
                        let f = Frame::from_normal(hit.ng);
                        (f.s, f.t)
                    }
                }
            }
            ShapeGeom::Sphere(s, param) => {
                param.differentials((hit.p - s.center) / s.radius, s.radius)
            }
            ShapeGeom::Analytic(a) => {
                let surf = a.surface(hit.p.as_dvec3());
                (surf.dpdu, surf.dpdv)
            }
        }
    }

    /// Where `material` is evaluated at `hit`: its shading frame is Mitsuba's ∂p/∂u frame, and
    /// its differentials are filled, where the material is anisotropic or perturbs its frame;
    /// elsewhere the frame is any one about the shading normal.
    pub fn shading_point(&self, hit: &SurfaceHit, material: &Material) -> ShadingPoint<'_> {
        let (frame, dpdu, dpdv) = if material.needs_tangent_frame() {
            let (dpdu, dpdv) = self.differentials(hit);
            (tangent_frame(hit.ns, dpdu), dpdu, dpdv)
        } else {
            (Frame::from_normal(hit.ns), Vec3::ZERO, Vec3::ZERO)
        };
        ShadingPoint {
            uv: hit.uv,
            prim: hit.prim,
            bary: hit.bary,
            dpdu,
            dpdv,
            ng: hit.ng,
            frame,
            attributes: if self.reads_mesh_attributes {
                self.hit_attributes(hit)
            } else {
                None
            },
        }
    }

    /// The attributes of the mesh `hit` is on (through an instance, the instanced mesh's).
    fn hit_attributes(&self, hit: &SurfaceHit) -> Option<HitAttributes<'_>> {
        let mesh = match &self.shapes[hit.shape].geom {
            ShapeGeom::Mesh(m) => m,
            ShapeGeom::Instance(inst) => &inst.meshes[hit.mesh as usize],
            _ => return None,
        };
        Some(HitAttributes {
            attributes: &mesh.attributes.kept,
            indices: mesh.tris.indices(),
        })
    }

    pub fn material_of(&self, hit: &SurfaceHit) -> &Material {
        &self.materials[self.shapes[hit.shape].material]
    }
}

/// Mitsuba's shading frame (`initialize_sh_frame`): the normal with its tangent along ∂p/∂u
/// (any tangent where that vanishes or is along the normal).
fn tangent_frame(n: Vec3, dpdu: Vec3) -> Frame {
    let s = (dpdu - n * n.dot(dpdu)).normalize_or_zero();
    if s == Vec3::ZERO {
        return Frame::from_normal(n);
    }
    Frame {
        s,
        t: n.cross(s),
        n,
    }
}

/// ∂p/∂u and ∂p/∂v of a mesh's triangle `prim` (in the mesh's space), as Mitsuba's
/// `compute_surface_interaction`; `None` where its UVs are degenerate (Mitsuba then takes a
/// tangent pair about the face normal).
fn mesh_differentials(mesh: &Mesh, prim: u32) -> Option<(Vec3, Vec3)> {
    let [p0, p1, p2] = mesh.tris.triangle(prim);
    let (dp0, dp1) = (p1 - p0, p2 - p0);
    let Some(uvs) = &mesh.uvs else {
        return Some((dp0, dp1));
    };
    let idx = mesh.tris.indices()[prim as usize];
    let [t0, t1, t2] = idx.map(|i| uvs[i as usize]);
    let (duv0, duv1) = (t1 - t0, t2 - t0);
    let det = duv0.x * duv1.y - duv0.y * duv1.x;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    Some((
        (dp0 * duv1.y - dp1 * duv0.y) / det,
        (dp1 * duv0.x - dp0 * duv1.x) / det,
    ))
}

/// Prepares the calling thread for ray queries (Embree asks for flush-to-zero and
/// denormals-are-zero); every thread that traces calls it once, before its first ray.
pub fn prepare_tracing_thread() {
    embree::enable_flush_to_zero();
}

/// The hit point o + t·d and a bound on its error per coordinate. Nothing about the triangle
/// is fetched (on a large mesh those loads are cache misses). Embree's robust triangle test
/// computes t from vertex coordinates taken relative to the origin, so t·d is off by a few
/// ulps of |o| + |t·d|; the sum adds one rounding. γ₁₆·(|o|∞ + |t·d|∞) bounds both with room.
#[inline]
pub fn ray_point(ray: &Ray, t: f32) -> (Vec3, f32) {
    const GAMMA_16: f32 = 16.0 * f32::EPSILON * 0.5 / (1.0 - 16.0 * f32::EPSILON * 0.5);
    let td = ray.d * t;
    let p = ray.o + td;
    (
        p,
        GAMMA_16 * (ray.o.abs().max_element() + td.abs().max_element()),
    )
}

/// Unit shading normal (on `ng`'s side) and UV of a mesh hit, in the mesh's space: the
/// triangle's indices are read only when the mesh has normals or UVs.
#[inline]
fn mesh_shading(mesh: &Mesh, hit: &embree::Hit, ng: Vec3) -> (Vec3, Vec2) {
    let (u, v) = (hit.u, hit.v);
    if mesh.normals.is_none() && mesh.uvs.is_none() {
        return (ng, Vec2::new(u, v));
    }
    let w = 1.0 - u - v;
    let idx = mesh.tris.indices()[hit.prim_id as usize];
    let ns = match &mesh.normals {
        Some(n) => {
            let ns = (n[idx[0] as usize] * w + n[idx[1] as usize] * u + n[idx[2] as usize] * v)
                .normalize_or_zero();
            if ns == Vec3::ZERO {
                ng
            } else if ns.dot(ng) < 0.0 {
                -ns
            } else {
                ns
            }
        }
        None => ng,
    };
    let uv = match &mesh.uvs {
        Some(t) => t[idx[0] as usize] * w + t[idx[1] as usize] * u + t[idx[2] as usize] * v,
        None => Vec2::new(u, v),
    };
    (ns, uv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Moving along ∂p/∂u (∂p/∂v) by ε moves the texture coordinates by (ε, 0) ((0, ε)),
    /// for both parameterisations, away from the seam and the poles.
    #[test]
    fn sphere_differentials_are_the_derivatives_of_the_uv_map() {
        let turn = glam::Mat3::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        for param in [SphereUv::Luz, SphereUv::Mitsuba(turn)] {
            for n in [
                Vec3::new(0.3, 0.5, -0.8),
                Vec3::new(-0.6, -0.2, 0.4),
                Vec3::new(0.1, 0.9, 0.2),
            ] {
                let (n, r, eps) = (n.normalize(), 0.7, 1e-3);
                let (du, dv) = param.differentials(n, r);
                let uv = param.uv(n);
                let moved = |d: Vec3| param.uv((n * r + d * eps).normalize()) - uv;
                let (a, b) = (moved(du) / eps, moved(dv) / eps);
                assert!((a - Vec2::X).length() < 1e-2, "{param:?} {n}: {a}");
                assert!((b - Vec2::Y).length() < 1e-2, "{param:?} {n}: {b}");
                assert!(du.dot(n).abs() < 1e-5 && dv.dot(n).abs() < 1e-5);
            }
        }
    }
}
