//! Mitsuba plugins → luz's scene description: each plugin reads and checks its own
//! parameters, with Mitsuba 3.9.1's defaults, and [`Obj::finish`] refuses any parameter it did
//! not read. The `<shape>`, `<bsdf>` and `<emitter>` plugins live in `shapes.rs`, `bsdfs.rs`
//! and `emitters.rs` (shapegroups in `instances.rs`), as other `impl`s of the same
//! context.
//!
//! The result is a [`MiScene`]: the [`SceneFile`] a TOML scene deserialises into (camera,
//! film, render settings, materials, shapes, lights), which the one loader then builds, with
//! the `-v` notes and warnings of the conversion and the files it read (the XML files and
//! spectra). Values outside luz's ranges (reflectances and opacities outside [0, 1]; negative
//! emission, env-map `scale`, α, η or k) are clamped here, with a warning naming file, line
//! and field, before the description exists; a TOML scene gets no such clamp: its
//! description's checks refuse the same values.
//!
//! Unit changes: Mitsuba's `max_depth` counts path segments (luz's bounces + 1; −1 =
//! unbounded); its `rr_depth` counts segments too (luz starts Russian roulette one bounce
//! later in its own count, the same vertex). luz keeps its own Russian-roulette rule
//! (continue with probability min(max β, 0.95)); both rules are unbiased, so the expected
//! image is unchanged.

use crate::settings::IntegratorKind;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Debug;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use anyhow::{Result, anyhow, bail};
use glam::{DMat3, DMat4, DVec3, Mat3};

use super::spectrum::{self, SpectrumUse};
use super::xml::{Document, Loc, Obj, Spectrum, Value};
use crate::lights::LightDesc;
use crate::materials::mesh_attribute::MeshAttributeDesc;
use crate::materials::textures::{
    BitmapDesc, CheckerboardDesc, TextureFilter, WrapMode, identity_uv,
};
use crate::materials::{ColorDesc, MaterialDesc};
use crate::scene::schema::{
    CameraDesc, FilmDesc, FilterDesc, RenderDesc, SceneFile, ShapeDesc, TransformOp,
};

/// A deliberate defect, for the render-test harness to show that its test can fail.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Plant {
    #[default]
    None,
    /// Mitsuba `max_depth` + 1 (or − 1).
    MaxDepth(i64),
    /// GGX ↔ Beckmann on every `roughdielectric`.
    SwapRoughDielectric,
    /// Every diffuse reflectance constant times this factor.
    ReflectanceScale(f32),
    /// The principal-point offsets negated.
    PrincipalPointFlip,
    /// The thin lens's focus distance times this factor.
    FocusScale(f32),
    /// The orthographic view's scale times this factor.
    OrthoScale(f32),
    /// Every PLY's `face_normals` and `flip_tex_coords` negated.
    PlyFlags,
    /// Every rectangle turned over (its normal, and so its emission, reversed).
    RectangleFlip,
    /// Spheres parameterised as luz's (world axes, y up) instead of Mitsuba's.
    SphereLuzUv,
    /// Every cube face's texture turned by 90°.
    CubeUvTurn,
    /// Every disk turned over (about its x axis: its normal and texture's v reversed).
    DiskTurned,
    /// Every cylinder turned by 90° about its axis (its azimuth's origin, and so its
    /// texture's u, moved by 1/4).
    CylinderTurned,
    /// Every serialized mesh's `face_normals` negated (smooth ↔ faceted).
    SerializedFaceNormals,
    /// `flip_normals` ignored.
    FlipIgnored,
    /// The film's crop window moved one pixel to the right.
    CropShift,
    /// Every `thindielectric`'s `specular_transmittance` dropped.
    ThinUntinted,
    /// Every spot light with pbrt-v4's smoothstep ramp instead of Mitsuba's linear one.
    SpotSmoothstep,
    /// Every textured spot light's `up` negated (its texture turned by 180°).
    SpotUpFlip,
    /// Every projector's `up` negated (its image turned by 180°).
    ProjectorUpFlip,
    /// Every blendbsdf's two BSDFs swapped (weight w on the first).
    BlendSwap,
    /// The `to_world` of every shape inside a shapegroup ignored.
    GroupTransformIgnored,
    /// No vertex normals computed for meshes without them (luz's flat TOML default).
    NormalsNotComputed,
    /// Every constant normal map with its green channel inverted (the other tangent
    /// convention).
    NormalMapGreenFlip,
    /// Every normal map's bitmaps decoded from sRGB (`raw` negated).
    NormalMapSrgb,
    /// Every shape's `area` emitter times this factor.
    AreaRadianceScale(f32),
    /// Every bump map's `scale` negated (the relief inverted).
    BumpScaleNegated,
    /// Every `mesh_attribute` reads the face attribute of a vertex attribute's name and the
    /// other way round (`vertex_color` ↔ `face_color`).
    AttributeKindSwap,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MiIntegrator {
    Path,
    Direct,
}

