//! Shapes from the scene file: spheres, quads, PLY and OBJ meshes and instances of named
//! meshes, each added to the Embree scene with its material and, when it emits, its area light.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use glam::{Mat4, Vec2, Vec3};
use rayon::prelude::*;

use super::load::{Loader, resolve, sampling_choice};
use super::materials::Images;
use super::obj::{ObjObject, load_obj};
use super::schema::{ColorDesc, EmitterDesc, ShapeDesc, TransformOp};
use super::{Instance, LoadOptions, LoadStats, Mesh, Shape, ShapeGeom, ply, transform};
use crate::accel::embree::{self, SphereGeom, TriangleBuffers};
use crate::geometry::Rgb;
use crate::lights::{AreaLight, AreaSampling, EmissionTexture, Light, SphereLight, SphereSampling};
use crate::materials::{Diffuse, Material, Texture};

impl Loader<'_> {
    /// Builds one entry of `[[shapes]]`.
    pub fn shape(&mut self, desc: &ShapeDesc, what: &str) -> Result<()> {
        let what = what.to_string();
        match desc {
            ShapeDesc::Sphere {
                center,
                radius,
                material,
                transform,
                emitter,
            } => self.sphere(*center, *radius, material, transform, emitter, what),
            ShapeDesc::Quad {
                vertices,
                material,
                transform,
                emitter,
            } => self.quad(vertices, material, transform, emitter, what),
            ShapeDesc::Ply {
                file,
                material,
                transform,
                emitter,
            } => self.ply(file, material, transform, emitter, what),
            ShapeDesc::Instance {
                mesh,
                material,
                transform,
            } => self.instance(mesh, material, transform, what),
            ShapeDesc::Obj {
                file,
                material,
                emission_from_ka,
                transform,
                emitter,
            } => self.obj(file, material, *emission_from_ka, transform, emitter, what),
        }
    }

    /// Makes a mesh's area light when it emits; returns the light's index.
    fn add_area_light(
        &mut self,
        e: Option<&EmitterDesc>,
        mesh: &Mesh,
        label: &str,
    ) -> Result<Option<usize>> {
        let Some(e) = e else {
            return Ok(None);
        };
        let (l, name) = area_light(e, mesh, label, self.base, self.opts, &mut self.images)?;
        Ok(Some(self.push_light(Light::Area(l), name)))
    }

    /// Adds a mesh's triangles to the scene and makes its area light when it emits; returns
    /// the light's index.
    fn add_mesh(
        &mut self,
        mesh: &Mesh,
        emitter: Option<&EmitterDesc>,
        label: &str,
    ) -> Result<Option<usize>> {
        self.builder.add_triangles(mesh.tris.clone())?;
        self.triangles += mesh.tris.indices().len();
        self.add_area_light(emitter, mesh, label)
    }

    /// Adds a mesh shape built from one scene-file entry (its material looked up by name).
    fn push_mesh(
        &mut self,
        mesh: Mesh,
        material: &Option<String>,
        emitter: &Option<EmitterDesc>,
        what: String,
    ) -> Result<()> {
        let light = self.add_mesh(&mesh, emitter.as_ref(), &what)?;
        self.shapes.push(Shape {
            material: self.lookup(material, &what)?,
            name: what,
            geom: ShapeGeom::Mesh(mesh),
            light,
        });
        Ok(())
    }

    fn sphere(
        &mut self,
        center: [f32; 3],
        radius: f32,
        material: &Option<String>,
        transform: &[TransformOp],
        emitter: &Option<EmitterDesc>,
        what: String,
    ) -> Result<()> {
        let m = self.world * transform::compose(transform);
        let center = m.transform_point3(Vec3::from(center));
        // A sphere stays a sphere under similarity transforms only.
        let scale = transform::uniform_scale(&m)
            .ok_or_else(|| anyhow!("{what}: a sphere's transform must scale uniformly"))?;
        let radius = radius * scale;
        if radius.is_nan() || radius <= 0.0 {
            bail!("{what}: field `radius` must be positive, got {radius}");
        }
        let geom = SphereGeom { center, radius };
        self.builder.add_sphere(geom)?;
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
                    &self.opts.light_sampling,
                    &name,
                    "sphere",
                    &emitter.sampling,
                );
                let sampling = match strategy.as_deref() {
                    None => SphereSampling::SolidAngle,
                    Some(n) => SphereSampling::from_name(n).ok_or_else(|| {
                        anyhow!(
                            "{what}: sphere light sampling `{n}` is not one of solid_angle, area"
                        )
                    })?,
                };
                if emitter.two_sided {
                    bail!("{what}: a sphere light emits outwards only (`two_sided` is for meshes)");
                }
                let radiance = Vec3::from(*c) * emitter.emission_scale;
                let light = SphereLight::new(center, radius, radiance, sampling);
                Some(self.push_light(Light::Sphere(light), name))
            }
            Some(_) => {
                bail!("{what}: textured emission needs a mesh (quad or obj), not a sphere")
            }
        };
        self.shapes.push(Shape {
            name: what.clone(),
            geom: ShapeGeom::Sphere(geom),
            material: self.lookup(material, &what)?,
            light,
        });
        Ok(())
    }

    fn quad(
        &mut self,
        vertices: &Option<[[f32; 3]; 4]>,
        material: &Option<String>,
        transform: &[TransformOp],
        emitter: &Option<EmitterDesc>,
        what: String,
    ) -> Result<()> {
        let v = vertices.unwrap_or([
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ]);
        let m = self.world * transform::compose(transform);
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
        let tris = Arc::new(TriangleBuffers::new(pos, vec![[0, 1, 2], [0, 2, 3]])?);
        self.stats.mesh_bytes += tris.bytes() as u64;
        self.stats.stored_triangles += 2;
        self.stats.instanced_triangles += 2;
        let mesh = Mesh {
            tris,
            normals: None,
            uvs: Some(uvs),
        };
        self.push_mesh(mesh, material, emitter, what)
    }

    fn ply(
        &mut self,
        file: &str,
        material: &Option<String>,
        transform: &[TransformOp],
        emitter: &Option<EmitterDesc>,
        what: String,
    ) -> Result<()> {
        let ply_path = resolve(self.base, file);
        let m = transform::compose(transform);
        let t = std::time::Instant::now();
        let mesh = load_ply(&ply_path, &m)
            .with_context(|| format!("{what}: PLY file {}", ply_path.display()))?;
        self.stats.parse_s += t.elapsed().as_secs_f64();
        count_mesh(&mut self.stats, &mesh, 1);
        self.push_mesh(mesh, material, emitter, what)
    }

    fn instance(
        &mut self,
        mesh_name: &str,
        material: &Option<String>,
        transform: &[TransformOp],
        what: String,
    ) -> Result<()> {
        let desc = self
            .file
            .meshes
            .get(mesh_name)
            .ok_or_else(|| anyhow!("{what}: no mesh named `{mesh_name}` in [meshes]"))?;
        if !self.named.contains_key(mesh_name) {
            let mesh_path = resolve(self.base, &desc.file);
            let t = std::time::Instant::now();
            let meshes = load_mesh_file(&mesh_path, &transform::compose(&desc.transform))
                .with_context(|| format!("mesh `{mesh_name}`: file {}", mesh_path.display()))?;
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
                .insert(mesh_name.to_string(), (Arc::new(meshes), child));
        }
        let (meshes, child) = &self.named[mesh_name];
        let (meshes, child) = (meshes.clone(), child.clone());
        let m = transform::compose(transform);
        if !m.is_finite() || m.determinant() == 0.0 {
            bail!("{what}: the instance transform is singular or not finite");
        }
        self.builder.add_instance(child, &m)?;
        let tris: usize = meshes.iter().map(|m| m.tris.indices().len()).sum();
        self.triangles += tris;
        self.stats.instanced_triangles += tris as u64;
        self.shapes.push(Shape {
            name: format!("{what} ({mesh_name})"),
            geom: ShapeGeom::Instance(Instance {
                name: mesh_name.to_string(),
                meshes,
                to_world: m,
                normal_matrix: transform::normal_matrix(&m),
            }),
            material: self.lookup(material, &what)?,
            light: None,
        });
        Ok(())
    }

    fn obj(
        &mut self,
        file: &str,
        material: &Option<String>,
        emission_from_ka: bool,
        transform: &[TransformOp],
        emitter: &Option<EmitterDesc>,
        what: String,
    ) -> Result<()> {
        let obj_path = resolve(self.base, file);
        let m = self.world * transform::compose(transform);
        let override_id = match material {
            Some(_) => Some(self.lookup(material, &what)?),
            None => None,
        };
        let t = std::time::Instant::now();
        let loaded = load_obj(
            &obj_path,
            &m,
            override_id,
            emission_from_ka,
            &mut self.materials,
            &mut self.images,
        )
        .with_context(|| format!("{what}: OBJ file {}", obj_path.display()))?;
        self.stats.parse_s += t.elapsed().as_secs_f64();
        for ObjObject {
            name,
            mesh,
            material: mat,
            emission,
        } in loaded
        {
            count_mesh(&mut self.stats, &mesh, 1);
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
            let light = self.add_mesh(&mesh, e, &label)?;
            self.shapes.push(Shape {
                name,
                geom: ShapeGeom::Mesh(mesh),
                material: mat,
                light,
            });
        }
        Ok(())
    }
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
    let sampling = match sampling_choice(&opts.light_sampling, &name, "area", &e.sampling) {
        None => AreaSampling::Area,
        Some(n) => AreaSampling::parse(&n).ok_or_else(|| {
            anyhow!("{what}: area light sampling `{n}` is not one of area, spherical")
        })?,
    };
    let emission = match &e.emission {
        ColorDesc::Rgb(c) => EmissionTexture::Constant(Vec3::from(*c)),
        ColorDesc::Texture { texture } => {
            if mesh.uvs.is_none() {
                bail!("{what}: textured emission needs UVs, and this mesh has none");
            }
            let path = resolve(base, texture);
            // Lookups clamp bad values to 0; read the image once to warn about them.
            let mut whole = crate::image::read_image_rgb(&path)?;
            let report = crate::lights::envmap::sanitize_texels(&mut whole);
            match crate::lights::envmap::bad_texel_warning(&path.display().to_string(), &report) {
                // OpenImageIO's bilinear would spread a bad texel over its neighbours: serve
                // the sanitised copy instead (same convention, Rust bilinear).
                Some(w) => {
                    eprintln!("{w}");
                    EmissionTexture::InMemory(Arc::new(whole))
                }
                None => EmissionTexture::Image(images.texture(&path)?),
            }
        }
    };
    let light = AreaLight::new(
        mesh.tris.clone(),
        mesh.uvs.clone(),
        emission,
        e.emission_scale,
        e.two_sided,
    )
    .with_sampling(sampling);
    Ok((light, name))
}
