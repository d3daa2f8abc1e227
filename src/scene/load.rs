//! Loading: the plan of what a scene needs, then the build that makes only that. Each entry
//! of the scene file is built by its type's `Desc` (`src/lights`, `src/materials`,
//! `src/scene/shapes`) through one [`LoadCtx`]; this module orchestrates: materials, shapes
//! (into the Embree scene, named meshes once), lights, the light selector and the `-v` log.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::Vec3;

use super::schema::SceneFile;
use super::shapes::{Built, Geom, MaterialRef};
use super::{
    Instance, LoadCtx, LoadOptions, LoadStats, Mesh, Plan, Scene, Shape, ShapeGeom, settings,
    transform,
};
use crate::accel::embree::{self, BuildOptions};
use crate::geometry::{RayOffset, Rgb};
use crate::lights::selection::LightSelector;
use crate::lights::{Light, LightSampling, SceneSphere};
use crate::materials::mesh_attribute::{AttributeUse, check_uses};
use crate::materials::{Diffuse, Material, Texture};
use crate::settings::Strategy;

/// Decides what the scene needs before building anything heavy.
pub(super) fn plan(file: &SceneFile, cx: &LoadCtx) -> Plan {
    let mut plan = Plan::default();
    for m in file.materials.values() {
        plan.images
            .extend(m.desc().images().into_iter().map(|f| cx.resolve(f)));
    }
    for s in &file.shapes {
        s.desc().plan(&mut plan, cx);
    }
    for l in &file.lights {
        plan.images
            .extend(l.desc().images().into_iter().map(|f| cx.resolve(f)));
        plan.count_light(l.type_name());
    }
    plan.lights_by_type.sort();
    plan
}

/// The Embree scene under construction, the shapes and lights made so far, and the named
/// meshes already loaded.
struct Builder<'a> {
    file: &'a SceneFile,
    materials: Vec<Material>,
    material_ids: HashMap<String, usize>,
    /// The mesh attributes each named material reads, with its name (by index).
    material_uses: Vec<(String, Vec<AttributeUse>)>,
    default_material: usize,
    lights: Vec<Light>,
    light_names: Vec<String>,
    shapes: Vec<Shape>,
    device: Arc<embree::Device>,
    build_opts: BuildOptions,
    accel: embree::SceneBuilder,
    named: HashMap<String, (Arc<Vec<Mesh>>, Arc<embree::Scene>)>,
    stats: LoadStats,
    triangles: usize,
}

impl Builder<'_> {
    /// The index of the material a shape names (the default grey when it names none).
    fn lookup(&self, name: &Option<String>, what: &str) -> Result<usize> {
        match name {
            None => Ok(self.default_material),
            Some(n) => self
                .material_ids
                .get(n)
                .copied()
                .ok_or_else(|| anyhow!("{what} uses material `{n}`, which is not defined")),
        }
    }

    /// Adds the parts of one shape entry, in order (Embree geometry IDs are shape indices).
    fn add(&mut self, built: Built, what: &str, cx: &LoadCtx) -> Result<()> {
        let first_own = self.materials.len();
        self.materials.extend(built.materials);
        for part in built.parts {
            let light = part.light.map(|(l, name)| {
                self.lights.push(l);
                self.light_names.push(name);
                self.lights.len() - 1
            });
            let geom = match part.geom {
                Geom::Mesh(mesh) => {
                    count_mesh(&mut self.stats, &mesh, 1);
                    self.accel.add_triangles(mesh.tris.clone())?;
                    self.triangles += mesh.tris.indices().len();
                    ShapeGeom::Mesh(mesh)
                }
                Geom::Sphere(s, uv) => {
                    self.accel.add_sphere(s)?;
                    ShapeGeom::Sphere(s, uv)
                }
                Geom::Analytic(a) => {
                    self.accel.add_analytic(a)?;
                    ShapeGeom::Analytic(a)
                }
                Geom::Instance { mesh, to_world } => self.instance(&mesh, to_world, what, cx)?,
            };
            let material = match part.material {
                MaterialRef::Named(n) => self.lookup(&n, what)?,
                MaterialRef::Own(i) => first_own + i,
            };
            if let Some((name, uses)) = self.material_uses.get(material) {
                check_attributes(&geom, uses, name).context(what.to_string())?;
            }
            self.shapes.push(Shape {
                name: part.name,
                geom,
                material,
                light,
            });
        }
        Ok(())
    }

    /// Places the named mesh `name`, loading it and building its Embree scene on first use.
    fn instance(
        &mut self,
        name: &str,
        to_world: glam::Mat4,
        what: &str,
        cx: &LoadCtx,
    ) -> Result<ShapeGeom> {
        if !self.named.contains_key(name) {
            let desc = self
                .file
                .meshes
                .get(name)
                .ok_or_else(|| anyhow!("{what}: no mesh named `{name}` in [meshes]"))?;
            let t = std::time::Instant::now();
            let meshes = desc.load(name, cx)?;
            self.stats.parse_s += t.elapsed().as_secs_f64();
            let mut child = embree::SceneBuilder::new(self.device.clone(), self.build_opts)?;
            for m in &meshes {
                child.add_triangles(m.tris.clone())?;
                count_mesh(&mut self.stats, m, 0);
            }
            let t = std::time::Instant::now();
            let child = Arc::new(child.commit()?);
            self.stats.build_s += t.elapsed().as_secs_f64();
            self.named
                .insert(name.to_string(), (Arc::new(meshes), child));
        }
        let (meshes, child) = &self.named[name];
        self.accel.add_instance(child.clone(), &to_world)?;
        let tris: usize = meshes.iter().map(|m| m.tris.indices().len()).sum();
        self.triangles += tris;
        self.stats.instanced_triangles += tris as u64;
        Ok(ShapeGeom::Instance(Instance {
            name: name.to_string(),
            meshes: meshes.clone(),
            to_world,
            normal_matrix: transform::normal_matrix(&to_world),
        }))
    }
}

