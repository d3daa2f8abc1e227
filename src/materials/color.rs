//! Colour values in a scene file ([`ColorDesc`]): the forms a reflectance, weight or emission
//! is written in, how each is read (a clear refusal naming the forms), and the texture each
//! becomes.

use std::path::Path;

use anyhow::Result;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{Texture, mesh_attribute, textures};
use crate::scene::{LoadCtx, SceneImage, TexelRange};

/// Where a colour comes from in the scene file: an RGB triple (or one number, a grey), an
/// image file on the shape's UVs (`{ texture = "file" }`, relative to the scene file), one of
/// Mitsuba's textures on Mitsuba's UVs (`{ bitmap = "file", … }`,
/// `{ checkerboard = [c0, c1], … }`, see [`textures`]), or a mesh attribute
/// (`{ mesh_attribute = "vertex_color", scale = 1 }`, see [`mesh_attribute`]).
#[derive(Debug, PartialEq, Serialize, Clone)]
#[serde(untagged)]
pub enum ColorDesc {
    Rgb([f32; 3]),
    Texture { texture: String },
    Bitmap(textures::BitmapDesc),
    Checkerboard(textures::CheckerboardDesc),
    MeshAttribute(mesh_attribute::MeshAttributeDesc),
}

/// The forms a colour value is written in: a number is a grey.
const COLOR_FORMS: &str = "a number, [r, g, b], { texture = \"file\" }, { bitmap = \"file\", … }, { checkerboard = [c0, c1], … } or { mesh_attribute = \"name\", … }";

impl<'de> Deserialize<'de> for ColorDesc {
    /// By the value's shape, so that a mistake is named with the accepted forms (serde's
    /// untagged enums say only that no variant matched).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error;
        let v = toml::Value::deserialize(d)?;
        let number = |v: &toml::Value| match v {
            toml::Value::Float(f) => Some(*f as f32),
            toml::Value::Integer(i) => Some(*i as f32),
            _ => None,
        };
        let table_key = |k: &str| v.as_table().is_some_and(|t| t.contains_key(k));
        let parsed = if let Some(g) = number(&v) {
            Ok(ColorDesc::Rgb([g; 3]))
        } else if let Some(a) = v.as_array() {
            match a.iter().map(number).collect::<Option<Vec<f32>>>() {
                Some(c) if c.len() == 3 => Ok(ColorDesc::Rgb([c[0], c[1], c[2]])),
                _ => Err(format!("an RGB colour is 3 numbers, got {v}")),
            }
        } else if table_key("texture") {
            #[derive(Deserialize)]
            #[serde(deny_unknown_fields)]
            struct File {
                texture: String,
            }
            File::deserialize(v.clone())
                .map(|f| ColorDesc::Texture { texture: f.texture })
                .map_err(|e| e.to_string())
        } else if table_key("bitmap") {
            textures::BitmapDesc::deserialize(v.clone())
                .map(ColorDesc::Bitmap)
                .map_err(|e| e.to_string())
        } else if table_key("checkerboard") {
            textures::CheckerboardDesc::deserialize(v.clone())
                .map(ColorDesc::Checkerboard)
                .map_err(|e| e.to_string())
        } else if table_key("mesh_attribute") {
            mesh_attribute::MeshAttributeDesc::deserialize(v.clone())
                .map(ColorDesc::MeshAttribute)
                .map_err(|e| e.to_string())
        } else {
            Err(format!("expected a colour ({COLOR_FORMS}), got {v}"))
        };
        parsed.map_err(D::Error::custom)
    }
}

impl ColorDesc {
    /// The image files it names.
    pub fn images(&self) -> Vec<&str> {
        match self {
            ColorDesc::Rgb(_) | ColorDesc::MeshAttribute(_) => Vec::new(),
            ColorDesc::Texture { texture } => vec![texture],
            ColorDesc::Bitmap(b) => vec![&b.bitmap],
            ColorDesc::Checkerboard(c) => {
                let mut v = c.checkerboard.0.images();
                v.extend(c.checkerboard.1.images());
                v
            }
        }
    }

    /// The texture of a reflectance, its image opened through `cx`: an RGB triple must be in
    /// [0, 1] per channel (`field` names it in the refusal); an image's texels are clamped to
    /// [0, 1] with a warning when it is read.
    pub fn reflectance(&self, field: &str, cx: &LoadCtx) -> Result<Texture> {
        crate::scene::checks::reflectance(field, self)?;
        self.texture(cx)
    }

    /// The texture of a value that is not a reflectance (a microfacet α, a checkerboard's
    /// colours, which may be either): an RGB triple as written (the caller checks it), an
    /// image as [`image_texture`] reads it. (A value read by a scalar lookup is built by
    /// [`ColorDesc::scalar_texture`].)
    pub fn texture(&self, cx: &LoadCtx) -> Result<Texture> {
        match self {
            ColorDesc::Rgb(c) => Ok(Texture::Constant(Vec3::from(*c))),
            ColorDesc::Texture { texture } => image_texture(cx, &cx.resolve(texture)),
            ColorDesc::Bitmap(b) => b.texture(cx),
            ColorDesc::Checkerboard(c) => c.texture(cx),
            ColorDesc::MeshAttribute(a) => a.texture(cx),
        }
    }
}

impl ColorDesc {
    /// [`ColorDesc::texture`] for a value read by scalar lookups (`eval_1`: a roughness, an
    /// opacity, a blend weight), so that the mesh attributes it reads are checked as scalars.
    pub fn scalar_texture(&self, cx: &LoadCtx) -> Result<Texture> {
        cx.scalar_lookups(|| self.texture(cx))
    }
}

/// The reflectance image at `path` as a texture (8-bit formats decoded from sRGB), read whole
/// at load ([`LoadCtx::scene_texture`]: a broken file is an error, bad texels are clamped).
pub fn image_texture(cx: &LoadCtx, path: &Path) -> Result<Texture> {
    let srgb = is_srgb_encoded(path);
    Ok(match cx.scene_texture(path, TexelRange::Reflectance)? {
        SceneImage::Oiio(image) => Texture::Image { image, srgb },
        SceneImage::Memory(image) => Texture::InMemory { image, srgb },
    })
}

/// 8-bit image formats store sRGB-encoded values; float formats store linear ones.
pub(crate) fn is_srgb_encoded(path: &Path) -> bool {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    matches!(ext.as_str(), "png" | "jpg" | "jpeg" | "bmp" | "tga" | "gif")
}

pub(crate) fn default_reflectance() -> ColorDesc {
    ColorDesc::Rgb([0.5, 0.5, 0.5])
}