/// A Mitsuba scene as luz's scene description.
#[derive(Debug)]
pub struct MiScene {
    pub file: SceneFile,
    /// Notes for `-v`: accepted no-op parameters, mappings.
    pub log: Vec<String>,
    /// Clamped values.
    pub warnings: Vec<String>,
    /// The files the conversion read: the XML files and spectra (meshes and images are
    /// opened by the build).
    pub files: Vec<PathBuf>,
}

/// `p` relative to the folder `base`: below it, `p` without the prefix (as written); else,
/// when both exist, the way from `base`'s real path up (`..`) and down to `p`'s (the
/// converter's output folder need not hold the scene); else `p` as it is.
pub fn relative_to(p: &Path, base: &Path) -> PathBuf {
    if let Ok(rel) = p.strip_prefix(base) {
        return rel.to_path_buf();
    }
    let (Ok(p_real), Ok(base_real)) = (p.canonicalize(), base.canonicalize()) else {
        return p.to_path_buf();
    };
    let common = p_real
        .components()
        .zip(base_real.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut rel: PathBuf = base_real.components().skip(common).map(|_| "..").collect();
    rel.extend(p_real.components().skip(common));
    rel
}

/// Interprets a parsed document; relative paths in the result are relative to `base` (the
/// scene file's folder, which the loader resolves them against).
pub fn interpret(doc: &Document, base: &Path, plant: Plant) -> Result<MiScene> {
    let mut cx = Cx {
        doc,
        base: base.to_path_buf(),
        plant,
        log: Vec::new(),
        warnings: Vec::new(),
        materials: BTreeMap::new(),
        meshes: BTreeMap::new(),
        groups: HashMap::new(),
        bsdf_names: HashMap::new(),
        files: doc.files.clone(),
        filter: FilterDesc::Gaussian { stddev: 0.5 },
        crop: None,
    };
    let top = cx.top_level(&doc.objects)?;
    let (mut camera, spp, sampler) = top
        .sensor
        .ok_or_else(|| anyhow!("the scene has no <sensor>"))?;
    plant_camera(&mut camera, plant);
    let film = FilmDesc {
        spp: Some(spp),
        output: None,
        jitter: true,
        aovs: Vec::new(),
        filter: cx.filter,
        crop: cx.crop,
    };
    let (shapes, lights) = (top.shapes, top.lights);
    let (kind, mut max_depth, rr_depth) = top.integrator.unwrap_or((MiIntegrator::Path, -1, 5));
    if let Plant::MaxDepth(d) = plant {
        max_depth = if max_depth < 0 {
            max_depth
        } else {
            (max_depth + d).max(0)
        };
    }
    cx.log.push(format!(
        "Mitsuba scene: {} shape(s), {} material(s), {} light(s) besides area emitters; integrator {kind:?} (Mitsuba max_depth {max_depth}, rr_depth {rr_depth}), sample_count {}, sampler {sampler}",
        shapes.len(),
        cx.materials.len(),
        lights.len(),
        spp,
    ));
    let file = SceneFile {
        camera,
        film,
        render: RenderDesc {
            bvh_robust: scene_robust(&doc.scene)?,
            ..render_desc(kind, max_depth, rr_depth, sampler)
        },
        materials: cx.materials,
        meshes: cx.meshes,
        shapes,
        lights,
        world: Vec::new(),
    };
    Ok(MiScene {
        file,
        log: cx.log,
        warnings: cx.warnings,
        files: cx.files,
    })
}

/// A planted camera defect (for the harness's power check).
fn plant_camera(c: &mut CameraDesc, plant: Plant) {
    match plant {
        Plant::PrincipalPointFlip => c.principal_point = c.principal_point.map(|p| p.map(|v| -v)),
        Plant::FocusScale(f) => c.focus_distance = c.focus_distance.map(|d| d * f),
        Plant::OrthoScale(f) => c.scale = c.scale.map(|s| s.map(|v| v * f)),
        _ => {}
    }
}

/// The `[render]` table: Mitsuba's depths in luz's units (see the module docs).
fn render_desc(kind: MiIntegrator, max_depth: i64, rr_depth: i64, sampler: &str) -> RenderDesc {
    let (integrator, max_depth) = match kind {
        // luz's `direct` is one bounce whatever `max_depth` says.
        MiIntegrator::Direct => (IntegratorKind::Direct, None),
        MiIntegrator::Path if max_depth < 0 => (IntegratorKind::Path, Some(u32::MAX)),
        MiIntegrator::Path => (IntegratorKind::Path, Some((max_depth.max(1) - 1) as u32)),
    };
    RenderDesc {
        integrator: Some(integrator),
        max_depth,
        rr_depth: Some((rr_depth.max(1) - 1) as u32),
        // luz's own sampler names (`independent`, `sobol`), from `sensor`.
        sampler: <crate::sampling::SamplerKind as clap::ValueEnum>::from_str(sampler, false).ok(),
        ..Default::default()
    }
}

/// The `<scene>` parameter `embree_use_robust_intersections`, as `render.bvh_robust`. Only
/// a scene that sets it changes luz's default (robust; Mitsuba's is not). Any other scene
/// parameter is an error naming it.
fn scene_robust(scene: &Obj) -> Result<Option<bool>> {
    const NAME: &str = "embree_use_robust_intersections";
    let robust = if scene.has(NAME) {
        Some(scene.bool_or(NAME, false)?)
    } else {
        None
    };
    scene.finish()?;
    Ok(robust)
}

/// The top-level objects of a scene, interpreted.
#[derive(Default)]
struct TopLevel {
    /// The camera, its sampler's `sample_count` and luz's sampler for it.
    sensor: Option<(CameraDesc, u32, &'static str)>,
    /// Kind, Mitsuba `max_depth` and `rr_depth`.
    integrator: Option<(MiIntegrator, i64, i64)>,
    shapes: Vec<ShapeDesc>,
    lights: Vec<LightDesc>,
}

pub(super) struct Cx<'a> {
    pub(super) doc: &'a Document,
    base: PathBuf,
    pub(super) plant: Plant,
    pub(super) log: Vec<String>,
    warnings: Vec<String>,
    /// The scene's named materials: every BSDF a shape uses.
    pub(super) materials: BTreeMap<String, MaterialDesc>,
    /// The named meshes that shapegroups' shapes became.
    pub(super) meshes: BTreeMap<String, crate::scene::shapes::instance::MeshDesc>,
    /// Each shapegroup read (by address): its meshes and their materials.
    pub(super) groups: HashMap<*const Obj, Vec<super::instances::GroupPart>>,
    /// The name each BSDF object (shared through `id`/`<ref>`, by address) got.
    pub(super) bsdf_names: HashMap<*const Obj, String>,
    pub(super) files: Vec<PathBuf>,
    /// The sensor film's `<rfilter>` (Mitsuba's default: gaussian).
    pub(super) filter: FilterDesc,
    /// The sensor film's crop window `[x0, y0, x1, y1)`, if it has one.
    pub(super) crop: Option<[u32; 4]>,
}

/// Which bound a colour parameter has in luz, and how a spectrum converts for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Range {
    /// [0, 1]: out-of-range constants are clamped with a warning.
    Unit,
    /// ≥ 0 (roughness, IOR parts).
    Positive,
    /// Emitted quantities (≥ 0; a constant spectrum becomes a tint).
    Emitter,
}

