//! [`MiScene`] → a loaded [`Scene`]: the one place where the Mitsuba import meets luz's scene
//! types (meshes and the Embree scene, lights, camera, integrator settings), so that moving to
//! another scene description stays local to this file.
//!
//! Unit changes: Mitsuba's `max_depth` counts path segments (luz's bounces + 1; −1 =
//! unbounded); its `rr_depth` counts segments too (luz starts Russian roulette one bounce
//! later in its own count, the same vertex). luz keeps its own Russian-roulette rule
//! (continue with probability min(max β, 0.95)); both rules are unbiased, so the expected
//! image is unchanged.

use std::path::Path;

use anyhow::{Context, Result, bail};
use glam::{DMat3, DVec3, Mat3, Vec2, Vec3};

use super::plugins::{MiIntegrator, MiLight, MiScene};
use crate::accel::embree;
use crate::camera::Camera;
use crate::geometry::RayOffset;
use crate::integrator::{Heuristic, IntegratorKind, PathSettings, Strategy};
use crate::lights::envmap::RowPlacement;
use crate::lights::selection::{LightSelector, Selection};
use crate::lights::{
    AreaLight, ConstantEnv, DirectionalLight, EmissionTexture, EnvMap, EnvSampling, EnvTable,
    Light, PointLight, SceneSphere,
};
use crate::scene::{
    LoadCtx, LoadOptions, LoadStats, Plan, Scene, Shape, ShapeGeom, load_mesh_file,
};

pub fn build(path: &Path, mi: MiScene, opts: &LoadOptions) -> Result<Scene> {
    let mut log = mi.log.clone();
    let camera = camera(&mi)?;
    let device = embree::Device::for_threads(opts.threads)?;
    // Meshes and images open through a LoadCtx, like a TOML scene's (the Mitsuba plugins have
    // already resolved every path and recorded the files for the scene hash).
    let cx = LoadCtx::new(
        glam::Mat4::IDENTITY,
        path.parent().unwrap_or(Path::new(".")),
        &opts.light_sampling,
    );
    let mut builder = embree::SceneBuilder::new(device, opts.build)?;
    let mut stats = LoadStats::default();
    let mut plan = Plan::default();
    let mut shapes = Vec::new();
    let mut lights = Vec::new();
    let mut light_names = Vec::new();
    for (i, s) in mi.shapes.iter().enumerate() {
        let m = s.to_world.as_mat4();
        if !m.is_finite() || m.determinant() == 0.0 {
            bail!("{}: the shape's to_world is singular or not finite", s.loc);
        }
        let t = std::time::Instant::now();
        let meshes = load_mesh_file(&s.file, &m, &cx)
            .with_context(|| format!("{}: OBJ file {}", s.loc, s.file.display()))?;
        stats.parse_s += t.elapsed().as_secs_f64();
        for (j, mut mesh) in meshes.into_iter().enumerate() {
            if s.flip_tex_coords
                && let Some(uv) = &mesh.uvs
            {
                mesh.uvs = Some(uv.iter().map(|t| Vec2::new(t.x, 1.0 - t.y)).collect());
            }
            if s.face_normals {
                mesh.normals = None;
            }
            let n = mesh.tris.indices().len();
            stats.stored_triangles += n as u64;
            stats.instanced_triangles += n as u64;
            stats.mesh_bytes += mesh.tris.bytes() as u64;
            plan.meshes += 1;
            plan.triangles += n;
            builder.add_triangles(mesh.tris.clone())?;
            let name = format!("shape {i} ({})", s.file.display());
            let light = match s.radiance {
                None => None,
                Some(r) => {
                    lights.push(Light::Area(AreaLight::new(
                        mesh.tris.clone(),
                        mesh.uvs.clone(),
                        EmissionTexture::Constant(r),
                        1.0,
                        false,
                    )));
                    light_names.push(format!("{name}/{j}"));
                    Some(lights.len() - 1)
                }
            };
            shapes.push(Shape {
                name,
                geom: ShapeGeom::Mesh(mesh),
                material: s.material,
                light,
            });
        }
    }
    let t = std::time::Instant::now();
    let accel = builder.commit()?;
    stats.build_s += t.elapsed().as_secs_f64();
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
    for (light, name) in &mi.lights {
        lights.push(match light {
            MiLight::Point {
                position,
                intensity,
            } => Light::Point(PointLight::new(*position, *intensity)),
            MiLight::Directional {
                direction,
                irradiance,
            } => Light::Directional(DirectionalLight::new(*direction, *irradiance)),
            MiLight::Constant { radiance } => {
                Light::Constant(ConstantEnv::new(*radiance, EnvSampling::Uniform))
            }
            MiLight::Envmap {
                file,
                to_world,
                scale,
            } => {
                let r = rotation_of(&DMat3::from_mat4(*to_world))
                    .with_context(|| format!("envmap `{name}`"))?;
                plan.images.push(file.clone());
                let table = EnvTable {
                    rows: RowPlacement::Poles,
                    ..Default::default()
                };
                Light::EnvMap(
                    EnvMap::from_file(
                        cx.image_system()?,
                        file,
                        r,
                        *scale,
                        EnvSampling::Importance,
                        table,
                    )
                    .with_context(|| format!("envmap `{name}`"))?,
                )
            }
        });
        light_names.push(name.clone());
    }
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for l in &lights {
        *counts.entry(l.type_name().to_string()).or_default() += 1;
    }
    plan.lights_by_type = counts.into_iter().collect();
    let (integrator_kind, integrator) = integrator(&mi, &sphere);
    let powers: Vec<f32> = lights.iter().map(|l| l.phi(&sphere).max(0.0)).collect();
    let selector = LightSelector::new(&powers, Selection::Power);
    let infinite_lights = (0..lights.len())
        .filter(|&i| lights[i].kind().is_infinite())
        .collect();
    log.push(format!(
        "Mitsuba scene: {} shape(s), {} material(s), {} light(s); integrator {:?} (Mitsuba max_depth {}, rr_depth {}), sample_count {}; files read: {}",
        mi.shapes.len(),
        mi.materials.len(),
        lights.len(),
        mi.integrator,
        mi.max_depth,
        mi.rr_depth,
        mi.spp,
        mi.files.len()
    ));
    log.extend(mi.warnings.iter().cloned());
    let emission_reachable = lights.iter().any(|l| !l.kind().is_delta());
    // The scene hash covers this text and the bytes of every file the XML load read (the
    // XML files themselves included).
    let resolved = format!("Mitsuba XML scene; -D {:?}", opts.defines);
    let files = mi.files.clone();
    Ok(Scene {
        path: path.to_path_buf(),
        camera,
        spp: Some(mi.spp),
        output: None,
        jitter: true,
        aovs: Default::default(),
        seed: None,
        shapes,
        materials: mi.materials,
        lights,
        light_names,
        infinite_lights,
        emission_reachable,
        selector,
        integrator,
        integrator_kind,
        accel,
        sphere,
        plan,
        log,
        stats,
        files,
        resolved,
    })
}

