//! Writing images: float EXR with render metadata (`exr` crate) and 8-bit sRGB PNG (`image`
//! crate), both written atomically (temporary file, then rename) so no reader ever sees a
//! truncated file; and reading EXR back (for tests, diffs and merges).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::film::aov::Channel;

pub mod meta;
pub mod preview;

pub use meta::ImageMeta;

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

/// The first layer of an EXR, every channel as flat samples, with its attributes.
pub type FirstLayer =
    exr::image::Image<exr::image::Layer<exr::image::AnyChannels<exr::image::FlatSamples>>>;

/// Reads the first valid layer of an EXR at its largest resolution level (no deep data).
pub fn read_first_layer(path: &Path) -> exr::error::Result<FirstLayer> {
    use exr::prelude::*;
    read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
}

/// The named channels of the first layer of an EXR (for tests and tools reading AOV layers).
pub fn read_exr_channels(path: &Path) -> Result<Vec<Channel>> {
    let image =
        read_first_layer(path).with_context(|| format!("reading EXR {}", path.display()))?;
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
    check_exr_claim(path)?;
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

/// Checks an EXR before its pixels are read: a regular file, whose header's layers (width ×
/// height × channels, as f32, plus the RGB copy) fit in the memory limit. Pixel values are
/// read raw afterwards (references and part files are data: variances may be negative).
pub fn check_exr_claim(path: &Path) -> Result<()> {
    let meta =
        std::fs::metadata(path).with_context(|| format!("cannot open {}", path.display()))?;
    if !meta.is_file() {
        bail!("{} is not a regular file", path.display());
    }
    let headers = exr::meta::MetaData::read_from_file(path, false)
        .with_context(|| format!("reading the EXR header of {}", path.display()))?;
    for h in &headers.headers {
        let px = h.layer_size.width() as u128 * h.layer_size.height() as u128;
        let bytes = px * (h.channels.list.len() as u128 * 4 + 12);
        crate::limits::check_claim(
            &format!(
                "EXR {} ({}×{}, {} channels)",
                path.display(),
                h.layer_size.width(),
                h.layer_size.height(),
                h.channels.list.len()
            ),
            bytes,
        )?;
    }
    Ok(())
}

/// The `Software` text of the PNGs luz writes (how [`check_output`] recognises them).
const PNG_SOFTWARE: &str = concat!("luz ", env!("CARGO_PKG_VERSION"));

/// The files an output path makes: the image, and for `.exr` the `.png` beside it.
pub fn output_files(out: &Path) -> Vec<PathBuf> {
    if is_exr(out) {
        vec![out.to_path_buf(), out.with_extension("png")]
    } else {
        vec![out.to_path_buf()]
    }
}

fn ext_is(p: &Path, e: &str) -> bool {
    p.extension().is_some_and(|x| x.eq_ignore_ascii_case(e))
}

fn is_exr(p: &Path) -> bool {
    ext_is(p, "exr")
}

/// Whether an existing file was written by luz (an EXR with `luz:` metadata or luz's
/// software name, a PNG with luz's `Software` text); such files may be replaced.
pub fn written_by_luz(path: &Path) -> bool {
    if is_exr(path) {
        exr::meta::MetaData::read_from_file(path, false).is_ok_and(|m| {
            m.headers.iter().any(|h| {
                h.own_attributes
                    .other
                    .keys()
                    .any(|k| k.to_string().starts_with("luz:"))
                    || h.own_attributes
                        .software_name
                        .as_ref()
                        .is_some_and(|s| s.to_string().starts_with("luz"))
            })
        })
    } else if path.with_extension("exr").exists() && written_by_luz(&path.with_extension("exr")) {
        // The PNG beside an EXR luz wrote (PNGs from before the Software text have none).
        true
    } else {
        std::fs::File::open(path)
            .ok()
            .and_then(|f| {
                png::Decoder::new(std::io::BufReader::new(f))
                    .read_info()
                    .ok()
            })
            .is_some_and(|r| {
                r.info()
                    .uncompressed_latin1_text
                    .iter()
                    .any(|t| t.keyword == "Software" && t.text.starts_with("luz"))
            })
    }
}

/// Checks an output path before the render: `.exr` or `.png`; not a directory; none of the
/// files it makes is an input of the scene (`inputs`); with `only_replace_luz` (a path from
/// the scene file rather than the command line) an existing file must have been written by
/// luz; and its folder is writable (probed with the temporary file the write will use, which
/// is removed at once).
pub fn check_output(out: &Path, inputs: &[PathBuf]) -> Result<()> {
    check_output_with(out, inputs, false)
}

pub fn check_output_with(out: &Path, inputs: &[PathBuf], only_replace_luz: bool) -> Result<()> {
    let shown = out.display();
    check_not_dir(out, ".exr or .png")?;
    if !(is_exr(out) || ext_is(out, "png")) {
        bail!(
            "output {shown}: luz writes .exr (with a .png beside it) or .png, not this extension"
        );
    }
    let files = output_files(out);
    check_not_input(out, &files, inputs)?;
    for f in files {
        if only_replace_luz && f.exists() && !written_by_luz(&f) {
            bail!(
                "film.output {shown}: {} exists and was not written by luz; luz replaces only its own outputs from a scene's film.output (use -o to choose)",
                f.display()
            );
        }
    }
    check_writable(out)
}

/// Refuses an output path that names a folder; `kinds` lists the files it may name.
pub fn check_not_dir(out: &Path, kinds: &str) -> Result<()> {
    if out.as_os_str().to_string_lossy().ends_with('/') || out.is_dir() {
        bail!(
            "output {} is a directory: name a file ({kinds})",
            out.display()
        );
    }
    Ok(())
}

/// Refuses `files` (what writing `out` makes) when one of them is one of `inputs` (compared
/// by their folders' real paths).
pub fn check_not_input(out: &Path, files: &[PathBuf], inputs: &[PathBuf]) -> Result<()> {
    let canon = |p: &Path| -> PathBuf {
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        match (dir.canonicalize(), p.file_name()) {
            (Ok(d), Some(n)) => d.join(n),
            _ => p.to_path_buf(),
        }
    };
    let ins: Vec<PathBuf> = inputs.iter().map(|p| canon(p.as_path())).collect();
    for f in files {
        if ins.contains(&canon(f)) {
            bail!(
                "output {} would overwrite {}, an input of the scene",
                out.display(),
                f.display()
            );
        }
    }
    Ok(())
}

/// Creates `out`'s folder and checks it is writable (probed with the temporary file the
/// atomic write will use, which is removed at once).
pub fn check_writable(out: &Path) -> Result<()> {
    let shown = out.display();
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("output {shown}: cannot create {}", dir.display()))?;
    }
    let tmp = temp_path(out);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .with_context(|| format!("output {shown} is not writable"))?;
    std::fs::remove_file(&tmp).ok();
    Ok(())
}

pub use preview::linear_to_srgb;

/// 8-bit sRGB PNG of the preview of `img` (see [`preview`]: exposure, tone curve, dither).
pub fn write_png(path: &Path, img: &RgbImage, p: &preview::Preview) -> Result<()> {
    write_rgb8(path, img.width, img.height, preview::srgb8(img, p))
}

/// Writes 8-bit RGB bytes (row-major) as a PNG, atomically, with luz's `Software` text (how
/// [`written_by_luz`] knows the file may be replaced).
pub fn write_rgb8(path: &Path, width: usize, height: usize, buf: Vec<u8>) -> Result<()> {
    if buf.len() != width * height * 3 {
        bail!("image buffer does not match {width}x{height}");
    }
    atomic_write(path, |tmp| {
        let write = || -> Result<()> {
            let file = std::io::BufWriter::new(std::fs::File::create(tmp)?);
            let mut enc = png::Encoder::new(file, width as u32, height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.add_text_chunk("Software".into(), PNG_SOFTWARE.into())?;
            let mut w = enc.write_header()?;
            w.write_image_data(&buf)?;
            w.finish()?;
            Ok(())
        };
        write().with_context(|| format!("writing PNG {}", path.display()))
    })
}
