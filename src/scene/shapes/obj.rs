//! `obj` shape: a Wavefront OBJ, one mesh per object (the reader is `src/scene/obj.rs`), with
//! its MTL materials unless `material` overrides them, and each object's MTL emission (`Ke`,
//! or `Ka` with `emission_from_ka`) as an area light unless `emitter` is given.
//!
//! Parameters: `file` (relative to the scene file), `material`, `emission_from_ka`,
//! `transform`, `emitter` (an area light, `src/lights/area.rs`), and for Mitsuba's `obj`:
//! `mtl = false` (ignore the MTL file's materials and emission, as Mitsuba does; `material`
//! absent then means the default grey), `flip_tex_coords` (v ← 1 − v, Mitsuba's default for
//! OBJ), `face_normals` (drop the shading normals), `compute_normals` and `single_mesh` (the
//! whole file as one mesh).

use anyhow::{Context, Result, bail};

use super::{BuildShape, Built, Geom, MaterialRef, Part, plan_mesh};
use crate::lights::area::EmitterDesc;
use crate::materials::ColorDesc;
use crate::scene::obj::{ObjObject, load_obj};
use crate::scene::{LoadCtx, Plan};

shape_desc! {
    /// A `[[shapes]]` entry of `type = "obj"`.
    {
        pub file: String,
        /// Read each MTL material's emission from `Ka` instead of `Ke` (the Cornell box of
        /// Embree's tutorials stores the light's radiance there).
        #[serde(default)]
        pub emission_from_ka: bool,
        /// Read the MTL file's materials and emission (default true).
        #[serde(default = "yes")]
        pub mtl: bool,
        /// v ← 1 − v on every texture coordinate.
        #[serde(default)]
        pub flip_tex_coords: bool,
        /// Flat shading: ignore the file's vertex normals.
        #[serde(default)]
        pub face_normals: bool,
        /// Without normals in the file (and without `face_normals`), compute vertex normals
        /// as Mitsuba 3 does (Thürmer and Wüthrich's angle weighting, after the transform);
        /// the XML import sets it, as Mitsuba always smooths such meshes. Default false: flat.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        pub compute_normals: bool,
        /// Read the whole file as one mesh, ignoring its `o`, `g` and `usemtl` lines (as
        /// Mitsuba does: a vertex that two groups share has one computed normal). Needs
        /// `mtl = false`. Default false: one mesh per object.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        pub single_mesh: bool,
    }
}

fn yes() -> bool {
    true
}

impl BuildShape for Desc {
    fn plan(&self, plan: &mut Plan, cx: &LoadCtx) {
        plan_mesh(plan, cx, self.emitter.as_ref());
    }

    fn build(&self, cx: &LoadCtx, what: &str) -> Result<Built> {
        let m = super::placement(cx, &self.transform, what)?;
        let path = cx.open(&self.file);
        if self.single_mesh && self.mtl {
            bail!("{what}: `single_mesh` needs `mtl = false` (one mesh has one material)");
        }
        let with_mtl = self.mtl && self.material.is_none();
        let loaded = load_obj(
            &path,
            &m,
            with_mtl,
            self.emission_from_ka,
            self.single_mesh,
            cx,
        )
        .with_context(|| format!("{what}: OBJ file {}", path.display()))?;
        let mut parts = Vec::new();
        for ObjObject {
            name,
            mesh,
            material,
            emission,
        } in loaded.objects
        {
            let mesh = super::finished(
                mesh,
                self.flip_tex_coords,
                self.face_normals,
                self.compute_normals,
                self.flip_normals,
            )?;
            let emission = emission.filter(|_| self.mtl);
            // An explicit emitter wins; otherwise the MTL's emission (Ke, or Ka).
            let mtl_emitter = emission.map(|c| EmitterDesc {
                emission: ColorDesc::Rgb(c.to_array()),
                emission_scale: 1.0,
                two_sided: false,
                name: None,
                sampling: None,
            });
            let label = format!("{what}/{name}");
            let light = match self.emitter.as_ref().or(mtl_emitter.as_ref()) {
                Some(e) => Some(e.area_light(&mesh.tris, &mesh.uvs, &label, cx)?),
                None => None,
            };
            parts.push(Part {
                name,
                geom: Geom::Mesh(mesh),
                material: match with_mtl {
                    true => MaterialRef::Own(material),
                    false => MaterialRef::Named(self.material.clone()),
                },
                light,
            });
        }
        Ok(Built {
            parts,
            materials: loaded.materials,
        })
    }
}
