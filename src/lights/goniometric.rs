//! Goniometric light (pbrt-v4's `goniometric`): a point emitter whose intensity by direction
//! comes from an image, as a luminaire's measured goniometric diagram does.
//!
//! Parameters (scene file):
//! - `position = [x, y, z]` (after `world`, within the coordinate range)
//! - `file = "diagram.exr"`: a square image over the sphere of directions in the equal-area
//!   octahedral parametrisation (Clarberg; pbrt-v4's `EqualAreaSphereToSquare`), whose centre
//!   is the light's up axis (+y of its frame) and whose corners are its down axis; values are
//!   linear and multiply `intensity` per RGB channel (a grey image scales it)
//! - `intensity = [r, g, b]` (W/sr, default `[1, 1, 1]`) and `scale = 1.0` multiply the image
//!   (both ≥ 0)
//! - `transform = [...]`: rotation steps from the light's frame to the world (only rotations)
//!
//! ```toml
//! [[lights]]
//! type = "goniometric"
//! position = [0.0, 1.9, 0.0]
//! file = "textures/diagram.exr"
//! intensity = [5.0, 5.0, 5.0]
//! ```
//!
//! I(ω) = scale · intensity · image(nearest texel of the square point of ω), in the light's
//! frame; incident radiance at distance d is the delta-weighted I(ω)/d² (ω from the light to
//! the receiver). A delta light: pdf 1 and the delta flag, `pdf_li` 0. Every texel covers the
//! same solid angle 4π/(w·h), so the power is exactly Φ = 4π · scale · intensity · (mean texel).
//! Non-finite or negative texels are set to 0 when the image is read (with a warning).

use std::f32::consts::{FRAC_2_PI, PI};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use glam::{Mat3, Mat4, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::{BuildLight, Light, LightSample, LightSampleContext, SceneSphere};
use super::{LightKind, LightSource};
use crate::geometry::Rgb;
use crate::image::{ImageF32, read_image_rgb};
use crate::scene::schema::TransformOp;
use crate::scene::{LoadCtx, checks, transform};

/// A `[[lights]]` entry of `type = "goniometric"` (parameters above).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Desc {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub position: [f32; 3],
    pub file: String,
    #[serde(default = "default_intensity")]
    pub intensity: [f32; 3],
    #[serde(default = "default_scale")]
    pub scale: f32,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub transform: Vec<TransformOp>,
}

fn default_intensity() -> [f32; 3] {
    [1.0; 3]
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

    fn build(&self, cx: &LoadCtx, _name: &str) -> Result<Light> {
        let world_rotation = cx.world.to_scale_rotation_translation().1;
        let m = Mat4::from_quat(world_rotation) * transform::compose(&self.transform);
        let (scale_part, rotation, _) = m.to_scale_rotation_translation();
        if (scale_part - Vec3::ONE).abs().max_element() > 1e-4 {
            bail!("a goniometric light's transform may only rotate");
        }
        checks::emission("intensity", &self.intensity)?;
        checks::non_negative("scale", self.scale)?;
        transform::check(&self.transform, "transform")?;
        let position = cx.world.transform_point3(Vec3::from(self.position));
        checks::point("position", position)?;
        let path = cx.open(&self.file);
        let mut image = read_image_rgb(&path).context("goniometric diagram")?;
        if image.width != image.height || image.width == 0 {
            bail!(
                "goniometric diagram {}: the image must be square (equal-area octahedral map), got {}×{}",
                path.display(),
                image.width,
                image.height
            );
        }
        let report = crate::image::sanitize_texels(&mut image);
        if let Some(w) = crate::image::bad_texel_warning(&path.display().to_string(), &report) {
            eprintln!("{w}");
        }
        Ok(Light::Goniometric(GoniometricLight::new(
            position,
            Mat3::from_quat(rotation),
            Vec3::from(self.intensity) * self.scale,
            Arc::new(image),
        )))
    }
}

#[derive(Clone, Debug)]
pub struct GoniometricLight {
    pub position: Vec3,
    /// World from the light's frame (a rotation).
    pub to_world: Mat3,
    /// `scale · intensity`.
    pub intensity: Rgb,
    pub image: Arc<ImageF32>,
    mean: Rgb,
}

impl GoniometricLight {
    pub fn new(position: Vec3, to_world: Mat3, intensity: Rgb, image: Arc<ImageF32>) -> Self {
        debug_assert!(position.is_finite() && intensity.is_finite());
        let sum = image
            .rgb
            .iter()
            .fold(glam::DVec3::ZERO, |s, t| s + Vec3::from(*t).as_dvec3());
        let mean = (sum / image.rgb.len().max(1) as f64).as_vec3();
        GoniometricLight {
            position,
            to_world,
            intensity,
            image,
            mean,
        }
    }

