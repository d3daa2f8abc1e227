//! Scene loading: TOML (serde) → a plan of what the scene needs → shapes, materials, lights and
//! the Embree scene. Only what the plan lists is built.

pub mod ply;
pub mod schema;
pub mod transform;
pub mod validate;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Mat3, Mat4, Vec2, Vec3};
use rayon::prelude::*;

use crate::accel::embree::{self, BuildOptions, BuildQuality, SphereGeom, TriangleBuffers};
use crate::camera::Camera;
use crate::geometry::{Ray, RayOffset, Rgb};
use crate::image::{TextureSystem, Wrap};
use crate::integrator::{Heuristic, IntegratorKind, PathSettings, Strategy};
use crate::lights::selection::{LightSelector, Selection};
use crate::lights::{
    AreaLight, ConstantEnv, DirectionalLight, EmissionTexture, EnvMap, EnvSampling, EnvTable,
    Light, LineLight, LineSampling, PointLight, SceneSphere, SphereLight, SphereSampling,
    SpotLight,
};
use crate::materials::{
    Conductor, ConductorFresnel, Dielectric, Diffuse, Material, Metal, Plastic, Texture,
    TrowbridgeReitz,
};
use schema::{ColorDesc, EmitterDesc, LightDesc, MaterialDesc, SceneFile, ShapeDesc};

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
        let text = crate::limits::read_text(path)
            .with_context(|| format!("cannot read scene file {}", path.display()))?;
        let file = parse(&text, &opts.overrides)
            .with_context(|| format!("in scene file {}", path.display()))?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        build(path, &base, file, opts).with_context(|| format!("in scene file {}", path.display()))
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

/// The scene's TOML table after `--set` overrides: what a render actually uses (and what a
/// scene hash covers).
pub fn resolved_table(text: &str, overrides: &[String]) -> Result<toml::Table> {
    let mut value: toml::Table = toml::from_str(text).map_err(|e| anyhow!("{e}"))?;
    for ov in overrides {
        apply_override(&mut value, ov)?;
    }
    Ok(value)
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

/// Parses the TOML text, applying `--set` overrides. Without overrides, errors keep the line
/// numbers of the source.
pub fn parse(text: &str, overrides: &[String]) -> Result<SceneFile> {
    let mut value: toml::Table = toml::from_str(text).map_err(|e| anyhow!("{e}"))?;
    for ov in overrides {
        apply_override(&mut value, ov)?;
    }
    check_finite(&toml::Value::Table(value.clone()), "")?;
    let file: SceneFile = if overrides.is_empty() {
        toml::from_str(text).map_err(|e| anyhow!("{e}"))?
    } else {
        toml::Value::Table(value)
            .try_into()
            .map_err(|e| anyhow!("{e}"))?
    };
    Ok(file)
}

/// `a.b.c=value` (value in TOML syntax; a bare word is taken as a string). Array elements are
/// addressed by index: `shapes.0.radius=2`.
fn apply_override(root: &mut toml::Table, ov: &str) -> Result<()> {
    let (key, raw) = ov
        .split_once('=')
        .ok_or_else(|| anyhow!("override `{ov}` is not of the form path.to.field=value"))?;
    let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur: &mut toml::Value = &mut *root.entry(parts[0]).or_insert_with(|| {
        if parts.len() > 1 {
            toml::Value::Table(Default::default())
        } else {
            value.clone()
        }
    });
    if parts.len() == 1 {
        *cur = value;
        return Ok(());
    }
    for (i, part) in parts.iter().enumerate().skip(1) {
        let last = i == parts.len() - 1;
        cur = match cur {
            toml::Value::Table(t) => t.entry(*part).or_insert_with(|| {
                if last {
                    value.clone()
                } else {
                    toml::Value::Table(Default::default())
                }
            }),
            toml::Value::Array(a) => {
                let idx: usize = part
                    .parse()
                    .map_err(|_| anyhow!("override `{key}`: `{part}` must index an array"))?;
                let len = a.len();
                a.get_mut(idx).ok_or_else(|| {
                    anyhow!("override `{key}`: index {idx} out of range (array has {len})")
                })?
            }
            _ => bail!("override `{key}`: `{part}` is below a value that is not a table"),
        };
        if last {
            *cur = value.clone();
        }
    }
    Ok(())
}

fn check_finite(v: &toml::Value, path: &str) -> Result<()> {
    match v {
        toml::Value::Float(f) if !f.is_finite() => {
            bail!("field `{path}` is {f}: numbers in a scene must be finite")
        }
        // Scene numbers are f32: a larger value would become infinite when converted.
        toml::Value::Float(f) if f.abs() > f32::MAX as f64 => {
            bail!("field `{path}` is {f:e}: beyond the f32 range (±3.4e38)")
        }
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                check_finite(v, &p)?;
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                check_finite(v, &format!("{path}[{i}]"))?;
            }
        }
        _ => {}
    }
    Ok(())
}