/// The rotation part of an envmap's `to_world`; a scale or shear is refused.
fn rotation_of(m: &DMat3) -> Result<Mat3> {
    let r = m.as_mat3();
    let rt_r = r.transpose() * r;
    if (rt_r - Mat3::IDENTITY).abs_diff_eq(Mat3::ZERO, 1e-4) && r.determinant() > 0.0 {
        Ok(r)
    } else {
        bail!("an environment map's to_world may only rotate")
    }
}

/// Mitsuba's camera (looking down its +z, +y up, +x to the image's left) as a luz camera.
fn camera(mi: &MiScene) -> Result<Camera> {
    let c = &mi.camera;
    let m = c.to_world;
    let origin = m.transform_point3(DVec3::ZERO);
    let forward = m.transform_vector3(DVec3::Z).normalize();
    let up = m.transform_vector3(DVec3::Y).normalize();
    let left = m.transform_vector3(DVec3::X).normalize();
    if !(forward.is_finite() && up.is_finite())
        || forward.dot(up).abs() > 1e-6
        || (up.cross(forward) - left).length() > 1e-4
    {
        bail!("the sensor's to_world must be a rotation and translation (a look-at frame)");
    }
    let aspect = c.width as f64 / c.height as f64;
    let v_fov = (2.0 * ((0.5 * c.x_fov.to_radians()).tan() / aspect).atan()).to_degrees();
    let mut cam = Camera::look_at(
        origin.as_vec3(),
        (origin + forward).as_vec3(),
        up.as_vec3(),
        v_fov as f32,
        c.width,
        c.height,
    );
    cam.set_clip(c.near_clip as f32, c.far_clip as f32);
    Ok(cam)
}

fn integrator(mi: &MiScene, sphere: &SceneSphere) -> (IntegratorKind, PathSettings) {
    let max_depth = match mi.max_depth {
        d if d < 0 => u32::MAX,
        d => (d.max(1) - 1) as u32,
    };
    let kind = match mi.integrator {
        MiIntegrator::Direct => IntegratorKind::Direct,
        MiIntegrator::Path => IntegratorKind::Path,
    };
    let extent = sphere.radius + sphere.center.abs().max_element();
    let offset = RayOffset::Scaled {
        scene_scale: if extent.is_finite() && extent > 0.0 {
            extent
        } else {
            1.0
        },
    };
    (
        kind,
        PathSettings {
            strategy: Strategy::Mis,
            heuristic: Heuristic::Power,
            max_depth,
            rr_depth: (mi.rr_depth.max(1) - 1) as u32,
            offset,
            // Mitsuba's `sample_count` sets the spp; the streams stay luz's independent ones
            // (the suite's z-test assumes independent samples).
            sampler: crate::sampling::SamplerKind::Independent,
        },
    )
}
