//! Environment map: radiance at infinity from an equirectangular (latitude–longitude) image.
//!
//! Parameters (scene file, a `[[lights]]` entry of `type = "envmap"`):
//! - `file = "sky.exr"`: the map (any format OpenImageIO reads; values are linear radiance)
//! - `scale = 1.0` multiplies the radiance (≥ 0)
//! - `transform = [...]`: rotation steps from the map's frame to the world
//! - `sampling = "importance"` (default, the same as `"product"`), `"warp"`, `"compensated"`,
//!   `"table"`, `"cosine"` or `"uniform"`; `product` is the warp times the receiver's cosine,
//!   the warp of the compensated luminance when the integrator combines light and BSDF samples
//!   by MIS (`render.strategy = "mis"`, the default) and of the plain one otherwise
//! - `table = [width, height]`: resolution of the `table` strategy's grid (default
//!   min(w, 512) × min(h, 256)); each side at most 65536, and the table within the memory
//!   limit (it is allocated before it is filled)
//! - `texel_placement = "luz"` (default: row y centred at v = (y + ½)/h) or `"mitsuba"`
//!   (Mitsuba 3.9.1's `envmap`: row y at v = y/(h − 1), the first and last rows on the poles);
//!   the axes are the same in both (below), only where the texels sit differs
//!
//! ```toml
//! [[lights]]
//! type = "envmap"
//! file = "textures/sky.exr"
//! scale = 1.0
//! sampling = "importance"
//! ```
//!
//! Convention (Mitsuba 3): +Y up, θ measured from +Y, u = φ / 2π, v = θ / π, and the local
//! direction of (u, v) is (sin θ sin φ, cos θ, −sin θ cos φ): u = 0 looks down −Z, u = ¼ down
//! +X. Texel (x, y) has its centre at ((x + ½)/w, (y + ½)/h), row 0 at the top (v = 0, +Y).
//! Radiance is bilinear, periodic in u and clamped in v.
//!
//! Strategies ([`EnvSampling`]):
//! - `uniform`: uniform on the sphere, p = 1/4π;
//! - `cosine`: cosine-weighted about `ctx.n`, p = max(cos θ, 0)/π (uniform when `ctx.n` is 0);
//! - `warp` (Mitsuba's warp): a piecewise-bilinear density
//!   ([`Bilinear2D`](crate::sampling::Bilinear2D), in [`EnvWarp`]) whose vertices are the texel
//!   centres of the map's own placement, at full resolution, with value luminance ×
//!   sin θ of the texel's row. It is periodic in u (vertex column w repeats column 0) and, for
//!   luz's placement, constant in v in the two polar half-texel bands, exactly as the bilinear
//!   lookup is; so it is > 0 wherever the radiance is. With Mitsuba's placement the rows on the
//!   poles have sin θ = 0; they get the sin θ of a quarter row instead, so that radiance there
//!   keeps a density > 0. p(ω) = warp(u, v) / (∫warp · 2π² sin θ).
//! - `compensated`: the same warp of max(L − L̄, ε L̄) where L > 0 (0 where L = 0), L̄ the mean
//!   luminance over the sphere and ε = [`COMPENSATION_FLOOR`] (Karlík et al. 2019, "MIS
//!   compensation"): BSDF samples cover what is below the mean, and the floor keeps the density
//!   > 0 wherever L > 0, so the estimator stays unbiased without them.
//! - `product` (what the default `importance` names): the warp (compensated under MIS) times
//!   a factor of the receiver's normal that is constant per cell of a 64 × 32 partition of the
//!   warp's square (its edges on vertex columns and row knots): a loosened cosine between the
//!   cell and the normal's bucket (32² buckets of the octahedral map), floored at 0.05
//!   (`envmap_product`). A cell is
//!   chosen from the bucket's table, then a point from the warp restricted to the cell, so
//!   p(u, v) = pmf_b(cell) · warp(u, v) / mass(cell) exactly. Without a normal (`ctx.n` = 0)
//!   it is the plain warp. The tables take 8.3 MiB whatever the map's size (the cells 1 KiB
//!   per map row).
//! - `table` (luz's earlier sampler, kept for comparison): a [`Distribution2D`] over a
//!   `table_width × table_height` grid in (u, v).
//!   Each cell holds an upper bound of the *filtered* luminance over its footprint: the max
//!   over every texel whose bilinear support overlaps the cell (u wraps, v clamps), so no
//!   direction with radiance > 0 has density 0. Rows are weighted by the max of sin θ over
//!   the row's θ range (> 0 for every row). The density of a direction is
//!   p(ω) = p(u, v) / (2π² sin θ), with sin θ of the direction itself; at the poles it is 0
//!   and samples there are rejected. A black map has no table or warp: `sample_li` returns
//!   `None` and `pdf_li` 0. The table or warp is built once, at construction, and only for its
//!   strategy.
//!
//! Bad texels: negative values are clamped to 0 and NaN/Inf replaced by 0 when the image is
//! read (a warning on stderr counts them and names the file and the first bad texel); lookups
//! through OpenImageIO clamp their result to ≥ 0 and drop non-finite values the same way
//! (a file opened without `importance` is not read whole, so it gets no warning).
//!
//! Power: Φ = π R² ∫ L(ω) dω (pbrt-v4's ImageInfiniteLight: 4π · π R² · the sphere's mean L),
//! R the scene's bounding-sphere radius. ∫ L dω is computed once from the texels with each
//! row's exact solid angle, Σ L_xy · (2π/w)(cos θ_y0 − cos θ_y1) (bilinear filtering changes it
//! by O(1/h²)).

