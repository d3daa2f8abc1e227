//! Area light: an emissive triangle mesh (or quad) in world space, emitting radiance `L` that is
//! constant or an image texture on the mesh's UVs, times `scale`.
//!
//! Parameters (scene file): an `[shapes.emitter]` table below a `quad` or `obj` shape (the
//! mesh, in world space after its transform):
//! - `emission = [r, g, b]` radiance (W/(m²·sr)), or `emission = { texture = "file.exr" }` on
//!   the shape's UVs (v up: the image's top row is at v = 1; values are linear radiance);
//!   RGB ≥ 0, texels negative or non-finite are set to 0 with a warning
//! - `emission_scale = 1.0` (≥ 0) multiplies the emission; their product must stay finite
//! - `two_sided = false`: a one-sided emitter emits on the side of (v1 − v0) × (v2 − v0)
//! - `name`, and `sampling = "area"` (default) or `"spherical"` (solid-angle sampling of
//!   triangles and rectangles, [`area_spherical`])
//!
//! ```toml
//! [[shapes]]
//! type = "quad"
//! vertices = [[-0.5, 1.99, -0.5], [0.5, 1.99, -0.5], [0.5, 1.99, 0.5], [-0.5, 1.99, 0.5]]
//! [shapes.emitter]
//! emission = [10.0, 10.0, 10.0]
//! two_sided = false
//! ```
//!
//! Sampling: a triangle is chosen with probability proportional to its area (an [`AliasTable`];
//! zero-area triangles are never chosen), then a uniform point in it ([`uniform_triangle`]). The
//! area density pmf_i / A_i = 1 / A_total becomes the solid-angle density
//! p(ω) = d² / (A_total · |cos θ_o|). Sampling stays area-uniform for textured emission too.
//! A point seen from the back of a one-sided emitter is still returned (its density is the
//! same), with zero radiance. A mesh whose triangles all have zero area has power 0 and
//! `sample_li` returns `None`.
//!
//! Power: Φ = π · A · L̄ (one-sided; twice that two-sided), with L̄ the area-weighted mean
//! emission. For constant emission this is exact; for a texture L̄ is integrated per triangle
//! numerically at construction with a fixed 8 × 8 stratified set of points (through
//! [`uniform_triangle`], so equal-area strata).
//!
//! UVs for `l` are recovered from the hit point's barycentrics in triangle `hit.prim`, so
//! [`EmitterHit`] needs no UV field.

use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3};

#[path = "area_spherical.rs"]
pub mod area_spherical;
pub use area_spherical::AreaSampling;
use area_spherical::Rect;

use super::{EmitterHit, LightSample, LightSampleContext, SceneSphere};
use super::{LightKind, LightSource};
use crate::geometry::Rgb;
use crate::geometry::TriangleBuffers;
use crate::image::{ImageF32, Texture as ImageTexture, Wrap};
use crate::sampling::AliasTable;
use crate::sampling::warp::uniform_triangle;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::Light;
use crate::materials::ColorDesc;
use crate::scene::{LoadCtx, SceneImage, TexelRange, checks};

/// What makes a shape an area light: the `[shapes.emitter]` table below a mesh shape
/// (parameters above; below a `sphere` it makes a sphere light instead).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct EmitterDesc {
    /// Emitted radiance: RGB, or `{ texture = "file" }` on the shape's UVs.
    pub emission: ColorDesc,
    /// Multiplies the emission (handy with textures).
    #[serde(default = "default_one")]
    pub emission_scale: f32,
    /// Emit from both faces (default: the side the normal points to).
    #[serde(default)]
    pub two_sided: bool,
    /// The light's name for `--light-sampling NAME=STRATEGY`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Sampling strategy (spheres: `solid_angle` (default) or `area`; meshes: `area`
    /// (default) or `spherical`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampling: Option<EmitterSampling>,
}

/// An emitter's `sampling`: the strategies of sphere lights and of mesh lights, which share
/// the `[shapes.emitter]` table; each narrows it to its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum EmitterSampling {
    /// Spheres: uniform over the subtended cone.
    SolidAngle,
    /// Spheres and meshes: uniform over the area.
    Area,
    /// Meshes: uniform in solid angle.
    Spherical,
}

fn default_one() -> f32 {
    1.0
}

impl EmitterDesc {
    /// Checks the emitted radiance: RGB ≥ 0, `emission_scale` ≥ 0, and their product (the
    /// radiance, in f32) finite.
    pub fn check(&self) -> Result<()> {
        checks::non_negative("emitter.emission_scale", self.emission_scale)?;
        if let ColorDesc::Rgb(c) = &self.emission {
            checks::emission("emitter.emission", c)?;
            if c.iter().any(|x| !(x * self.emission_scale).is_finite()) {
                bail!(
                    "fields `emitter.emission` {c:?} × `emission_scale` {} overflow f32",
                    self.emission_scale
                );
            }
        }
        Ok(())
    }