fn resolve(base: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// Decides what the scene needs before building anything heavy.
fn plan(file: &SceneFile, base: &Path) -> Plan {
    let mut plan = Plan::default();
    let texture_of = |c: &ColorDesc, plan: &mut Plan| {
        if let ColorDesc::Texture { texture } = c {
            plan.images.push(resolve(base, texture));
        }
    };
    for m in file.materials.values() {
        match m {
            MaterialDesc::Diffuse { reflectance, .. }
            | MaterialDesc::Plastic { reflectance, .. } => texture_of(reflectance, &mut plan),
            MaterialDesc::Conductor { .. } | MaterialDesc::Dielectric { .. } => {}
        }
    }
    let mut counts: HashMap<&str, usize> = HashMap::new();
    for s in &file.shapes {
        match s {
            ShapeDesc::Instance { .. } => plan.instances += 1,
            ShapeDesc::Obj { emitter, .. }
            | ShapeDesc::Quad { emitter, .. }
            | ShapeDesc::Ply { emitter, .. } => {
                plan.meshes += 1;
                if let Some(e) = emitter {
                    texture_of(&e.emission, &mut plan);
                    *counts.entry("area").or_default() += 1;
                }
            }
            ShapeDesc::Sphere { emitter, .. } => {
                plan.spheres += 1;
                if emitter.is_some() {
                    *counts.entry("sphere").or_default() += 1;
                }
            }
        }
    }
    for l in &file.lights {
        let name = match l {
            LightDesc::Point { .. } => "point",
            LightDesc::Spot { .. } => "spot",
            LightDesc::Directional { .. } => "directional",
            LightDesc::Line { .. } => "line",
            LightDesc::Envmap { file: map, .. } => {
                plan.images.push(resolve(base, map));
                "envmap"
            }
            LightDesc::Constant { .. } => "constant",
        };
        *counts.entry(name).or_default() += 1;
    }
    plan.lights_by_type = counts
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    plan.lights_by_type.sort();
    plan
}

fn build(path: &Path, base: &Path, file: SceneFile, opts: &LoadOptions) -> Result<Scene> {
    validate::check_file(&file)?;
    let mut plan = plan(&file, base);
    let c = &file.camera;
    if c.resolution[0] == 0 || c.resolution[1] == 0 {
        bail!(
            "field `camera.resolution` must be at least 1×1, got {:?}",
            c.resolution
        );
    }
    if c.fov.is_nan() || c.fov <= 0.0 || c.fov >= 180.0 {
        bail!(
            "field `camera.fov` must be in (0, 180) degrees, got {}",
            c.fov
        );
    }
    // The whole-scene transform, then (with `rebase`) the shift that puts the camera at the
    // origin, where f32 coordinates are finest.
    let mut world = transform::compose(&file.world);
    if file.render.rebase {
        world = Mat4::from_translation(-world.transform_point3(Vec3::from(c.from))) * world;
    }
    uniform_scale(&world).context("field `world`")?;
    let world_rotation = world.to_scale_rotation_translation().1;
    let (camera, camera_note) = Camera::checked(
        world.transform_point3(Vec3::from(c.from)),
        world.transform_point3(Vec3::from(c.to)),
        c.up.map(|u| world.transform_vector3(Vec3::from(u))),
        c.fov,
        c.resolution[0],
        c.resolution[1],
    )?;
    crate::film::check_size(c.resolution[0], c.resolution[1])
        .context("field `camera.resolution`")?;

    let mut images = Images::default();
    // Materials: named ones from the file, plus a default grey for shapes that name none.
    let mut materials = Vec::new();
    let mut material_ids = HashMap::new();
    for (name, desc) in &file.materials {
        material_ids.insert(name.clone(), materials.len());
        materials.push(
            material(desc, base, &mut images).with_context(|| format!("in material `{name}`"))?,
        );
    }
    let default_material = materials.len();
    materials.push(Material::Diffuse(Diffuse {
        reflectance: Texture::Constant(Rgb::splat(0.5)),
        two_sided: false,
    }));
    let lookup = |name: &Option<String>, what: &str| -> Result<usize> {
        match name {
            None => Ok(default_material),
            Some(n) => material_ids
                .get(n)
                .copied()
                .ok_or_else(|| anyhow!("{what} uses material `{n}`, which is not defined")),
        }
    };

    let mut lights = Vec::new();
    let mut light_names = Vec::new();
    // Makes a mesh's area light when it emits; returns the light's index.
    let add_area_light = |e: Option<&EmitterDesc>,
                          mesh: &Mesh,
                          label: &str,
                          images: &mut Images,
                          lights: &mut Vec<Light>,
                          names: &mut Vec<String>|
     -> Result<Option<usize>> {
        let Some(e) = e else {
            return Ok(None);
        };
        let (l, name) = area_light(e, mesh, label, base, opts, images)?;
        lights.push(Light::Area(l));
        names.push(name);
        Ok(Some(lights.len() - 1))
    };
    let build_opts = build_options(&file.render, opts.build)?;
    let mut stats = LoadStats::default();
    let device = embree::Device::new()?;
    let mut builder = embree::SceneBuilder::new(device.clone(), build_opts)?;
    let mut shapes = Vec::new();
    // Named meshes, loaded and built (as their own Embree scene) on first use.
    let mut named: HashMap<String, (Arc<Vec<Mesh>>, Arc<embree::Scene>)> = HashMap::new();
    for (i, desc) in file.shapes.iter().enumerate() {
        let what = format!("shapes[{i}]");
        match desc {
            ShapeDesc::Sphere {
                center,
                radius,
                material,
                transform,
                emitter,
            } => {
                let m = world * transform::compose(transform);
                let center = m.transform_point3(Vec3::from(*center));
                // A sphere stays a sphere under similarity transforms only.
                let scale =
                    uniform_scale(&m).with_context(|| format!("{what}: a sphere's transform"))?;
                let radius = radius * scale;
                if radius.is_nan() || radius <= 0.0 {
                    bail!("{what}: field `radius` must be positive, got {radius}");
                }
                crate::limits::check_point(&format!("{what}: the sphere's centre"), center)?;
                crate::limits::check_length(&format!("{what}: the sphere's radius"), radius)?;
                let geom = SphereGeom { center, radius };
                builder.add_sphere(geom)?;
                let light = match emitter {
                    None => None,
                    Some(
                        emitter @ EmitterDesc {
                            emission: ColorDesc::Rgb(c),
                            ..
                        },
                    ) => {
                        let name = emitter.name.clone().unwrap_or_else(|| what.clone());
                        let strategy = sampling_choice(
                            &opts.light_sampling,
                            &name,
                            "sphere",
                            &emitter.sampling,
                        );
                        let sampling = match strategy.as_deref() {
                            None => SphereSampling::SolidAngle,
                            Some(n) => SphereSampling::from_name(n).ok_or_else(|| {
                                anyhow!("{what}: sphere light sampling `{n}` is not one of solid_angle, area")
                            })?,
                        };
                        if emitter.two_sided {
                            bail!(
                                "{what}: a sphere light emits outwards only (`two_sided` is for meshes)"
                            );
                        }
                        let radiance = Vec3::from(*c) * emitter.emission_scale;
                        lights.push(Light::Sphere(SphereLight::new(
                            center, radius, radiance, sampling,
                        )));
                        light_names.push(name);
                        Some(lights.len() - 1)
                    }
                    Some(_) => {
                        bail!("{what}: textured emission needs a mesh (quad or obj), not a sphere")
                    }
                };
                shapes.push(Shape {
                    name: what.clone(),
                    geom: ShapeGeom::Sphere(geom),
                    material: lookup(material, &what)?,
                    light,
                });
            }
            ShapeDesc::Quad {
                vertices,
                material,
                transform,
                emitter,
            } => {
                let v = vertices.unwrap_or([
                    [-1.0, -1.0, 0.0],
                    [1.0, -1.0, 0.0],
                    [1.0, 1.0, 0.0],
                    [-1.0, 1.0, 0.0],
                ]);
                let m = world * transform::compose(transform);
                let pos: Vec<[f32; 3]> = v
                    .iter()
                    .map(|p| m.transform_point3(Vec3::from(*p)).to_array())
                    .collect();
                let uvs: Arc<[Vec2]> = Arc::new([
                    Vec2::new(0.0, 0.0),
                    Vec2::new(1.0, 0.0),
                    Vec2::new(1.0, 1.0),
                    Vec2::new(0.0, 1.0),
                ]);
                check_positions(&what, &pos)?;
                let tris = Arc::new(TriangleBuffers::new(pos, vec![[0, 1, 2], [0, 2, 3]])?);
                stats.mesh_bytes += tris.bytes() as u64;
                stats.stored_triangles += 2;
                stats.instanced_triangles += 2;
                builder.add_triangles(tris.clone())?;
                plan.triangles += 2;
                let mesh = Mesh {
                    tris,
                    normals: None,
                    uvs: Some(uvs),
                };
                let light = add_area_light(
                    emitter.as_ref(),
                    &mesh,
                    &what,
                    &mut images,
                    &mut lights,
                    &mut light_names,
                )?;
                shapes.push(Shape {
                    name: what.clone(),
                    geom: ShapeGeom::Mesh(mesh),
                    material: lookup(material, &what)?,
                    light,
                });
            }
            ShapeDesc::Ply {
                file: ply_file,
                material,
                transform,
                emitter,
            } => {
                let ply_path = resolve(base, ply_file);
                let m = world * transform::compose(transform);
                let t = std::time::Instant::now();
                let mesh = load_ply(&ply_path, &m)
                    .with_context(|| format!("{what}: PLY file {}", ply_path.display()))?;
                stats.parse_s += t.elapsed().as_secs_f64();
                count_mesh(&mut stats, &mesh, 1);
                builder.add_triangles(mesh.tris.clone())?;
                plan.triangles += mesh.tris.indices().len();
                let light = add_area_light(
                    emitter.as_ref(),
                    &mesh,
                    &what,
                    &mut images,
                    &mut lights,
                    &mut light_names,
                )?;
                shapes.push(Shape {
                    name: what.clone(),
                    geom: ShapeGeom::Mesh(mesh),
                    material: lookup(material, &what)?,
                    light,
                });
            }
            ShapeDesc::Instance {
                mesh: mesh_name,
                material,
                transform,
            } => {
                let desc = file
                    .meshes
                    .get(mesh_name)
                    .ok_or_else(|| anyhow!("{what}: no mesh named `{mesh_name}` in [meshes]"))?;
                if !named.contains_key(mesh_name) {
                    let mesh_path = resolve(base, &desc.file);
                    let t = std::time::Instant::now();
                    let meshes = load_mesh_file(&mesh_path, &transform::compose(&desc.transform))
                        .with_context(|| {
                        format!("mesh `{mesh_name}`: file {}", mesh_path.display())
                    })?;
                    stats.parse_s += t.elapsed().as_secs_f64();
                    let mut child = embree::SceneBuilder::new(device.clone(), build_opts)?;
                    for m in &meshes {
                        child.add_triangles(m.tris.clone())?;
                        count_mesh(&mut stats, m, 0);
                    }
                    let t = std::time::Instant::now();
                    let child = Arc::new(child.commit()?);
                    stats.build_s += t.elapsed().as_secs_f64();
                    named.insert(mesh_name.clone(), (Arc::new(meshes), child));
                }
                let (meshes, child) = &named[mesh_name];
                let m = world * transform::compose(transform);
                if !m.is_finite() || m.determinant() == 0.0 {
                    bail!("{what}: the instance transform is singular or not finite");
                }
                builder.add_instance(child.clone(), &m)?;
                let tris: usize = meshes.iter().map(|m| m.tris.indices().len()).sum();
                plan.triangles += tris;
                stats.instanced_triangles += tris as u64;
                shapes.push(Shape {
                    name: format!("{what} ({mesh_name})"),
                    geom: ShapeGeom::Instance(Instance {
                        name: mesh_name.clone(),
                        meshes: meshes.clone(),
                        to_world: m,
                        normal_matrix: transform::normal_matrix(&m),
                    }),
                    material: lookup(material, &what)?,
                    light: None,
                });
            }
            ShapeDesc::Obj {
                file: obj,
                material,
                emission_from_ka,
                transform,
                emitter,
            } => {
                let obj_path = resolve(base, obj);
                let m = world * transform::compose(transform);
                let override_id = match material {
                    Some(_) => Some(lookup(material, &what)?),
                    None => None,
                };
                let t = std::time::Instant::now();
                let loaded = load_obj(
                    &obj_path,
                    &m,
                    override_id,
                    *emission_from_ka,
                    &mut materials,
                    &mut images,
                )
                .with_context(|| format!("{what}: OBJ file {}", obj_path.display()))?;
                stats.parse_s += t.elapsed().as_secs_f64();
                for ObjObject {
                    name,
                    mesh,
                    material: mat,
                    emission,
                } in loaded
                {
                    count_mesh(&mut stats, &mesh, 1);
                    builder.add_triangles(mesh.tris.clone())?;
                    plan.triangles += mesh.tris.indices().len();
                    // An explicit emitter wins; otherwise the MTL's emission (Ke, or Ka).
                    let mtl_emitter = emission.map(|c| EmitterDesc {
                        emission: ColorDesc::Rgb(c.to_array()),
                        emission_scale: 1.0,
                        two_sided: false,
                        name: None,
                        sampling: None,
                    });
                    let label = format!("{what}/{name}");
                    let e = emitter.as_ref().or(mtl_emitter.as_ref());
                    let light = add_area_light(
                        e,
                        &mesh,
                        &label,
                        &mut images,
                        &mut lights,
                        &mut light_names,
                    )?;
                    shapes.push(Shape {
                        name,
                        geom: ShapeGeom::Mesh(mesh),
                        material: mat,
                        light,
                    });
                }
            }
        }
    }

    let t = std::time::Instant::now();
    let accel = builder.commit()?;
    stats.build_s += t.elapsed().as_secs_f64();
    drop(named);
    let (lo, hi) = accel.bounds();
    if lo.cmple(hi).all() {
        crate::limits::check_point("the scene's geometry (bounding box corner)", lo)?;
        crate::limits::check_point("the scene's geometry (bounding box corner)", hi)?;
    }
    let sphere = if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
        SceneSphere {
            center: (lo + hi) * 0.5,
            radius: (hi - lo).length() * 0.5,
        }
    } else {
        SceneSphere {
            center: Vec3::ZERO,
            radius: 0.0,
        }
    };

    for (i, l) in file.lights.iter().enumerate() {
        let what = format!("lights[{i}]");
        match l {
            LightDesc::Point {
                name,
                position,
                intensity,
                power,
            } => {
                let light = match (intensity, power) {
                    (Some(i), None) => PointLight::new(
                        world.transform_point3(Vec3::from(*position)),
                        Vec3::from(*i),
                    ),
                    (None, Some(p)) => PointLight::from_power(
                        world.transform_point3(Vec3::from(*position)),
                        Vec3::from(*p),
                    ),
                    _ => {
                        bail!("{what}: a point light takes exactly one of `intensity` and `power`")
                    }
                };
                crate::limits::check_point(
                    &format!("{what}: field `position`"),
                    world.transform_point3(Vec3::from(*position)),
                )?;
                lights.push(Light::Point(light));
                light_names.push(name.clone().unwrap_or(what));
            }
            LightDesc::Spot {
                name,
                position,
                direction,
                to,
                intensity,
                cone_angle,
                falloff_start,
            } => {
                let position = world.transform_point3(Vec3::from(*position));
                crate::limits::check_point(&format!("{what}: field `position`"), position)?;
                let axis = match (direction, to) {
                    (Some(d), None) => world.transform_vector3(Vec3::from(*d)),
                    (None, Some(t)) => world.transform_point3(Vec3::from(*t)) - position,
                    _ => bail!("{what}: a spot light takes exactly one of `direction` and `to`"),
                };
                if axis.length_squared() == 0.0 {
                    bail!("{what}: the spot light's axis has zero length");
                }
                let start = falloff_start.unwrap_or((cone_angle - 5.0).max(0.0));
                let light =
                    SpotLight::new(position, axis, Vec3::from(*intensity), *cone_angle, start);
                lights.push(Light::Spot(light));
                light_names.push(name.clone().unwrap_or(what));
            }
            LightDesc::Directional {
                name,
                direction,
                from,
                to,
                irradiance,
            } => {
                let dir = match (direction, from, to) {
                    (Some(d), None, None) => world.transform_vector3(Vec3::from(*d)),
                    (None, Some(f), Some(t)) => {
                        world.transform_vector3(Vec3::from(*t) - Vec3::from(*f))
                    }
                    _ => bail!("{what}: a directional light takes `direction`, or `from` and `to`"),
                };
                if dir.length_squared() == 0.0 {
                    bail!("{what}: the light's direction has zero length");
                }
                lights.push(Light::Directional(DirectionalLight::new(
                    dir,
                    Vec3::from(*irradiance),
                )));
                light_names.push(name.clone().unwrap_or(what));
            }
            LightDesc::Envmap {
                name,
                file: map,
                scale,
                transform,
                sampling,
                table,
            } => {
                let label = name.clone().unwrap_or(what.clone());
                let sampling = match sampling_choice(&opts.light_sampling, &label, "envmap", sampling).as_deref() {
                    None => EnvSampling::Importance,
                    Some(n) => EnvSampling::from_name(n).ok_or_else(|| {
                        anyhow!("{what}: envmap sampling `{n}` is not one of importance, cosine, uniform")
                    })?,
                };
                let m = Mat4::from_quat(world_rotation) * transform::compose(transform);
                let (scale_part, rotation, _) = m.to_scale_rotation_translation();
                if (scale_part - Vec3::ONE).abs().max_element() > 1e-4 {
                    bail!("{what}: an environment map's transform may only rotate");
                }
                let path = resolve(base, map);
                let table = EnvTable {
                    width: table[0] as usize,
                    height: table[1] as usize,
                    ..Default::default()
                };
                let env = EnvMap::from_file(
                    images.system()?,
                    &path,
                    glam::Mat3::from_quat(rotation),
                    *scale,
                    sampling,
                    table,
                )
                .with_context(|| format!("{what}: environment map"))?;
                lights.push(Light::EnvMap(env));
                light_names.push(label);
            }
            LightDesc::Constant {
                name,
                radiance,
                sampling,
            } => {
                let label = name.clone().unwrap_or(what.clone());
                let sampling =
                    match sampling_choice(&opts.light_sampling, &label, "constant", sampling)
                        .as_deref()
                    {
                        None | Some("uniform") => EnvSampling::Uniform,
                        Some("cosine") => EnvSampling::Cosine,
                        Some(n) => bail!(
                            "{what}: constant light sampling `{n}` is not one of uniform, cosine"
                        ),
                    };
                lights.push(Light::Constant(ConstantEnv::new(
                    Vec3::from(*radiance),
                    sampling,
                )));
                light_names.push(label);
            }
            LightDesc::Line {
                name,
                p0,
                p1,
                intensity,
                sampling,
            } => {
                let label = name.clone().unwrap_or(what.clone());
                let sampling = match sampling_choice(&opts.light_sampling, &label, "line", sampling)
                    .as_deref()
                {
                    None => LineSampling::Angle,
                    Some(n) => LineSampling::from_name(n).ok_or_else(|| {
                        anyhow!("{what}: line light sampling `{n}` is not one of angle, uniform")
                    })?,
                };
                let (q0, q1) = (
                    world.transform_point3(Vec3::from(*p0)),
                    world.transform_point3(Vec3::from(*p1)),
                );
                crate::limits::check_point(&format!("{what}: field `p0`"), q0)?;
                crate::limits::check_point(&format!("{what}: field `p1`"), q1)?;
                if q0 == q1 {
                    bail!("{what}: the line light's endpoints coincide");
                }
                let light = LineLight::new(
                    world.transform_point3(Vec3::from(*p0)),
                    world.transform_point3(Vec3::from(*p1)),
                    Vec3::from(*intensity),
                    sampling,
                );
                lights.push(Light::Line(light));
                light_names.push(label);
            }
        }
    }
    check_light_selectors(&opts.light_sampling, &lights, &light_names)?;

    let (integrator_kind, mut integrator) = integrator_settings(&file.render)?;
    if let RayOffset::Scaled { scene_scale } = &mut integrator.offset {
        // The scene's size sets the near-origin offset step (f32 errors there are relative to
        // the vertices, whose magnitude is about the scene's extent).
        let extent = sphere.radius + sphere.center.abs().max_element();
        *scene_scale = if extent.is_finite() && extent > 0.0 {
            extent
        } else {
            1.0
        };
    }
    let selection = match &file.render.light_selection {
        None => Selection::Power,
        Some(n) => Selection::parse(n).ok_or_else(|| {
            anyhow!("field `render.light_selection`: `{n}` is not one of power, uniform")
        })?,
    };
    let powers: Vec<f32> = lights.iter().map(|l| l.phi(&sphere).max(0.0)).collect();
    for (p, name) in powers.iter().zip(&light_names) {
        if !p.is_finite() {
            bail!("light `{name}`: its power is {p} (the emission overflows f32): lower it");
        }
    }
    let selector = LightSelector::new(&powers, selection);
    let infinite_lights = (0..lights.len())
        .filter(|&i| lights[i].is_infinite())
        .collect();

    let mut log: Vec<String> = camera_note.into_iter().collect();
    if lights.is_empty() {
        eprintln!(
            "luz: warning: {}: the scene has no lights (no [[lights]] and no emitters): the image will be black",
            path.display()
        );
    }
    log.push(format!(
        "geometry: {} meshes ({} triangles), {} spheres; bounding sphere radius {:.4}",
        plan.meshes, plan.triangles, plan.spheres, sphere.radius
    ));
    log.push(if images.system.is_some() {
        format!("OpenImageIO: loaded for {} image(s)", plan.images.len())
    } else {
        "OpenImageIO: not loaded (the scene references no image)".to_string()
    });
    for (i, l) in lights.iter().enumerate() {
        let built = match l {
            Light::EnvMap(_) if l.strategy_name() == "importance" => ", importance table built",
            Light::EnvMap(_) => ", no importance table (not needed)",
            Light::Area(_) => ", triangle alias table built",
            _ => "",
        };
        log.push(format!(
            "light {i} `{}`: {} ({} sampling{built}), power {:.4e} W, selection pmf {:.4}",
            light_names[i],
            l.type_name(),
            l.strategy_name(),
            powers[i],
            selector.pmf(i)
        ));
    }
    log.push(format!(
        "light selection: {:?} over {} light(s); integrator {:?}, {:?}",
        selection,
        lights.len(),
        integrator_kind,
        integrator
    ));

    Ok(Scene {
        path: path.to_path_buf(),
        camera,
        spp: file.film.spp,
        output: file.film.output.as_deref().map(|o| resolve(base, o)),
        jitter: file.film.jitter,
        seed: file.render.seed,
        shapes,
        materials,
        lights,
        light_names,
        infinite_lights,
        selector,
        integrator,
        integrator_kind,
        accel,
        sphere,
        plan,
        log,
        stats,
    })
}