use std::f32::consts::PI;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat3, Vec2, Vec3};

use super::envmap_product::CosineProduct;
pub use super::envmap_table::{importance_weights, importance_weights_placed};
pub use super::envmap_warp::EnvWarp;
use super::{EmitterHit, LightSample, LightSampleContext, SceneSphere};
use super::{LightKind, LightSource};
use crate::geometry::{Frame, Rgb, luminance};
use crate::image::{
    ImageError, ImageF32, Texture, TextureSystem, Wrap, read_image_rgb, sanitize_image,
};
use crate::sampling::Distribution2D;
use crate::sampling::warp::{cosine_hemisphere, uniform_sphere};
use anyhow::{Context, Result, bail};
use glam::Mat4;
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light};
use crate::scene::schema::TransformOp;
use crate::scene::{LoadCtx, checks, transform};

/// A `[[lights]]` entry of `type = "envmap"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub file: String,
    #[serde(default = "default_scale")]
    pub scale: f32,
    /// Rotation from the map's frame to the world (only rotations are meaningful).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub transform: Vec<TransformOp>,
    /// `importance` (default), `warp`, `compensated`, `table`, `cosine` or `uniform`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampling: Option<EnvmapSampling>,
    /// Importance-table resolution (0: min(w, 512) × min(h, 256)).
    #[serde(default)]
    pub table: [u32; 2],
    /// `luz` (default) or `mitsuba` (see [`RowPlacement`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texel_placement: Option<TexelPlacement>,
}

fn default_scale() -> f32 {
    1.0
}

impl BuildLight for Desc {
    fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn images(&self) -> Vec<&str> {
        vec![&self.file]
    }

