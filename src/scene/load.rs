//! Loading: the plan of what a scene needs, then the build that makes only that (materials,
//! shapes with their area lights, the Embree scene, the other lights, the light selector).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Mat4, Vec3};

use super::materials::{Images, material};
use super::schema::{ColorDesc, LightDesc, MaterialDesc, SceneFile, ShapeDesc};
use super::{LoadOptions, LoadStats, Mesh, Plan, Scene, Shape, settings, transform};
use crate::accel::embree::{self, BuildOptions};
use crate::geometry::{RayOffset, Rgb};
use crate::lights::selection::LightSelector;
use crate::lights::{
    ConstantEnv, DirectionalLight, EnvMap, EnvSampling, EnvTable, Light, LineLight, LineSampling,
    PointLight, SceneSphere, SpotLight,
};
use crate::materials::{Diffuse, Material, Texture};

pub(super) fn resolve(base: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// Decides what the scene needs before building anything heavy.
pub(super) fn plan(file: &SceneFile, base: &Path) -> Plan {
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

/// What the build of one scene accumulates: shapes, materials and lights as they are made,
/// the Embree scene under construction and the named meshes already loaded.
pub(super) struct Loader<'a> {
    pub base: &'a Path,
    pub opts: &'a LoadOptions,
    pub file: &'a SceneFile,
    /// The whole-scene transform (with `rebase`, the camera moved to the origin).
    pub world: Mat4,
    pub images: Images,
    pub materials: Vec<Material>,
    pub material_ids: HashMap<String, usize>,
    pub default_material: usize,
    pub lights: Vec<Light>,
    pub light_names: Vec<String>,
    pub shapes: Vec<Shape>,
    pub device: Arc<embree::Device>,
    pub build_opts: BuildOptions,
    pub builder: embree::SceneBuilder,
    /// Named meshes, loaded and built (as their own Embree scene) on first use.
    pub named: HashMap<String, (Arc<Vec<Mesh>>, Arc<embree::Scene>)>,
    pub stats: LoadStats,
    pub triangles: usize,
}

impl Loader<'_> {
    /// The index of the material a shape names (the default grey when it names none).
    pub fn lookup(&self, name: &Option<String>, what: &str) -> Result<usize> {
        match name {
            None => Ok(self.default_material),
            Some(n) => self
                .material_ids
                .get(n)
                .copied()
                .ok_or_else(|| anyhow!("{what} uses material `{n}`, which is not defined")),
        }
    }

    /// Adds a light under `name`; returns its index.
    pub fn push_light(&mut self, light: Light, name: String) -> usize {
        self.lights.push(light);
        self.light_names.push(name);
        self.lights.len() - 1
    }
}

pub(super) fn build(
    path: &Path,
    base: &Path,
    file: SceneFile,
    opts: &LoadOptions,
) -> Result<Scene> {
    let mut plan = plan(&file, base);
    let (camera, world) = settings::camera(&file)?;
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
    let build_opts = settings::build_options(&file.render, opts.build)?;
    let device = embree::Device::new()?;
    let builder = embree::SceneBuilder::new(device.clone(), build_opts)?;
    let mut ld = Loader {
        base,
        opts,
        file: &file,
        world,
        images,
        materials,
        material_ids,
        default_material,
        lights: Vec::new(),
        light_names: Vec::new(),
        shapes: Vec::new(),
        device,
        build_opts,
        builder,
        named: HashMap::new(),
        stats: LoadStats::default(),
        triangles: 0,
    };
    for (i, desc) in file.shapes.iter().enumerate() {
        ld.shape(desc, &format!("shapes[{i}]"))?;
    }

    let t = std::time::Instant::now();
    let accel = ld.builder.commit()?;
    ld.stats.build_s += t.elapsed().as_secs_f64();
    drop(std::mem::take(&mut ld.named));
    plan.triangles = ld.triangles;
    let (lo, hi) = accel.bounds();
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
        let (light, name) = light(l, &what, ld.world, base, opts, &mut ld.images)?;
        ld.lights.push(light);
        ld.light_names.push(name);
    }
    let Loader {
        images,
        materials,
        lights,
        light_names,
        shapes,
        stats,
        ..
    } = ld;
    check_light_selectors(&opts.light_sampling, &lights, &light_names)?;

    let (integrator_kind, mut integrator) = settings::integrator_settings(&file.render)?;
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
    let selection = settings::light_selection(&file.render)?;
    let powers: Vec<f32> = lights.iter().map(|l| l.phi(&sphere).max(0.0)).collect();
    let selector = LightSelector::new(&powers, selection);
    let infinite_lights = (0..lights.len())
        .filter(|&i| lights[i].is_infinite())
        .collect();

    let mut log = vec![format!(
        "geometry: {} meshes ({} triangles), {} spheres; bounding sphere radius {:.4}",
        plan.meshes, plan.triangles, plan.spheres, sphere.radius
    )];
    log.push(if images.loaded() {
        format!("OpenImageIO: loaded for {} image(s)", plan.images.len())
    } else {
        "OpenImageIO: not loaded (the scene references no image)".to_string()
    });
    log_lights(&mut log, &lights, &light_names, &powers, &selector);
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

