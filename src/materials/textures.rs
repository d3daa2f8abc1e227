//! Mitsuba 3's `bitmap` and `checkerboard` textures, on Mitsuba's UV convention: (0, 0) is the
//! image's top-left corner (the OBJ loader flips v with `flip_tex_coords`, so the image still
//! appears upright on the mesh).
//!
//! `bitmap` (parameters `filename`, `filter_type` = bilinear | nearest, `wrap_mode` = repeat |
//! mirror | clamp, `raw`, `to_uv`): 8-bit images are sRGB-encoded and decoded to linear per
//! texel *before* interpolation (unless `raw`), as Mitsuba does; bilinear with texel centres at
//! ((x + ½)/w, (y + ½)/h). A scalar lookup (roughness, opacity) is the luminance of the colour.
//!
//! `checkerboard` (`color0` = 0.4, `color1` = 0.2, `to_uv`): with (s, t) = frac(to_uv · uv),
//! colour lookups return `color0` where (s > ½) = (t > ½) and `color1` elsewhere; scalar
//! lookups swap the two (Mitsuba 3.9.1's `eval` and `eval_1` differ exactly so).
//!
//! In a scene file both are colour values ([`super::ColorDesc`]) wherever a colour or a scalar
//! texture is read:
//!
//! ```toml
//! reflectance = { bitmap = "wood.jpg", filter = "bilinear", wrap = "repeat", raw = false,
//!                 to_uv = [1, 0, 0, 0, 1, 0] }
//! reflectance = { checkerboard = [[0.4, 0.4, 0.4], [0.2, 0.2, 0.2]], to_uv = [4, 0, 0, 0, 4, 0] }
//! ```
//!
//! A colour is also read from the hit mesh's attributes, `{ mesh_attribute = "vertex_color",
//! scale = 0.5 }` (Mitsuba's `mesh_attribute`, see [`super::mesh_attribute`]), anywhere a
//! material reads a texture (a checkerboard's colours too).
//!
//! `to_uv` is a row-major 2 × 3 affine map: (u', v') = (a u + b v + c, d u + e v + f)
//! (default identity). `filter` is `bilinear` (default) or `nearest`, `wrap` `repeat`
//! (default), `mirror` or `clamp`; `raw` skips the sRGB decoding of 8-bit images.

use anyhow::{Context, Result, bail};
use glam::{Affine2, Mat2, Vec2};
use serde::{Deserialize, Serialize};

use super::{ColorDesc, Texture};
use crate::geometry::Rgb;
use crate::image::ImageF32;
use crate::scene::LoadCtx;

/// A `bitmap` colour value (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct BitmapDesc {
    /// The image file, relative to the scene file.
    pub bitmap: String,
    /// `bilinear` (default) or `nearest`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub filter: Option<TextureFilter>,
    /// `repeat` (default), `mirror` or `clamp`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrap: Option<WrapMode>,
    /// Use 8-bit values as they are (no sRGB decoding).
    #[serde(default)]
    pub raw: bool,
    #[serde(default = "identity_uv")]
    pub to_uv: [f32; 6],
}

/// A `checkerboard` colour value: `[color0, color1]` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CheckerboardDesc {
    pub checkerboard: Box<(ColorDesc, ColorDesc)>,
    #[serde(default = "identity_uv")]
    pub to_uv: [f32; 6],
}

pub fn identity_uv() -> [f32; 6] {
    [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
}

/// The row-major 2 × 3 `to_uv` as an affine map.
pub fn affine_of(m: &[f32; 6]) -> Result<Affine2> {
    if m.iter().any(|v| !v.is_finite()) {
        bail!("field `to_uv` must be finite, got {m:?}");
    }
    Ok(Affine2::from_mat2_translation(
        Mat2::from_cols(Vec2::new(m[0], m[3]), Vec2::new(m[1], m[4])),
        Vec2::new(m[2], m[5]),
    ))
}

impl BitmapDesc {
    /// Reads the image (recorded through `cx`) into memory, linear, with non-finite texels
    /// replaced by 0.
    pub fn texture(&self, cx: &LoadCtx) -> Result<Texture> {
        let nearest = self.filter == Some(TextureFilter::Nearest);
        let wrap = self.wrap.unwrap_or(WrapMode::Repeat);
        let to_uv = affine_of(&self.to_uv)?;
        let path = cx.open(&self.bitmap);
        let mut image = crate::image::read_image_rgb(&path)
            .with_context(|| format!("bitmap {}", path.display()))?;
        if image.width == 0 || image.height == 0 {
            bail!("bitmap {} is empty", path.display());
        }
        if !self.raw && super::is_srgb_encoded(&path) {
            image.srgb_to_linear_in_place();
        }
        image.rgb.iter_mut().for_each(|p| {
            *p = p.map(|v| if v.is_finite() { v } else { 0.0 });
        });
        Ok(Texture::Bitmap(std::sync::Arc::new(Bitmap::new(
            image, wrap, nearest, to_uv,
        ))))
    }
}

impl CheckerboardDesc {
    pub fn texture(&self, cx: &LoadCtx) -> Result<Texture> {
        let (c0, c1) = &*self.checkerboard;
        Ok(Texture::Checkerboard(std::sync::Arc::new(Checkerboard {
            color0: c0.texture(cx)?,
            color1: c1.texture(cx)?,
            to_uv: affine_of(&self.to_uv)?,
        })))
    }
}

/// Mitsuba's luminance weights (the Y row of its sRGB → XYZ matrix).
pub fn mi_luminance(c: Rgb) -> f32 {
    0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z
}

/// A bitmap's `filter`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum TextureFilter {
    #[default]
    Bilinear,
    Nearest,
}

