//! Sample warps, discrete and piecewise-constant distributions, and MIS heuristics.

pub mod alias;
pub mod bilinear;
pub mod distribution;
pub mod filter;
pub mod mis;
pub mod rng;
pub mod sobol;
pub mod spherical;
pub mod warp;

pub use alias::AliasTable;
pub use bilinear::{Bilinear2D, Cells};
pub use distribution::{Distribution1D, Distribution2D};
pub use mis::{balance_heuristic, power_heuristic};
pub use rng::SampleStream;
pub use sobol::{Sampler, SamplerKind};

/// Largest f32 below 1: samples and remapped uniforms are clamped here so that `[0, 1)` holds.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;
