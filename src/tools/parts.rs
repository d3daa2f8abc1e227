//! Splitting one render into `N` independent parts, the part files they write, merging them,
//! checkpoints and resume, and the scene hash that ties parts together.
//!
//! **Splits.** `samples`: part `I` of `N` renders every pixel's sample indices
//! `[⌊S·I/N⌋, ⌊S·(I+1)/N⌋)` of the `S` spp. `tiles`: part `I` renders the full-width band of
//! pixel rows `[⌊H·I/N⌋, ⌊H·(I+1)/N⌋)` with all `S` samples. Sampling is driven by per-pixel,
//! per-sample counter-based streams, so every part is exactly the corresponding slice of the
//! single-machine render.
//!
//! **Part file** (format `luz-part-1`): an EXR whose single layer covers the part's pixel
//! window, with channels
//! - `R`, `G`, `B` (f32): the mean, for previews only (merges never read them);
//! - `sum.{R,G,B}.hi` / `.lo` and `sumsq.{R,G,B}.hi` / `.lo` (u32): the upper and lower 32 bits
//!   of the IEEE-754 bit pattern of each f64 sum and sum of squares, so the accumulation is
//!   stored **bit-exactly** (no f32 rounding of sums at all);
//! - `count` (u32): samples per pixel;
//! - with per-sample AOV layers (`film.aovs` has `albedo`, `normal` or `depth`), their f64
//!   sums the same way: `aov.albedo.{R,G,B}`, `aov.normal.{X,Y,Z}` and `aov.depth`, each with
//!   `.hi` / `.lo`, so merges and resumes keep the layers as exact as the beauty pass;
//!
//! and `luz:` text attributes: `format`, `scene_hash` (16 hex digits), `part`, `parts`,
//! `split`, `seed`, `spp` (of the whole render), `sample_start`, `sample_end` (this part's
//! range), `spp_done` (samples done so far: below the range's length in a checkpoint),
//! `width`, `height` (whole image), `window` (`x0,y0,x1,y1`), `nonfinite`, `aovs` (the AOV
//! layers asked for, comma-separated; absent: none), `version`, `hash_version`.
//!
//! **Merge exactness.** `tiles`: each pixel is rendered by exactly one part, and its sums are
//! copied, so the merged sums and image are bit-identical to a single render. `samples`: a
//! pixel's merged f64 sum adds `N` partial sums that each ran sequentially over its range,
//! while the single render runs sequentially over all `S` samples: both are f64 recursive
//! summations of the same `S` values `xᵢ`, so each differs from the exact sum by at most
//! `(S−1)·u·Σ|xᵢ|` (`u = 2⁻⁵³`) and from each other by at most `2(S−1)·2⁻⁵³·Σ|xᵢ|`
//! (radiance is non-negative, so `Σ|xᵢ|` is the sum itself): a relative `≤ S·2⁻⁵²`,
//! ≈ 2⁻⁴² at 1024 spp. The f32 mean image then differs by at most 1 ulp per channel (and is
//! almost always identical). Both bounds are tested in `tests/cluster.rs`.
//!
//! **Resume exactness.** A checkpoint stores the f64 sums bit-exactly and a resumed render
//! continues each pixel's sequential sum with the next sample index, so a resumed render is
//! bit-identical to an uninterrupted one.
//!
//! **Scene hash** (version [`HASH_VERSION`]): 64-bit FNV-1a over the version, the resolved
//! scene (the scene file's every entry after `--set` and CLI overrides and defaults, as the
//! loader read it), the `--light-sampling` options, and the length and bytes of every file the
//! load opened (the loader's record: PLY and OBJ files, `[meshes]` files, MTL files and their
//! textures, textures and environment maps), in the order it opened them. It detects parts
//! rendered from a different scene, different overrides or a changed asset; it is not a
//! cryptographic hash. Paths enter only as written in the scene, so parts may be rendered in
//! different folders as long as the relative layout is the same. Part files carry the version
//! (`luz:hash_version`, 1 when absent): parts and checkpoints of another version are refused.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use glam::DVec3;