/// Adds a stored mesh to the load statistics; `placements` is how many times it counts in
/// the scene's triangle total (1 for a plain shape, 0 for a named mesh counted per instance).
fn count_mesh(stats: &mut LoadStats, m: &Mesh, placements: u64) {
    let n = m.tris.indices().len() as u64;
    stats.mesh_bytes += m.tris.bytes() as u64;
    stats.attribute_bytes += m.normals.as_ref().map_or(0, |v| v.capacity() * 12) as u64
        + m.uvs.as_ref().map_or(0, |v| v.len() * 8) as u64;
    stats.stored_triangles += n;
    stats.instanced_triangles += n * placements;
}

/// Effective BVH build options: the scene's `[render] bvh_quality` / `bvh_compact` (which
/// `--bvh-quality` / `--bvh-compact` set through overrides) over the caller's defaults.
pub fn build_options(r: &schema::RenderDesc, defaults: BuildOptions) -> Result<BuildOptions> {
    let mut b = defaults;
    if let Some(q) = &r.bvh_quality {
        b.quality = parse_quality(q).ok_or_else(|| {
            anyhow!("field `render.bvh_quality`: `{q}` is not one of low, medium, high")
        })?;
    }
    if let Some(c) = r.bvh_compact {
        b.compact = c;
    }
    Ok(b)
}

