//! Wavefront OBJ meshes with their MTL materials (through `tobj`), in world space.
//!
//! The OBJ and its MTL files are read with a bound (the memory limit, and lines of at most
//! 1 MiB: a FIFO or `/dev/zero` cannot grow a buffer without end). A missing or unparsable
//! MTL is an error, and so is a `usemtl` naming no material of its MTL files. Each MTL
//! material is checked as a scene's material is ([`check_mtl`]):
//!
//! | key | accepted |
//! |---|---|
//! | `Kd`, `Ks` | each channel in [0, 1] (reflectances) |
//! | `Ke`, or `Ka` where `emission_from_ka` reads it as emission | finite, ≥ 0 |
//! | `Ns`, `d` | finite, ≥ 0 |
//! | `Ni` | finite |
//!
//! Every vertex, after the transforms, must lie within the coordinate range.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Mat4, Vec2, Vec3};

use super::ctx::resolve_in;
use super::{LoadCtx, Mesh, checks, transform};
use crate::geometry::Rgb;
use crate::geometry::TriangleBuffers;
use crate::materials::{
    Conductor, ConductorFresnel, Diffuse, Material, Plastic, Texture, TrowbridgeReitz,
    image_texture,
};

/// An OBJ file as [`load_obj`] returns it: its objects and (when asked for) the luz
/// materials of its MTL, then a default grey for objects without one.
pub struct ObjFile {
    pub objects: Vec<ObjObject>,
    pub materials: Vec<Material>,
}

/// One OBJ object.
pub struct ObjObject {
    pub name: String,
    pub mesh: Mesh,
    /// Index into [`ObjFile::materials`] (0 when the MTL was not asked for).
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

/// Loads every object of an OBJ as its own mesh, transformed to world space by `m`. With
/// `with_mtl`, each MTL material becomes a luz material (see [`mtl_material`]). Each object's
/// emission comes from `Ke` (or `Ka` if `emission_from_ka`) either way. The OBJ, its MTL
/// files and their textures are read through `cx`, which records them.
pub fn load_obj(
    path: &Path,
    m: &Mat4,
    with_mtl: bool,
    emission_from_ka: bool,
    single_mesh: bool,
    cx: &LoadCtx,
) -> Result<ObjFile> {
    if !path.exists() {
        bail!("file not found");
    }
    let (text, models, mtl) = read_obj(path, single_mesh, cx)?;
    for mat in &mtl {
        check_mtl(mat, emission_from_ka)?;
    }
    // Mitsuba's reading ignores `usemtl`: a name its MTL files lack is no error there.
    if !single_mesh {
        check_usemtl(&text, &mtl)?;
    }
    let mut materials = Vec::new();
    if with_mtl {
        let dir = path.parent().unwrap_or(Path::new("."));
        for mat in &mtl {
            let reflectance = match &mat.diffuse_texture {
                Some(file) => image_texture(cx, &resolve_in(dir, file))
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
    if with_mtl {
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
        checks::positions(&format!("object `{}`", model.name), &positions)?;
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
        let mat = match mesh.material_id {
            _ if !with_mtl => 0,
            Some(id) if id < mtl.len() => id,
            _ => default_id,
        };
        let emission = match mesh.material_id {
            Some(id) if id < mtl.len() => emissions[id],
            _ => None,
        };
        let tris = Arc::new(TriangleBuffers::new(positions, indices)?);
        out.push(ObjObject {
            name: model.name,
            mesh: Mesh {
                tris,
                normals,
                uvs,
                attributes: Default::default(),
            },
            material: mat,
            emission,
        });
    }
    Ok(ObjFile {
        objects: out,
        materials,
    })
}

/// `text` with its `o`, `g` and `usemtl` lines blanked (line numbers kept for tobj's errors).
fn without_groups(text: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(text.len());
    for line in text.split_inclusive(|&b| b == b'\n') {
        let first = line
            .split(|b| b.is_ascii_whitespace())
            .find(|w| !w.is_empty());
        if matches!(first, Some(b"o" | b"g" | b"usemtl")) {
            out.push(b'\n');
        } else {
            out.extend_from_slice(line);
        }
    }
    out
}

/// The OBJ's text, its objects and its MTL materials, each file read with a bound and
/// recorded in `cx` as tobj opens it. Every MTL failure is an error (tobj reports one only
/// when no other MTL loaded), even where the materials are overridden (an instance's mesh):
/// the file set is broken, and its emission may be read.
///
/// With `single_mesh` the file is read as one object, as Mitsuba reads it: its `o`, `g` and
/// `usemtl` lines are skipped, so that a vertex shared by two groups is one vertex (one
/// computed normal), keyed by its (position, uv, normal) indices as Mitsuba's `obj.cpp` does.
fn read_obj(
    path: &Path,
    single_mesh: bool,
    cx: &LoadCtx,
) -> Result<(Vec<u8>, Vec<tobj::Model>, Vec<tobj::Material>)> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let limit = crate::limits::max_memory();
    let text = crate::limits::read_text_bounded(path, limit)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mtl_errors = std::cell::RefCell::new(Vec::new());
    // Borrowed unless groups are blanked: a large OBJ is not copied for nothing.
    let read: std::borrow::Cow<[u8]> = if single_mesh {
        without_groups(&text).into()
    } else {
        text.as_slice().into()
    };
    let (models, mtl) = tobj::load_obj_buf(&mut &read[..], &opts, |p| {
        let full = dir.join(p);
        cx.record(&full);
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
    if let Some(e) = mtl_errors.borrow().first() {
        bail!("{e}");
    }
    let mtl = mtl.map_err(|e| anyhow!("cannot load its MTL: {e}"))?;
    Ok((text, models, mtl))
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

/// One MTL material, checked as the module's table says; NaN anywhere is refused, as in TOML.
pub fn check_mtl(m: &tobj::Material, emission_from_ka: bool) -> Result<()> {
    let name = &m.name;
    for (key, v) in [("Kd", m.diffuse), ("Ks", m.specular)] {
        if let Some(v) = v
            && v.iter().any(|x| !(0.0..=1.0).contains(x))
        {
            bail!("MTL material `{name}`: `{key}` is {v:?}: a reflectance must be in [0, 1]");
        }
    }
    let (key, e) = if emission_from_ka {
        ("Ka", m.ambient)
    } else {
        ("Ke", m.emissive)
    };
    if let Some(e) = e {
        checks::emission(&format!("MTL material `{name}`: `{key}`"), &e)?;
    }
    for (key, v) in [("Ns", m.shininess), ("d", m.dissolve)] {
        if let Some(v) = v {
            checks::non_negative(&format!("MTL material `{name}`: `{key}`"), v)?;
        }
    }
    if let Some(v) = m.optical_density
        && !v.is_finite()
    {
        bail!("MTL material `{name}`: `Ni` is {v}: it must be finite");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials::{ConductorFresnel, Material};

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
            let cx = LoadCtx::new(Mat4::IDENTITY, &dir, &[]);
            let file = load_obj(
                &dir.join("m.obj"),
                &Mat4::IDENTITY,
                true,
                from_ka,
                false,
                &cx,
            )
            .unwrap();
            assert_eq!(cx.files(), [dir.join("m.mtl")], "the MTL is recorded");
            let (objs, materials) = (&file.objects, &file.materials);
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