use crate::film::Film;
use crate::film::aov::{AovSums, Aovs};
use crate::output::{self, ImageMeta, Metadata, RgbImage};
use crate::render::target::{Target, render_to_target};
use crate::render::{Control, Progress, RenderResult, RenderSettings, render_with};
use crate::scene::{LoadOptions, Scene};
use crate::settings::Core;

pub const FORMAT: &str = "luz-part-1";

/// The version of the scene hash: raised whenever what the hash covers changes. Version 1 (no
/// `luz:hash_version` attribute) hashed the scene TOML and only some referenced files; version
/// 2 printed the resolved scene's choices as strings (`Some("mis")`), version 3 as the typed
/// values they are now (`Some(Mis)`).
pub const HASH_VERSION: u32 = 3;

/// How the work of one render is divided among parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Split {
    /// Disjoint ranges of sample indices, every pixel.
    #[default]
    Samples,
    /// Disjoint bands of pixel rows, all samples.
    Tiles,
}

impl FromStr for Split {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        <Split as clap::ValueEnum>::from_str(s, false).map_err(|_| {
            anyhow!(
                "split mode `{s}` is not one of {}",
                crate::settings::names::<Split>()
            )
        })
    }
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&crate::settings::name(self))
    }
}

/// `I/N`: part `I` (0-based) of `N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PartIndex {
    pub index: u32,
    pub count: u32,
}

impl FromStr for PartIndex {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| anyhow!("part `{s}` is not of the form I/N (e.g. 0/4)"))?;
        let index: u32 = i
            .trim()
            .parse()
            .map_err(|_| anyhow!("part `{s}`: `{i}` is not an index"))?;
        let count: u32 = n
            .trim()
            .parse()
            .map_err(|_| anyhow!("part `{s}`: `{n}` is not a count"))?;
        if count == 0 || index >= count {
            bail!("part `{s}`: the index must be in 0..N (0-based) and N at least 1");
        }
        Ok(PartIndex { index, count })
    }
}

/// Everything recorded about a part besides its pixels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartMeta {
    pub scene_hash: u64,
    pub part: u32,
    pub parts: u32,
    pub split: Split,
    pub seed: u64,
    /// Samples per pixel of the whole render.
    pub spp: u32,
    /// This part's sample range `[sample_start, sample_end)`.
    pub sample_start: u32,
    pub sample_end: u32,
    /// Samples of the range done so far (the range's length once complete).
    pub spp_done: u32,
    /// Whole image.
    pub width: u32,
    pub height: u32,
    /// This part's pixel window `[x0, y0, x1, y1)`.
    pub window: [u32; 4],
    pub nonfinite: u64,
    /// The AOV layers the render writes (set from the scene by [`render_part`]).
    pub aovs: Aovs,
    /// The render core (parts of one render, and a resume, must use the same one: the cores
    /// agree only statistically). Files from before `luz:core` existed are `scalar`.
    pub core: Core,
}

impl PartMeta {
    /// The metadata of part `p` of a render of `spp` samples of a `width`×`height` image,
    /// before any sample is done.
    pub fn plan(
        p: PartIndex,
        split: Split,
        scene_hash: u64,
        seed: u64,
        spp: u32,
        width: u32,
        height: u32,
    ) -> Result<PartMeta> {
        let (i, n) = (p.index as u64, p.count as u64);
        let cut = |total: u32, k: u64| (total as u64 * k / n) as u32;
        let (range, window) = match split {
            Split::Samples => {
                if p.count > spp {
                    bail!(
                        "--split samples into {} parts needs at least {} spp (got {spp})",
                        p.count,
                        p.count
                    );
                }
                ((cut(spp, i), cut(spp, i + 1)), [0, 0, width, height])
            }
            Split::Tiles => {
                if p.count > height {
                    bail!(
                        "--split tiles into {} parts needs at least {} pixel rows (got {height})",
                        p.count,
                        p.count
                    );
                }
                ((0, spp), [0, cut(height, i), width, cut(height, i + 1)])
            }
        };
        Ok(PartMeta {
            scene_hash,
            part: p.index,
            parts: p.count,
            split,
            seed,
            spp,
            sample_start: range.0,
            sample_end: range.1,
            spp_done: 0,
            width,
            height,
            window,
            nonfinite: 0,
            aovs: Aovs::default(),
            core: Core::Scalar,
        })
    }

