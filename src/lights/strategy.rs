//! `--light-sampling SELECTOR=STRATEGY`: a light's name or type, and a sampling strategy of
//! any light type ([`LightStrategy`]), which the light narrows to its own enum
//! ([`crate::settings::narrow`]) when it is built.

use std::fmt;
use std::str::FromStr;

use clap::ValueEnum;
use serde::{Deserialize, Serialize};

use crate::settings::{name, names};

/// Every light type's sampling strategies in one list: what `--light-sampling` and an
/// emitter's `sampling` (shared by sphere and mesh lights) accept before the light narrows
/// it to the ones it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum LightStrategy {
    /// Sphere: uniform over the subtended cone.
    SolidAngle,
    /// Sphere, mesh, disk, cylinder: uniform over the area.
    Area,
    /// Mesh: uniform in solid angle.
    Spherical,
    /// Line: uniform in length; constant, envmap: uniform over the sphere.
    Uniform,
    /// Constant, envmap: cosine-weighted about the normal.
    Cosine,
    /// Line: uniform in the subtended angle.
    Angle,
    /// Envmap: `product` (the default).
    Importance,
    /// Envmap: the piecewise-bilinear warp of L sin θ.
    Warp,
    /// Envmap: the warp of the MIS-compensated luminance.
    Compensated,
    /// Envmap: the warp (compensated under MIS) times the receiver's cosine.
    Product,
    /// Envmap: the piecewise-constant table of per-cell maxima.
    Table,
}

/// One `--light-sampling` entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LightSampling {
    /// A light's name, or a light type (every light of that type).
    pub selector: String,
    pub strategy: LightStrategy,
}

impl FromStr for LightSampling {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let Some((selector, strategy)) = s.split_once('=') else {
            return Err(format!("`{s}` is not of the form SELECTOR=STRATEGY"));
        };
        let strategy = LightStrategy::from_str(strategy, false).map_err(|_| {
            format!(
                "`{strategy}` is not a light sampling strategy: one of {}",
                names::<LightStrategy>()
            )
        })?;
        Ok(LightSampling {
            selector: selector.to_string(),
            strategy,
        })
    }
}

impl fmt::Display for LightSampling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.selector, name(&self.strategy))
    }
}