    fn build(&self, cx: &LoadCtx, name: &str) -> Result<Light> {
        let choice = cx.sampling(name, "envmap", self.sampling)?;
        let sampling = choice.unwrap_or_default().resolve(cx.bsdf_mis);
        checks::non_negative("scale", self.scale)?;
        transform::check(&self.transform, "transform")?;
        self.check_table()?;
        let world_rotation = cx.world.to_scale_rotation_translation().1;
        let m = Mat4::from_quat(world_rotation) * transform::compose(&self.transform);
        let (scale_part, rotation, _) = m.to_scale_rotation_translation();
        if (scale_part - Vec3::ONE).abs().max_element() > 1e-4 {
            bail!("an environment map's transform may only rotate");
        }
        let system = cx.image_system()?;
        let path = cx.open(&self.file);
        let rows = match self.texel_placement.unwrap_or_default() {
            TexelPlacement::Luz => RowPlacement::Centres,
            TexelPlacement::Mitsuba => RowPlacement::Poles,
        };
        let table = EnvTable {
            width: self.table[0] as usize,
            height: self.table[1] as usize,
            rows,
            ..Default::default()
        };
        let rotation = Mat3::from_quat(rotation);
        let env = EnvMap::from_file(system, &path, rotation, self.scale, sampling, table)
            .context("environment map")?;
        Ok(Light::EnvMap(env))
    }
}

impl Desc {
    /// The importance table's claimed size, before it is allocated.
    fn check_table(&self) -> Result<()> {
        let table = self.table;
        if table.iter().any(|&s| s > 65536) {
            bail!("field `table` is {table:?}: each side must be at most 65536");
        }
        // Weights, the conditional CDFs and their integrals: about 12 bytes per cell.
        let cells = table[0] as u128 * table[1] as u128;
        crate::limits::check_claim(&format!("field `table` = {table:?}"), cells * 12)
    }
}

/// An environment light's `sampling`, as the scene names it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum EnvmapSampling {
    /// `product`: the warp, compensated when BSDF samples are combined by MIS, times the
    /// receiver's cosine.
    #[default]
    Importance,
    Warp,
    Compensated,
    /// The warp (compensated under MIS) times the receiver's cosine, per cell and normal bucket.
    Product,
    Table,
    Cosine,
    Uniform,
}

impl EnvmapSampling {
    /// The strategy this name selects; `importance` resolves by whether BSDF samples are
    /// combined with light samples by MIS.
    pub fn resolve(self, bsdf_mis: bool) -> EnvSampling {
        match self {
            EnvmapSampling::Uniform => EnvSampling::Uniform,
            EnvmapSampling::Cosine => EnvSampling::Cosine,
            EnvmapSampling::Table => EnvSampling::Table,
            EnvmapSampling::Warp => EnvSampling::Importance,
            EnvmapSampling::Compensated => EnvSampling::Compensated,
            EnvmapSampling::Importance | EnvmapSampling::Product => EnvSampling::Product {
                compensated: bsdf_mis,
            },
        }
    }
}

/// Sampling strategy of an environment light (scene names above).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EnvSampling {
    Uniform,
    Cosine,
    /// The piecewise-constant table of per-cell maxima (scene name `table`).
    Table,
    /// The piecewise-bilinear warp of L sin θ (scene name `warp`).
    #[default]
    Importance,
    /// The warp of the MIS-compensated luminance (scene name `compensated`).
    Compensated,
    /// The warp (of the compensated luminance when `compensated`) times a factor of the
    /// receiver's normal, constant per cell
    /// ([`CosineProduct`](super::envmap_product::CosineProduct); scene name `product`).
    Product {
        compensated: bool,
    },
}

impl EnvSampling {
    pub fn name(self) -> &'static str {
        match self {
            EnvSampling::Uniform => "uniform",
            EnvSampling::Cosine => "cosine",
            EnvSampling::Table => "table",
            EnvSampling::Importance => "warp",
            EnvSampling::Compensated => "compensated",
            EnvSampling::Product { compensated: false } => "product",
            EnvSampling::Product { compensated: true } => "product (compensated)",
        }
    }
    fn is_warp(self) -> bool {
        matches!(
            self,
            EnvSampling::Importance | EnvSampling::Compensated | EnvSampling::Product { .. }
        )
    }
    /// Whether the warp is of the MIS-compensated luminance.
    fn is_compensated(self) -> bool {
        matches!(
            self,
            EnvSampling::Compensated | EnvSampling::Product { compensated: true }
        )
    }
}

/// ε of the compensated warp: the density's floor, ε × the mean luminance, where L > 0.
pub const COMPENSATION_FLOOR: f32 = 0.05;