    pub fn complete(&self) -> bool {
        self.spp_done == self.sample_end - self.sample_start
    }

    fn to_metadata(&self) -> Metadata {
        let mut m = Metadata::new();
        let w = self.window;
        for (k, v) in [
            ("format", FORMAT.to_string()),
            ("scene_hash", format!("{:016x}", self.scene_hash)),
            ("part", self.part.to_string()),
            ("parts", self.parts.to_string()),
            ("split", self.split.to_string()),
            ("seed", self.seed.to_string()),
            ("spp", self.spp.to_string()),
            ("sample_start", self.sample_start.to_string()),
            ("sample_end", self.sample_end.to_string()),
            ("spp_done", self.spp_done.to_string()),
            ("width", self.width.to_string()),
            ("height", self.height.to_string()),
            ("window", format!("{},{},{},{}", w[0], w[1], w[2], w[3])),
            ("nonfinite", self.nonfinite.to_string()),
            ("aovs", self.aovs.names().join(",")),
            ("core", self.core.name().to_string()),
            ("version", env!("CARGO_PKG_VERSION").to_string()),
            ("hash_version", HASH_VERSION.to_string()),
        ] {
            m.insert(k.into(), v);
        }
        m
    }

    fn from_metadata(m: &Metadata) -> Result<PartMeta> {
        let get = |k: &str| {
            m.get(k)
                .map(String::as_str)
                .ok_or_else(|| anyhow!("missing attribute `luz:{k}`"))
        };
        fn num<T: FromStr>(k: &str, v: &str) -> Result<T> {
            v.parse()
                .map_err(|_| anyhow!("attribute `luz:{k}` = `{v}` is not a number"))
        }
        match m.get("format") {
            Some(f) if f == FORMAT => {}
            Some(f) => bail!("part file format `{f}`, this luz reads `{FORMAT}`"),
            None => bail!("not a luz part file (no `luz:format` attribute)"),
        }
        let hash_version: u32 = match m.get("hash_version") {
            Some(v) => num("hash_version", v)?,
            None => 1,
        };
        if hash_version != HASH_VERSION {
            bail!(
                "the part was rendered with scene hash version {hash_version}; this luz computes \
                 version {HASH_VERSION}, so it cannot check that the part belongs to the scene: \
                 render it again"
            );
        }
        let window: Vec<u32> = get("window")?
            .split(',')
            .map(|v| num("window", v))
            .collect::<Result<_>>()?;
        let window: [u32; 4] = window
            .try_into()
            .map_err(|_| anyhow!("attribute `luz:window` needs 4 numbers"))?;
        Ok(PartMeta {
            scene_hash: u64::from_str_radix(get("scene_hash")?, 16)
                .map_err(|_| anyhow!("attribute `luz:scene_hash` is not hexadecimal"))?,
            part: num("part", get("part")?)?,
            parts: num("parts", get("parts")?)?,
            split: get("split")?.parse()?,
            seed: num("seed", get("seed")?)?,
            spp: num("spp", get("spp")?)?,
            sample_start: num("sample_start", get("sample_start")?)?,
            sample_end: num("sample_end", get("sample_end")?)?,
            spp_done: num("spp_done", get("spp_done")?)?,
            width: num("width", get("width")?)?,
            height: num("height", get("height")?)?,
            window,
            nonfinite: num("nonfinite", get("nonfinite")?)?,
            aovs: match m.get("aovs").map(|v| v.trim()).filter(|v| !v.is_empty()) {
                Some(v) => Aovs::parse(&v.split(',').collect::<Vec<_>>())
                    .map_err(|e| anyhow!("attribute `luz:aovs`: {e}"))?,
                None => Aovs::default(),
            },
            core: match m.get("core") {
                Some(v) => <Core as clap::ValueEnum>::from_str(v, false)
                    .map_err(|_| anyhow!("attribute `luz:core` = `{v}` is not a render core"))?,
                None => Core::Scalar,
            },
        })
    }