/// A bitmap's `wrap`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum WrapMode {
    Repeat,
    Mirror,
    Clamp,
}

impl WrapMode {
    fn index(self, i: i64, n: usize) -> usize {
        let n = n as i64;
        (match self {
            WrapMode::Repeat => i.rem_euclid(n),
            WrapMode::Clamp => i.clamp(0, n - 1),
            WrapMode::Mirror => {
                let p = i.rem_euclid(2 * n);
                if p < n { p } else { 2 * n - 1 - p }
            }
        }) as usize
    }
}

/// An image texture held in memory as linear RGB.
#[derive(Clone, Debug)]
pub struct Bitmap {
    pub image: ImageF32,
    pub wrap: WrapMode,
    pub nearest: bool,
    pub to_uv: Affine2,
}

impl Bitmap {
    /// `image` must already be linear (decode sRGB before).
    pub fn new(image: ImageF32, wrap: WrapMode, nearest: bool, to_uv: Affine2) -> Self {
        Bitmap {
            image,
            wrap,
            nearest,
            to_uv,
        }
    }

    fn texel(&self, x: i64, y: i64) -> Rgb {
        let (w, h) = (self.image.width, self.image.height);
        Rgb::from(
            self.image
                .pixel(self.wrap.index(x, w), self.wrap.index(y, h)),
        )
    }