    /// The area light of a mesh (sharing its triangle and UV buffers), and its name (the
    /// emitter's, else `what`).
    pub fn area_light(
        &self,
        tris: &Arc<TriangleBuffers>,
        uvs: &Option<Arc<[Vec2]>>,
        what: &str,
        cx: &LoadCtx,
    ) -> Result<(Light, String)> {
        self.check().with_context(|| what.to_string())?;
        let name = self.name.clone().unwrap_or_else(|| what.to_string());
        let scene = self
            .sampling
            .as_ref()
            .map(crate::settings::narrow)
            .transpose();
        let scene = scene.with_context(|| format!("{what}: field `emitter.sampling` of a mesh"))?;
        let sampling = cx
            .sampling(&name, "area", scene)
            .context(what.to_string())?;
        let sampling = sampling.unwrap_or(AreaSampling::Area);
        let emission = match &self.emission {
            ColorDesc::Rgb(c) => EmissionTexture::Constant(Vec3::from(*c)),
            ColorDesc::Texture { texture } => {
                if uvs.is_none() {
                    bail!("{what}: textured emission needs UVs, and this mesh has none");
                }
                let path = cx.resolve(texture);
                match cx.scene_texture(&path, TexelRange::Radiance)? {
                    SceneImage::Oiio(t) => EmissionTexture::Image(t),
                    SceneImage::Memory(img) => EmissionTexture::InMemory(img),
                }
            }
            ColorDesc::Bitmap(_) | ColorDesc::Checkerboard(_) => {
                bail!("{what}: emission takes an RGB triple or `{{ texture = \"file\" }}`")
            }
            ColorDesc::MeshAttribute(a) => bail!(
                "{what}: field `emitter.emission` is {{ mesh_attribute = \"{}\" }}: an area \
                 light's emission takes an RGB triple or `{{ texture = \"file\" }}`, not a mesh \
                 attribute (its power integrates the emission over the mesh, which luz does \
                 not do for mesh attributes)",
                a.mesh_attribute
            ),
        };
        let light = AreaLight::new(
            tris.clone(),
            uvs.clone(),
            emission,
            self.emission_scale,
            self.two_sided,
        )
        .with_sampling(sampling);
        Ok((Light::Area(light), name))
    }
}

/// How a sampled point's density is known: per unit area (converted to solid angle at the
/// receiver), or already per unit solid angle.
#[derive(Clone, Copy, Debug)]
enum PointDensity {
    Area(f64),
    SolidAngle(f64),
}

/// Source of an area light's emitted radiance (before `scale`).
#[derive(Clone, Debug)]
pub enum EmissionTexture {
    Constant(Rgb),
    /// An image through OpenImageIO (bilinear, linear values as stored), looked up at
    /// (u, 1 − v).
    Image(Arc<ImageTexture>),
    /// An in-memory image (Rust bilinear, periodic wrap, same convention as `Image`).
    InMemory(Arc<ImageF32>),
}

impl EmissionTexture {
    pub fn eval(&self, uv: Vec2) -> Rgb {
        let c = match self {
            EmissionTexture::Constant(c) => return *c,
            EmissionTexture::Image(t) => Vec3::from(t.lookup(uv.x, 1.0 - uv.y)),
            EmissionTexture::InMemory(img) => {
                Vec3::from(img.bilinear(uv.x, 1.0 - uv.y, Wrap::Periodic, Wrap::Periodic))
            }
        };
        // Negative or non-finite texels emit nothing.
        c.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 })
    }
}

#[derive(Clone)]
pub struct AreaLight {
    mesh: Arc<TriangleBuffers>,
    uvs: Option<Arc<[Vec2]>>,
    emission: EmissionTexture,
    scale: f32,
    two_sided: bool,
    /// Per-triangle area (f64 cross product, stored f32).
    areas: Vec<f32>,
    /// Per-triangle unit normal on the emitting side (f64 cross product, stored f32; zero for
    /// a degenerate triangle): computed once, not on every `sample_li`, `pdf_li` and `l`.
    normals: Vec<Vec3>,
    total_area: f32,
    /// Area-proportional selection; `None` when every triangle is degenerate.
    table: Option<AliasTable>,
    /// Area-weighted mean emission (before `scale`).
    mean_emission: Rgb,
    pub sampling: AreaSampling,
    /// The mesh as one rectangle, when it is one (for spherical-rectangle sampling).
    rect: Option<Rect>,
}