    /// The fields that must agree between parts of one render, as `(name, value)`.
    fn identity(&self) -> [(&'static str, String); 7] {
        [
            ("scene hash", format!("{:016x}", self.scene_hash)),
            ("seed", self.seed.to_string()),
            ("split mode", self.split.to_string()),
            ("part count N", self.parts.to_string()),
            ("spp", self.spp.to_string()),
            ("resolution", format!("{}x{}", self.width, self.height)),
            ("core", self.core.name().to_string()),
        ]
    }
}

/// A part's metadata and its accumulation (a film of its window's size).
#[derive(Clone, Debug)]
pub struct Part {
    pub meta: PartMeta,
    pub film: Film,
}

const CHANNELS: [&str; 3] = ["R", "G", "B"];

/// Writes a part file atomically (temporary file, then rename).
pub fn write_part(path: &Path, part: &Part) -> Result<()> {
    write_part_with(path, part, &Metadata::new())
}

/// [`write_part`], with `extra` attributes besides the part's own (which win on a shared name:
/// a part's `spp` is the whole render's, its samples done are `spp_done`).
pub fn write_part_with(path: &Path, part: &Part, extra: &Metadata) -> Result<()> {
    use exr::meta::attribute::{AttributeValue, Text};
    use exr::prelude::*;
    let f = &part.film;
    let [x0, y0, x1, y1] = part.meta.window;
    if (f.width, f.height) != (x1 - x0, y1 - y0) {
        bail!("the film does not match the part's window");
    }
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    let image = f.image();
    for (c, name) in CHANNELS.iter().enumerate() {
        channels.push(AnyChannel::new(
            *name,
            FlatSamples::F32(image.iter().map(|p| p[c]).collect()),
        ));
        for (what, data) in [("sum", &f.sum), ("sumsq", &f.sum_sq)] {
            let bits: Vec<u64> = data.iter().map(|v| v[c].to_bits()).collect();
            channels.push(AnyChannel::new(
                format!("{what}.{name}.hi").as_str(),
                FlatSamples::U32(bits.iter().map(|b| (b >> 32) as u32).collect()),
            ));
            channels.push(AnyChannel::new(
                format!("{what}.{name}.lo").as_str(),
                FlatSamples::U32(bits.iter().map(|&b| b as u32).collect()),
            ));
        }
    }
    channels.push(AnyChannel::new("count", FlatSamples::U32(f.count.clone())));
    if let Some(a) = &f.aov {
        for (name, values) in aov_columns(a) {
            push_f64(&mut channels, &name, &values);
        }
    }
    let mut attrs = LayerAttributes::named("luz-part");
    attrs.software_name = Some(Text::from(
        format!("luz {}", env!("CARGO_PKG_VERSION")).as_str(),
    ));
    let mut meta = extra.clone();
    meta.extend(part.meta.to_metadata());
    for (k, v) in meta {
        attrs.other.insert(
            Text::from(format!("luz:{k}").as_str()),
            AttributeValue::Text(Text::from(v.as_str())),
        );
    }
    let layer = Layer::new(
        (f.width as usize, f.height as usize),
        attrs,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels.into()),
    );
    output::atomic_write(path, |tmp| {
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .with_context(|| format!("writing part file {}", path.display()))
    })
}