/// Checks that the shape `geom` has the mesh attributes its material `name` reads (`uses`):
/// every mesh of an instance; a sphere, disk or cylinder has none.
fn check_attributes(geom: &ShapeGeom, uses: &[AttributeUse], name: &str) -> Result<()> {
    if uses.is_empty() {
        return Ok(());
    }
    match geom {
        ShapeGeom::Mesh(m) => check_uses(uses, &m.attributes, name),
        ShapeGeom::Instance(inst) => inst.meshes.iter().enumerate().try_for_each(|(i, m)| {
            check_uses(uses, &m.attributes, name)
                .with_context(|| format!("mesh {i} of `{}`", inst.name))
        }),
        ShapeGeom::Sphere(..) | ShapeGeom::Analytic(_) => bail!(
            "material `{name}` reads the mesh attribute \"{}\", but this shape is not a mesh \
             (mesh attributes come from PLY files)",
            uses[0].name
        ),
    }
}

/// Adds a stored mesh to the load statistics; `placements` is how many times it counts in
/// the scene's triangle total (1 for a plain shape, 0 for a named mesh counted per instance).
fn count_mesh(stats: &mut LoadStats, m: &Mesh, placements: u64) {
    let n = m.tris.indices().len() as u64;
    stats.mesh_bytes += m.tris.bytes() as u64;
    stats.attribute_bytes += m.normals.as_ref().map_or(0, |v| v.capacity() * 12) as u64
        + m.uvs.as_ref().map_or(0, |v| v.len() * 8) as u64
        + m.attributes
            .kept
            .iter()
            .map(|a| a.data.len() as u64 * 4)
            .sum::<u64>();
    stats.stored_triangles += n;
    stats.instanced_triangles += n * placements;
}

/// What [`materials`] makes: the materials, their indices by name, and the mesh attributes
/// each named one reads.
type Materials = (
    Vec<Material>,
    HashMap<String, usize>,
    Vec<(String, Vec<AttributeUse>)>,
);

/// Materials: the named ones of the file, then a default grey for shapes that name none.
fn materials(file: &SceneFile, cx: &LoadCtx) -> Result<Materials> {
    let mut materials = Vec::new();
    let mut ids = HashMap::new();
    let mut uses = Vec::new();
    for (name, desc) in &file.materials {
        ids.insert(name.clone(), materials.len());
        let (m, read) = cx.reading_attributes(|| desc.desc().build(cx));
        materials.push(m.with_context(|| format!("in material `{name}`"))?);
        uses.push((name.clone(), read));
    }
    materials.push(Material::Diffuse(Diffuse {
        reflectance: Texture::Constant(Rgb::splat(0.5)),
        two_sided: false,
    }));
    Ok((materials, ids, uses))
}

