//! Wavefront OBJ meshes with their MTL materials (through `tobj`), in world space.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Mat4, Vec2, Vec3};

use super::materials::{Images, color};
use super::schema::ColorDesc;
use super::{Mesh, transform};
use crate::accel::embree::TriangleBuffers;
use crate::geometry::Rgb;
use crate::materials::{
    Conductor, ConductorFresnel, Diffuse, Material, Plastic, Texture, TrowbridgeReitz,
};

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
pub fn load_obj(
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
    let (models, mtl) = tobj::load_obj(path, &opts).map_err(|e| anyhow!("cannot parse: {e}"))?;
    let mtl = mtl.unwrap_or_default();
    let first_mtl = materials.len();
    if override_material.is_none() {
        let dir = path.parent().unwrap_or(Path::new("."));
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
mod tests {
    use super::*;
    use crate::materials::{ConductorFresnel, Material};
    use crate::scene::materials::Images;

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