/// Reads a part file written by [`write_part`].
pub fn read_part(path: &Path) -> Result<Part> {
    use exr::meta::attribute::AttributeValue;
    use exr::prelude::*;
    let ctx = || format!("reading part file {}", path.display());
    crate::output::check_exr_claim(path).with_context(ctx)?;
    let image = crate::output::read_first_layer(path).with_context(ctx)?;
    let layer = &image.layer_data;
    let mut m = Metadata::new();
    for (k, v) in &layer.attributes.other {
        if let (Some(key), AttributeValue::Text(t)) = (k.to_string().strip_prefix("luz:"), v) {
            m.insert(key.to_string(), t.to_string());
        }
    }
    let meta = PartMeta::from_metadata(&m).with_context(ctx)?;
    let [x0, y0, x1, y1] = meta.window;
    let (w, h) = (layer.size.width(), layer.size.height());
    if x0 >= x1 || y0 >= y1 || (w, h) != ((x1 - x0) as usize, (y1 - y0) as usize) {
        return Err(anyhow!(
            "the pixels ({w}×{h}) do not match the window {:?}",
            meta.window
        ))
        .with_context(ctx);
    }
    let channel = |name: &str| -> anyhow::Result<&[u32]> {
        let c = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .ok_or_else(|| anyhow!("missing channel `{name}`"))?;
        match &c.sample_data {
            FlatSamples::U32(v) => Ok(v),
            _ => bail!("channel `{name}` is not u32"),
        }
    };
    let mut film = Film::new(w as u32, h as u32);
    film.count = channel("count").with_context(ctx)?.to_vec();
    for (c, name) in CHANNELS.iter().enumerate() {
        for (what, data) in [("sum", &mut film.sum), ("sumsq", &mut film.sum_sq)] {
            let hi = channel(&format!("{what}.{name}.hi")).with_context(ctx)?;
            let lo = channel(&format!("{what}.{name}.lo")).with_context(ctx)?;
            for (i, v) in data.iter_mut().enumerate() {
                v[c] = f64::from_bits(((hi[i] as u64) << 32) | lo[i] as u64);
            }
        }
    }
    if layer
        .channel_data
        .list
        .iter()
        .any(|c| c.name.to_string() == "aov.depth.hi")
    {
        let mut sums = AovSums::new(film.count.len());
        let names: Vec<String> = aov_columns(&sums).into_iter().map(|c| c.0).collect();
        for (k, name) in names.iter().enumerate() {
            let hi = channel(&format!("{name}.hi")).with_context(ctx)?;
            let lo = channel(&format!("{name}.lo")).with_context(ctx)?;
            for i in 0..sums.depth.len() {
                let v = f64::from_bits(((hi[i] as u64) << 32) | lo[i] as u64);
                match k {
                    0..=2 => sums.albedo[i][k] = v,
                    3..=5 => sums.normal[i][k - 3] = v,
                    _ => sums.depth[i] = v,
                }
            }
        }
        film.aov = Some(sums);
    }
    film.nonfinite = meta.nonfinite;
    Ok(Part { meta, film })
}

const AOV3: [(&str, [&str; 3]); 2] = [("albedo", ["R", "G", "B"]), ("normal", ["X", "Y", "Z"])];

/// The part-file columns of the AOV sums: (channel stem, one f64 per pixel).
fn aov_columns(a: &AovSums) -> Vec<(String, Vec<f64>)> {
    let mut out = Vec::new();
    for (layer, names) in AOV3 {
        let data = if layer == "albedo" {
            &a.albedo
        } else {
            &a.normal
        };
        for (c, n) in names.iter().enumerate() {
            out.push((
                format!("aov.{layer}.{n}"),
                data.iter().map(|v| v[c]).collect(),
            ));
        }
    }
    out.push(("aov.depth".into(), a.depth.clone()));
    out
}

/// Pushes an f64 column as the `.hi` / `.lo` u32 halves of its bit patterns.
fn push_f64(
    channels: &mut Vec<exr::prelude::AnyChannel<exr::prelude::FlatSamples>>,
    name: &str,
    values: &[f64],
) {
    use exr::prelude::*;
    let bits: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
    channels.push(AnyChannel::new(
        format!("{name}.hi").as_str(),
        FlatSamples::U32(bits.iter().map(|b| (b >> 32) as u32).collect()),
    ));
    channels.push(AnyChannel::new(
        format!("{name}.lo").as_str(),
        FlatSamples::U32(bits.iter().map(|&b| b as u32).collect()),
    ));
}

