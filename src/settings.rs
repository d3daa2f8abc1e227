//! The render settings a scene's `[render]` table and the command line choose, as typed
//! values: one enum per single-valued choice, each deriving serde (the scene file, `luz
//! convert`) and [`clap::ValueEnum`] (the flags and their `--help`), so that one list of names
//! serves both and neither keeps its own. The loader ([`crate::scene`]) reads them and the
//! integrator ([`crate::integrator`]) runs them; this module depends on neither.

use clap::ValueEnum;
use serde::{Deserialize, Serialize};

use crate::geometry::RayOffset;
use crate::sampling::{SamplerKind, balance_heuristic, power_heuristic};

/// `render.integrator`, `--integrator`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// The path tracer stopped after one bounce.
    Direct,
    /// Unidirectional path tracing.
    #[default]
    Path,
}

/// `render.strategy`, `--strategy`: which estimators find the light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// Next-event estimation only.
    Light,
    /// BSDF sampling only.
    Bsdf,
    /// Both, weighted by multiple importance sampling.
    #[default]
    Mis,
}

/// `--core`: how the render loop advances paths. Both run the same per-path arithmetic
/// (`integrator::path::PathState`); they trace rays differently, so their images agree
/// statistically, not bit for bit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Core {
    /// One path at a time, one Embree query per ray.
    #[default]
    Scalar,
    /// Paths of 4×2-pixel blocks advance together, bounce by bounce, their rays traced as
    /// 8-wide Embree packets (scenes with AOV layers fall back to `scalar`).
    Batched,
}

impl Core {
    pub fn name(self) -> &'static str {
        match self {
            Core::Scalar => "scalar",
            Core::Batched => "batched",
        }
    }
}

/// `render.heuristic`, `--heuristic`: the MIS weight.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Heuristic {
    #[default]
    Power,
    Balance,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSettings {
    pub strategy: Strategy,
    pub heuristic: Heuristic,
    /// Maximum number of bounces (1 = direct lighting only).
    pub max_depth: u32,
    /// Bounces before Russian roulette may end a path.
    pub rr_depth: u32,
    /// How rays leave surfaces.
    pub offset: RayOffset,
    /// Which uniform numbers the samples use (`render.sampler`).
    pub sampler: SamplerKind,
}

impl Default for PathSettings {
    fn default() -> Self {
        PathSettings {
            strategy: Strategy::Mis,
            heuristic: Heuristic::Power,
            max_depth: 8,
            rr_depth: 3,
            offset: RayOffset::default(),
            sampler: SamplerKind::default(),
        }
    }
}

impl PathSettings {
    /// The MIS weight of the estimator with density `pdf_a` against the one with `pdf_b`.
    pub fn weight(&self, pdf_a: f32, pdf_b: f32) -> f32 {
        match self.heuristic {
            Heuristic::Power => power_heuristic(1, pdf_a, 1, pdf_b),
            Heuristic::Balance => balance_heuristic(1, pdf_a, 1, pdf_b),
        }
    }
}

/// A choice's name as the scene file and the command line spell it.
pub fn name<T: ValueEnum>(v: &T) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

/// Every name of a choice, quoted and comma-separated (for error messages).
pub fn names<T: ValueEnum>() -> String {
    T::value_variants()
        .iter()
        .map(|v| format!("`{}`", name(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The `T` of the same name as `v` (one light type's own strategy named by a choice that
/// spans every light type), or an error listing `T`'s names.
pub fn narrow<S: ValueEnum, T: ValueEnum>(v: &S) -> anyhow::Result<T> {
    let n = name(v);
    T::from_str(&n, false).map_err(|_| anyhow::anyhow!("`{n}` is not one of {}", names::<T>()))
}