/// One `-v` line per light: type, strategy, what was built for it, power and selection pmf.
fn log_lights(
    log: &mut Vec<String>,
    lights: &[Light],
    names: &[String],
    powers: &[f32],
    selector: &LightSelector,
) {
    for (i, l) in lights.iter().enumerate() {
        let built = match l {
            Light::EnvMap(_) if l.strategy_name() == "importance" => ", importance table built",
            Light::EnvMap(_) => ", no importance table (not needed)",
            Light::Area(_) => ", triangle alias table built",
            _ => "",
        };
        log.push(format!(
            "light {i} `{}`: {} ({} sampling{built}), power {:.4e} W, selection pmf {:.4}",
            names[i],
            l.type_name(),
            l.strategy_name(),
            powers[i],
            selector.pmf(i)
        ));
    }
}

/// One entry of `[[lights]]`, and its name.
fn light(
    l: &LightDesc,
    what: &str,
    world: Mat4,
    base: &Path,
    opts: &LoadOptions,
    images: &mut Images,
) -> Result<(Light, String)> {
    let what = what.to_string();
    Ok(match l {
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
            (Light::Point(light), name.clone().unwrap_or(what))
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
            let axis = match (direction, to) {
                (Some(d), None) => world.transform_vector3(Vec3::from(*d)),
                (None, Some(t)) => world.transform_point3(Vec3::from(*t)) - position,
                _ => bail!("{what}: a spot light takes exactly one of `direction` and `to`"),
            };
            if axis.length_squared() == 0.0 {
                bail!("{what}: the spot light's axis has zero length");
            }
            let start = falloff_start.unwrap_or((cone_angle - 5.0).max(0.0));
            let light = SpotLight::new(position, axis, Vec3::from(*intensity), *cone_angle, start);
            (Light::Spot(light), name.clone().unwrap_or(what))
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
            let light = DirectionalLight::new(dir, Vec3::from(*irradiance));
            (Light::Directional(light), name.clone().unwrap_or(what))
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
            let sampling = match sampling_choice(&opts.light_sampling, &label, "envmap", sampling)
                .as_deref()
            {
                None => EnvSampling::Importance,
                Some(n) => EnvSampling::from_name(n).ok_or_else(|| {
                    anyhow!(
                        "{what}: envmap sampling `{n}` is not one of importance, cosine, uniform"
                    )
                })?,
            };
            let world_rotation = world.to_scale_rotation_translation().1;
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
            (Light::EnvMap(env), label)
        }
        LightDesc::Constant {
            name,
            radiance,
            sampling,
        } => {
            let label = name.clone().unwrap_or(what.clone());
            let sampling = match sampling_choice(&opts.light_sampling, &label, "constant", sampling)
                .as_deref()
            {
                None | Some("uniform") => EnvSampling::Uniform,
                Some("cosine") => EnvSampling::Cosine,
                Some(n) => {
                    bail!("{what}: constant light sampling `{n}` is not one of uniform, cosine")
                }
            };
            let light = ConstantEnv::new(Vec3::from(*radiance), sampling);
            (Light::Constant(light), label)
        }
        LightDesc::Line {
            name,
            p0,
            p1,
            intensity,
            sampling,
        } => {
            let label = name.clone().unwrap_or(what.clone());
            let sampling =
                match sampling_choice(&opts.light_sampling, &label, "line", sampling).as_deref() {
                    None => LineSampling::Angle,
                    Some(n) => LineSampling::from_name(n).ok_or_else(|| {
                        anyhow!("{what}: line light sampling `{n}` is not one of angle, uniform")
                    })?,
                };
            if p0 == p1 {
                bail!("{what}: the line light's endpoints coincide");
            }
            let light = LineLight::new(
                world.transform_point3(Vec3::from(*p0)),
                world.transform_point3(Vec3::from(*p1)),
                Vec3::from(*intensity),
                sampling,
            );
            (Light::Line(light), label)
        }
    })
}

/// The sampling strategy of one light: `--light-sampling` by name beats by type, which beats
/// the scene file's `sampling`.
pub(super) fn sampling_choice(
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