/// Checks that `parts` are the complete set of parts of one render, naming what is wrong.
pub fn validate(parts: &[(PathBuf, Part)]) -> Result<()> {
    let Some((p0, first)) = parts.first() else {
        bail!("no part files to merge");
    };
    let id0 = first.meta.identity();
    for (p, part) in &parts[1..] {
        for ((what, a), (_, b)) in id0.iter().zip(part.meta.identity()) {
            if *a != b {
                bail!(
                    "parts do not belong together: {} has {what} {b} but {} has {what} {a}",
                    p.display(),
                    p0.display()
                );
            }
        }
    }
    let n = first.meta.parts;
    let mut seen: Vec<Option<&Path>> = vec![None; n as usize];
    for (p, part) in parts {
        let i = part.meta.part;
        if i >= n {
            bail!("{} claims part index {i} of {n}", p.display());
        }
        if let Some(other) = seen[i as usize] {
            bail!(
                "duplicate part index {i} of {n}: {} and {}",
                other.display(),
                p.display()
            );
        }
        seen[i as usize] = Some(p);
    }
    let missing: Vec<u32> = (0..n).filter(|&i| seen[i as usize].is_none()).collect();
    if !missing.is_empty() {
        bail!(
            "missing part {} {missing:?} of {n} (got {} of {n} part files)",
            if missing.len() == 1 {
                "index"
            } else {
                "indices"
            },
            parts.len()
        );
    }
    for (p, part) in parts {
        let m = &part.meta;
        let expect = PartMeta::plan(
            PartIndex {
                index: m.part,
                count: n,
            },
            m.split,
            m.scene_hash,
            m.seed,
            m.spp,
            m.width,
            m.height,
        )?;
        if (m.sample_start, m.sample_end, m.window)
            != (expect.sample_start, expect.sample_end, expect.window)
        {
            bail!(
                "{} covers samples [{}, {}) of window {:?}; part {}/{n} should cover [{}, {}) of {:?}",
                p.display(),
                m.sample_start,
                m.sample_end,
                m.window,
                m.part,
                expect.sample_start,
                expect.sample_end,
                expect.window
            );
        }
        if !m.complete() {
            bail!(
                "{} is incomplete (a checkpoint): {} of {} samples done; finish it with \
                 `luz render ... --part {}/{n} --resume {}`",
                p.display(),
                m.spp_done,
                m.sample_end - m.sample_start,
                m.part,
                p.display()
            );
        }
    }
    Ok(())
}

/// Validates and merges parts (in index order) into one part covering the whole render: `0/1`,
/// split `samples`, all samples, the whole image.
pub fn merge(parts: &[(PathBuf, Part)]) -> Result<Part> {
    validate(parts)?;
    let m0 = &parts[0].1.meta;
    let mut order: Vec<&Part> = parts.iter().map(|(_, p)| p).collect();
    order.sort_by_key(|p| p.meta.part);
    let mut film = Film::new(m0.width, m0.height);
    for p in &order {
        film.merge_tile(&p.film, p.meta.window[0], p.meta.window[1]);
    }
    let meta = PartMeta {
        part: 0,
        parts: 1,
        split: Split::Samples,
        sample_start: 0,
        sample_end: m0.spp,
        spp_done: m0.spp,
        window: [0, 0, m0.width, m0.height],
        nonfinite: film.nonfinite,
        ..m0.clone()
    };
    Ok(Part { meta, film })
}

/// The mean image of a film.
pub fn film_image(film: &Film) -> RgbImage {
    RgbImage {
        width: film.width as usize,
        height: film.height as usize,
        pixels: film.image(),
    }
}

/// What to do while a part renders.
pub struct PartJob<'a> {
    pub scene: &'a Scene,
    /// `spp` is the whole render's; `sample_start` and `crop` are set from the part.
    pub settings: RenderSettings,
    pub meta: PartMeta,
    /// Write the accumulation to this file every so many seconds (and at the end).
    pub checkpoint: Option<(f64, PathBuf)>,
    /// A checkpoint of this same part to continue.
    pub resume: Option<Part>,
    /// Stop at a target error (a whole render only: `meta` is part 0/1 and `spp` the
    /// target's ceiling).
    pub target: Option<Target>,
    /// The final image's attributes, which every checkpoint carries too (with its own samples
    /// done, seconds and non-finite count).
    pub image: ImageMeta,
}

