//! Writing images: float EXR with render metadata (`exr` crate) and 8-bit sRGB PNG (`image`
//! crate), both written atomically (temporary file, then rename) so no reader ever sees a
//! truncated file; and reading EXR back (for tests, diffs and merges).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::film::aov::Channel;

pub mod preview;

/// An RGB float image, row-major from the top row.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 3]>,
}

/// Metadata stored as text attributes `luz:<key>` in the EXR header.
pub type Metadata = BTreeMap<String, String>;

fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".{}.tmp", std::process::id()));
    path.with_file_name(name)
}

/// Writes `write` into a temporary sibling of `path`, then renames it into place.
pub fn atomic_write(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let tmp = temp_path(path);
    let result = write(&tmp);
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming into {}", path.display()))
}

pub fn write_exr(path: &Path, img: &RgbImage, meta: &Metadata) -> Result<()> {
    use exr::meta::attribute::{AttributeValue, Text};
    use exr::prelude::*;
    atomic_write(path, |tmp| {
        let mut attrs = LayerAttributes::named("rgb");
        attrs.software_name = Some(Text::from(
            format!("luz {}", env!("CARGO_PKG_VERSION")).as_str(),
        ));
        for (k, v) in meta {
            attrs.other.insert(
                Text::from(format!("luz:{k}").as_str()),
                AttributeValue::Text(Text::from(v.as_str())),
            );
        }
        let w = img.width;
        let layer = Layer::new(
            (img.width, img.height),
            attrs,
            Encoding::SMALL_LOSSLESS,
            SpecificChannels::rgb(|p: Vec2<usize>| {
                let [r, g, b] = img.pixels[p.y() * w + p.x()];
                (r, g, b)
            }),
        );
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .with_context(|| format!("writing EXR {}", path.display()))
    })
}

/// An EXR of the beauty pass `img` (`R`, `G`, `B`) plus the named float channels `extra` (AOV
/// layers such as `albedo.R`) in one layer; the same as [`write_exr`] when `extra` is empty.
pub fn write_exr_layers(
    path: &Path,
    img: &RgbImage,
    extra: &[Channel],
    meta: &Metadata,
) -> Result<()> {
    use exr::meta::attribute::{AttributeValue, Text};
    use exr::prelude::*;
    if extra.is_empty() {
        return write_exr(path, img, meta);
    }
    let n = img.width * img.height;
    if let Some(c) = extra.iter().find(|c| c.data.len() != n) {
        bail!(
            "channel `{}` has {} values for {n} pixels",
            c.name,
            c.data.len()
        );
    }
    atomic_write(path, |tmp| {
        let mut attrs = LayerAttributes {
            software_name: Some(Text::from(
                format!("luz {}", env!("CARGO_PKG_VERSION")).as_str(),
            )),
            ..Default::default()
        };
        for (k, v) in meta {
            attrs.other.insert(
                Text::from(format!("luz:{k}").as_str()),
                AttributeValue::Text(Text::from(v.as_str())),
            );
        }
        let mut channels: Vec<AnyChannel<FlatSamples>> = ["R", "G", "B"]
            .iter()
            .enumerate()
            .map(|(c, name)| {
                AnyChannel::new(
                    *name,
                    FlatSamples::F32(img.pixels.iter().map(|p| p[c]).collect()),
                )
            })
            .collect();
        for c in extra {
            channels.push(AnyChannel::new(
                c.name.as_str(),
                FlatSamples::F32(c.data.clone()),
            ));
        }
        let layer = Layer::new(
            (img.width, img.height),
            attrs,
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(channels.into()),
        );
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .with_context(|| format!("writing EXR {}", path.display()))
    })
}

/// The named channels of the first layer of an EXR (for tests and tools reading AOV layers).
pub fn read_exr_channels(path: &Path) -> Result<Vec<Channel>> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .with_context(|| format!("reading EXR {}", path.display()))?;
    Ok(image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| Channel {
            name: c.name.to_string(),
            data: c.sample_data.values_as_f32().collect(),
        })
        .collect())
}

/// Reads the first RGB(A) layer of an EXR and its `luz:` metadata.
pub fn read_exr(path: &Path) -> Result<(RgbImage, Metadata)> {
    use exr::meta::attribute::AttributeValue;
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res: Vec2<usize>, _| RgbImage {
            width: res.width(),
            height: res.height(),
            pixels: vec![[0.0; 3]; res.width() * res.height()],
        },
        |img: &mut RgbImage, p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width;
            img.pixels[p.y() * w + p.x()] = [r, g, b];
        },
    )
    .with_context(|| format!("reading EXR {}", path.display()))?;
    let mut meta = Metadata::new();
    for (k, v) in &image.layer_data.attributes.other {
        if let (Some(key), AttributeValue::Text(t)) = (k.to_string().strip_prefix("luz:"), v) {
            meta.insert(key.to_string(), t.to_string());
        }
    }
    Ok((image.layer_data.channel_data.pixels, meta))
}

pub use preview::linear_to_srgb;

/// 8-bit sRGB PNG of the preview of `img` (see [`preview`]: exposure, tone curve, dither).
pub fn write_png(path: &Path, img: &RgbImage, p: &preview::Preview) -> Result<()> {
    write_rgb8(path, img.width, img.height, preview::srgb8(img, p))
}

/// Writes 8-bit RGB bytes (row-major) as a PNG, atomically.
pub fn write_rgb8(path: &Path, width: usize, height: usize, buf: Vec<u8>) -> Result<()> {
    let Some(png) = image::RgbImage::from_raw(width as u32, height as u32, buf) else {
        bail!("image buffer does not match {width}x{height}");
    };
    atomic_write(path, |tmp| {
        png.save_with_format(tmp, image::ImageFormat::Png)
            .with_context(|| format!("writing PNG {}", path.display()))
    })
}