/// `low`, `medium` or `high`.
pub fn parse_quality(q: &str) -> Option<BuildQuality> {
    match q {
        "low" => Some(BuildQuality::Low),
        "medium" => Some(BuildQuality::Medium),
        "high" => Some(BuildQuality::High),
        _ => None,
    }
}

/// Loads a PLY file as one mesh transformed by `m` (in place: positions and normals are the
/// arrays the parser filled, handed on without a copy).
pub fn load_ply(path: &Path, m: &Mat4) -> Result<Mesh> {
    if !path.exists() {
        bail!("file not found");
    }
    let ply::PlyMesh {
        mut positions,
        indices,
        normals,
        uvs,
    } = ply::read(path)?;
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
    check_positions("the mesh", &positions)?;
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
    })
}

/// Loads a mesh file by extension: `.ply` / `.ply.gz` as one mesh, `.obj` as one mesh per
/// object (MTL materials ignored: an instance's `material` applies).
pub fn load_mesh_file(path: &Path, m: &Mat4) -> Result<Vec<Mesh>> {
    let name = path.to_string_lossy().to_ascii_lowercase();
    if name.ends_with(".ply") || name.ends_with(".ply.gz") {
        Ok(vec![load_ply(path, m)?])
    } else if name.ends_with(".obj") {
        let mut scratch = vec![Material::Diffuse(Diffuse {
            reflectance: Texture::Constant(Rgb::splat(0.5)),
            two_sided: false,
        })];
        let objs = load_obj(
            path,
            m,
            Some(0),
            false,
            &mut scratch,
            &mut Images::default(),
        )?;
        Ok(objs.into_iter().map(|o| o.mesh).collect())
    } else {
        bail!("unknown mesh format (expected .ply, .ply.gz or .obj)")
    }
}

