//! Integrators: estimate the radiance arriving along a camera ray. `direct` is the path
//! tracer limited to one bounce; both share next-event estimation and MIS. [`path`] holds the
//! per-path arithmetic and the scalar loop, [`batched`] the packet loop of the batched core.

pub mod aov;
pub mod batched;
pub mod path;

pub use crate::settings::{Core, Heuristic, IntegratorKind, PathSettings, Strategy};