/// The bounding sphere of the committed scene (zero for an empty one); geometry beyond the
/// coordinate range is refused (an instance can place a mesh there).
fn bounding_sphere(accel: &embree::Scene) -> Result<SceneSphere> {
    let (lo, hi) = accel.bounds();
    if lo.cmple(hi).all() {
        let what = "the scene's geometry (bounding box corner)";
        crate::limits::check_point(what, lo)?;
        crate::limits::check_point(what, hi)?;
    }
    Ok(if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
        SceneSphere {
            center: (lo + hi) * 0.5,
            radius: (hi - lo).length() * 0.5,
        }
    } else {
        SceneSphere {
            center: Vec3::ZERO,
            radius: 0.0,
        }
    })
}

/// Every light's power must be finite: an overflow would make its selection pmf 0 (and the
/// others' NaN), a silently wrong image.
fn check_powers(powers: &[f32], names: &[String]) -> Result<()> {
    for (p, name) in powers.iter().zip(names) {
        if !p.is_finite() {
            bail!("light `{name}`: its power is {p} (the emission overflows f32): lower it");
        }
    }
    Ok(())
}

/// Builds the scene `file` describes; `read` are the files its front end read to make it
/// (a Mitsuba scene's XML files and spectra), recorded first for the scene hash.
pub(super) fn build(
    path: &Path,
    base: &Path,
    file: SceneFile,
    read: &[PathBuf],
    opts: &LoadOptions,
) -> Result<Scene> {
    let (camera, world, camera_note) = settings::camera(&file)?;
    let resolved = format!("{file:?}");
    let mut cx = LoadCtx::new(world, base, &opts.light_sampling);
    for f in read {
        cx.record(f);
    }
    let mut plan = plan(&file, &cx);
    let (materials, material_ids, material_uses) = materials(&file, &cx)?;
    for u in material_uses.iter().flat_map(|(_, u)| u) {
        if !cx.mesh_attributes.contains(&u.name) {
            cx.mesh_attributes.push(u.name.clone());
        }
    }
    let reads_mesh_attributes = !cx.mesh_attributes.is_empty();
    let build_opts = settings::build_options(&file.render, opts.build);
    let device = embree::Device::for_threads(opts.threads)?;
    let mut b = Builder {
        file: &file,
        default_material: materials.len() - 1,
        materials,
        material_ids,
        material_uses,
        lights: Vec::new(),
        light_names: Vec::new(),
        shapes: Vec::new(),
        accel: embree::SceneBuilder::new(device.clone(), build_opts)?,
        device,
        build_opts,
        named: HashMap::new(),
        stats: LoadStats::default(),
        triangles: 0,
    };
    for (i, desc) in file.shapes.iter().enumerate() {
        let what = format!("shapes[{i}]");
        let t = std::time::Instant::now();
        let built = desc.desc().build(&cx, &what)?;
        b.stats.parse_s += t.elapsed().as_secs_f64();
        b.add(built, &what, &cx)?;
    }
    let t = std::time::Instant::now();
    let accel = b.accel.commit()?;
    b.stats.build_s += t.elapsed().as_secs_f64();
    plan.triangles = b.triangles;
    let sphere = bounding_sphere(&accel)?;
    let (integrator_kind, mut integrator) = settings::integrator_settings(&file.render)?;
    cx.bsdf_mis = integrator.strategy == Strategy::Mis;
    let (mut lights, mut light_names) = (b.lights, b.light_names);
    for (i, l) in file.lights.iter().enumerate() {
        let what = format!("lights[{i}]");
        let d = l.desc();
        let name = d.name().map_or_else(|| what.clone(), str::to_string);
        lights.push(d.build(&cx, &name).with_context(|| what)?);
        light_names.push(name);
    }
    check_light_selectors(&opts.light_sampling, &lights, &light_names)?;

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
    let selection = settings::light_selection(&file.render);
    let powers: Vec<f32> = lights.iter().map(|l| l.phi(&sphere).max(0.0)).collect();
    check_powers(&powers, &light_names)?;
    let selection = selection.unwrap_or_else(|| crate::lights::selection::default_for(&lights));
    let selector = LightSelector::for_lights(&lights, &powers, selection);
    let infinite_lights = (0..lights.len())
        .filter(|&i| lights[i].kind().is_infinite())
        .collect();
    let emission_reachable = lights.iter().any(|l| !l.kind().is_delta());

    if lights.is_empty() {
        eprintln!(
            "luz: warning: {}: the scene has no lights (no [[lights]] and no emitters): the image will be black",
            path.display()
        );
    }
    let crop = film_crop(&file.film, &camera)?;
    let filter = pixel_filter(&file.film, &camera, crop)?;
    let mut log: Vec<String> = camera_note.into_iter().collect();
    if !file.film.filter.is_box() {
        log.push(format!(
            "pixel filter: {:?} (filter importance sampling)",
            file.film.filter
        ));
    }
    let analytic = match plan.analytic {
        0 => String::new(),
        n => format!(", {n} disks and cylinders"),
    };
    log.push(format!(
        "geometry: {} meshes ({} triangles), {} spheres{analytic}; bounding sphere radius {:.4}",
        plan.meshes, plan.triangles, plan.spheres, sphere.radius
    ));
    log.push(format!(
        "Embree: {} traversal, {:?} build quality{}",
        if accel.robust() {
            "robust (watertight)"
        } else {
            "non-robust (faster)"
        },
        build_opts.quality,
        if build_opts.compact { ", compact" } else { "" }
    ));
    log.push(if cx.images_loaded() {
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
        output: file.film.output.as_deref().map(|o| cx.resolve(o)),
        jitter: file.film.jitter,
        filter,
        crop,
        aovs: crate::film::aov::Aovs::parse(&file.film.aovs).context("film.aovs")?,
        seed: file.render.seed,
        shapes: b.shapes,
        materials: b.materials,
        reads_mesh_attributes,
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
        stats: b.stats,
        files: cx.files(),
        resolved,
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
    let sel = selector.selection();
    if sel == crate::lights::selection::Selection::Bvh {
        log.push(format!(
            "light selection: bvh, {} nodes over the bounded lights, the others beside it",
            selector.bvh_nodes()
        ));
    }
    for (i, l) in lights.iter().enumerate() {
        let pmf = if sel.is_context_free() {
            format!("selection pmf {:.4}", selector.pmf(i))
        } else {
            format!("selection by {} per shading point", sel.name())
        };
        log.push(format!(
            "light {i} `{}`: {} ({} sampling{}), power {:.4e} W, {pmf}",
            names[i],
            l.type_name(),
            l.strategy_name(),
            l.built(),
            powers[i],
        ));
    }
}

/// Every `--light-sampling` selector must name a light or a light type of the scene.
fn check_light_selectors(cli: &[LightSampling], lights: &[Light], names: &[String]) -> Result<()> {
    for entry in cli {
        let sel = &entry.selector;
        if !names.iter().any(|n| n == sel) && !lights.iter().any(|l| l.type_name() == sel) {
            bail!("--light-sampling `{entry}`: no light is named or typed `{sel}` in this scene");
        }
    }
    Ok(())
}

/// The film's pixel filter as a sampler over the camera's image (`None` for the box).
fn pixel_filter(
    film: &super::schema::FilmDesc,
    camera: &crate::camera::Camera,
    crop: Option<[u32; 4]>,
) -> Result<Option<Arc<crate::sampling::filter::FilterSampler>>> {
    let f = film.filter.filter("film.filter")?;
    if f == crate::sampling::filter::PixelFilter::Box {
        return Ok(None);
    }
    if !film.jitter {
        bail!("field `film.filter`: a {f:?} filter needs `film.jitter = true`");
    }
    let region = crop.unwrap_or([0, 0, camera.width, camera.height]);
    Ok(Some(Arc::new(
        crate::sampling::filter::FilterSampler::with_region(f, region),
    )))
}

/// `film.crop`, checked: a non-empty window inside `camera.resolution`.
fn film_crop(
    film: &super::schema::FilmDesc,
    camera: &crate::camera::Camera,
) -> Result<Option<[u32; 4]>> {
    let Some(c @ [x0, y0, x1, y1]) = film.crop else {
        return Ok(None);
    };
    if !(x0 < x1 && y0 < y1 && x1 <= camera.width && y1 <= camera.height) {
        bail!(
            "field `film.crop`: {c:?} is not a non-empty window [x0, y0, x1, y1) of the {}×{} image",
            camera.width,
            camera.height
        );
    }
    Ok(Some(c))
}