/// What a scene texture's texels may be (see [`Images::scene_texture`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelRange {
    Reflectance,
    Radiance,
}

/// A loaded scene texture: through OpenImageIO, or the cleaned copy in memory.
pub enum SceneImage {
    Oiio(Arc<crate::image::Texture>),
    Memory(Arc<crate::image::ImageF32>),
}

/// Image resources, created on first need: a scene without images never loads OpenImageIO.
#[derive(Default)]
pub struct Images {
    system: Option<TextureSystem>,
}

impl Images {
    pub fn system(&mut self) -> Result<&TextureSystem> {
        if self.system.is_none() {
            self.system = Some(TextureSystem::new()?);
        }
        Ok(self.system.as_ref().expect("created above"))
    }

    /// A scene texture, read whole now (so a truncated or unreadable file is an error at load,
    /// not black pixels), its bad texels cleaned with a warning (`Reflectance`: clamped to
    /// [0, 1]; `Radiance`: negative and non-finite set to 0, as for environment maps). A clean
    /// image is served by OpenImageIO; a cleaned one from memory, since OpenImageIO's bilinear
    /// would spread a bad texel over its neighbours.
    pub fn scene_texture(&mut self, path: &Path, range: TexelRange) -> Result<SceneImage> {
        let mut whole = crate::image::read_image_rgb(path)?;
        let warning = match range {
            TexelRange::Reflectance => {
                let r = validate::sanitize_reflectance(&mut whole);
                validate::reflectance_warning(&path.display().to_string(), &r)
            }
            TexelRange::Radiance => {
                let r = crate::lights::envmap::sanitize_texels(&mut whole);
                crate::lights::envmap::bad_texel_warning(&path.display().to_string(), &r)
            }
        };
        match warning {
            Some(w) => {
                eprintln!("{w}");
                Ok(SceneImage::Memory(Arc::new(whole)))
            }
            None => Ok(SceneImage::Oiio(self.texture(path)?)),
        }
    }

    pub fn texture(&mut self, path: &Path) -> Result<Arc<crate::image::Texture>> {
        if self.system.is_none() {
            self.system = Some(TextureSystem::new()?);
        }
        let system = self.system.as_ref().expect("created above");
        Ok(Arc::new(system.open(
            path,
            Wrap::Periodic,
            Wrap::Periodic,
        )?))
    }
}

/// 8-bit image formats store sRGB-encoded values; float formats store linear ones.
fn is_srgb_encoded(path: &Path) -> bool {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    matches!(ext.as_str(), "png" | "jpg" | "jpeg" | "bmp" | "tga" | "gif")
}

/// The scale factor of a similarity transform; an error naming the problem when it is
/// singular, not finite, or scales axes differently (column lengths compared in f64, so a
/// uniform 1e30 is not mistaken for a non-uniform one).
fn uniform_scale(m: &Mat4) -> Result<f32> {
    if !m.is_finite() {
        bail!("the transform is not finite");
    }
    let l = Mat3::from_mat4(*m).as_dmat3();
    let s = [l.x_axis.length(), l.y_axis.length(), l.z_axis.length()];
    if s.iter().any(|&v| v == 0.0) || l.determinant() == 0.0 {
        bail!("the transform scales by 0 (singular): the scene would collapse to a point");
    }
    let tol = 1e-5 * s[0];
    if (s[0] - s[1]).abs() > tol || (s[0] - s[2]).abs() > tol {
        bail!("the transform must scale uniformly, but scales the axes by {s:?}");
    }
    if s[0] > crate::limits::COORD_LIMIT as f64 {
        bail!(
            "the transform scales by {:e}, which puts the scene beyond the coordinate range ±{:e}",
            s[0],
            crate::limits::COORD_LIMIT
        );
    }
    // glam's f32 scale where it is finite (what the sphere radii always used).
    let f = m.to_scale_rotation_translation().0.x.abs();
    Ok(if f.is_finite() && f > 0.0 {
        f
    } else {
        s[0] as f32
    })
}

/// Refuses mesh vertices outside the coordinate range (see [`crate::limits`]).
fn check_positions(what: &str, pos: &[[f32; 3]]) -> Result<()> {
    if let Some((i, p)) = pos.iter().enumerate().find(|(_, p)| {
        let v = Vec3::from(**p);
        !v.is_finite() || v.abs().max_element() > crate::limits::COORD_LIMIT
    }) {
        crate::limits::check_point(&format!("{what}: vertex {i}"), Vec3::from(*p))?;
    }
    Ok(())
}