impl std::fmt::Debug for AreaLight {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AreaLight")
            .field("triangles", &self.areas.len())
            .field("total_area", &self.total_area)
            .field("emission", &self.emission)
            .field("scale", &self.scale)
            .field("two_sided", &self.two_sided)
            .finish_non_exhaustive()
    }
}

fn tri_area(t: &[Vec3; 3]) -> f32 {
    let [a, b, c] = t.map(|v| v.as_dvec3());
    (0.5 * (b - a).cross(c - a).length()) as f32
}

fn tri_normal(t: &[Vec3; 3]) -> Vec3 {
    let [a, b, c] = t.map(|v| v.as_dvec3());
    let n: DVec3 = (b - a).cross(c - a);
    let len = n.length();
    if len > 0.0 {
        (n / len).as_vec3()
    } else {
        Vec3::ZERO
    }
}

impl AreaLight {
    /// `uvs`, when given, has one entry per vertex of `mesh`.
    pub fn new(
        mesh: Arc<TriangleBuffers>,
        uvs: Option<Arc<[Vec2]>>,
        emission: EmissionTexture,
        scale: f32,
        two_sided: bool,
    ) -> Self {
        if let Some(uv) = &uvs {
            assert_eq!(uv.len(), mesh.positions().len(), "one UV per vertex");
        }
        let n = mesh.indices().len();
        let areas: Vec<f32> = (0..n as u32)
            .map(|i| {
                let a = tri_area(&mesh.triangle(i));
                if a.is_finite() { a } else { 0.0 }
            })
            .collect();
        let normals = (0..n as u32)
            .map(|i| tri_normal(&mesh.triangle(i)))
            .collect();
        let total_area = areas.iter().map(|&a| a as f64).sum::<f64>() as f32;
        let table = AliasTable::new(&areas);
        let mut light = AreaLight {
            mesh,
            uvs,
            emission,
            scale,
            two_sided,
            areas,
            normals,
            total_area,
            table,
            mean_emission: Rgb::ZERO,
            sampling: AreaSampling::Area,
            rect: None,
        };
        light.rect = Rect::detect(&light.mesh);
        light.mean_emission = light.integrate_mean_emission();
        light
    }

    /// A parallelogram `corner + s·edge_u + t·edge_v`, s, t ∈ [0, 1], UVs (s, t), emitting on
    /// the side of `edge_u × edge_v` (and the other too if `two_sided`).
    pub fn quad(corner: Vec3, edge_u: Vec3, edge_v: Vec3, radiance: Rgb, two_sided: bool) -> Self {
        Self::quad_textured(
            corner,
            edge_u,
            edge_v,
            EmissionTexture::Constant(radiance),
            1.0,
            two_sided,
        )
    }

