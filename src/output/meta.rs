//! [`ImageMeta`]: the `luz:` attributes of every image luz writes — a render, a reference, a
//! merge — and of the checkpoints on the way to it, built in one place so that they agree.

use std::path::PathBuf;

use super::Metadata;
use crate::sampling::SamplerKind;

#[derive(Clone, Debug, Default)]
pub struct ImageMeta {
    /// Samples per pixel done.
    pub spp: u32,
    /// Render time, when the image was rendered by this process.
    pub seconds: Option<f64>,
    pub seed: u64,
    pub sampler: Option<SamplerKind>,
    /// The scene file, when known (a merge knows only the hash).
    pub scene: Option<PathBuf>,
    pub scene_hash: Option<u64>,
    pub merged_parts: Option<usize>,
    /// Non-finite sample contributions dropped as zero.
    pub nonfinite: u64,
    /// Further attributes: how a reference was made, a target-error stop.
    pub extra: Metadata,
}

impl ImageMeta {
    pub fn metadata(&self) -> Metadata {
        let mut m = self.extra.clone();
        let mut put = |k: &str, v: String| {
            m.insert(k.to_string(), v);
        };
        put("spp", self.spp.to_string());
        if let Some(s) = self.seconds {
            put("seconds", format!("{s:.6}"));
        }
        put("seed", self.seed.to_string());
        if let Some(s) = self.sampler {
            put("sampler", s.name().to_string());
        }
        put("version", env!("CARGO_PKG_VERSION").to_string());
        if let Some(s) = &self.scene {
            put("scene", s.display().to_string());
        }
        if let Some(h) = self.scene_hash {
            put("scene_hash", format!("{h:016x}"));
        }
        if let Some(n) = self.merged_parts {
            put("merged_parts", n.to_string());
        }
        put("nonfinite_samples", self.nonfinite.to_string());
        m
    }
}