/// How each importance-table cell bounds the radiance over it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TableBound {
    /// Max over every texel whose bilinear support overlaps the cell (conservative).
    #[default]
    FilteredMax,
    /// Max over the texels whose centres lie in the cell: NOT conservative under bilinear
    /// filtering (a hot texel's neighbours get density 0). Only for the test suite's power
    /// checks.
    RawTexels,
}

/// An environment map's `texel_placement`, as the scene names its [`RowPlacement`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TexelPlacement {
    /// [`RowPlacement::Centres`].
    #[default]
    Luz,
    /// [`RowPlacement::Poles`].
    Mitsuba,
}

/// Where the image's rows sit in v.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RowPlacement {
    /// Row y centred at v = (y + ½)/h (luz's TOML maps, OpenImageIO's convention).
    #[default]
    Centres,
    /// Row y at v = y/(h − 1): the first and last rows lie on the poles (Mitsuba 3.9.1's
    /// `envmap`, used for XML scenes). Columns are centred in both placements.
    Poles,
}

impl RowPlacement {
    /// The texture coordinate t (luz's convention) that puts chart point v on this placement.
    pub fn t_of_v(self, v: f32, h: usize) -> f32 {
        match self {
            RowPlacement::Centres => v,
            RowPlacement::Poles if h > 1 => (v * (h - 1) as f32 + 0.5) / h as f32,
            RowPlacement::Poles => 0.5,
        }
    }
}

/// Resolution (0 = default) and bound of the importance table, and the row placement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct EnvTable {
    pub width: usize,
    pub height: usize,
    pub bound: TableBound,
    pub rows: RowPlacement,
}

/// Where the radiance comes from.
#[derive(Clone, Debug)]
pub enum EnvSource {
    /// OpenImageIO bilinear lookups (opened periodic in s, clamped in t).
    Texture(Arc<Texture>),
    /// Rust bilinear of a sanitised in-memory image (tests, procedural maps).
    Image(Arc<ImageF32>),
}

#[derive(Clone, Debug)]
pub struct EnvMap {
    source: EnvSource,
    /// Map frame → world (orthonormal); world → map is its transpose.
    to_world: Mat3,
    to_local: Mat3,
    scale: f32,
    sampling: EnvSampling,
    /// `Some` iff `sampling` is `table` and the map is not black.
    distribution: Option<Arc<Distribution2D>>,
    /// `Some` iff `sampling` is a warp and the map is not black.
    warp: Option<Arc<EnvWarp>>,
    /// Seconds spent building the table or warp (for the `-v` line).
    sampler_build_s: f64,
    /// ∫ L dω over the sphere (RGB, before `scale`).
    integral: Rgb,
    rows: RowPlacement,
    height: usize,
}

