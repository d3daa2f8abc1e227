//! Scene loading: TOML (serde) → a plan of what the scene needs → shapes, materials, lights and
//! the Embree scene. Only what the plan lists is built.
//!
//! This module holds the loaded scene's types and ray queries; the loader is split by concern:
//! [`overrides`] (the one TOML parse and `--set`), [`load`] (plan and build), [`settings`]
//! (camera, integrator, BVH options), `shapes`, `materials`, [`obj`] and [`ply`] (mesh files),
//! [`schema`] (the scene format) and [`transform`].

pub mod load;
mod materials;
pub mod obj;
pub mod overrides;
pub mod ply;
pub mod schema;
pub mod settings;
mod shapes;
pub mod transform;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result};
use glam::{Mat3, Mat4, Vec2, Vec3};

use crate::accel::embree::{self, BuildOptions, SphereGeom, TriangleBuffers};
use crate::camera::Camera;
use crate::geometry::Ray;
use crate::integrator::{IntegratorKind, PathSettings};
use crate::lights::selection::LightSelector;
use crate::lights::{Light, SceneSphere};
use crate::materials::Material;

pub use materials::Images;
pub use obj::{ObjObject, alpha_from_phong};
pub use overrides::{parse, resolved_table};
pub use settings::{build_options, parse_quality};
pub use shapes::{load_mesh_file, load_ply};

/// A triangle mesh: positions and indices shared with Embree, optional shading normals and UVs.
pub struct Mesh {
    pub tris: Arc<TriangleBuffers>,
    pub normals: Option<Vec<Vec3>>,
    /// Shared with the mesh's area light, if it emits.
    pub uvs: Option<Arc<[Vec2]>>,
}

pub enum ShapeGeom {
    Mesh(Mesh),
    Sphere(SphereGeom),
    /// A placement of a named mesh group (stored once, in its own Embree scene); the hit's
    /// `geom_id` indexes `meshes`.
    Instance(Instance),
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
    pub lights_by_type: Vec<(String, usize)>,
    /// Image files referenced (textures, environment maps): OpenImageIO loads only if non-empty.
    pub images: Vec<PathBuf>,
}

/// A loaded scene, ready to render.
pub struct Scene {
    pub path: PathBuf,
    pub camera: Camera,
    pub spp: Option<u32>,
    pub output: Option<PathBuf>,
    pub jitter: bool,
    pub seed: Option<u64>,
    pub shapes: Vec<Shape>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub light_names: Vec<String>,
    /// Lights seen by rays that escape the scene (environment maps).
    pub infinite_lights: Vec<usize>,
    pub selector: LightSelector,
    pub integrator: PathSettings,
    pub integrator_kind: IntegratorKind,
    pub accel: embree::Scene,
    pub sphere: SceneSphere,
    pub plan: Plan,
    /// What loading built and what it skipped, for `-v`.
    pub log: Vec<String>,
    pub stats: LoadStats,
}

/// Local geometry at a ray hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    pub p: Vec3,
    /// Unit geometric normal, as the shape orients it (not flipped towards the ray).
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    pub uv: Vec2,
    pub shape: usize,
    pub prim: u32,
    pub t: f32,
}

/// Loading options that come from the command line.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `path.to.field=value` overrides applied to the TOML before it is interpreted.
    pub overrides: Vec<String>,
    /// `SELECTOR=STRATEGY`: a light's name or a light type, and its sampling strategy.
    pub light_sampling: Vec<String>,
    pub build: BuildOptions,
}

impl Scene {
    pub fn load(path: &Path, opts: &LoadOptions) -> Result<Scene> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read scene file {}", path.display()))?;
        let file = parse(&text, &opts.overrides)
            .with_context(|| format!("in scene file {}", path.display()))?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        load::build(path, &base, file, opts)
            .with_context(|| format!("in scene file {}", path.display()))
    }

    /// Closest surface hit along the ray, in world space (hits through an instance are
    /// transformed from the mesh's object space).
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceHit> {
        let hit = self.accel.intersect(ray)?;
        let direct = hit.inst_id == embree::INVALID_ID;
        let shape = if direct { hit.geom_id } else { hit.inst_id } as usize;
        Some(match &self.shapes[shape].geom {
            ShapeGeom::Mesh(mesh) => {
                let (p, ng, ns, uv) = mesh_hit(mesh, &hit);
                SurfaceHit {
                    p,
                    ng,
                    ns,
                    uv,
                    shape,
                    prim: hit.prim_id,
                    t: hit.t,
                }
            }
            ShapeGeom::Instance(inst) => {
                let (p, ng, ns, uv) = mesh_hit(&inst.meshes[hit.geom_id as usize], &hit);
                SurfaceHit {
                    p: inst.to_world.transform_point3(p),
                    ng: (inst.normal_matrix * ng).normalize_or_zero(),
                    ns: (inst.normal_matrix * ns).normalize_or_zero(),
                    uv,
                    shape,
                    prim: hit.prim_id,
                    t: hit.t,
                }
            }
            ShapeGeom::Sphere(s) => {
                let p64 = ray.o.as_dvec3() + ray.d.as_dvec3() * hit.t as f64;
                let n64 = (p64 - s.center.as_dvec3()).normalize();
                // Reproject onto the sphere so the point's error is relative to the radius.
                let p = (s.center.as_dvec3() + n64 * s.radius as f64).as_vec3();
                let n = n64.as_vec3();
                let uv = Vec2::new(
                    (n.x.atan2(-n.z) * 0.5 * std::f32::consts::FRAC_1_PI).rem_euclid(1.0),
                    n.y.clamp(-1.0, 1.0).acos() * std::f32::consts::FRAC_1_PI,
                );
                SurfaceHit {
                    p,
                    ng: n,
                    ns: n,
                    uv,
                    shape,
                    prim: 0,
                    t: hit.t,
                }
            }
        })
    }

    /// Every triangle of the scene in world space (instances expanded), as one flat list of
    /// positions and indices: what `luz bvh-check` gives both BVHs. Spheres are left out.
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
                ShapeGeom::Sphere(_) => {}
            }
        }
        (pos, idx)
    }

    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    pub fn material_of(&self, hit: &SurfaceHit) -> &Material {
        &self.materials[self.shapes[hit.shape].material]
    }
}

/// Point, unit geometric and shading normals and UV of a hit on a mesh, in the mesh's space.
fn mesh_hit(mesh: &Mesh, hit: &embree::Hit) -> (Vec3, Vec3, Vec3, Vec2) {
    let [a, b, c] = mesh.tris.triangle(hit.prim_id);
    let (u, v) = (hit.u, hit.v);
    let w = 1.0 - u - v;
    // From barycentrics, not o + t·d: the point then lies on the triangle's plane to
    // within a few ulps of its vertices, whatever t's error.
    let p = a * w + b * u + c * v;
    let ng = (b - a).cross(c - a).normalize_or_zero();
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
    (p, ng, ns, uv)
}