    pub fn eval(&self, uv: Vec2) -> Rgb {
        let uv = self.to_uv.transform_point2(uv);
        let (w, h) = (self.image.width as f32, self.image.height as f32);
        if self.nearest {
            return self.texel((uv.x * w).floor() as i64, (uv.y * h).floor() as i64);
        }
        let (x, y) = (uv.x * w - 0.5, uv.y * h - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.texel(x0, y0) * (1.0 - fx) + self.texel(x0 + 1, y0) * fx;
        let bottom = self.texel(x0, y0 + 1) * (1.0 - fx) + self.texel(x0 + 1, y0 + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Mitsuba 3.9.1's `eval_1_grad`: the (u, v) gradient of the bilinear lookup's luminance
    /// (zero for `nearest`, whose gradient is zero almost everywhere). As Mitsuba's, it goes
    /// through `to_uv` by the transposed matrix and then multiplies by the resolution per
    /// axis (the exact chain rule wherever `to_uv` does not mix u and v).
    pub fn eval_1_grad(&self, uv: Vec2) -> Vec2 {
        if self.nearest {
            return Vec2::ZERO;
        }
        let res = Vec2::new(self.image.width as f32, self.image.height as f32);
        let q = self.to_uv.transform_point2(uv) * res - 0.5;
        let i = q.floor();
        let (w1, w0) = (q - i, Vec2::ONE - (q - i));
        let (x, y) = (i.x as i64, i.y as i64);
        let f = |dx, dy| mi_luminance(self.texel(x + dx, y + dy));
        let (f00, f10, f01, f11) = (f(0, 0), f(1, 0), f(0, 1), f(1, 1));
        let dx = w0.y * (f10 - f00) + w1.y * (f11 - f01);
        let dy = w0.x * (f01 - f00) + w1.x * (f11 - f10);
        let m = self.to_uv.matrix2;
        Vec2::new(
            m.x_axis.x * dx + m.x_axis.y * dy,
            m.y_axis.x * dx + m.y_axis.y * dy,
        ) * res
    }

    /// Mean of the texels (Mitsuba's `mean()`, for sampling weights).
    pub fn mean(&self) -> Rgb {
        let n = self.image.rgb.len().max(1) as f64;
        let s: glam::DVec3 = self
            .image
            .rgb
            .iter()
            .map(|p| Rgb::from(*p).as_dvec3())
            .sum();
        (s / n).as_vec3()
    }
}

#[derive(Clone, Debug)]
pub struct Checkerboard {
    pub color0: Texture,
    pub color1: Texture,
    pub to_uv: Affine2,
}

impl Checkerboard {
    /// True where the colour lookup returns `color0`.
    fn first(&self, uv: Vec2) -> bool {
        let p = self.to_uv.transform_point2(uv);
        let f = p - p.floor();
        (f.x > 0.5) == (f.y > 0.5)
    }

    pub fn eval(&self, uv: Vec2) -> Rgb {
        if self.first(uv) {
            self.color0.eval(uv)
        } else {
            self.color1.eval(uv)
        }
    }

    pub fn eval_1(&self, uv: Vec2) -> f32 {
        if self.first(uv) {
            self.color1.eval_1(uv)
        } else {
            self.color0.eval_1(uv)
        }
    }

    /// [`Checkerboard::eval`] at a shading point (its colours may be read there).
    pub fn eval_at(&self, sp: &super::ShadingPoint) -> Rgb {
        if self.first(sp.uv) {
            self.color0.eval_at(sp)
        } else {
            self.color1.eval_at(sp)
        }
    }

    /// [`Checkerboard::eval_1`] at a shading point.
    pub fn eval_1_at(&self, sp: &super::ShadingPoint) -> f32 {
        if self.first(sp.uv) {
            self.color1.eval_1_at(sp)
        } else {
            self.color0.eval_1_at(sp)
        }
    }

    pub fn mean(&self) -> Rgb {
        (self.color0.mean() + self.color1.mean()) * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: usize, h: usize) -> ImageF32 {
        ImageF32 {
            width: w,
            height: h,
            rgb: (0..w * h).map(|i| [i as f32, 0.0, 1.0]).collect(),
        }
    }

    #[test]
    fn bitmap_texel_centres_and_wraps() {
        let b = Bitmap::new(image(4, 2), WrapMode::Repeat, false, Affine2::IDENTITY);
        // Texel (1, 0) centre, top row at v = 0.
        assert_eq!(b.eval(Vec2::new(1.5 / 4.0, 0.25)).x, 1.0);
        // Between texels 3 and 0 (wrap) in the bottom row.
        let v = b.eval(Vec2::new(0.0, 0.75)).x;
        assert!((v - 0.5 * (7.0 + 4.0)).abs() < 1e-5, "{v}");
        let c = Bitmap::new(image(4, 2), WrapMode::Clamp, false, Affine2::IDENTITY);
        assert!((c.eval(Vec2::new(0.0, 0.75)).x - 4.0).abs() < 1e-5);
        let m = Bitmap::new(image(4, 2), WrapMode::Mirror, true, Affine2::IDENTITY);
        assert_eq!(m.eval(Vec2::new(-0.1, 0.25)).x, 0.0);
        assert_eq!(m.eval(Vec2::new(1.1, 0.25)).x, 3.0);
    }

    #[test]
    fn bitmap_gradient_matches_finite_differences() {
        // A smooth-ish ramp so that the bilinear surface has no kink between the two points.
        let img = ImageF32 {
            width: 8,
            height: 4,
            rgb: (0..32)
                .map(|i| {
                    let (x, y) = ((i % 8) as f32, (i / 8) as f32);
                    [0.1 * x * x + 0.3 * y, 0.05 * x, 0.2 * y * x]
                })
                .collect(),
        };
        let to_uv = Affine2::from_scale_angle_translation(Vec2::new(1.0, 1.0), 0.0, Vec2::ZERO);
        let b = Bitmap::new(img, WrapMode::Clamp, false, to_uv);
        let lum = |uv: Vec2| mi_luminance(b.eval(uv));
        let uv = Vec2::new(0.41, 0.37);
        let h = 1e-3;
        let fd = Vec2::new(
            (lum(uv + Vec2::X * h) - lum(uv - Vec2::X * h)) / (2.0 * h),
            (lum(uv + Vec2::Y * h) - lum(uv - Vec2::Y * h)) / (2.0 * h),
        );
        let g = b.eval_1_grad(uv);
        assert!((g - fd).length() < 1e-2 * fd.length(), "{g} vs {fd}");
        let mut near = b.clone();
        near.nearest = true;
        assert_eq!(near.eval_1_grad(uv), Vec2::ZERO);
    }

    #[test]
    fn checkerboard_colour_and_scalar_lookups_swap() {
        let c = Checkerboard {
            color0: Texture::Constant(Rgb::splat(0.05)),
            color1: Texture::Constant(Rgb::splat(0.3)),
            to_uv: Affine2::from_scale(Vec2::splat(25.0)),
        };
        let uv = Vec2::new(0.1 / 25.0, 0.1 / 25.0);
        assert_eq!(c.eval(uv), Rgb::splat(0.05));
        assert!((c.eval_1(uv) - 0.3).abs() < 1e-5);
        let uv = Vec2::new(0.7 / 25.0, 0.1 / 25.0);
        assert_eq!(c.eval(uv), Rgb::splat(0.3));
        assert!((c.eval_1(uv) - 0.05).abs() < 1e-5);
    }
}
