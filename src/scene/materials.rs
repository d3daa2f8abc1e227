//! Materials from the scene file: each `[materials.NAME]` table checked and turned into a
//! luz material, with its colours (RGB or image textures) and the image loader they share.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, anyhow, bail};
use glam::Vec3;

use super::load::resolve;
use super::schema::{ColorDesc, MaterialDesc};
use crate::image::{TextureSystem, Wrap};
use crate::materials::{
    Conductor, ConductorFresnel, Dielectric, Diffuse, Material, Metal, Plastic, Texture,
    TrowbridgeReitz,
};

/// Image resources, created on first need: a scene without images never loads OpenImageIO.
#[derive(Default)]
pub struct Images {
    system: Option<TextureSystem>,
}

impl Images {
    /// Whether OpenImageIO was loaded.
    pub fn loaded(&self) -> bool {
        self.system.is_some()
    }

    pub fn system(&mut self) -> Result<&TextureSystem> {
        if self.system.is_none() {
            self.system = Some(TextureSystem::new()?);
        }
        Ok(self.system.as_ref().expect("created above"))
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

pub(super) fn color(desc: &ColorDesc, base: &Path, images: &mut Images) -> Result<Texture> {
    match desc {
        ColorDesc::Rgb(c) => Ok(Texture::Constant(Vec3::from(*c))),
        ColorDesc::Texture { texture } => {
            let p = resolve(base, texture);
            Ok(Texture::Image {
                image: images.texture(&p)?,
                srgb: is_srgb_encoded(&p),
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

pub(super) fn material(desc: &MaterialDesc, base: &Path, images: &mut Images) -> Result<Material> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials::Metal;
    use crate::scene::overrides::parse;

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
}