/// Local direction of chart point (u, v).
pub fn uv_to_dir(uv: Vec2) -> Vec3 {
    let (theta, phi) = (uv.y * PI, uv.x * 2.0 * PI);
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// Chart point (u, v) ∈ [0, 1]² of a local direction (need not be normalised).
pub fn dir_to_uv(d: Vec3) -> Vec2 {
    let d = d.normalize();
    let mut phi = d.x.atan2(-d.z);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let u = (phi / (2.0 * PI)).clamp(0.0, 1.0);
    // atan2 rather than acos: accurate near the poles, where acos of a rounded y is not.
    let v = (d.x * d.x + d.z * d.z).sqrt().atan2(d.y) / PI;
    Vec2::new(if u >= 1.0 { 0.0 } else { u }, v.clamp(0.0, 1.0))
}

fn sphere_integral(img: &ImageF32) -> Rgb {
    let (w, h) = (img.width, img.height);
    let mut acc = glam::DVec3::ZERO;
    for y in 0..h {
        let c0 = (std::f64::consts::PI * y as f64 / h as f64).cos();
        let c1 = (std::f64::consts::PI * (y + 1) as f64 / h as f64).cos();
        let omega = std::f64::consts::TAU / w as f64 * (c0 - c1);
        let row: glam::DVec3 = (0..w).map(|x| Vec3::from(img.pixel(x, y)).as_dvec3()).sum();
        acc += row * omega;
    }
    acc.as_vec3()
}

impl EnvMap {
    /// From an in-memory image (sanitised here).
    pub fn from_image(
        image: ImageF32,
        to_world: Mat3,
        scale: f32,
        sampling: EnvSampling,
        table: EnvTable,
    ) -> Self {
        let mut image = image;
        sanitize_image(&mut image, "in-memory environment map");
        let image = Arc::new(image);
        let integral = sphere_integral(&image);
        let t = std::time::Instant::now();
        let (dist, warp) = Self::build_sampler(&image, integral, sampling, table);
        let build_s = t.elapsed().as_secs_f64();
        let height = image.height;
        Self::assemble(
            EnvSource::Image(image),
            to_world,
            scale,
            sampling,
            dist,
            integral,
        )
        .with_warp(warp, build_s)
        .placed(table.rows, height)
    }

    /// From a file: lookups through an OpenImageIO texture. With `importance` the image is also
    /// read whole once (sanitised, with the warning) for the table and the power; otherwise
    /// the power's ∫ L dω comes from texture lookups at the texel centres (which return the
    /// texels, clamped the same way), computed here.
    pub fn from_file(
        texsys: &TextureSystem,
        path: &Path,
        to_world: Mat3,
        scale: f32,
        sampling: EnvSampling,
        table: EnvTable,
    ) -> Result<Self, ImageError> {
        // The whole image is read once: for the power, the importance table, and to apply the
        // bad-texel policy. A map with bad texels is served from the sanitised copy (Rust
        // bilinear, same convention), because OpenImageIO's bilinear would spread a NaN over
        // its neighbours' footprints; a clean map is served by OpenImageIO.
        let mut image = read_image_rgb(path)?;
        let bad = sanitize_image(&mut image, &path.display().to_string());
        if sampling.is_warp() {
            // The warp's vertex values and row CDFs, beside the image already held.
            let (w, h) = (image.width as u128, image.height as u128);
            let product = match sampling {
                EnvSampling::Product { .. } => CosineProduct::claim_bytes(h + 2),
                _ => 0,
            };
            let bytes = (w + 1) * (h + 2) * 8 + w * h * 12 + product;
            let what = format!("{}: environment map and its warp", path.display());
            crate::limits::check_claim(&what, bytes)
                .map_err(|e| ImageError::Refused(e.to_string()))?;
        }
        let integral = sphere_integral(&image);
        let t = std::time::Instant::now();
        let (dist, warp) = Self::build_sampler(&image, integral, sampling, table);
        let build_s = t.elapsed().as_secs_f64();
        let height = image.height;
        let source = if bad > 0 {
            EnvSource::Image(Arc::new(image))
        } else {
            drop(image);
            EnvSource::Texture(Arc::new(texsys.open(path, Wrap::Periodic, Wrap::Clamp)?))
        };
        Ok(
            Self::assemble(source, to_world, scale, sampling, dist, integral)
                .with_warp(warp, build_s)
                .placed(table.rows, height),
        )
    }

    /// The table or the warp of `sampling` (neither for uniform or cosine, or a black map).
    /// `integral` is the image's ∫ L dω, whose luminance / 4π the compensated warp subtracts.
    fn build_sampler(
        image: &ImageF32,
        integral: Rgb,
        sampling: EnvSampling,
        table: EnvTable,
    ) -> (Option<Arc<Distribution2D>>, Option<Arc<EnvWarp>>) {
        match sampling {
            EnvSampling::Table => (Self::build_table(image, table), None),
            EnvSampling::Importance | EnvSampling::Compensated | EnvSampling::Product { .. } => {
                let mean = sampling
                    .is_compensated()
                    .then(|| luminance(integral) / (4.0 * PI));
                let warp = EnvWarp::new(image, table.rows, mean);
                let warp = if matches!(sampling, EnvSampling::Product { .. }) {
                    warp.map(EnvWarp::with_product)
                } else {
                    warp
                };
                (None, warp.map(Arc::new))
            }
            EnvSampling::Uniform | EnvSampling::Cosine => (None, None),
        }
    }

    fn with_warp(mut self, warp: Option<Arc<EnvWarp>>, build_s: f64) -> Self {
        self.warp = warp;
        self.sampler_build_s = build_s;
        self
    }

    fn build_table(image: &ImageF32, table: EnvTable) -> Option<Arc<Distribution2D>> {
        let tw = if table.width == 0 {
            image.width.min(512)
        } else {
            table.width
        };
        let th = if table.height == 0 {
            image.height.min(256)
        } else {
            table.height
        };
        let weights =
            importance_weights_placed(image, tw.max(1), th.max(1), table.bound, table.rows);
        let d = Distribution2D::new(&weights, tw.max(1), th.max(1));
        (d.integral() > 0.0).then(|| Arc::new(d))
    }

    fn assemble(
        source: EnvSource,
        to_world: Mat3,
        scale: f32,
        sampling: EnvSampling,
        distribution: Option<Arc<Distribution2D>>,
        integral: Rgb,
    ) -> Self {
        EnvMap {
            source,
            to_world,
            to_local: to_world.transpose(),
            scale,
            sampling,
            distribution,
            warp: None,
            sampler_build_s: 0.0,
            integral,
            rows: RowPlacement::Centres,
            height: 1,
        }
    }

    fn placed(mut self, rows: RowPlacement, height: usize) -> Self {
        self.rows = rows;
        self.height = height;
        self
    }

    pub fn sampling(&self) -> EnvSampling {
        self.sampling
    }
    pub fn distribution(&self) -> Option<&Distribution2D> {
        self.distribution.as_deref()
    }
    pub fn warp(&self) -> Option<&EnvWarp> {
        self.warp.as_deref()
    }
    pub fn to_local(&self, w: Vec3) -> Vec3 {
        self.to_local * w
    }
    pub fn to_world(&self, l: Vec3) -> Vec3 {
        self.to_world * l
    }

    /// Radiance (times `scale`) at chart point (u, v).
    pub fn radiance_uv(&self, uv: Vec2) -> Rgb {
        let t = self.rows.t_of_v(uv.y, self.height);
        let c = match &self.source {
            EnvSource::Texture(tex) => Vec3::from(tex.lookup(uv.x, t)),
            EnvSource::Image(img) => Vec3::from(img.bilinear(uv.x, t, Wrap::Periodic, Wrap::Clamp)),
        };
        c.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 }) * self.scale
    }

    /// ∫ L dω over the sphere (RGB, with `scale`).
    pub fn radiance_integral(&self) -> Rgb {
        self.integral * self.scale
    }

    /// The receiver's normal in the map's frame, unit, or `None` where the context has none.
    fn local_normal(&self, ctx: &LightSampleContext) -> Option<Vec3> {
        (ctx.n != Vec3::ZERO).then(|| (self.to_local * ctx.n).normalize())
    }

    /// Solid-angle density of the table or warp at local direction `l`: p(u, v)/(2π² sin θ),
    /// with sin θ of the direction itself (0 on the poles).
    /// `n` is the receiver's local unit normal, or 0 (the product is then the plain warp).
    fn chart_pdf(&self, l: Vec3, n: Vec3) -> f32 {
        let sin_theta = (l.x * l.x + l.z * l.z).sqrt();
        if sin_theta.is_nan() || sin_theta <= 0.0 {
            return 0.0;
        }
        let uv = dir_to_uv(l);
        let p_uv = match (&self.distribution, &self.warp) {
            (Some(d), _) if self.sampling == EnvSampling::Table => d.pdf(uv),
            (_, Some(w)) if n != Vec3::ZERO => w.pdf_product(uv, n),
            (_, Some(w)) if self.sampling.is_warp() => w.pdf(uv),
            _ => return 0.0,
        };
        let p = p_uv / (2.0 * PI * PI * sin_theta);
        if p.is_finite() { p } else { 0.0 }
    }
}