/// The area light of an emissive mesh (sharing its triangle and UV buffers).
fn area_light(
    e: &EmitterDesc,
    mesh: &Mesh,
    what: &str,
    base: &Path,
    opts: &LoadOptions,
    images: &mut Images,
) -> Result<(AreaLight, String)> {
    let name = e.name.clone().unwrap_or_else(|| what.to_string());
    match sampling_choice(&opts.light_sampling, &name, "area", &e.sampling).as_deref() {
        None | Some("area") => {}
        Some(n) => bail!("{what}: area light sampling `{n}` is not `area`"),
    }
    let emission = match &e.emission {
        ColorDesc::Rgb(c) => EmissionTexture::Constant(Vec3::from(*c)),
        ColorDesc::Texture { texture } => {
            if mesh.uvs.is_none() {
                bail!("{what}: textured emission needs UVs, and this mesh has none");
            }
            let path = resolve(base, texture);
            match images.scene_texture(&path, TexelRange::Radiance)? {
                SceneImage::Oiio(t) => EmissionTexture::Image(t),
                SceneImage::Memory(img) => EmissionTexture::InMemory(img),
            }
        }
    };
    let light = AreaLight::new(
        mesh.tris.clone(),
        mesh.uvs.clone(),
        emission,
        e.emission_scale,
        e.two_sided,
    );
    Ok((light, name))
}

/// The sampling strategy of one light: `--light-sampling` by name beats by type, which beats
/// the scene file's `sampling`.
fn sampling_choice(
    cli: &[String],
    name: &str,
    type_name: &str,
    scene: &Option<String>,
) -> Option<String> {
    let mut choice = scene.clone();
    for want in [type_name, name] {
        for entry in cli {
            if let Some((sel, strategy)) = entry.split_once('=')
                && sel == want
            {
                choice = Some(strategy.to_string());
            }
        }
    }
    choice
}

/// Every `--light-sampling` selector must name a light or a light type of the scene.
fn check_light_selectors(cli: &[String], lights: &[Light], names: &[String]) -> Result<()> {
    for entry in cli {
        let Some((sel, _)) = entry.split_once('=') else {
            bail!("--light-sampling `{entry}` is not of the form SELECTOR=STRATEGY");
        };
        if !names.iter().any(|n| n == sel) && !lights.iter().any(|l| l.type_name() == sel) {
            bail!("--light-sampling `{entry}`: no light is named or typed `{sel}` in this scene");
        }
    }
    Ok(())
}

fn integrator_settings(r: &schema::RenderDesc) -> Result<(IntegratorKind, PathSettings)> {
    let kind = match &r.integrator {
        None => IntegratorKind::Path,
        Some(n) => IntegratorKind::parse(n).ok_or_else(|| {
            anyhow!("field `render.integrator`: `{n}` is not one of path, direct")
        })?,
    };
    let strategy = match &r.strategy {
        None => Strategy::Mis,
        Some(n) => Strategy::parse(n).ok_or_else(|| {
            anyhow!("field `render.strategy`: `{n}` is not one of light, bsdf, mis")
        })?,
    };
    let heuristic = match r.heuristic.as_deref() {
        None | Some("power") => Heuristic::Power,
        Some("balance") => Heuristic::Balance,
        Some(n) => bail!("field `render.heuristic`: `{n}` is not one of power, balance"),
    };
    let max_depth = match kind {
        IntegratorKind::Direct => 1,
        IntegratorKind::Path => r.max_depth.unwrap_or(8),
    };
    let rr_depth = r.rr_depth.unwrap_or(3);
    let offset = match &r.ray_offset {
        None => RayOffset::default(),
        Some(schema::OffsetDesc::Named(n)) if n == "scaled" => RayOffset::default(),
        Some(schema::OffsetDesc::Named(n)) => {
            bail!("field `render.ray_offset`: `{n}` is not `scaled` or a number")
        }
        Some(schema::OffsetDesc::Fixed(e)) if *e >= 0.0 => RayOffset::Fixed(*e),
        Some(schema::OffsetDesc::Fixed(e)) => bail!("field `render.ray_offset`: {e} is negative"),
    };
    Ok((
        kind,
        PathSettings {
            strategy,
            heuristic,
            max_depth,
            rr_depth,
            offset,
        },
    ))
}

fn color(desc: &ColorDesc, base: &Path, images: &mut Images) -> Result<Texture> {
    match desc {
        ColorDesc::Rgb(c) => Ok(Texture::Constant(Vec3::from(*c))),
        ColorDesc::Texture { texture } => {
            let p = resolve(base, texture);
            let srgb = is_srgb_encoded(&p);
            Ok(match images.scene_texture(&p, TexelRange::Reflectance)? {
                SceneImage::Oiio(image) => Texture::Image { image, srgb },
                SceneImage::Memory(image) => Texture::InMemory { image, srgb },
            })
        }
    }
}

fn check_roughness(name: &str, a: f32) -> Result<f32> {
    if a.is_nan() || a < 0.0 {
        bail!("field `{name}` must be ≥ 0, got {a}");
    }
    Ok(a)
}

fn check_ior(ior: f32) -> Result<f32> {
    if ior.is_nan() || ior <= 0.0 {
        bail!("field `ior` must be positive, got {ior}");
    }
    Ok(ior)
}

fn material(desc: &MaterialDesc, base: &Path, images: &mut Images) -> Result<Material> {
    Ok(match desc {
        MaterialDesc::Diffuse {
            reflectance,
            two_sided,
        } => Material::Diffuse(Diffuse {
            reflectance: color(reflectance, base, images)?,
            two_sided: *two_sided,
        }),
        MaterialDesc::Conductor {
            roughness,
            roughness_u,
            roughness_v,
            metal,
            eta,
            k,
            specular,
        } => {
            let distrib = match (roughness, roughness_u, roughness_v) {
                (r, None, None) => {
                    TrowbridgeReitz::isotropic(check_roughness("roughness", r.unwrap_or(0.1))?)
                }
                (None, Some(u), Some(v)) => TrowbridgeReitz::new(
                    check_roughness("roughness_u", *u)?,
                    check_roughness("roughness_v", *v)?,
                ),
                _ => bail!(
                    "give either `roughness` or both `roughness_u` and `roughness_v`, not a mix"
                ),
            };
            let fresnel = match (metal, eta, k, specular) {
                (Some(m), None, None, None) => {
                    ConductorFresnel::metal(Metal::from_name(m).ok_or_else(|| {
                        anyhow!("unknown metal `{m}` (known: gold, silver, copper, aluminium)")
                    })?)
                }
                (None, Some(e), Some(k), None) => {
                    if e.iter().chain(k.iter()).any(|&x| x < 0.0) {
                        bail!("fields `eta` and `k` must be ≥ 0");
                    }
                    ConductorFresnel::Complex {
                        eta: Vec3::from(*e),
                        k: Vec3::from(*k),
                    }
                }
                (None, None, None, Some(s)) => {
                    if s.iter().any(|&x| !(0.0..=1.0).contains(&x)) {
                        bail!("field `specular` must be in [0, 1], got {s:?}");
                    }
                    ConductorFresnel::Schlick(Vec3::from(*s))
                }
                _ => {
                    bail!("a conductor takes exactly one of `metal`, `eta` with `k`, or `specular`")
                }
            };
            Material::Conductor(Conductor::new(distrib, fresnel))
        }
        MaterialDesc::Dielectric { ior } => Material::Dielectric(Dielectric::new(check_ior(*ior)?)),
        MaterialDesc::Plastic {
            reflectance,
            roughness,
            ior,
            two_sided,
        } => Material::Plastic(Plastic::new(
            color(reflectance, base, images)?,
            check_roughness("roughness", *roughness)?,
            check_ior(*ior)?,
            *two_sided,
        )),
    })
}