    /// Intensity (W/sr) emitted in the unit world direction `w`.
    pub fn i(&self, w: Vec3) -> Rgb {
        let l = self.to_world.transpose() * w;
        // The map's pole axis is the light's up (+y).
        let uv = equal_area_sphere_to_square(Vec3::new(l.x, l.z, l.y));
        let n = self.image.width;
        let px = ((uv.x * n as f32) as usize).min(n - 1);
        let py = ((uv.y * n as f32) as usize).min(n - 1);
        self.intensity * Vec3::from(self.image.rgb[py * n + px])
    }
}

impl LightSource for GoniometricLight {
    const TYPE_NAME: &'static str = "goniometric";
    const KIND: LightKind = LightKind::DeltaPosition;

    fn sample_li(&self, ctx: &LightSampleContext, _u: Vec2) -> Option<LightSample> {
        LightSample::from_point_emitter(ctx.p, self.position, |w| self.i(w))
    }

    fn phi(&self, _sphere: &SceneSphere) -> Rgb {
        4.0 * PI * self.intensity * self.mean
    }

    fn bounds(&self) -> Option<super::LightBounds> {
        let phi = crate::geometry::luminance(4.0 * PI * self.intensity * self.mean);
        Some(super::LightBounds::omni(self.position, self.position, phi))
    }
}

