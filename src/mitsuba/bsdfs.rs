//! The XML `<bsdf>` plugins (`diffuse`, `dielectric`, `thindielectric`, `roughdielectric`,
//! `conductor`, `roughconductor`, `plastic`, `roughplastic`, `twosided`, `mask`, `blendbsdf`)
//! with their IOR, distribution and roughness parameters, as luz material descriptions: another
//! `impl` of the context in `plugins.rs`.

use std::rc::Rc;

use anyhow::{Result, anyhow, bail};

use super::plugins::{Cx, IOR_TABLE, Plant, Range, find_ior, ior_by_name};
use super::spectrum::{self, SpectrumUse};
use super::xml::{Obj, Value};
use crate::materials::mi_microfacet::MicrofacetKind;
use crate::materials::roughconductor::RoughnessDesc;
use crate::materials::{self, ColorDesc, MaterialDesc};

impl Cx<'_> {
    fn reflectance(&mut self, obj: &Obj, name: &str, default: f64) -> Result<ColorDesc> {
        let t = self.texture(obj, name, Range::Unit, default)?;
        Ok(match (self.plant, t) {
            (Plant::ReflectanceScale(s), ColorDesc::Rgb(c)) => ColorDesc::Rgb(c.map(|v| v * s)),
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

    /// `int_ior` over `ext_ior`, refused equal where the model needs an interface.
    fn eta(&mut self, obj: &Obj, int_default: &str, interface: bool) -> Result<f32> {
        let (int, ext) = (
            self.ior(obj, "int_ior", int_default)?,
            self.ior(obj, "ext_ior", "air")?,
        );
        if interface && int == ext {
            bail!(
                "{}: {}: `int_ior` and `ext_ior` must differ",
                obj.loc,
                obj.what()
            );
        }
        Ok((int / ext) as f32)
    }

    fn distribution(&mut self, obj: &Obj) -> Result<MicrofacetKind> {
        let mut kind = match obj.string("distribution")? {
            None => MicrofacetKind::Beckmann,
            Some(d) => MicrofacetKind::from_name(&d).ok_or_else(|| {
                anyhow!(
                    "{}: {}: `distribution` = `{d}` is not one of {}",
                    obj.loc,
                    obj.what(),
                    crate::settings::names::<MicrofacetKind>()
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
        Ok(kind)
    }

    fn roughness(&mut self, obj: &Obj) -> Result<RoughnessDesc> {
        let kind = self.distribution(obj)?;
        let (alpha, alpha_u, alpha_v) =
            match (obj.has("alpha"), obj.has("alpha_u") || obj.has("alpha_v")) {
                (true, true) => bail!(
                    "{}: {}: give either `alpha` or `alpha_u`/`alpha_v`",
                    obj.loc,
                    obj.what()
                ),
                (false, true) => {
                    let u = self.texture_opt(obj, "alpha_u", Range::Positive)?;
                    let v = self.texture_opt(obj, "alpha_v", Range::Positive)?;
                    if u.is_none() || v.is_none() {
                        bail!(
                            "{}: {}: both `alpha_u` and `alpha_v` must be given",
                            obj.loc,
                            obj.what()
                        );
                    }
                    (None, u, v)
                }
                _ => (
                    Some(self.texture(obj, "alpha", Range::Positive, 0.1)?),
                    None,
                    None,
                ),
            };
        Ok(RoughnessDesc {
            distribution: Some(kind),
            alpha,
            alpha_u,
            alpha_v,
        })
    }

    /// Converts (once per object) the BSDF of a shape into a named material; returns its
    /// name: the BSDF's `id`, else its plugin and place.
    pub(super) fn bsdf(&mut self, obj: &Rc<Obj>) -> Result<String> {
        let key = Rc::as_ptr(obj);
        if let Some(n) = self.bsdf_names.get(&key) {
            return Ok(n.clone());
        }
        let desc = self.bsdf_desc(obj)?;
        let mut name = obj
            .id
            .clone()
            .unwrap_or_else(|| format!("{} ({})", obj.plugin, obj.loc));
        while self.materials.contains_key(&name) {
            name.push('\'');
        }
        self.materials.insert(name.clone(), desc);
        self.bsdf_names.insert(key, name.clone());
        Ok(name)
    }

    fn nested_bsdfs(&mut self, obj: &Obj) -> Result<Vec<MaterialDesc>> {
        let kids: Vec<Rc<Obj>> = obj.children_tagged("bsdf").cloned().collect();
        kids.iter().map(|k| self.bsdf_desc(k)).collect()
    }

    fn bsdf_desc(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let d = self.bsdf_plugin(obj)?;
        obj.finish()?;
        Ok(d)
    }

    fn bsdf_plugin(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let p = obj.plugin.as_str();
        Ok(match p {
            "diffuse" => MaterialDesc::Diffuse(materials::diffuse::Desc {
                reflectance: self.reflectance(obj, "reflectance", 0.5)?,
                two_sided: false,
            }),
            "dielectric" => {
                let ior = self.eta(obj, "bk7", false)?;
                for t in ["specular_reflectance", "specular_transmittance"] {
                    if obj.has(t) {
                        bail!("{}: dielectric: `{t}` is not supported", obj.loc);
                    }
                }
                MaterialDesc::Dielectric(materials::dielectric::Desc { ior })
            }
            "thindielectric" => MaterialDesc::ThinDielectric(materials::thindielectric::Desc {
                ior: self.eta(obj, "bk7", false)?,
                specular_reflectance: self.texture_opt(obj, "specular_reflectance", Range::Unit)?,
                specular_transmittance: self
                    .texture_opt(obj, "specular_transmittance", Range::Unit)?
                    .filter(|_| self.plant != Plant::ThinUntinted),
            }),
            "roughdielectric" => {
                MaterialDesc::MitsubaRoughDielectric(materials::roughdielectric::Desc {
                    ior: self.eta(obj, "bk7", true)?,
                    roughness: self.roughness(obj)?,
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
                let roughness = match p {
                    "roughconductor" => Some(self.roughness(obj)?),
                    _ => None,
                };
                MaterialDesc::MitsubaConductor(materials::roughconductor::Desc {
                    eta,
                    k,
                    specular_reflectance: self.texture_opt(
                        obj,
                        "specular_reflectance",
                        Range::Unit,
                    )?,
                    roughness,
                })
            }
            "plastic" => self.plastic(obj)?,
            "roughplastic" => self.roughplastic(obj)?,
            "twosided" => self.twosided(obj)?,
            "mask" => self.mask(obj)?,
            "blendbsdf" => self.blendbsdf(obj)?,
            "normalmap" => self.normalmap(obj)?,
            "bumpmap" => self.bumpmap(obj)?,
            _ => bail!(
                "{}: bsdf \"{p}\" is not supported (luz has diffuse, dielectric, thindielectric, roughdielectric, conductor, roughconductor, plastic, roughplastic, twosided, mask, blendbsdf, normalmap, bumpmap)",
                obj.loc
            ),
        })
    }

    fn plastic(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        Ok(MaterialDesc::MitsubaPlastic(
            materials::smoothplastic::Desc {
                ior: self.eta(obj, "polypropylene", false)?,
                diffuse_reflectance: self.reflectance(obj, "diffuse_reflectance", 0.5)?,
                specular_reflectance: self.texture_opt(obj, "specular_reflectance", Range::Unit)?,
                nonlinear: obj.bool_or("nonlinear", false)?,
            },
        ))
    }

    fn roughplastic(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let ior = self.eta(obj, "polypropylene", true)?;
        let diffuse_reflectance = self.reflectance(obj, "diffuse_reflectance", 0.5)?;
        let specular_reflectance = self.texture_opt(obj, "specular_reflectance", Range::Unit)?;
        let nonlinear = obj.bool_or("nonlinear", false)?;
        let r = self.roughness(obj)?;
        let alpha = match (&r.alpha, &r.alpha_u, &r.alpha_v) {
            (Some(ColorDesc::Rgb([a, b, c])), None, None) if a == b && b == c => *a,
            _ => bail!(
                "{}: roughplastic takes one constant `alpha` (Mitsuba's is isotropic and untextured)",
                obj.loc
            ),
        };
        Ok(MaterialDesc::MitsubaRoughPlastic(
            materials::roughplastic::Desc {
                diffuse_reflectance,
                specular_reflectance,
                ior,
                nonlinear,
                distribution: r.distribution,
                alpha,
            },
        ))
    }

    fn twosided(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let mut n = self.nested_bsdfs(obj)?.into_iter().map(Box::new);
        match (n.next(), n.next(), n.next()) {
            (Some(front), back, None) => Ok(MaterialDesc::TwoSided(materials::twosided::Desc {
                front,
                back,
            })),
            _ => bail!(
                "{}: twosided takes one or two nested BSDFs, got {}",
                obj.loc,
                obj.children_tagged("bsdf").count()
            ),
        }
    }

    fn mask(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let opacity = self.texture(obj, "opacity", Range::Unit, 0.5)?;
        let mut n = self.nested_bsdfs(obj)?;
        match (n.pop(), n.is_empty()) {
            (Some(material), true) => Ok(MaterialDesc::Mask(materials::mask::Desc {
                opacity,
                material: Box::new(material),
            })),
            _ => bail!(
                "{}: mask takes exactly one nested BSDF, got {}",
                obj.loc,
                obj.children_tagged("bsdf").count()
            ),
        }
    }

    /// `blendbsdf`: `weight` (required, as in Mitsuba) and exactly two nested BSDFs, the first
    /// weighted by 1 − weight.
    fn blendbsdf(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let Some(weight) = self.texture_opt(obj, "weight", Range::Unit)? else {
            bail!("{}: blendbsdf needs `weight`", obj.loc);
        };
        let mut n = self.nested_bsdfs(obj)?.into_iter().map(Box::new);
        match (n.next(), n.next(), n.next()) {
            (Some(a), Some(b), None) => {
                let materials = if self.plant == Plant::BlendSwap {
                    [b, a]
                } else {
                    [a, b]
                };
                Ok(MaterialDesc::Blend(materials::blend::Desc {
                    weight,
                    materials,
                }))
            }
            _ => bail!(
                "{}: blendbsdf takes exactly two nested BSDFs, got {}",
                obj.loc,
                obj.children_tagged("bsdf").count()
            ),
        }
    }

    /// The one BSDF nested in a `normalmap` or `bumpmap`.
    fn one_nested(&mut self, obj: &Rc<Obj>) -> Result<Box<MaterialDesc>> {
        let mut n = self.nested_bsdfs(obj)?;
        match (n.pop(), n.is_empty()) {
            (Some(m), true) => Ok(Box::new(m)),
            _ => bail!(
                "{}: {} takes exactly one nested BSDF, got {}",
                obj.loc,
                obj.plugin,
                obj.children_tagged("bsdf").count()
            ),
        }
    }

    /// `normalmap`: the `normalmap` texture (required) and one nested BSDF.
    fn normalmap(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let Some(mut normalmap) = self.texture_opt(obj, "normalmap", Range::Positive)? else {
            bail!("{}: normalmap needs a `normalmap` texture", obj.loc);
        };
        if matches!(self.plant, Plant::NormalMapGreenFlip | Plant::NormalMapSrgb) {
            normalmap = misread(normalmap, self.plant);
        }
        Ok(MaterialDesc::NormalMap(materials::normalmap::Desc {
            normalmap,
            material: self.one_nested(obj)?,
            flip_invalid_normals: obj.bool_or("flip_invalid_normals", true)?,
            use_shadowing_function: obj.bool_or("use_shadowing_function", true)?,
        }))
    }

    /// `bumpmap`: exactly one nested texture, whatever its name (as Mitsuba reads it), and one
    /// nested BSDF.
    fn bumpmap(&mut self, obj: &Rc<Obj>) -> Result<MaterialDesc> {
        let textures: Vec<Rc<Obj>> = obj.children_any_name("texture").cloned().collect();
        let [t] = textures.as_slice() else {
            bail!(
                "{}: bumpmap takes exactly one nested texture, got {}",
                obj.loc,
                textures.len()
            );
        };
        let height = self.texture_obj(t, Range::Positive)?;
        let scale = obj.float_or("scale", 1.0)? as f32;
        Ok(MaterialDesc::BumpMap(materials::bumpmap::Desc {
            height,
            scale: if self.plant == Plant::BumpScaleNegated {
                -scale
            } else {
                scale
            },
            material: self.one_nested(obj)?,
            flip_invalid_normals: obj.bool_or("flip_invalid_normals", true)?,
            use_shadowing_function: obj.bool_or("use_shadowing_function", true)?,
        }))
    }

    /// η and k of a conductor: `material` (from `ior/NAME.{eta,k}.spd`) or `eta`/`k`
    /// (default η = 0, k = 1), converted unweighted and unbounded.
    fn conductor_ior(&mut self, obj: &Obj) -> Result<([f32; 3], [f32; 3])> {
        let material = obj.string("material")?;
        match material.as_deref() {
            None | Some("none") => {
                if material.is_some() && obj.has("eta") {
                    bail!("{}: give either `eta`/`k` or `material`, not both", obj.loc);
                }
                let eta = self.constant(obj, "eta", Range::Positive, 0.0)?;
                let k = self.constant(obj, "k", Range::Positive, 1.0)?;
                Ok((eta, k))
            }
            Some(m) => {
                if obj.has("eta") || obj.has("k") {
                    bail!(
                        "{}: {}: give either `eta`/`k` or `material`, not both",
                        obj.loc,
                        obj.what()
                    );
                }
                let mut read = |part: &str| -> Result<[f32; 3]> {
                    let file = format!("{m}.{part}.spd");
                    let path = find_ior(self.doc, &file).ok_or_else(|| {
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
                        .as_vec3()
                        .to_array())
                };
                Ok((read("eta")?, read("k")?))
            }
        }
    }
}

/// The planted defects of a normal map: the green channel of a constant inverted,
/// c.y → 1 − c.y, or a bitmap decoded from sRGB (`raw` negated).
fn misread(c: ColorDesc, plant: Plant) -> ColorDesc {
    match c {
        ColorDesc::Rgb([r, g, b]) if plant == Plant::NormalMapGreenFlip => {
            ColorDesc::Rgb([r, 1.0 - g, b])
        }
        ColorDesc::Bitmap(mut b) if plant == Plant::NormalMapSrgb => {
            b.raw = !b.raw;
            ColorDesc::Bitmap(b)
        }
        c => c,
    }
}