impl Cx<'_> {
    fn top_level(&mut self, objects: &[Rc<Obj>]) -> Result<TopLevel> {
        let mut top = TopLevel::default();
        for obj in objects {
            match obj.tag.as_str() {
                "sensor" => {
                    if top.sensor.is_some() {
                        bail!("{}: luz renders one sensor per scene", obj.loc);
                    }
                    top.sensor = Some(self.sensor(obj)?);
                }
                "integrator" => {
                    if top.integrator.is_some() {
                        bail!("{}: more than one integrator", obj.loc);
                    }
                    top.integrator = Some(self.integrator(obj)?);
                }
                "shape" if obj.plugin == "cube" => top.shapes.extend(self.cube(obj)?),
                // Read (and checked) here; rendered only through instances.
                "shape" if obj.plugin == "shapegroup" => {
                    self.shapegroup(obj)?;
                }
                "shape" if obj.plugin == "instance" => top.shapes.extend(self.instance(obj)?),
                "shape" => top.shapes.push(self.shape(obj)?),
                "emitter" => {
                    let name = obj
                        .id
                        .clone()
                        .unwrap_or_else(|| format!("{} ({})", obj.plugin, obj.loc));
                    top.lights.push(self.emitter(obj, name)?);
                }
                // Top-level BSDFs and textures are built where they are referenced.
                "bsdf" | "texture" => {}
                t => bail!(
                    "{}: top-level <{t} type=\"{}\"> is not supported",
                    obj.loc,
                    obj.plugin
                ),
            }
        }
        Ok(top)
    }

    /// A file the scene names, found as Mitsuba finds it, as a path relative to `base` (the
    /// build opens and records it).
    pub(super) fn resolve(&mut self, obj: &Obj, loc: &Loc, name: &str) -> Result<String> {
        let p = self.doc.resolve(name).ok_or_else(|| {
            anyhow!(
                "{loc}: {}: file `{name}` not found (searched {:?})",
                obj.what(),
                self.doc.search
            )
        })?;
        let rel = relative_to(&p, &self.base);
        rel.to_str()
            .map(str::to_string)
            .ok_or_else(|| anyhow!("{loc}: {}: file `{name}`: path is not UTF-8", obj.what()))
    }

    pub(super) fn warn_clamp(
        &mut self,
        loc: &Loc,
        obj: &Obj,
        name: &str,
        from: &dyn Debug,
        to: &dyn Debug,
    ) {
        let w = format!(
            "warning: {loc}: {}: `{name}` = {from:?} is outside luz's range; clamped to {to:?}",
            obj.what(),
        );
        self.warn(w);
    }

    /// Prints a warning (on stderr, whatever `-v`) and keeps it with the scene.
    pub(super) fn warn(&mut self, w: String) {
        eprintln!("{w}");
        self.warnings.push(w);
    }

    /// A colour or scalar parameter: a nested texture, `rgb`, `float`, or `spectrum`.
    pub(super) fn texture(
        &mut self,
        obj: &Obj,
        name: &str,
        range: Range,
        default: f64,
    ) -> Result<ColorDesc> {
        Ok(self
            .texture_opt(obj, name, range)?
            .unwrap_or(ColorDesc::Rgb([default as f32; 3])))
    }

    pub(super) fn texture_opt(
        &mut self,
        obj: &Obj,
        name: &str,
        range: Range,
    ) -> Result<Option<ColorDesc>> {
        if let Some(t) = obj.child_named(name).cloned() {
            if t.tag != "texture" {
                bail!(
                    "{}: {}: `{name}` must be a texture, got <{}>",
                    t.loc,
                    obj.what(),
                    t.tag
                );
            }
            return Ok(Some(self.texture_obj(&t, range)?));
        }
        let Some((value, loc)) = obj.value(name) else {
            return Ok(None);
        };
        let (value, loc) = (value.clone(), loc.clone());
        let usage = match range {
            Range::Unit => SpectrumUse::Reflectance,
            Range::Positive => SpectrumUse::Unbounded,
            Range::Emitter => SpectrumUse::Emitter,
        };
        let c = match value {
            Value::Float(f) => DVec3::splat(f),
            Value::Int(i) => DVec3::splat(i as f64),
            Value::Rgb(c) => c,
            Value::Spectrum(Spectrum::Uniform(v)) => spectrum::uniform_to_srgb(v, usage),
            Value::Spectrum(Spectrum::List(w, v)) => {
                let (c, clamped) = spectrum::list_to_srgb(&w, &v, usage);
                if clamped {
                    self.log.push(format!(
                        "{loc}: {}: `{name}`: the spectrum's RGB was clamped (out of gamut), as Mitsuba does",
                        obj.what()
                    ));
                }
                c
            }
            v => bail!(
                "{loc}: {}: `{name}` must be a texture, rgb, float or spectrum, got {v:?}",
                obj.what()
            ),
        };
        if !c.is_finite() {
            bail!(
                "{loc}: {}: `{name}` = {:?} is not finite",
                obj.what(),
                c.to_array()
            );
        }
        let clamped = match range {
            Range::Unit => c.clamp(DVec3::ZERO, DVec3::ONE),
            Range::Positive | Range::Emitter => c.max(DVec3::ZERO),
        };
        if clamped != c {
            self.warn_clamp(&loc, obj, name, &c.to_array(), &clamped.to_array());
        }
        Ok(Some(ColorDesc::Rgb(clamped.as_vec3().to_array())))
    }

    /// A colour parameter that must be a constant (no texture), as RGB.
    pub(super) fn constant(
        &mut self,
        obj: &Obj,
        name: &str,
        range: Range,
        default: f64,
    ) -> Result<[f32; 3]> {
        match self.texture(obj, name, range, default)? {
            ColorDesc::Rgb(c) => Ok(c),
            _ => bail!(
                "{}: {}: a textured `{name}` is not supported",
                obj.loc,
                obj.what()
            ),
        }
    }

    pub(super) fn texture_obj(&mut self, t: &Rc<Obj>, range: Range) -> Result<ColorDesc> {
        let tex = match t.plugin.as_str() {
            "bitmap" => self.bitmap(t)?,
            "checkerboard" => {
                let color0 = self.texture(t, "color0", range, 0.4)?;
                let color1 = self.texture(t, "color1", range, 0.2)?;
                ColorDesc::Checkerboard(CheckerboardDesc {
                    checkerboard: Box::new((color0, color1)),
                    to_uv: to_uv(t)?,
                })
            }
            "mesh_attribute" => self.mesh_attribute(t)?,
            p => bail!(
                "{}: texture \"{p}\" is not supported (luz has bitmap, checkerboard, \
                 mesh_attribute)",
                t.loc
            ),
        };
        t.finish()?;
        Ok(tex)
    }

    /// Mitsuba's `mesh_attribute` (`name`, `scale`); luz's loader checks the name against
    /// the shapes that read it.
    fn mesh_attribute(&mut self, t: &Obj) -> Result<ColorDesc> {
        let name = t
            .string("name")?
            .ok_or_else(|| anyhow!("{}: mesh_attribute needs `name`", t.loc))?;
        let name = if self.plant == Plant::AttributeKindSwap {
            match (name.strip_prefix("vertex_"), name.strip_prefix("face_")) {
                (Some(rest), _) => format!("face_{rest}"),
                (_, Some(rest)) => format!("vertex_{rest}"),
                _ => name,
            }
        } else {
            name
        };
        Ok(ColorDesc::MeshAttribute(MeshAttributeDesc {
            mesh_attribute: name,
            scale: t.float_or("scale", 1.0)? as f32,
        }))
    }

    fn bitmap(&mut self, t: &Obj) -> Result<ColorDesc> {
        let name = t
            .string("filename")?
            .ok_or_else(|| anyhow!("{}: bitmap needs `filename`", t.loc))?;
        let file = self.resolve(t, &t.loc, &name)?;
        let raw = t.bool_or("raw", false)?;
        let filter = t
            .string("filter_type")?
            .map(|f| parse_choice::<TextureFilter>(&f, "filter_type", &t.loc))
            .transpose()?;
        let wrap = t
            .string("wrap_mode")?
            .map(|w| parse_choice::<WrapMode>(&w, "wrap_mode", &t.loc))
            .transpose()?;
        Ok(ColorDesc::Bitmap(BitmapDesc {
            bitmap: file,
            filter,
            wrap,
            raw,
            to_uv: to_uv(t)?,
        }))
    }

    fn integrator(&mut self, obj: &Rc<Obj>) -> Result<(MiIntegrator, i64, i64)> {
        let r = match obj.plugin.as_str() {
            "moment" => {
                let inner: Vec<Rc<Obj>> = obj.children_tagged("integrator").cloned().collect();
                if inner.len() != 1 {
                    bail!(
                        "{}: moment: luz unwraps exactly one nested integrator, got {}",
                        obj.loc,
                        inner.len()
                    );
                }
                self.log.push(format!(
                    "{}: integrator \"moment\" unwrapped (luz estimates variance its own way)",
                    obj.loc
                ));
                self.integrator(&inner[0])?
            }
            "path" => self.path_depths(obj, "path")?,
            "ptracer" => {
                if let Some(n) = obj.int("samples_per_pass")? {
                    self.log.push(format!(
                        "{}: ptracer: `samples_per_pass` = {n} has no effect on the image",
                        obj.loc
                    ));
                }
                self.warn(format!(
                    "warning: {}: integrator \"ptracer\" (Mitsuba's particle tracer) is rendered with luz's path tracer: the same image in expectation, except what a particle tracer cannot connect to the camera (surfaces seen through smooth specular ones)",
                    obj.loc
                ));
                self.path_depths(obj, "ptracer")?
            }
            "direct" => {
                for p in ["shading_samples", "emitter_samples", "bsdf_samples"] {
                    if let Some(n) = obj.int(p)? {
                        self.log.push(format!(
                            "{}: direct: `{p}` = {n}: luz draws one light and one BSDF sample per pixel sample (same expectation)",
                            obj.loc
                        ));
                    }
                }
                if obj.bool_or("hide_emitters", false)? {
                    bail!(
                        "{}: direct: `hide_emitters` = true is not supported",
                        obj.loc
                    );
                }
                (MiIntegrator::Direct, 2, 5)
            }
            p => bail!(
                "{}: integrator \"{p}\" is not supported (luz has path, direct, moment, and ptracer through path)",
                obj.loc
            ),
        };
        obj.finish()?;
        Ok(r)
    }

    /// `path`'s (and `ptracer`'s) `max_depth` −1 and `rr_depth` 5, in Mitsuba's units.
    fn path_depths(&mut self, obj: &Obj, name: &str) -> Result<(MiIntegrator, i64, i64)> {
        let max_depth = obj.int("max_depth")?.unwrap_or(-1);
        let rr_depth = obj.int("rr_depth")?.unwrap_or(5);
        if max_depth < -1 || rr_depth < 1 {
            bail!("{}: {name}: need max_depth ≥ −1 and rr_depth ≥ 1", obj.loc);
        }
        if obj.bool_or("hide_emitters", false)? {
            bail!(
                "{}: {name}: `hide_emitters` = true is not supported",
                obj.loc
            );
        }
        Ok((MiIntegrator::Path, max_depth, rr_depth))
    }
}