/// Every `usemtl NAME` of the OBJ must name a material of its MTL files.
fn check_usemtl(text: &[u8], mtl: &[tobj::Material]) -> Result<()> {
    for line in String::from_utf8_lossy(text).lines() {
        if let Some(name) = line.trim_start().strip_prefix("usemtl ") {
            let name = name.trim();
            if !mtl.iter().any(|m| m.name == name) {
                bail!(
                    "`usemtl {name}` names no material of its MTL files (missing `mtllib`, or the MTL lacks it)"
                );
            }
        }
    }
    Ok(())
}

/// One OBJ object, as [`load_obj`] returns it.
pub struct ObjObject {
    pub name: String,
    pub mesh: Mesh,
    /// Index into the scene's materials.
    pub material: usize,
    /// Emitted radiance from the MTL (`Ke`, or `Ka` with `emission_from_ka`), when nonzero.
    /// Parsed only: turning it into an area light is the caller's job.
    pub emission: Option<Rgb>,
}

/// GGX α from a Phong exponent: the Beckmann–Phong correspondence α = √(2/(Ns + 2)).
pub fn alpha_from_phong(ns: f32) -> f32 {
    (2.0 / (ns.max(0.0) + 2.0)).sqrt()
}

/// The luz material for one MTL entry: `Kd` (or `map_Kd`) → diffuse; `Ks` > 0 with `Kd` > 0 →
/// plastic (roughness from `Ns`, IOR from `Ni` if > 1, else 1.5); `Ks` > 0 alone → conductor
/// with Schlick colour `Ks`. `illum` 0 or 1 (no highlights) ignores `Ks`.
fn mtl_material(mat: &tobj::Material, reflectance: Texture, has_diffuse: bool) -> Material {
    let ks = Vec3::from(mat.specular.unwrap_or([0.0; 3]));
    let highlights = !matches!(mat.illumination_model, Some(0) | Some(1));
    let alpha = alpha_from_phong(mat.shininess.unwrap_or(0.0));
    if highlights && ks.max_element() > 0.0 {
        if has_diffuse {
            let ior = mat.optical_density.filter(|&n| n > 1.0).unwrap_or(1.5);
            return Material::Plastic(Plastic::new(reflectance, alpha, ior, false));
        }
        return Material::Conductor(Conductor::new(
            TrowbridgeReitz::isotropic(alpha),
            ConductorFresnel::Schlick(ks.clamp(Vec3::ZERO, Vec3::ONE)),
        ));
    }
    Material::Diffuse(Diffuse {
        reflectance,
        two_sided: false,
    })
}