/// Renders (the rest of) a part; returns its accumulation and the render's statistics (of
/// this call only). A resumed part is bit-identical to an uninterrupted one.
pub fn render_part(job: PartJob) -> Result<(Part, Option<RenderResult>)> {
    let PartJob {
        scene,
        mut settings,
        meta,
        checkpoint,
        resume,
        target,
        image,
    } = job;
    let extra = |spp: u32, seconds: f64, nonfinite: u64| {
        ImageMeta {
            spp,
            seconds: Some(seconds),
            nonfinite,
            ..image.clone()
        }
        .metadata()
    };
    if target.is_some() && meta.parts != 1 {
        bail!(
            "a target-error stop cannot be split into parts: an exact merge needs fixed sample ranges"
        );
    }
    let mut meta = meta;
    meta.aovs = scene.aovs;
    let [x0, y0, x1, y1] = meta.window;
    let (start_film, mut meta) = match resume {
        Some(r) => {
            for ((what, a), (_, b)) in meta.identity().iter().zip(r.meta.identity()) {
                if *a != b {
                    bail!("cannot resume: the checkpoint has {what} {b}, this render {a}");
                }
            }
            if (
                r.meta.part,
                r.meta.sample_start,
                r.meta.sample_end,
                r.meta.window,
            ) != (meta.part, meta.sample_start, meta.sample_end, meta.window)
            {
                bail!(
                    "cannot resume: the checkpoint is part {}/{} (samples [{}, {}), window {:?}), \
                     this render part {}/{} (samples [{}, {}), window {:?})",
                    r.meta.part,
                    r.meta.parts,
                    r.meta.sample_start,
                    r.meta.sample_end,
                    r.meta.window,
                    meta.part,
                    meta.parts,
                    meta.sample_start,
                    meta.sample_end,
                    meta.window
                );
            }
            (r.film, r.meta)
        }
        None => (Film::new(x1 - x0, y1 - y0), meta),
    };
    let range = meta.sample_end - meta.sample_start;
    let done0 = meta.spp_done;
    let nonfinite0 = meta.nonfinite;
    if done0 >= range {
        meta.spp_done = range;
        if let Some((_, path)) = &checkpoint {
            let part = Part {
                meta: meta.clone(),
                film: start_film.clone(),
            };
            write_part_with(path, &part, &extra(range, 0.0, meta.nonfinite))?;
        }
        return Ok((
            Part {
                meta,
                film: start_film,
            },
            None,
        ));
    }
    settings.sample_start = meta.sample_start + done0;
    settings.spp = range - done0;
    settings.crop = Some(meta.window);
    let mut last = Instant::now();
    let mut error = None;
    let mut on_pass = |total: u32, p: &Progress| {
        let Some((every, path)) = &checkpoint else {
            return Control::Continue;
        };
        if last.elapsed().as_secs_f64() < *every || total >= range {
            return Control::Continue;
        }
        let film = p.film();
        let snapshot = Part {
            meta: PartMeta {
                spp_done: total,
                nonfinite: nonfinite0 + film.nonfinite,
                ..meta.clone()
            },
            film,
        };
        let m = &snapshot.meta;
        if let Err(e) = write_part_with(path, &snapshot, &extra(total, p.seconds, m.nonfinite)) {
            error = Some(e);
            return Control::Stop;
        }
        last = Instant::now();
        Control::Continue
    };
    let initial = (done0 > 0).then_some(&start_film);
    let result = match &target {
        Some(t) => {
            settings.sample_start = meta.sample_start;
            render_to_target(
                scene,
                &settings,
                t,
                initial.map(|f| (f, done0)),
                &mut on_pass,
            )?
            .result
        }
        None => render_with(scene, &settings, initial, &mut |p| {
            on_pass(done0 + p.spp_done, p)
        })?,
    };
    if let Some(e) = error {
        return Err(e.context("writing a checkpoint"));
    }
    let mut film = result.film.clone();
    film.nonfinite += nonfinite0;
    meta.spp_done = done0 + result.spp;
    meta.nonfinite = film.nonfinite;
    let part = Part { meta, film };
    if let Some((_, path)) = &checkpoint {
        let m = &part.meta;
        write_part_with(path, &part, &extra(m.spp_done, result.seconds, m.nonfinite))?;
    }
    Ok((part, Some(result)))
}