/// A 4 × 4 transform as one `matrix` step (none for the identity).
pub(super) fn matrix_op(m: &DMat4) -> Vec<TransformOp> {
    if *m == DMat4::IDENTITY {
        return Vec::new();
    }
    let rows = m.transpose().to_cols_array().map(|v| v as f32);
    vec![TransformOp::Matrix(rows)]
}

/// Whether a to_world's linear part is a rotation (orthonormal, no mirror).
pub(super) fn is_rotation(m: &DMat3) -> bool {
    let r = m.as_mat3();
    (r.transpose() * r - Mat3::IDENTITY).abs_diff_eq(Mat3::ZERO, 1e-4) && r.determinant() > 0.0
}

/// Mitsuba ships its IOR tables as `data/ior/*.spd`; here they are looked for in `ior/` (or
/// `data/ior/`) beside any search folder or any of its ancestors.
pub fn find_ior(doc: &Document, file: &str) -> Option<PathBuf> {
    for dir in &doc.search {
        let dir = dir.canonicalize().unwrap_or_else(|_| dir.clone());
        for anc in dir.ancestors() {
            for sub in ["ior", "data/ior"] {
                let p = anc.join(sub).join(file);
                if p.exists() {
                    return Some(p);
                }
            }
        }
    }
    None
}