    pub fn quad_textured(
        corner: Vec3,
        edge_u: Vec3,
        edge_v: Vec3,
        emission: EmissionTexture,
        scale: f32,
        two_sided: bool,
    ) -> Self {
        let p = [
            corner,
            corner + edge_u,
            corner + edge_u + edge_v,
            corner + edge_v,
        ];
        let mesh =
            TriangleBuffers::new(p.map(|v| v.to_array()).to_vec(), vec![[0, 1, 2], [0, 2, 3]])
                .expect("valid quad indices");
        let uvs: Arc<[Vec2]> = Arc::from(vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ]);
        Self::new(Arc::new(mesh), Some(uvs), emission, scale, two_sided)
    }

    /// A single triangle emitting on the side of (b − a) × (c − a).
    pub fn triangle(a: Vec3, b: Vec3, c: Vec3, radiance: Rgb, two_sided: bool) -> Self {
        let mesh = TriangleBuffers::new(
            vec![a.to_array(), b.to_array(), c.to_array()],
            vec![[0, 1, 2]],
        )
        .expect("valid triangle indices");
        Self::new(
            Arc::new(mesh),
            None,
            EmissionTexture::Constant(radiance),
            1.0,
            two_sided,
        )
    }

    pub fn mesh(&self) -> &Arc<TriangleBuffers> {
        &self.mesh
    }
    pub fn total_area(&self) -> f32 {
        self.total_area
    }
    pub fn two_sided(&self) -> bool {
        self.two_sided
    }
    /// Probability of choosing triangle `prim` (0 for a degenerate one).
    pub fn triangle_pmf(&self, prim: u32) -> f32 {
        match &self.table {
            Some(t) if (prim as usize) < t.len() => t.pmf(prim as usize),
            _ => 0.0,
        }
    }
    pub fn triangle_area(&self, prim: u32) -> f32 {
        self.areas.get(prim as usize).copied().unwrap_or(0.0)
    }

    /// Unit geometric normal of triangle `prim` (the emitting side's).
    #[inline]
    pub fn face_normal(&self, prim: u32) -> Vec3 {
        self.normals[prim as usize]
    }

    fn uv_at(&self, prim: u32, b: (f32, f32, f32)) -> Vec2 {
        match &self.uvs {
            Some(uv) => {
                let [i0, i1, i2] = self.mesh.indices()[prim as usize];
                uv[i0 as usize] * b.0 + uv[i1 as usize] * b.1 + uv[i2 as usize] * b.2
            }
            // Without UVs: the barycentric parameterisation (pbrt's default (0,0),(1,0),(1,1)).
            None => Vec2::new(b.1 + b.2, b.2),
        }
    }

    /// Barycentrics of `p` (assumed on the triangle's plane), clamped to the triangle.
    fn barycentrics(&self, prim: u32, p: Vec3) -> (f32, f32, f32) {
        let [a, b, c] = self.mesh.triangle(prim).map(|v| v.as_dvec3());
        let (e1, e2, d) = (b - a, c - a, p.as_dvec3() - a);
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (d1, d2) = (d.dot(e1), d.dot(e2));
        let den = d11 * d22 - d12 * d12;
        if den <= 0.0 {
            return (1.0, 0.0, 0.0);
        }
        let b1 = ((d22 * d1 - d12 * d2) / den).clamp(0.0, 1.0);
        let b2 = ((d11 * d2 - d12 * d1) / den).clamp(0.0, 1.0 - b1);
        ((1.0 - b1 - b2) as f32, b1 as f32, b2 as f32)
    }

    fn emission_at(&self, prim: u32, b: (f32, f32, f32)) -> Rgb {
        match &self.emission {
            EmissionTexture::Constant(c) => *c * self.scale,
            e => e.eval(self.uv_at(prim, b)) * self.scale,
        }
    }

    fn integrate_mean_emission(&self) -> Rgb {
        if self.total_area <= 0.0 {
            return Rgb::ZERO;
        }
        if let EmissionTexture::Constant(c) = &self.emission {
            return *c;
        }
        const K: usize = 8;
        let mut acc = DVec3::ZERO;
        for (prim, &area) in self.areas.iter().enumerate() {
            if area <= 0.0 {
                continue;
            }
            let mut tri = DVec3::ZERO;
            for i in 0..K {
                for j in 0..K {
                    let u = Vec2::new((i as f32 + 0.5) / K as f32, (j as f32 + 0.5) / K as f32);
                    let b = uniform_triangle(u);
                    tri += self.emission.eval(self.uv_at(prim as u32, b)).as_dvec3();
                }
            }
            acc += tri / (K * K) as f64 * area as f64;
        }
        (acc / self.total_area as f64).as_vec3()
    }

    /// The light with the sampling strategy `sampling`.
    pub fn with_sampling(mut self, sampling: AreaSampling) -> Self {
        self.sampling = sampling;
        self
    }

    fn sample_li_area(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        let table = self.table.as_ref()?;
        let (i, pmf, ur) = table.sample(u.x);
        let prim = i as u32;
        let [a, b, c] = self.mesh.triangle(prim);
        let bary = uniform_triangle(Vec2::new(ur, u.y));
        let p = a * bary.0 + b * bary.1 + c * bary.2;
        let density = PointDensity::Area(pmf as f64 / self.areas[i] as f64);
        self.light_sample(ctx, prim, p, bary, density)
    }

    /// The sample at point `p` (barycentrics `bary`) of triangle `prim`, drawn with `density`.
    fn light_sample(
        &self,
        ctx: &LightSampleContext,
        prim: u32,
        p: Vec3,
        bary: (f32, f32, f32),
        density: PointDensity,
    ) -> Option<LightSample> {
        let n = self.face_normal(prim);
        let to = (p - ctx.p).as_dvec3();
        let d2 = to.length_squared();
        if d2 == 0.0 {
            return None;
        }
        let dist = d2.sqrt();
        let wi = (to / dist).as_vec3();
        let cos_o = n.dot(wi); // < 0 when the front faces ctx.p
        if cos_o == 0.0 {
            return None;
        }
        let pdf = match density {
            PointDensity::Area(pa) => (pa * d2 / cos_o.abs() as f64) as f32,
            PointDensity::SolidAngle(pw) => pw as f32,
        };
        if !(pdf.is_finite() && pdf > 0.0) {
            return None;
        }
        let front = cos_o < 0.0;
        let radiance = if front || self.two_sided {
            self.emission_at(prim, bary)
        } else {
            Rgb::ZERO
        };
        Some(LightSample {
            radiance,
            wi,
            pdf,
            dist: dist as f32,
            p_light: p,
            // Facing the receiver, for the shadow ray's offset.
            n_light: if front { n } else { -n },
            delta: false,
        })
    }

    fn pdf_li_area(&self, ctx: &LightSampleContext, wi: Vec3, hit: Option<&EmitterHit>) -> f32 {
        let Some(hit) = hit else { return 0.0 };
        let area = self.triangle_area(hit.prim);
        let pmf = self.triangle_pmf(hit.prim);
        if area <= 0.0 || pmf <= 0.0 {
            return 0.0;
        }
        let n = self.face_normal(hit.prim);
        let cos_o = n.dot(wi.normalize()).abs() as f64;
        if cos_o == 0.0 {
            return 0.0;
        }
        let d2 = (hit.p - ctx.p).as_dvec3().length_squared();
        let pdf = (pmf as f64 / area as f64 * d2 / cos_o) as f32;
        if pdf.is_finite() { pdf } else { 0.0 }
    }
}