impl LightSource for EnvMap {
    const TYPE_NAME: &'static str = "envmap";
    const KIND: LightKind = LightKind::Infinite;

    /// Radiance of a ray escaping in world direction `dir`.
    fn le(&self, dir: Vec3) -> Rgb {
        self.radiance_uv(dir_to_uv(self.to_local * dir))
    }

    fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightSample> {
        let wi = match self.sampling {
            EnvSampling::Uniform => uniform_sphere(u),
            EnvSampling::Cosine if ctx.n != Vec3::ZERO => {
                Frame::from_normal(ctx.n.normalize()).to_world(cosine_hemisphere(u))
            }
            EnvSampling::Cosine => uniform_sphere(u),
            EnvSampling::Table => {
                let d = self.distribution.as_ref()?;
                let (uv, _) = d.sample_continuous(u);
                self.to_world * uv_to_dir(uv)
            }
            EnvSampling::Importance | EnvSampling::Compensated => {
                self.to_world * uv_to_dir(self.warp.as_ref()?.sample(u))
            }
            EnvSampling::Product { .. } => {
                let w = self.warp.as_ref()?;
                let uv = match self.local_normal(ctx) {
                    Some(n) => w.sample_product(u, n),
                    None => w.sample(u),
                };
                self.to_world * uv_to_dir(uv)
            }
        };
        let wi = wi.normalize();
        // The density of the returned direction, evaluated exactly as `pdf_li` does.
        let pdf = self.pdf_li(ctx, wi, None);
        if !(pdf.is_finite() && pdf > 0.0 && wi.is_finite()) {
            return None;
        }
        Some(LightSample::at_infinity(ctx, self.le(wi), wi, pdf))
    }

    fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3, _hit: Option<&EmitterHit>) -> f32 {
        let wi = wi.normalize();
        match self.sampling {
            EnvSampling::Uniform => 1.0 / (4.0 * PI),
            EnvSampling::Cosine if ctx.n != Vec3::ZERO => ctx.n.normalize().dot(wi).max(0.0) / PI,
            EnvSampling::Cosine => 1.0 / (4.0 * PI),
            EnvSampling::Table | EnvSampling::Importance | EnvSampling::Compensated => {
                self.chart_pdf(self.to_local * wi, Vec3::ZERO)
            }
            EnvSampling::Product { .. } => {
                let n = self.local_normal(ctx).unwrap_or(Vec3::ZERO);
                self.chart_pdf(self.to_local * wi, n)
            }
        }
    }

    fn phi(&self, sphere: &SceneSphere) -> Rgb {
        PI * sphere.radius * sphere.radius * self.radiance_integral()
    }

    fn strategy_name(&self) -> &'static str {
        self.sampling().name()
    }

    fn built(&self) -> String {
        let mb = |bytes: usize| bytes as f64 / (1024.0 * 1024.0);
        let (what, bytes) = match (self.sampling(), &self.distribution, &self.warp) {
            (EnvSampling::Uniform | EnvSampling::Cosine, ..) => {
                return ", no importance table (not needed)".into();
            }
            (EnvSampling::Table, Some(d), _) => {
                let (w, h) = d.resolution();
                (format!("importance table {w}×{h}"), d.memory_bytes())
            }
            (s, _, Some(w)) => {
                let kind = if s.is_compensated() {
                    "compensated "
                } else {
                    ""
                };
                let product = if matches!(s, EnvSampling::Product { .. }) {
                    " with cosine-product tables"
                } else {
                    ""
                };
                (format!("{kind}bilinear warp{product}"), w.memory_bytes())
            }
            _ => return ", black map: nothing to sample".into(),
        };
        format!(
            ", {what} built ({:.1} MiB, {:.3} s)",
            mb(bytes),
            self.sampler_build_s
        )
    }
}