/// A texture's `to_uv` (a 4×4 transform whose x/y rows and columns apply to (u, v)), as
/// the row-major 2 × 3 of a colour value.
fn to_uv(t: &Obj) -> Result<[f32; 6]> {
    let Some(m) = t.transform("to_uv")? else {
        return Ok(identity_uv());
    };
    let m = m.as_mat4();
    Ok([
        m.x_axis.x, m.y_axis.x, m.w_axis.x, m.x_axis.y, m.y_axis.y, m.w_axis.y,
    ])
}

/// Mitsuba's table of named IORs (`ior.h`; Hecht, Optics, at ~589 nm).
pub const IOR_TABLE: &[(&str, f64)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

pub fn ior_by_name(name: &str) -> Option<f64> {
    let n = name.to_ascii_lowercase();
    IOR_TABLE.iter().find(|e| e.0 == n).map(|e| e.1)
}

/// A bitmap's choice named in the XML: the luz enum of the same name, or an error listing the
/// names.
fn parse_choice<T: clap::ValueEnum>(
    v: &str,
    field: &str,
    loc: &impl std::fmt::Display,
) -> Result<T> {
    T::from_str(v, false).map_err(|_| {
        anyhow!(
            "{loc}: bitmap: `{field}` = `{v}` is not one of {}",
            crate::settings::names::<T>()
        )
    })
}