/// Clarberg's equal-area map of the unit sphere onto [0, 1]²: the upper hemisphere (z ≥ 0)
/// fills the inner diamond, the lower one the four corners; equal areas on the sphere map to
/// equal areas in the square.
pub fn equal_area_sphere_to_square(d: Vec3) -> Vec2 {
    let (x, y, z) = (d.x.abs(), d.y.abs(), d.z.abs());
    let r = (1.0 - z).max(0.0).sqrt();
    let (a, b) = (x.max(y), x.min(y));
    let t = if a == 0.0 { 0.0 } else { b / a };
    let mut phi = t.atan() * FRAC_2_PI;
    if x < y {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if d.z < 0.0 {
        std::mem::swap(&mut u, &mut v);
        u = 1.0 - u;
        v = 1.0 - v;
    }
    let u = u.copysign(d.x);
    let v = v.copysign(d.y);
    Vec2::new((u + 1.0) * 0.5, (v + 1.0) * 0.5)
}

/// The inverse of [`equal_area_sphere_to_square`].
pub fn equal_area_square_to_sphere(p: Vec2) -> Vec3 {
    let (u, v) = (2.0 * p.x - 1.0, 2.0 * p.y - 1.0);
    let (up, vp) = (u.abs(), v.abs());
    let sd = 1.0 - (up + vp);
    let d = sd.abs();
    let r = 1.0 - d;
    let phi = if r == 0.0 { 1.0 } else { (vp - up) / r + 1.0 } * PI / 4.0;
    let z = (1.0 - r * r).copysign(sd);
    let cos_phi = phi.cos().copysign(u);
    let sin_phi = phi.sin().copysign(v);
    let s = r * (2.0 - r * r).max(0.0).sqrt();
    Vec3::new(cos_phi * s, sin_phi * s, z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(image: ImageF32) -> GoniometricLight {
        GoniometricLight::new(Vec3::ZERO, Mat3::IDENTITY, Rgb::splat(2.0), Arc::new(image))
    }

    #[test]
    fn the_equal_area_map_round_trips() {
        for i in 0..64 {
            for j in 0..64 {
                let p = Vec2::new((i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 64.0);
                let q = equal_area_sphere_to_square(equal_area_square_to_sphere(p));
                assert!((p - q).abs().max_element() < 1e-4, "{p} -> {q}");
            }
        }
    }

    #[test]
    fn a_constant_image_is_a_point_light() {
        let img = ImageF32 {
            width: 4,
            height: 4,
            rgb: vec![[0.5; 3]; 16],
        };
        let l = light(img);
        let ctx = LightSampleContext {
            p: Vec3::new(0.0, -2.0, 0.0),
            n: Vec3::Y,
        };
        let s = l.sample_li(&ctx, Vec2::ZERO).unwrap();
        // I = 2 · 0.5 = 1 W/sr at d = 2: E-radiance 1/4.
        assert!((s.radiance - Vec3::splat(0.25)).abs().max_element() < 1e-7);
        assert!(s.delta && s.pdf == 1.0 && s.wi == Vec3::Y);
        assert_eq!(l.pdf_li(&ctx, s.wi, None), 0.0);
        assert!(
            (l.phi(&SceneSphere {
                center: Vec3::ZERO,
                radius: 1.0
            }) - Vec3::splat(4.0 * PI))
            .abs()
            .max_element()
                < 1e-5
        );
    }

    #[test]
    fn a_two_valued_image_lights_up_and_down_differently() {
        // The inner diamond (|u−½| + |v−½| < ½) is the upper hemisphere (+y of the light).
        let n = 8;
        let rgb = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f32 + 0.5, (k / n) as f32 + 0.5);
                let inner = (x / n as f32 - 0.5).abs() + (y / n as f32 - 0.5).abs() < 0.5;
                if inner { [3.0; 3] } else { [1.0; 3] }
            })
            .collect();
        let l = light(ImageF32 {
            width: n,
            height: n,
            rgb,
        });
        let at = |p: Vec3| {
            let ctx = LightSampleContext { p, n: Vec3::ZERO };
            l.sample_li(&ctx, Vec2::ZERO).unwrap().radiance
        };
        // Above the light at d = 2: I = 2·3 = 6 → 1.5; below at d = 1: I = 2·1 → 2.
        assert!(
            (at(Vec3::new(0.1, 2.0, 0.3).normalize() * 2.0) - Vec3::splat(1.5))
                .abs()
                .max_element()
                < 1e-6
        );
        assert!(
            (at(Vec3::new(0.2, -1.0, -0.1).normalize()) - Vec3::splat(2.0))
                .abs()
                .max_element()
                < 1e-6
        );
        // Each texel covers 4π/64 sr; 24 texel centres lie strictly inside the diamond (value 3),
        // 40 on or outside it (value 1): Φ = 4π · 2 · (3·24 + 40)/64 = 14π.
        let phi = l.phi(&SceneSphere {
            center: Vec3::ZERO,
            radius: 1.0,
        });
        assert!(
            (phi - Vec3::splat(14.0 * PI)).abs().max_element() < 1e-4,
            "{phi}"
        );
    }

    #[test]
    fn rotating_the_light_rotates_its_diagram() {
        let n = 8;
        let rgb = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f32 + 0.5, (k / n) as f32 + 0.5);
                let inner = (x / n as f32 - 0.5).abs() + (y / n as f32 - 0.5).abs() < 0.5;
                if inner { [1.0; 3] } else { [0.0; 3] }
            })
            .collect();
        let down = Mat3::from_rotation_x(PI); // the light's up now points down
        let l = GoniometricLight::new(
            Vec3::ZERO,
            down,
            Rgb::ONE,
            Arc::new(ImageF32 {
                width: n,
                height: n,
                rgb,
            }),
        );
        assert_eq!(l.i(Vec3::Y), Vec3::ZERO);
        assert_eq!(l.i(-Vec3::Y), Vec3::ONE);
    }

    #[test]
    fn a_scene_file_entry_builds_the_light_and_records_its_image() {
        let dir = std::env::temp_dir().join(format!("luz-gonio-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // 2×2 texels of 0.4 (a float format: no sRGB decoding).
        std::fs::write(dir.join("d.pfm"), pfm(2, 0.4)).unwrap();
        std::fs::write(
            dir.join("s.toml"),
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nresolution = [4, 4]\n\
             [[lights]]\ntype = \"goniometric\"\nposition = [0, 1, 0]\nfile = \"d.pfm\"\n\
             intensity = [2, 2, 2]\nscale = 0.5\n",
        )
        .unwrap();
        let scene = crate::scene::Scene::load(&dir.join("s.toml"), &Default::default()).unwrap();
        assert_eq!(scene.files, [dir.join("d.pfm")]);
        let Light::Goniometric(l) = &scene.lights[0] else {
            panic!("{:?}", scene.lights[0]);
        };
        assert_eq!(scene.lights[0].type_name(), "goniometric");
        let ctx = LightSampleContext {
            p: Vec3::new(0.0, -1.0, 0.0),
            n: Vec3::Y,
        };
        let s = l.sample_li(&ctx, Vec2::ZERO).unwrap();
        // I = 0.5 · 2 · 0.4 = 0.4 W/sr at d = 2.
        assert!(
            (s.radiance - Vec3::splat(0.1)).abs().max_element() < 1e-6,
            "{}",
            s.radiance
        );
        let bad = dir.join("bad.toml");
        std::fs::write(
            &bad,
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\n\
             [[lights]]\ntype = \"goniometric\"\nposition = [0, 1, 0]\nfile = \"d.pfm\"\n\
             transform = [{ scale = 2 }]\n",
        )
        .unwrap();
        let err = format!(
            "{:#}",
            crate::scene::Scene::load(&bad, &Default::default())
                .err()
                .unwrap()
        );
        assert!(
            err.contains("lights[0]: a goniometric light's transform may only rotate"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A grey `n`×`n` PFM (little-endian, RGB) of value `v`.
    fn pfm(n: usize, v: f32) -> Vec<u8> {
        let mut b = format!("PF\n{n} {n}\n-1.0\n").into_bytes();
        for _ in 0..n * n * 3 {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }
}
