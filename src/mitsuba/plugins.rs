//! Mitsuba plugins → luz objects: each plugin reads and checks its own parameters, with
//! Mitsuba 3.9.1's defaults, and [`Obj::finish`] refuses any parameter it did not read.
//!
//! The result is a [`MiScene`]: a renderer-neutral description (camera, film, integrator,
//! shapes with their built materials, lights) that [`super::adapter`] turns into a scene.

use std::collections::HashMap;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Affine2, DMat4, DVec3, Mat2, Vec2, Vec3};

use super::spectrum::{self, SpectrumUse};
use super::xml::{Document, Loc, Obj, Spectrum, Value};
use crate::geometry::Rgb;
use crate::materials::mi_microfacet::MicrofacetKind;
use crate::materials::textures::WrapMode;
use crate::materials::{
    Bitmap, Checkerboard, Dielectric, Diffuse, Mask, Material, RoughConductor, RoughDielectric,
    RoughPlastic, Roughness, SmoothPlastic, Texture, TwoSided,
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
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MiIntegrator {
    Path,
    Direct,
}

/// The camera as Mitsuba defines it (camera space: +z forward, +y up, +x left).
#[derive(Clone, Debug)]
pub struct MiCamera {
    pub to_world: DMat4,
    /// Horizontal field of view, degrees.
    pub x_fov: f64,
    pub near_clip: f64,
    pub far_clip: f64,
    pub width: u32,
    pub height: u32,
}

#[derive(Debug)]
pub struct MiShape {
    pub file: PathBuf,
    pub to_world: DMat4,
    pub flip_tex_coords: bool,
    pub face_normals: bool,
    /// Index into [`MiScene::materials`].
    pub material: usize,
    /// Area emitter radiance.
    pub radiance: Option<Rgb>,
    pub loc: Loc,
}

#[derive(Debug)]
pub enum MiLight {
    Point {
        position: Vec3,
        intensity: Rgb,
    },
    Directional {
        direction: Vec3,
        irradiance: Rgb,
    },
    Constant {
        radiance: Rgb,
    },
    Envmap {
        file: PathBuf,
        to_world: DMat4,
        scale: f32,
    },
}

#[derive(Debug)]
pub struct MiScene {
    pub camera: MiCamera,
    pub spp: u32,
    pub integrator: MiIntegrator,
    /// Mitsuba's units: path segments, −1 = unbounded.
    pub max_depth: i64,
    pub rr_depth: i64,
    pub shapes: Vec<MiShape>,
    pub lights: Vec<(MiLight, String)>,
    pub materials: Vec<Material>,
    /// Notes for `-v`: accepted no-op parameters, mappings.
    pub log: Vec<String>,
    /// Clamped values.
    pub warnings: Vec<String>,
    pub files: Vec<PathBuf>,
}

/// Interprets a parsed document.
pub fn interpret(doc: &Document, plant: Plant) -> Result<MiScene> {
    let mut cx = Cx {
        doc,
        plant,
        log: Vec::new(),
        warnings: Vec::new(),
        materials: Vec::new(),
        bsdf_ids: HashMap::new(),
        bitmaps: HashMap::new(),
        files: doc.files.clone(),
    };
    let mut camera = None;
    let mut spp = 4;
    let mut integrator = None;
    let mut shapes = Vec::new();
    let mut lights = Vec::new();
    for obj in &doc.objects {
        match obj.tag.as_str() {
            "sensor" => {
                if camera.is_some() {
                    bail!("{}: luz renders one sensor per scene", obj.loc);
                }
                let (c, s) = cx.sensor(obj)?;
                camera = Some(c);
                spp = s;
            }
            "integrator" => {
                if integrator.is_some() {
                    bail!("{}: more than one integrator", obj.loc);
                }
                integrator = Some(cx.integrator(obj)?);
            }
            "shape" => shapes.push(cx.shape(obj)?),
            "emitter" => {
                let name = obj
                    .id
                    .clone()
                    .unwrap_or_else(|| format!("{} ({})", obj.plugin, obj.loc));
                lights.push((cx.emitter(obj)?, name));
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
    let camera = camera.ok_or_else(|| anyhow!("the scene has no <sensor>"))?;
    let (kind, mut max_depth, rr_depth) = integrator.unwrap_or((MiIntegrator::Path, -1, 5));
    if let Plant::MaxDepth(d) = plant {
        max_depth = if max_depth < 0 {
            max_depth
        } else {
            (max_depth + d).max(0)
        };
    }
    Ok(MiScene {
        camera,
        spp,
        integrator: kind,
        max_depth,
        rr_depth,
        shapes,
        lights,
        materials: cx.materials,
        log: cx.log,
        warnings: cx.warnings,
        files: cx.files,
    })
}

struct Cx<'a> {
    doc: &'a Document,
    plant: Plant,
    log: Vec<String>,
    warnings: Vec<String>,
    materials: Vec<Material>,
    /// Built BSDF objects (shared through `id`/`<ref>`), by address.
    bsdf_ids: HashMap<*const Obj, usize>,
    bitmaps: HashMap<(PathBuf, bool), Arc<crate::image::ImageF32>>,
    files: Vec<PathBuf>,
}

/// Which bound a colour parameter has in luz, and how a spectrum converts for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Range {
    /// [0, 1]: out-of-range constants are clamped with a warning.
    Unit,
    /// ≥ 0 (roughness, IOR parts).
    Positive,
    /// Emitted quantities (≥ 0; a constant spectrum becomes a tint).
    Emitter,
}

impl Cx<'_> {
    fn resolve(&mut self, obj: &Obj, loc: &Loc, name: &str) -> Result<PathBuf> {
        let p = self.doc.resolve(name).ok_or_else(|| {
            anyhow!(
                "{loc}: {}: file `{name}` not found (searched {:?})",
                obj.what(),
                self.doc.search
            )
        })?;
        self.files.push(p.clone());
        Ok(p)
    }

    fn warn_clamp(&mut self, loc: &Loc, obj: &Obj, name: &str, from: DVec3, to: DVec3) {
        let w = format!(
            "warning: {loc}: {}: `{name}` = {:?} is outside luz's range; clamped to {:?}",
            obj.what(),
            from.to_array(),
            to.to_array()
        );
        eprintln!("{w}");
        self.warnings.push(w);
    }

    /// A colour or scalar parameter: a nested texture, `rgb`, `float`, or `spectrum`.
    fn texture(&mut self, obj: &Obj, name: &str, range: Range, default: f64) -> Result<Texture> {
        Ok(self
            .texture_opt(obj, name, range)?
            .unwrap_or(Texture::Constant(Rgb::splat(default as f32))))
    }

    fn texture_opt(&mut self, obj: &Obj, name: &str, range: Range) -> Result<Option<Texture>> {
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
        let clamped = match range {
            Range::Unit => c.clamp(DVec3::ZERO, DVec3::ONE),
            Range::Positive | Range::Emitter => c.max(DVec3::ZERO),
        };
        if clamped != c {
            self.warn_clamp(&loc, obj, name, c, clamped);
        }
        Ok(Some(Texture::Constant(clamped.as_vec3())))
    }

    fn texture_obj(&mut self, t: &Rc<Obj>, range: Range) -> Result<Texture> {
        let tex = match t.plugin.as_str() {
            "bitmap" => self.bitmap(t)?,
            "checkerboard" => {
                let color0 = self.texture(t, "color0", range, 0.4)?;
                let color1 = self.texture(t, "color1", range, 0.2)?;
                let to_uv = to_uv(t)?;
                Texture::Checkerboard(Arc::new(Checkerboard {
                    color0,
                    color1,
                    to_uv,
                }))
            }
            p => bail!(
                "{}: texture \"{p}\" is not supported (luz has bitmap, checkerboard)",
                t.loc
            ),
        };
        t.finish()?;
        Ok(tex)
    }

    fn bitmap(&mut self, t: &Obj) -> Result<Texture> {
        let name = t
            .string("filename")?
            .ok_or_else(|| anyhow!("{}: bitmap needs `filename`", t.loc))?;
        let path = self.resolve(t, &t.loc, &name)?;
        let raw = t.bool_or("raw", false)?;
        let nearest = match t.string("filter_type")?.as_deref() {
            None | Some("bilinear") => false,
            Some("nearest") => true,
            Some(f) => bail!(
                "{}: bitmap: `filter_type` = `{f}` is not bilinear or nearest",
                t.loc
            ),
        };
        let wrap = match t.string("wrap_mode")? {
            None => WrapMode::Repeat,
            Some(w) => WrapMode::from_name(&w).ok_or_else(|| {
                anyhow!(
                    "{}: bitmap: `wrap_mode` = `{w}` is not repeat, mirror or clamp",
                    t.loc
                )
            })?,
        };
        let to_uv = to_uv(t)?;
        let key = (path.clone(), raw);
        let image = match self.bitmaps.get(&key) {
            Some(i) => i.clone(),
            None => {
                let mut img = crate::image::read_image_rgb(&path)
                    .with_context(|| format!("{}: bitmap `{name}`", t.loc))?;
                if !raw && is_8bit(&path) {
                    img.srgb_to_linear_in_place();
                }
                let img = Arc::new(img);
                self.bitmaps.insert(key, img.clone());
                img
            }
        };
        let mut image = (*image).clone();
        if image.width == 0 || image.height == 0 {
            bail!("{}: bitmap `{name}` is empty", t.loc);
        }
        image.rgb.iter_mut().for_each(|p| {
            *p = p.map(|v| if v.is_finite() { v } else { 0.0 });
        });
        Ok(Texture::Bitmap(Arc::new(Bitmap::new(
            image, wrap, nearest, to_uv,
        ))))
    }

    fn reflectance(&mut self, obj: &Obj, name: &str, default: f64) -> Result<Texture> {
        let t = self.texture(obj, name, Range::Unit, default)?;
        Ok(match (self.plant, t) {
            (Plant::ReflectanceScale(s), Texture::Constant(c)) => Texture::Constant(c * s),
            (_, t) => t,
        })
    }

    fn ior(&mut self, obj: &Obj, name: &str, default: &str) -> Result<f64> {
        let v = match obj.value(name) {
            None => return ior_by_name(default).ok_or_else(|| anyhow!("unknown IOR {default}")),
            Some((v, loc)) => (v.clone(), loc.clone()),
        };
        let n = match &v.0 {
            Value::Float(f) => *f,
            Value::Int(i) => *i as f64,
            Value::Str(s) => ior_by_name(s).ok_or_else(|| {
                anyhow!(
                    "{}: {}: `{name}` = `{s}` is not a known IOR (known: {})",
                    v.1,
                    obj.what(),
                    IOR_TABLE.iter().map(|e| e.0).collect::<Vec<_>>().join(", ")
                )
            })?,
            other => bail!(
                "{}: {}: `{name}` must be a float or an IOR name, got {other:?}",
                v.1,
                obj.what()
            ),
        };
        if n.is_nan() || n <= 0.0 {
            bail!(
                "{}: {}: `{name}` must be positive, got {n}",
                v.1,
                obj.what()
            );
        }
        Ok(n)
    }

    fn roughness(&mut self, obj: &Obj) -> Result<Roughness> {
        let mut kind = match obj.string("distribution")? {
            None => MicrofacetKind::Beckmann,
            Some(d) => MicrofacetKind::from_name(&d).ok_or_else(|| {
                anyhow!(
                    "{}: {}: `distribution` = `{d}` is not beckmann or ggx",
                    obj.loc,
                    obj.what()
                )
            })?,
        };
        if !obj.bool_or("sample_visible", true)? {
            bail!(
                "{}: {}: `sample_visible` = false is not supported (luz samples visible normals)",
                obj.loc,
                obj.what()
            );
        }
        if obj.plugin == "roughdielectric" && self.plant == Plant::SwapRoughDielectric {
            kind = match kind {
                MicrofacetKind::Beckmann => MicrofacetKind::Ggx,
                MicrofacetKind::Ggx => MicrofacetKind::Beckmann,
            };
        }
        let (au, av) = match (obj.has("alpha"), obj.has("alpha_u") || obj.has("alpha_v")) {
            (true, true) => bail!(
                "{}: {}: give either `alpha` or `alpha_u`/`alpha_v`",
                obj.loc,
                obj.what()
            ),
            (false, true) => {
                let u = self.texture_opt(obj, "alpha_u", Range::Positive)?;
                let v = self.texture_opt(obj, "alpha_v", Range::Positive)?;
                match (u, v) {
                    (Some(u), Some(v)) => (u, v),
                    _ => bail!(
                        "{}: {}: both `alpha_u` and `alpha_v` must be given",
                        obj.loc,
                        obj.what()
                    ),
                }
            }
            _ => {
                let a = self.texture(obj, "alpha", Range::Positive, 0.1)?;
                (a.clone(), a)
            }
        };
        Ok(Roughness {
            kind,
            alpha_u: au,
            alpha_v: av,
        })
    }

    /// Builds (once per object) the BSDF; returns its index in `materials`.
    fn bsdf(&mut self, obj: &Rc<Obj>) -> Result<usize> {
        let key = Rc::as_ptr(obj);
        if let Some(&i) = self.bsdf_ids.get(&key) {
            return Ok(i);
        }
        let m = self.bsdf_material(obj)?;
        obj.finish()?;
        self.materials.push(m);
        let i = self.materials.len() - 1;
        self.bsdf_ids.insert(key, i);
        Ok(i)
    }

    fn nested_bsdfs(&mut self, obj: &Obj) -> Result<Vec<Material>> {
        let kids: Vec<Rc<Obj>> = obj.children_tagged("bsdf").cloned().collect();
        kids.iter()
            .map(|k| {
                let i = self.bsdf(k)?;
                Ok(self.materials[i].clone())
            })
            .collect()
    }

    fn bsdf_material(&mut self, obj: &Rc<Obj>) -> Result<Material> {
        let p = obj.plugin.as_str();
        Ok(match p {
            "diffuse" => Material::Diffuse(Diffuse {
                reflectance: self.reflectance(obj, "reflectance", 0.5)?,
                two_sided: false,
            }),
            "dielectric" => {
                let eta = self.ior(obj, "int_ior", "bk7")? / self.ior(obj, "ext_ior", "air")?;
                for t in ["specular_reflectance", "specular_transmittance"] {
                    if obj.has(t) {
                        bail!("{}: dielectric: `{t}` is not supported", obj.loc);
                    }
                }
                Material::Dielectric(Dielectric::new(eta as f32))
            }
            "roughdielectric" => {
                let (int, ext) = (
                    self.ior(obj, "int_ior", "bk7")?,
                    self.ior(obj, "ext_ior", "air")?,
                );
                if int == ext {
                    bail!(
                        "{}: roughdielectric: `int_ior` and `ext_ior` must differ",
                        obj.loc
                    );
                }
                Material::RoughDielectric(RoughDielectric {
                    rough: self.roughness(obj)?,
                    eta: (int / ext) as f32,
                    specular_reflectance: self.texture_opt(
                        obj,
                        "specular_reflectance",
                        Range::Unit,
                    )?,
                    specular_transmittance: self.texture_opt(
                        obj,
                        "specular_transmittance",
                        Range::Unit,
                    )?,
                })
            }
            "conductor" | "roughconductor" => {
                let (eta, k) = self.conductor_ior(obj)?;
                let rough = if p == "roughconductor" {
                    Some(self.roughness(obj)?)
                } else {
                    None
                };
                Material::RoughConductor(RoughConductor {
                    rough,
                    eta,
                    k,
                    specular: self.texture_opt(obj, "specular_reflectance", Range::Unit)?,
                })
            }
            "plastic" | "roughplastic" => {
                let (int, ext) = (
                    self.ior(obj, "int_ior", "polypropylene")?,
                    self.ior(obj, "ext_ior", "air")?,
                );
                let eta = (int / ext) as f32;
                let diffuse = self.reflectance(obj, "diffuse_reflectance", 0.5)?;
                let specular = self.texture_opt(obj, "specular_reflectance", Range::Unit)?;
                let nonlinear = obj.bool_or("nonlinear", false)?;
                if p == "plastic" {
                    Material::SmoothPlastic(SmoothPlastic::new(diffuse, specular, eta, nonlinear))
                } else {
                    if int == ext {
                        bail!(
                            "{}: roughplastic: `int_ior` and `ext_ior` must differ",
                            obj.loc
                        );
                    }
                    let r = self.roughness(obj)?;
                    let alpha = match (&r.alpha_u, &r.alpha_v) {
                        (Texture::Constant(a), Texture::Constant(b)) if a == b => a.x,
                        _ => bail!(
                            "{}: roughplastic takes one constant `alpha` (Mitsuba's is isotropic and untextured)",
                            obj.loc
                        ),
                    };
                    Material::RoughPlastic(Box::new(RoughPlastic::new(
                        r.kind, alpha, diffuse, specular, eta, nonlinear,
                    )))
                }
            }
            "twosided" => {
                let mut n = self.nested_bsdfs(obj)?;
                match n.len() {
                    1 => {
                        let f = n.pop().expect("one");
                        Material::TwoSided(Box::new(TwoSided {
                            front: f.clone(),
                            back: f,
                        }))
                    }
                    2 => {
                        let b = n.pop().expect("two");
                        let f = n.pop().expect("two");
                        Material::TwoSided(Box::new(TwoSided { front: f, back: b }))
                    }
                    c => bail!(
                        "{}: twosided takes one or two nested BSDFs, got {c}",
                        obj.loc
                    ),
                }
            }
            "mask" => {
                let opacity = self.texture(obj, "opacity", Range::Unit, 0.5)?;
                let mut n = self.nested_bsdfs(obj)?;
                if n.len() != 1 {
                    bail!(
                        "{}: mask takes exactly one nested BSDF, got {}",
                        obj.loc,
                        n.len()
                    );
                }
                Material::Mask(Box::new(Mask {
                    opacity,
                    nested: n.pop().expect("one"),
                }))
            }
            _ => bail!(
                "{}: bsdf \"{p}\" is not supported (luz has diffuse, dielectric, roughdielectric, conductor, roughconductor, plastic, roughplastic, twosided, mask)",
                obj.loc
            ),
        })
    }

    /// η and k of a conductor: `material` (from `ior/NAME.{eta,k}.spd`) or `eta`/`k`
    /// (default η = 0, k = 1), converted unweighted and unbounded.
    fn conductor_ior(&mut self, obj: &Obj) -> Result<(Rgb, Rgb)> {
        let material = obj.string("material")?;
        let constant = |t: Texture, name: &str| -> Result<Rgb> {
            match t {
                Texture::Constant(c) => Ok(c),
                _ => bail!(
                    "{}: {}: a textured `{name}` is not supported",
                    obj.loc,
                    obj.what()
                ),
            }
        };
        match material.as_deref() {
            None | Some("none") => {
                let eta = self.texture(obj, "eta", Range::Positive, 0.0)?;
                let k = self.texture(obj, "k", Range::Positive, 1.0)?;
                if material.is_some() && obj.has("eta") {
                    bail!("{}: give either `eta`/`k` or `material`, not both", obj.loc);
                }
                Ok((constant(eta, "eta")?, constant(k, "k")?))
            }
            Some(m) => {
                if obj.has("eta") || obj.has("k") {
                    bail!(
                        "{}: {}: give either `eta`/`k` or `material`, not both",
                        obj.loc,
                        obj.what()
                    );
                }
                let mut read = |part: &str| -> Result<Rgb> {
                    let file = format!("{m}.{part}.spd");
                    let path = self.find_ior(&file).ok_or_else(|| {
                        anyhow!(
                            "{}: {}: `material` = `{m}`: no ior/{file} in the scene's search path or its parent folders",
                            obj.loc,
                            obj.what()
                        )
                    })?;
                    self.files.push(path.clone());
                    let (w, v) = spectrum::read_spd(&path)?;
                    Ok(spectrum::list_to_srgb(&w, &v, SpectrumUse::Unbounded)
                        .0
                        .as_vec3())
                };
                Ok((read("eta")?, read("k")?))
            }
        }
    }

    fn find_ior(&self, file: &str) -> Option<PathBuf> {
        find_ior(self.doc, file)
    }

    fn sensor(&mut self, obj: &Rc<Obj>) -> Result<(MiCamera, u32)> {
        if obj.plugin != "perspective" {
            bail!(
                "{}: sensor \"{}\" is not supported (luz has perspective)",
                obj.loc,
                obj.plugin
            );
        }
        let film = obj
            .children_tagged("film")
            .next()
            .cloned()
            .ok_or_else(|| anyhow!("{}: the sensor has no <film>", obj.loc))?;
        let (width, height) = self.film(&film)?;
        let aspect = width as f64 / height as f64;
        let x_fov = parse_fov(obj, aspect)?;
        let near_clip = obj.float_or("near_clip", 0.01)?;
        let far_clip = obj.float_or("far_clip", 10000.0)?;
        if !(near_clip > 0.0 && far_clip > near_clip) {
            bail!(
                "{}: perspective: need 0 < near_clip < far_clip, got {near_clip}, {far_clip}",
                obj.loc
            );
        }
        let to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        for p in ["principal_point_offset_x", "principal_point_offset_y"] {
            if obj.float(p)?.is_some_and(|v| v != 0.0) {
                bail!("{}: perspective: `{p}` is not supported", obj.loc);
            }
        }
        let spp = match obj.children_tagged("sampler").next().cloned() {
            None => 4,
            Some(s) => self.sampler(&s)?,
        };
        obj.finish()?;
        Ok((
            MiCamera {
                to_world,
                x_fov,
                near_clip,
                far_clip,
                width,
                height,
            },
            spp,
        ))
    }

    fn film(&mut self, film: &Rc<Obj>) -> Result<(u32, u32)> {
        if film.plugin != "hdrfilm" {
            bail!(
                "{}: film \"{}\" is not supported (luz has hdrfilm)",
                film.loc,
                film.plugin
            );
        }
        let w = film.int("width")?.unwrap_or(768);
        let h = film.int("height")?.unwrap_or(576);
        if !(1..=65536).contains(&w) || !(1..=65536).contains(&h) {
            bail!(
                "{}: hdrfilm: width and height must be in 1..=65536, got {w}×{h}",
                film.loc
            );
        }
        for p in ["pixel_format", "component_format", "file_format"] {
            if let Some(v) = film.accept(p) {
                self.log.push(format!(
                    "{}: hdrfilm: `{p}` = `{v}` accepted (does not change the image; luz writes its own format)",
                    film.loc
                ));
            }
        }
        for p in [
            "crop_offset_x",
            "crop_offset_y",
            "crop_width",
            "crop_height",
        ] {
            if film.has(p) {
                bail!(
                    "{}: hdrfilm: `{p}` is not supported (use luz's --crop)",
                    film.loc
                );
            }
        }
        let rf = film.children_tagged("rfilter").next().cloned().ok_or_else(|| {
            anyhow!(
                "{}: hdrfilm without an <rfilter> means Mitsuba's default gaussian filter, which luz does not have yet; add <rfilter type=\"box\"/>",
                film.loc
            )
        })?;
        if rf.plugin != "box" {
            bail!(
                "{}: rfilter \"{}\" is not supported (luz has box)",
                rf.loc,
                rf.plugin
            );
        }
        if rf.float_or("radius", 0.5)? != 0.5 {
            bail!(
                "{}: box rfilter: only `radius` = 0.5 is supported (one pixel)",
                rf.loc
            );
        }
        rf.finish()?;
        film.finish()?;
        Ok((w as u32, h as u32))
    }

    fn sampler(&mut self, s: &Rc<Obj>) -> Result<u32> {
        match s.plugin.as_str() {
            "independent" => {}
            "stratified" | "multijitter" | "ldsampler" | "orthogonal" => {
                for p in ["jitter", "strength"] {
                    s.accept(p);
                }
                self.log.push(format!(
                    "{}: sampler \"{}\": luz has no low-discrepancy sampler yet; its independent sampler is used (same expectation)",
                    s.loc, s.plugin
                ));
            }
            p => bail!("{}: sampler \"{p}\" is not supported", s.loc),
        }
        if let Some(seed) = s.accept("seed") {
            self.log.push(format!(
                "{}: sampler `seed` = {seed} ignored: luz keeps its own streams (--seed)",
                s.loc
            ));
        }
        let n = s.int("sample_count")?.unwrap_or(4);
        if !(1..=1 << 24).contains(&n) {
            bail!(
                "{}: sampler: `sample_count` must be in 1..=16777216, got {n}",
                s.loc
            );
        }
        s.finish()?;
        Ok(n as u32)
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
            "path" => {
                let max_depth = obj.int("max_depth")?.unwrap_or(-1);
                let rr_depth = obj.int("rr_depth")?.unwrap_or(5);
                if max_depth < -1 || rr_depth < 1 {
                    bail!("{}: path: need max_depth ≥ −1 and rr_depth ≥ 1", obj.loc);
                }
                if obj.bool_or("hide_emitters", false)? {
                    bail!("{}: path: `hide_emitters` = true is not supported", obj.loc);
                }
                (MiIntegrator::Path, max_depth, rr_depth)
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
                "{}: integrator \"{p}\" is not supported (luz has path, direct, moment)",
                obj.loc
            ),
        };
        obj.finish()?;
        Ok(r)
    }

    fn shape(&mut self, obj: &Rc<Obj>) -> Result<MiShape> {
        if obj.plugin != "obj" {
            bail!(
                "{}: shape \"{}\" is not supported (luz reads obj)",
                obj.loc,
                obj.plugin
            );
        }
        let name = obj
            .string("filename")?
            .ok_or_else(|| anyhow!("{}: obj needs `filename`", obj.loc))?;
        let file = self.resolve(obj, &obj.loc, &name)?;
        let to_world = obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
        let flip_tex_coords = obj.bool_or("flip_tex_coords", true)?;
        let face_normals = obj.bool_or("face_normals", false)?;
        if obj.bool_or("flip_normals", false)? {
            bail!("{}: obj: `flip_normals` = true is not supported", obj.loc);
        }
        let bsdfs: Vec<Rc<Obj>> = obj.children_tagged("bsdf").cloned().collect();
        let material = match bsdfs.as_slice() {
            [] => {
                // Mitsuba's default: a diffuse BSDF of reflectance 0.5.
                self.materials.push(Material::Diffuse(Diffuse {
                    reflectance: Texture::Constant(Rgb::splat(0.5)),
                    two_sided: false,
                }));
                self.materials.len() - 1
            }
            [b] => self.bsdf(b)?,
            _ => bail!("{}: a shape takes one BSDF", obj.loc),
        };
        let emitters: Vec<Rc<Obj>> = obj.children_tagged("emitter").cloned().collect();
        let radiance = match emitters.as_slice() {
            [] => None,
            [e] => {
                if e.plugin != "area" {
                    bail!(
                        "{}: a shape's emitter must be \"area\", got \"{}\"",
                        e.loc,
                        e.plugin
                    );
                }
                let r = match self.texture(e, "radiance", Range::Emitter, 1.0)? {
                    Texture::Constant(c) => c,
                    _ => bail!("{}: area: a textured `radiance` is not supported", e.loc),
                };
                e.finish()?;
                Some(r)
            }
            _ => bail!("{}: a shape takes one emitter", obj.loc),
        };
        obj.finish()?;
        Ok(MiShape {
            file,
            to_world,
            flip_tex_coords,
            face_normals,
            material,
            radiance,
            loc: obj.loc.clone(),
        })
    }

    fn emitter(&mut self, obj: &Rc<Obj>) -> Result<MiLight> {
        let rgb = |cx: &mut Self, name: &str| -> Result<Rgb> {
            match cx.texture(obj, name, Range::Emitter, 1.0)? {
                Texture::Constant(c) => Ok(c),
                _ => bail!(
                    "{}: {}: a textured `{name}` is not supported",
                    obj.loc,
                    obj.what()
                ),
            }
        };
        let light = match obj.plugin.as_str() {
            "point" => {
                let pos = obj.vector("position")?;
                let xf = obj.transform("to_world")?;
                let position = match (pos, xf) {
                    (Some(p), None) => p,
                    (None, Some(m)) => m.transform_point3(DVec3::ZERO),
                    (None, None) => DVec3::ZERO,
                    (Some(_), Some(_)) => bail!(
                        "{}: point: give `position` or `to_world`, not both",
                        obj.loc
                    ),
                };
                MiLight::Point {
                    position: position.as_vec3(),
                    intensity: rgb(self, "intensity")?,
                }
            }
            "directional" => {
                let dir = obj.vector("direction")?;
                let xf = obj.transform("to_world")?;
                let direction = match (dir, xf) {
                    (Some(d), None) => d,
                    (None, Some(m)) => m.transform_vector3(DVec3::Z),
                    (None, None) => DVec3::Z,
                    (Some(_), Some(_)) => bail!(
                        "{}: directional: give `direction` or `to_world`, not both",
                        obj.loc
                    ),
                };
                if direction.length_squared() == 0.0 {
                    bail!("{}: directional: the direction has zero length", obj.loc);
                }
                MiLight::Directional {
                    direction: direction.normalize().as_vec3(),
                    irradiance: rgb(self, "irradiance")?,
                }
            }
            "constant" => MiLight::Constant {
                radiance: rgb(self, "radiance")?,
            },
            "envmap" => {
                let name = obj.string("filename")?.ok_or_else(|| {
                    anyhow!(
                        "{}: envmap needs `filename` (a `bitmap` object is not supported)",
                        obj.loc
                    )
                })?;
                let file = self.resolve(obj, &obj.loc, &name)?;
                let scale = obj.float_or("scale", 1.0)?;
                if scale.is_nan() || scale < 0.0 {
                    bail!("{}: envmap: `scale` must be ≥ 0, got {scale}", obj.loc);
                }
                if obj.bool_or("mis_compensation", false)? {
                    bail!(
                        "{}: envmap: `mis_compensation` = true is not supported",
                        obj.loc
                    );
                }
                MiLight::Envmap {
                    file,
                    to_world: obj.transform("to_world")?.unwrap_or(DMat4::IDENTITY),
                    scale: scale as f32,
                }
            }
            p => bail!(
                "{}: emitter \"{p}\" is not supported (luz has point, directional, constant, envmap, and area on shapes)",
                obj.loc
            ),
        };
        obj.finish()?;
        Ok(light)
    }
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

/// Every file a scene reads: the XML files, spectrum files, and each `filename` (meshes,
/// images) and conductor `material` of its objects, resolved as loading resolves them.
pub fn referenced_files(doc: &Document) -> Vec<PathBuf> {
    fn walk(doc: &Document, o: &Obj, out: &mut Vec<PathBuf>) {
        for p in &o.props {
            match (p.name.as_str(), &p.value) {
                ("filename", Value::Str(f)) => out.extend(doc.resolve(f)),
                ("material", Value::Str(m)) if o.tag == "bsdf" => {
                    for part in ["eta", "k"] {
                        out.extend(find_ior(doc, &format!("{m}.{part}.spd")));
                    }
                }
                _ => {}
            }
        }
        for c in &o.children {
            walk(doc, &c.obj, out);
        }
    }
    let mut out = doc.files.clone();
    for o in &doc.objects {
        walk(doc, o, &mut out);
    }
    out
}

/// Mitsuba's `parse_fov`: `fov` along `fov_axis` (x, y, diagonal, smaller, larger; default
/// x), or `focal_length` (default 50 mm, on a 36 × 24 mm film's diagonal); returns fov_x.
fn parse_fov(obj: &Obj, aspect: f64) -> Result<f64> {
    let fov = obj.float("fov")?;
    let focal = obj.string("focal_length")?;
    let (fov, axis) = match (fov, focal) {
        (Some(_), Some(_)) => bail!(
            "{}: perspective: give `fov` or `focal_length`, not both",
            obj.loc
        ),
        (Some(f), None) => {
            let axis = obj
                .string("fov_axis")?
                .unwrap_or_else(|| "x".into())
                .to_ascii_lowercase();
            let axis = match axis.as_str() {
                "smaller" => if aspect > 1.0 { "y" } else { "x" }.to_string(),
                "larger" => if aspect > 1.0 { "x" } else { "y" }.to_string(),
                _ => axis,
            };
            (f, axis)
        }
        (None, f) => {
            let f = f.unwrap_or_else(|| "50mm".into());
            let v: f64 = f.trim_end_matches("mm").parse().map_err(|_| {
                anyhow!(
                    "{}: perspective: `focal_length` = `{f}` is not of the form <x>mm",
                    obj.loc
                )
            })?;
            if v.is_nan() || v <= 0.0 {
                bail!("{}: perspective: `focal_length` must be positive", obj.loc);
            }
            let diag = (36.0f64 * 36.0 + 24.0 * 24.0).sqrt();
            (
                2.0 * (diag / (2.0 * v)).atan().to_degrees(),
                "diagonal".to_string(),
            )
        }
    };
    let x = match axis.as_str() {
        "x" => fov,
        "y" => (2.0 * ((0.5 * fov.to_radians()).tan() * aspect).atan()).to_degrees(),
        "diagonal" => {
            let d = 2.0 * (0.5 * fov.to_radians()).tan();
            let w = d / (1.0 + 1.0 / (aspect * aspect)).sqrt();
            (2.0 * (w * 0.5).atan()).to_degrees()
        }
        a => bail!(
            "{}: perspective: `fov_axis` = `{a}` is not x, y, diagonal, smaller or larger",
            obj.loc
        ),
    };
    if !(x > 0.0 && x < 180.0) {
        bail!(
            "{}: perspective: the field of view must be in (0°, 180°), got {x}°",
            obj.loc
        );
    }
    Ok(x)
}

/// A texture's `to_uv` (a 4×4 transform whose x/y rows and columns apply to (u, v)).
fn to_uv(t: &Obj) -> Result<Affine2> {
    let Some(m) = t.transform("to_uv")? else {
        return Ok(Affine2::IDENTITY);
    };
    let m = m.as_mat4();
    Ok(Affine2::from_mat2_translation(
        Mat2::from_cols(
            m.x_axis.truncate().truncate(),
            m.y_axis.truncate().truncate(),
        ),
        Vec2::new(m.w_axis.x, m.w_axis.y),
    ))
}

fn is_8bit(path: &std::path::Path) -> bool {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    matches!(ext.as_str(), "png" | "jpg" | "jpeg" | "bmp" | "tga" | "gif")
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
