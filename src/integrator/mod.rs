//! Integrators: estimate the radiance arriving along a camera ray. `direct` is the path
//! tracer limited to one bounce; both share next-event estimation and MIS.

pub mod aov;
pub mod path;

pub use path::{Heuristic, PathSettings, Strategy};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IntegratorKind {
    Direct,
    #[default]
    Path,
}

impl IntegratorKind {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "direct" => Some(IntegratorKind::Direct),
            "path" => Some(IntegratorKind::Path),
            _ => None,
        }
    }
}
