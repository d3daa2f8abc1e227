//! The command-line flags that set scene fields (`--integrator`, `--strategy`, …, `--aov`):
//! a typed patch of the parsed scene, applied after `--set`, so that the resolved scene stays
//! the one source of truth (and what the scene hash covers).

use super::schema::SceneFile;
use crate::accel::embree::BuildQuality;
use crate::lights::selection::Selection;
use crate::sampling::SamplerKind;
use crate::settings::{Heuristic, IntegratorKind, Strategy};

/// Each field, when set, replaces the scene's `[render]` or `[film]` field of the same name.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ScenePatch {
    pub integrator: Option<IntegratorKind>,
    pub strategy: Option<Strategy>,
    pub heuristic: Option<Heuristic>,
    pub max_depth: Option<u32>,
    pub rr_depth: Option<u32>,
    pub light_selection: Option<Selection>,
    pub sampler: Option<SamplerKind>,
    pub bvh_quality: Option<BuildQuality>,
    /// `true` sets `render.bvh_compact`; `false` leaves the scene's.
    pub bvh_compact: bool,
    pub bvh_robust: Option<bool>,
    /// `film.aovs`, when not empty.
    pub aovs: Vec<String>,
}

impl ScenePatch {
    pub fn is_empty(&self) -> bool {
        *self == ScenePatch::default()
    }

    /// The flags, as `--flag` names (for the error of a scene format that takes none).
    pub const FLAGS: &'static str = "--integrator, --strategy, --heuristic, --max-depth, --rr-depth, --light-selection, --sampler, --bvh-quality, --bvh-compact, --bvh-robust, --aov";

    pub fn apply(&self, file: &mut SceneFile) {
        let r = &mut file.render;
        set(&mut r.integrator, self.integrator);
        set(&mut r.strategy, self.strategy);
        set(&mut r.heuristic, self.heuristic);
        set(&mut r.max_depth, self.max_depth);
        set(&mut r.rr_depth, self.rr_depth);
        set(&mut r.light_selection, self.light_selection);
        set(&mut r.sampler, self.sampler);
        set(&mut r.bvh_quality, self.bvh_quality);
        if self.bvh_compact {
            r.bvh_compact = Some(true);
        }
        set(&mut r.bvh_robust, self.bvh_robust);
        if !self.aovs.is_empty() {
            file.film.aovs = self.aovs.iter().map(|a| a.trim().to_string()).collect();
        }
    }
}

fn set<T: Copy>(field: &mut Option<T>, value: Option<T>) {
    if value.is_some() {
        *field = value;
    }
}
