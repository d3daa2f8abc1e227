//! Integrators: estimate the radiance arriving along a camera ray. `direct` is the path
//! tracer limited to one bounce; both share next-event estimation and MIS.

pub mod aov;
pub mod path;

pub use crate::settings::{Heuristic, IntegratorKind, PathSettings, Strategy};