/// FNV-1a, 64 bits.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, data: &[u8]) {
        for &b in data {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// A length-prefixed field, so concatenations cannot collide by shifting bytes.
    fn field(&mut self, data: &[u8]) {
        self.bytes(&(data.len() as u64).to_le_bytes());
        self.bytes(data);
    }
}

/// The scene hash of a loaded scene (see the module docs): `opts` are the options it was
/// loaded with.
pub fn scene_hash(scene: &Scene, opts: &LoadOptions) -> u64 {
    let mut h = Fnv::new();
    h.field(format!("luz scene hash {HASH_VERSION}").as_bytes());
    h.field(scene.resolved.as_bytes());
    for ls in &opts.light_sampling {
        h.field(ls.to_string().as_bytes());
    }
    for f in &scene.files {
        match std::fs::read(f) {
            Ok(bytes) => h.field(&bytes),
            Err(_) => h.field(b"<missing>"),
        }
    }
    h.0
}

/// How two images differ: the largest absolute difference and the largest distance in f32
/// ulps over all channels, and the number of differing channel values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    pub max_abs: f64,
    pub max_ulps: u64,
    pub differing: usize,
}

fn ulps(a: f32, b: f32) -> u64 {
    if a.to_bits() == b.to_bits() || a == b {
        return 0;
    }
    if a.is_nan() || b.is_nan() {
        return u64::MAX;
    }
    let ordered = |x: f32| {
        let bits = x.to_bits();
        if bits & 0x8000_0000 != 0 {
            -((bits & 0x7fff_ffff) as i64)
        } else {
            bits as i64
        }
    };
    ordered(a).abs_diff(ordered(b))
}

pub fn compare(a: &RgbImage, b: &RgbImage) -> Result<Comparison> {
    if (a.width, a.height) != (b.width, b.height) {
        bail!(
            "images differ in size: {}×{} and {}×{}",
            a.width,
            a.height,
            b.width,
            b.height
        );
    }
    let mut c = Comparison {
        max_abs: 0.0,
        max_ulps: 0,
        differing: 0,
    };
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for k in 0..3 {
            let u = ulps(pa[k], pb[k]);
            if u > 0 {
                c.differing += 1;
                c.max_ulps = c.max_ulps.max(u);
                c.max_abs = c.max_abs.max((pa[k] as f64 - pb[k] as f64).abs());
            }
        }
    }
    Ok(c)
}

/// The bound on `|merged − single|` of one f64 sum channel in `samples` mode (module docs):
/// `2(S−1)·2⁻⁵³·Σ|xᵢ|`, with `Σ|xᵢ|` taken from `single` (non-negative samples).
pub fn samples_merge_bound(single: DVec3, samples: u32) -> DVec3 {
    let s = samples.max(1) as f64;
    single.abs() * (2.0 * (s - 1.0) * f64::EPSILON / 2.0) * (1.0 + 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_of_another_hash_version_are_refused_naming_both() {
        let p = PartIndex { index: 0, count: 1 };
        let meta = PartMeta::plan(p, Split::Samples, 7, 0, 4, 8, 8).unwrap();
        let mut m = meta.to_metadata();
        assert_eq!(PartMeta::from_metadata(&m).unwrap(), meta);
        m.remove("hash_version");
        let this = format!("version {HASH_VERSION}");
        let err = PartMeta::from_metadata(&m).unwrap_err().to_string();
        assert!(err.contains("version 1") && err.contains(&this), "{err}");
        m.insert("hash_version".into(), "99".into());
        let err = PartMeta::from_metadata(&m).unwrap_err().to_string();
        assert!(err.contains("version 99") && err.contains(&this), "{err}");
    }
}