impl LightSource for AreaLight {
    const TYPE_NAME: &'static str = "area";
    const KIND: LightKind = LightKind::Area;

    fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        match self.sampling {
            AreaSampling::Area => self.sample_li_area(ctx, u),
            AreaSampling::Spherical => self.sample_li_spherical(ctx, u),
        }
    }

    /// Density of `sample_li` for the direction `wi` that reached `hit` (triangle `hit.prim` at
    /// `hit.p`); 0 without a hit.
    fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3, hit: Option<&EmitterHit>) -> f32 {
        match self.sampling {
            AreaSampling::Area => self.pdf_li_area(ctx, wi, hit),
            AreaSampling::Spherical => self.pdf_li_spherical(ctx, wi, hit),
        }
    }

    /// Radiance leaving the surface point `hit` towards `w` (pointing away from the surface).
    fn l(&self, hit: &EmitterHit, w: Vec3) -> Rgb {
        if hit.prim as usize >= self.areas.len() {
            return Rgb::ZERO;
        }
        let n = self.face_normal(hit.prim);
        if !self.two_sided && n.dot(w) <= 0.0 {
            return Rgb::ZERO;
        }
        match &self.emission {
            // Constant emission needs no barycentrics (and so no fetch of the triangle).
            EmissionTexture::Constant(c) => *c * self.scale,
            _ => self.emission_at(hit.prim, self.barycentrics(hit.prim, hit.p)),
        }
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        std::f32::consts::PI * sides * self.total_area * self.scale * self.mean_emission
    }

    /// The box of the non-degenerate triangles, and the cone of their normals about the
    /// area-weighted mean normal (the whole sphere when they cancel out).
    fn bounds(&self) -> Option<super::LightBounds> {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let mut sum = DVec3::ZERO;
        for (i, (&a, &n)) in self.areas.iter().zip(&self.normals).enumerate() {
            if a > 0.0 {
                for v in self.mesh.triangle(i as u32) {
                    (lo, hi) = (lo.min(v), hi.max(v));
                }
                sum += n.as_dvec3() * a as f64;
            }
        }
        if !(lo.is_finite() && hi.is_finite()) {
            // Every triangle degenerate: no power, so never chosen (as by `power`).
            return Some(super::LightBounds::omni(Vec3::ZERO, Vec3::ZERO, 0.0));
        }
        let w = sum.normalize_or_zero().as_vec3();
        let cos_o = if w == Vec3::ZERO {
            -1.0
        } else {
            let min = self
                .areas
                .iter()
                .zip(&self.normals)
                .filter(|(a, _)| **a > 0.0);
            min.map(|(_, n)| w.dot(*n))
                .fold(1.0f32, f32::min)
                .clamp(-1.0, 1.0)
        };
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        let phi = std::f32::consts::PI * sides * self.total_area * self.scale * self.mean_emission;
        Some(super::LightBounds {
            min: lo,
            max: hi,
            phi: crate::geometry::luminance(phi),
            w: if w == Vec3::ZERO { Vec3::Z } else { w },
            // Normals within the cone; a little slack for the f32 normals of nearly
            // coplanar triangles.
            cos_theta_o: (cos_o - 1e-4).max(-1.0),
            cos_theta_e: 0.0,
            two_sided: self.two_sided,
        })
    }

    fn strategy_name(&self) -> &'static str {
        self.sampling.name()
    }

    fn built(&self) -> String {
        ", triangle alias table built".into()
    }
}