/// Loads every object of an OBJ as its own mesh, transformed to world space. Unless
/// `override_material` is given, each MTL material becomes a luz material (see
/// [`mtl_material`]). Each object's emission comes from `Ke` (or `Ka` if `emission_from_ka`),
/// also with `override_material`.
fn load_obj(
    path: &Path,
    m: &Mat4,
    override_material: Option<usize>,
    emission_from_ka: bool,
    materials: &mut Vec<Material>,
    images: &mut Images,
) -> Result<Vec<ObjObject>> {
    if !path.exists() {
        bail!("file not found");
    }
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    // Read with a bound (a FIFO or /dev/zero cannot grow a buffer without end); every MTL
    // failure is kept, since tobj reports one only when no other MTL loaded.
    let limit = crate::limits::max_memory();
    let text = crate::limits::read_text_bounded(path, limit)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mtl_errors = std::cell::RefCell::new(Vec::new());
    let (models, mtl) = tobj::load_obj_buf(&mut text.as_slice(), &opts, |p| {
        let full = dir.join(p);
        match crate::limits::read_text_bounded(&full, limit) {
            Ok(bytes) => tobj::load_mtl_buf(&mut bytes.as_slice()).inspect_err(|e| {
                mtl_errors
                    .borrow_mut()
                    .push(format!("MTL file {}: cannot parse: {e}", full.display()))
            }),
            Err(e) => {
                mtl_errors.borrow_mut().push(format!("MTL file: {e:#}"));
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    })
    .map_err(|e| anyhow!("cannot parse: {e}"))?;
    // A missing or unparsable MTL is an error even where its materials are overridden (an
    // instance's mesh): the file set is broken, and its emission may be read.
    if let Some(e) = mtl_errors.borrow().first() {
        bail!("{e}");
    }
    let mtl = mtl.map_err(|e| anyhow!("cannot load its MTL: {e}"))?;
    for m in &mtl {
        validate::check_mtl(m, emission_from_ka)?;
    }
    check_usemtl(&text, &mtl)?;
    let first_mtl = materials.len();
    if override_material.is_none() {
        for mat in &mtl {
            let reflectance = match &mat.diffuse_texture {
                Some(file) => color(
                    &ColorDesc::Texture {
                        texture: file.clone(),
                    },
                    dir,
                    images,
                )
                .with_context(|| format!("MTL material `{}`", mat.name))?,
                None => Texture::Constant(Vec3::from(mat.diffuse.unwrap_or([0.5; 3]))),
            };
            let has_diffuse = mat.diffuse_texture.is_some()
                || mat.diffuse.is_some_and(|kd| kd.iter().any(|&c| c > 0.0));
            materials.push(mtl_material(mat, reflectance, has_diffuse));
        }
    }
    let emissions: Vec<Option<Rgb>> = mtl
        .iter()
        .map(|mat| {
            let e = if emission_from_ka {
                mat.ambient
            } else {
                mat.emissive
            };
            e.map(Vec3::from).filter(|e| e.max_element() > 0.0)
        })
        .collect();
    let default_id = materials.len();
    if override_material.is_none() {
        materials.push(Material::Diffuse(Diffuse {
            reflectance: Texture::Constant(Rgb::splat(0.5)),
            two_sided: false,
        }));
    }
    let nm = transform::normal_matrix(m);
    let mut out = Vec::new();
    for model in models {
        let mesh = model.mesh;
        let positions: Vec<[f32; 3]> = mesh
            .positions
            .chunks_exact(3)
            .map(|p| m.transform_point3(Vec3::new(p[0], p[1], p[2])).to_array())
            .collect();
        if let Some((i, p)) = positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
        {
            bail!("object `{}`: vertex {i} is not finite ({p:?})", model.name);
        }
        check_positions(&format!("object `{}`", model.name), &positions)?;
        let indices: Vec<[u32; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        if indices.is_empty() {
            continue;
        }
        let normals = (mesh.normals.len() == mesh.positions.len()).then(|| {
            mesh.normals
                .chunks_exact(3)
                .map(|n| (nm * Vec3::new(n[0], n[1], n[2])).normalize_or_zero())
                .collect()
        });
        let uvs = (mesh.texcoords.len() / 2 == mesh.positions.len() / 3
            && !mesh.texcoords.is_empty())
        .then(|| {
            mesh.texcoords
                .chunks_exact(2)
                .map(|t| Vec2::new(t[0], t[1]))
                .collect()
        });
        let mat = override_material.unwrap_or_else(|| match mesh.material_id {
            Some(id) if id < mtl.len() => first_mtl + id,
            _ => default_id,
        });
        let emission = match mesh.material_id {
            Some(id) if id < mtl.len() => emissions[id],
            _ => None,
        };
        let tris = Arc::new(TriangleBuffers::new(positions, indices)?);
        out.push(ObjObject {
            name: model.name,
            mesh: Mesh { tris, normals, uvs },
            material: mat,
            emission,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod material_tests {
    use super::*;

    const CAMERA: &str = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\n";

    fn materials_of(toml: &str) -> Result<Vec<(String, Material)>> {
        let file = parse(&format!("{CAMERA}{toml}"), &[])?;
        let mut images = Images::default();
        file.materials
            .iter()
            .map(|(n, d)| Ok((n.clone(), material(d, Path::new("."), &mut images)?)))
            .collect()
    }

    #[test]
    fn every_material_type_parses_and_maps() {
        let ms = materials_of(
            r#"
[materials.a_gold]
type = "conductor"
metal = "gold"
roughness = 0.2
[materials.b_complex]
type = "conductor"
eta = [0.2, 0.9, 1.1]
k = [3.9, 2.4, 2.1]
roughness_u = 0.1
roughness_v = 0.4
[materials.c_schlick]
type = "conductor"
specular = [0.9, 0.8, 0.7]
[materials.d_glass]
type = "dielectric"
[materials.e_plastic]
type = "plastic"
reflectance = [0.6, 0.1, 0.1]
roughness = 0.3
ior = 1.4
"#,
        )
        .unwrap();
        match &ms[0].1 {
            Material::Conductor(c) => {
                assert_eq!(c.distrib, TrowbridgeReitz::isotropic(0.2));
                let (eta, _) = Metal::Gold.eta_k();
                assert!(matches!(c.fresnel, ConductorFresnel::Complex { eta: e, .. } if e == eta));
            }
            m => panic!("{m:?}"),
        }
        match &ms[1].1 {
            Material::Conductor(c) => assert_eq!(c.distrib, TrowbridgeReitz::new(0.1, 0.4)),
            m => panic!("{m:?}"),
        }
        match &ms[2].1 {
            Material::Conductor(c) => {
                assert_eq!(c.distrib, TrowbridgeReitz::isotropic(0.1));
                assert!(matches!(c.fresnel, ConductorFresnel::Schlick(_)));
            }
            m => panic!("{m:?}"),
        }
        assert!(matches!(&ms[3].1, Material::Dielectric(d) if d.eta == 1.5));
        assert!(
            matches!(&ms[4].1, Material::Plastic(p) if p.eta == 1.4 && p.distrib.alpha_x == 0.3)
        );
    }

    #[test]
    fn bad_material_parameters_are_errors() {
        for (toml, what) in [
            (
                "type = \"conductor\"\nmetal = \"gold\"\nspecular = [1, 1, 1]",
                "exactly one",
            ),
            ("type = \"conductor\"", "exactly one"),
            (
                "type = \"conductor\"\nmetal = \"unobtainium\"",
                "unknown metal",
            ),
            (
                "type = \"conductor\"\nmetal = \"gold\"\nroughness = 0.1\nroughness_u = 0.2",
                "either `roughness`",
            ),
            ("type = \"plastic\"\nroughness = -1", "must be ≥ 0"),
            ("type = \"dielectric\"\nior = 0", "must be positive"),
            ("type = \"dielectric\"\nroughness = 0.1", "unknown field"),
        ] {
            let err = materials_of(&format!("[materials.m]\n{toml}\n"))
                .err()
                .unwrap_or_else(|| panic!("`{toml}` was accepted"));
            let msg = format!("{err:#}");
            assert!(msg.contains(what), "`{toml}`: {msg}");
        }
    }

    #[test]
    fn mtl_materials_map_to_diffuse_plastic_conductor_and_emission() {
        let dir = std::env::temp_dir().join(format!("luz-mtl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("m.mtl"),
            "newmtl white\nKd 0.7 0.7 0.7\nKs 0 0 0\n\
             newmtl shiny\nKd 0.5 0.1 0.1\nKs 0.04 0.04 0.04\nNs 100\nNi 1.4\n\
             newmtl metal\nKd 0 0 0\nKs 0.9 0.8 0.6\nNs 30\n\
             newmtl matte\nKd 0.3 0.3 0.3\nKs 0.5 0.5 0.5\nillum 1\n\
             newmtl lamp\nKd 0.8 0.8 0.8\nKa 17 12 4\nKe 1 2 3\n",
        )
        .unwrap();
        let mut obj = String::from("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
        for name in ["white", "shiny", "metal", "matte", "lamp"] {
            obj += &format!("o {name}\nusemtl {name}\nf 1 2 3\n");
        }
        std::fs::write(dir.join("m.obj"), obj).unwrap();
        for from_ka in [false, true] {
            let mut materials = Vec::new();
            let mut images = Images::default();
            let objs = load_obj(
                &dir.join("m.obj"),
                &Mat4::IDENTITY,
                None,
                from_ka,
                &mut materials,
                &mut images,
            )
            .unwrap();
            assert_eq!(objs.len(), 5);
            let m = |i: usize| &materials[objs[i].material];
            assert!(matches!(m(0), Material::Diffuse(_)));
            match m(1) {
                Material::Plastic(p) => {
                    assert!((p.distrib.alpha_x - alpha_from_phong(100.0)).abs() < 1e-6);
                    assert_eq!(p.eta, 1.4);
                }
                other => panic!("{other:?}"),
            }
            match m(2) {
                Material::Conductor(c) => {
                    assert!((c.distrib.alpha_x - alpha_from_phong(30.0)).abs() < 1e-6);
                    assert!(
                        matches!(c.fresnel, ConductorFresnel::Schlick(s) if s == Vec3::new(0.9, 0.8, 0.6))
                    );
                }
                other => panic!("{other:?}"),
            }
            assert!(
                matches!(m(3), Material::Diffuse(_)),
                "illum 1 has no highlights"
            );
            assert!(objs[..4].iter().all(|o| o.emission.is_none()));
            let expect = if from_ka {
                Vec3::new(17.0, 12.0, 4.0)
            } else {
                Vec3::new(1.0, 2.0, 3.0)
            };
            assert_eq!(objs[4].emission, Some(expect));
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
