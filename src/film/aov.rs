//! AOV layers (arbitrary output variables): which are asked for, their per-pixel sums, and
//! the layers written as named EXR channels beside the beauty pass.
//!
//! | layer | EXR channels | value |
//! |---|---|---|
//! | `albedo` | `albedo.R/G/B` | reflectance of the first non-specular surface, through perfectly specular chains (tinted by them), in [0, 1] |
//! | `normal` | `normal.X/Y/Z` | world-space shading normal there, facing the arriving ray (the average of unit normals: shorter than 1 at edges) |
//! | `depth` | `depth.Z` | camera distance to the first surface the camera ray hits |
//! | `variance` | `variance.R/G/B` | variance of the pixel mean, `s²/n` (from the beauty pass's sums) |
//! | `samples` | `samples` | samples in the pixel |
//!
//! A sample whose path leaves the scene before reaching a non-specular surface adds 0 to
//! `albedo` and `normal`; a camera ray that hits nothing adds 0 to `depth` (as Mitsuba's
//! `depth` AOV does): the layers never hold infinities. The convention for `albedo` and
//! `normal` is Intel Open Image Denoise's, so the layers feed it directly.
//!
//! `albedo`, `normal` and `depth` are averaged over the beauty pass's own samples, in the same
//! order into f64 sums, so they keep its determinism contract. They are recorded only when one
//! of them is asked for; `variance` and `samples` come from the film alone.

use anyhow::{Result, bail};
use glam::DVec3;

use crate::integrator::aov::AovSample;

/// The layer names, in the order they are written.
pub const NAMES: [&str; 5] = ["albedo", "normal", "depth", "variance", "samples"];

/// Which AOV layers a render writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Aovs {
    pub albedo: bool,
    pub normal: bool,
    pub depth: bool,
    pub variance: bool,
    pub samples: bool,
}

impl Aovs {
    /// Parses layer names (`film.aovs` or `--aov`), naming a wrong one.
    pub fn parse<S: AsRef<str>>(names: &[S]) -> Result<Aovs> {
        let mut a = Aovs::default();
        for name in names {
            let name = name.as_ref().trim();
            let flag = match name {
                "albedo" => &mut a.albedo,
                "normal" => &mut a.normal,
                "depth" => &mut a.depth,
                "variance" => &mut a.variance,
                "samples" => &mut a.samples,
                _ => bail!("unknown AOV layer `{name}` (known: {})", NAMES.join(", ")),
            };
            *flag = true;
        }
        Ok(a)
    }

    fn flags(&self) -> [bool; 5] {
        [
            self.albedo,
            self.normal,
            self.depth,
            self.variance,
            self.samples,
        ]
    }

    /// The layers asked for, in write order.
    pub fn names(&self) -> Vec<&'static str> {
        NAMES
            .iter()
            .zip(self.flags())
            .filter(|(_, on)| *on)
            .map(|(n, _)| *n)
            .collect()
    }

    pub fn is_empty(&self) -> bool {
        !self.flags().contains(&true)
    }

    /// Whether each sample must record its first-hit data (albedo, normal or depth).
    pub fn per_sample(&self) -> bool {
        self.albedo || self.normal || self.depth
    }
}

/// Per-pixel f64 sums of the per-sample layers (all three kept when any is asked for).
#[derive(Clone, Debug, PartialEq)]
pub struct AovSums {
    pub albedo: Vec<DVec3>,
    pub normal: Vec<DVec3>,
    pub depth: Vec<f64>,
}

impl AovSums {
    pub fn new(n: usize) -> Self {
        AovSums {
            albedo: vec![DVec3::ZERO; n],
            normal: vec![DVec3::ZERO; n],
            depth: vec![0.0; n],
        }
    }

    /// Adds one sample's record; a non-finite value counts as 0 (as the beauty pass does).
    #[inline]
    pub fn add(&mut self, idx: usize, s: &AovSample) {
        let finite = |v: DVec3| if v.is_finite() { v } else { DVec3::ZERO };
        self.albedo[idx] += finite(s.albedo.as_dvec3());
        self.normal[idx] += finite(s.normal.as_dvec3());
        let d = s.depth as f64;
        self.depth[idx] += if d.is_finite() { d } else { 0.0 };
    }

    /// `self[dst] = other[src]`.
    pub fn copy_pixel(&mut self, dst: usize, other: &AovSums, src: usize) {
        self.albedo[dst] = other.albedo[src];
        self.normal[dst] = other.normal[src];
        self.depth[dst] = other.depth[src];
    }

    /// `self[dst] += other[src]`.
    pub fn add_pixel(&mut self, dst: usize, other: &AovSums, src: usize) {
        self.albedo[dst] += other.albedo[src];
        self.normal[dst] += other.normal[src];
        self.depth[dst] += other.depth[src];
    }
}

/// One named float channel of an output image, row-major from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub name: String,
    pub data: Vec<f32>,
}

/// The EXR channels of the layers `aovs` asks for, from `film` (per-sample layers need its
/// sums: an error if it has none).
pub fn channels(film: &super::Film, aovs: Aovs) -> Result<Vec<Channel>> {
    let n = film.count.len();
    let inv = |i: usize| 1.0 / film.count[i].max(1) as f64;
    let mut out = Vec::new();
    let mut push3 = |layer: &str, names: [&str; 3], f: &dyn Fn(usize) -> DVec3| {
        let vals: Vec<DVec3> = (0..n).map(f).collect();
        for (c, cn) in names.iter().enumerate() {
            out.push(Channel {
                name: format!("{layer}.{cn}"),
                data: vals.iter().map(|v| v[c] as f32).collect(),
            });
        }
    };
    if aovs.per_sample() && film.aov.is_none() {
        bail!("the film has no albedo/normal/depth sums (it was rendered without those layers)");
    }
    if let Some(s) = &film.aov {
        if aovs.albedo {
            push3("albedo", ["R", "G", "B"], &|i| s.albedo[i] * inv(i));
        }
        if aovs.normal {
            push3("normal", ["X", "Y", "Z"], &|i| s.normal[i] * inv(i));
        }
    }
    if aovs.variance {
        push3("variance", ["R", "G", "B"], &|i| film.variance(i) * inv(i));
    }
    if let (true, Some(s)) = (aovs.depth, &film.aov) {
        out.push(Channel {
            name: "depth.Z".into(),
            data: (0..n).map(|i| (s.depth[i] * inv(i)) as f32).collect(),
        });
    }
    if aovs.samples {
        out.push(Channel {
            name: "samples".into(),
            data: film.count.iter().map(|&c| c as f32).collect(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_names_and_reject_unknown() {
        let a = Aovs::parse(&["depth", "albedo"]).unwrap();
        assert_eq!(a.names(), ["albedo", "depth"]);
        assert!(a.per_sample());
        let v = Aovs::parse(&["variance", "samples"]).unwrap();
        assert!(!v.per_sample() && !v.is_empty());
        let e = Aovs::parse(&["albedo", "nromal"]).unwrap_err().to_string();
        assert!(e.contains("nromal") && e.contains("normal"), "{e}");
        assert!(Aovs::parse::<&str>(&[]).unwrap().is_empty());
    }
}
