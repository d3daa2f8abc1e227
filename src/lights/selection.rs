//! Choosing one light among many for next-event estimation: `uniform` (every light equally),
//! `power` (an alias table on each light's power Φ), `bvh` (a light BVH: by a bound of each
//! light's contribution at the shading point, [`super::bvh`]) or `oracle` (for tests and
//! benchmarks: by an estimate of each light's unoccluded contribution, every light evaluated
//! at every shading point). The probability of the choice is part of every pdf the
//! integrator uses, for sampling and for MIS weights alike.

use clap::ValueEnum;
use glam::Vec2;
use serde::{Deserialize, Serialize};

use super::bvh::LightBvh;
use super::{Light, LightSampleContext};
use crate::sampling::AliasTable;

/// `render.light_selection`, `--light-selection`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// Every light equally.
    Uniform,
    /// By each light's power Φ.
    #[default]
    Power,
    /// A light BVH: by a bound of each light's contribution at the shading point.
    Bvh,
    /// Tests and benchmarks: every light evaluated at every shading point.
    Oracle,
}

impl Selection {
    pub fn name(self) -> &'static str {
        match self {
            Selection::Uniform => "uniform",
            Selection::Power => "power",
            Selection::Bvh => "bvh",
            Selection::Oracle => "oracle",
        }
    }
    /// The choice does not depend on the shading point.
    pub fn is_context_free(self) -> bool {
        matches!(self, Selection::Uniform | Selection::Power)
    }
}

#[derive(Clone, Debug)]
pub struct LightSelector {
    count: usize,
    /// `None` with uniform selection, or when no light has power (then nothing is sampled).
    alias: Option<AliasTable>,
    selection: Selection,
    /// The tree, with `bvh` selection.
    bvh: Option<LightBvh>,
    /// Each light's power (the oracle's floor weighs a light with power > 0 only).
    powers: Vec<f32>,
}

/// From this many lights with bounds (all but env maps, constant and directional lights) the
/// default selection is `bvh`; below it, `power`. Measured (README, "Light selection"): the
/// BVH wins on every scene of three or more such lights that was tried, and on two of the
/// three two-light scenes (`point_far_sphere`, `lights/textured`). On the third,
/// `stiff/degenerate` (direct lighting, four triangles), it gains nothing and its traversal
/// costs 7 % a sample.
pub const BVH_DEFAULT_MIN_LIGHTS: usize = 2;

/// The default selection for a scene's lights: `bvh` from [`BVH_DEFAULT_MIN_LIGHTS`] bounded
/// lights, or from one beside an unbounded light; else `power` (with one bounded light alone
/// the BVH would only add its traversal).
///
/// Beside an environment, `power` judges the environment by its flux through the scene's
/// whole bounding sphere and starves the bounded light: a spot under a dim sky
/// (tests/mitsuba_cameras/test_emitter_spot_path.xml) got p = 0.041 and 21× the relMSE of
/// `bvh` (1024 spp, K = 8, `luz converge`), which gives the tree and each unbounded light
/// equal shares, as pbrt-v4's does.
pub fn default_for(lights: &[Light]) -> Selection {
    let bounded = lights.iter().filter(|l| l.bounds().is_some()).count();
    let unbounded = lights.len() - bounded;
    if bounded >= BVH_DEFAULT_MIN_LIGHTS || (bounded >= 1 && unbounded >= 1) {
        Selection::Bvh
    } else {
        Selection::Power
    }
}

/// The oracle's floor: every light with power gets at least this share of the largest
/// estimate, so that no light that can contribute has probability 0.
const ORACLE_FLOOR: f64 = 1e-3;

impl LightSelector {
    /// `powers[i]` is light i's Φ; lights with zero power are never chosen by `power`.
    pub fn new(powers: &[f32], selection: Selection) -> Self {
        debug_assert!(powers.iter().all(|p| p.is_finite() && *p >= 0.0));
        // The context-dependent selections keep the power table for `pmf(i)`.
        let selection = if selection.is_context_free() {
            selection
        } else {
            Selection::Power
        };
        let alias = match selection {
            Selection::Uniform => None,
            _ => AliasTable::new(powers),
        };
        let count = match (selection, &alias) {
            (Selection::Power, None) => 0,
            _ => powers.len(),
        };
        LightSelector {
            count,
            alias,
            selection,
            bvh: None,
            powers: powers.to_vec(),
        }
    }

    /// Any selection for `lights` (`powers[i]` = light i's Φ): the BVH is built here.
    pub fn for_lights(lights: &[Light], powers: &[f32], selection: Selection) -> Self {
        if selection.is_context_free() {
            return Self::new(powers, selection);
        }
        let mut s = Self::new(powers, Selection::Power);
        match selection {
            Selection::Uniform | Selection::Power => {}
            Selection::Bvh => {
                // A light without power (a black env map) is never chosen, as by `power`:
                // zero-power bounds keep it out of the tree and out of the lights beside it.
                let none = super::LightBounds::omni(glam::Vec3::ZERO, glam::Vec3::ZERO, 0.0);
                let bounds: Vec<_> = lights
                    .iter()
                    .zip(powers)
                    .map(|(l, &p)| if p > 0.0 { l.bounds() } else { Some(none) })
                    .collect();
                s.bvh = Some(LightBvh::new(&bounds));
            }
            Selection::Oracle => {}
        }
        s.selection = selection;
        s.count = lights.len();
        s
    }

    pub fn selection(&self) -> Selection {
        self.selection
    }

    /// Nodes of the light BVH (0 without one).
    pub fn bvh_nodes(&self) -> usize {
        self.bvh.as_ref().map_or(0, |b| b.node_count())
    }

    /// Picks a light for shading point `ctx`: (index, probability).
    pub fn sample_at(
        &self,
        lights: &[Light],
        ctx: &LightSampleContext,
        u: f32,
    ) -> Option<(usize, f32)> {
        match (self.selection, &self.bvh) {
            (Selection::Bvh, Some(b)) => b.sample(ctx, u),
            (Selection::Oracle, _) => self.oracle_sample(lights, ctx, u),
            _ => self.sample(u).map(|(i, p, _)| (i, p)),
        }
    }

    /// Probability that [`Self::sample_at`] at `ctx` picks light `i`.
    pub fn pmf_at(&self, lights: &[Light], ctx: &LightSampleContext, i: usize) -> f32 {
        match (self.selection, &self.bvh) {
            (Selection::Bvh, Some(b)) => b.pmf(ctx, i),
            (Selection::Oracle, _) => {
                let w = self.oracle_weights(lights, ctx);
                let total: f64 = w.iter().sum();
                if total > 0.0 && i < w.len() {
                    (w[i] / total) as f32
                } else {
                    0.0
                }
            }
            _ => self.pmf(i),
        }
    }

    /// The oracle's weights: each light's unoccluded contribution at `ctx`, estimated from 16
    /// stratified samples of its own sampler (1 for a delta light, exact), times |cos| at the
    /// receiver; floored at [`ORACLE_FLOOR`] × the largest for lights with power.
    fn oracle_weights(&self, lights: &[Light], ctx: &LightSampleContext) -> Vec<f64> {
        let n = if ctx.n == glam::Vec3::ZERO {
            glam::Vec3::ZERO
        } else {
            ctx.n.normalize()
        };
        let est: Vec<f64> = lights
            .iter()
            .map(|l| {
                let m = if l.kind().is_delta() { 1 } else { 4 };
                let mut sum = 0.0f64;
                for k in 0..m * m {
                    let u = Vec2::new(
                        ((k % m) as f32 + 0.5) / m as f32,
                        ((k / m) as f32 + 0.5) / m as f32,
                    );
                    if let Some(s) = l.sample_li(ctx, u)
                        && s.pdf > 0.0
                    {
                        let cos = if n == glam::Vec3::ZERO {
                            1.0
                        } else {
                            n.dot(s.wi).abs()
                        };
                        let y = crate::geometry::luminance(s.radiance) as f64;
                        sum += y * cos as f64 / s.pdf as f64;
                    }
                }
                let e = sum / (m * m) as f64;
                if e.is_finite() { e } else { 0.0 }
            })
            .collect();
        let max = est.iter().cloned().fold(0.0, f64::max);
        est.iter()
            .zip(&self.powers)
            .map(|(&e, &p)| {
                if p > 0.0 {
                    e.max(ORACLE_FLOOR * max)
                } else {
                    0.0
                }
            })
            .collect()
    }

    fn oracle_sample(
        &self,
        lights: &[Light],
        ctx: &LightSampleContext,
        u: f32,
    ) -> Option<(usize, f32)> {
        let w = self.oracle_weights(lights, ctx);
        let total: f64 = w.iter().sum();
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        let target = u as f64 * total;
        let mut acc = 0.0;
        let last = w.iter().rposition(|&x| x > 0.0)?;
        for (i, &x) in w.iter().enumerate() {
            acc += x;
            if x > 0.0 && (target < acc || i == last) {
                return Some((i, (x / total) as f32));
            }
        }
        None
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Picks a light: (index, probability, `u` remapped to [0, 1) for reuse).
    pub fn sample(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.count == 0 {
            return None;
        }
        match (&self.alias, self.selection) {
            (Some(a), _) => Some(a.sample(u)),
            (None, _) => {
                let x = u * self.count as f32;
                let i = (x as usize).min(self.count - 1);
                Some((
                    i,
                    1.0 / self.count as f32,
                    (x - i as f32).clamp(0.0, crate::sampling::ONE_MINUS_EPSILON),
                ))
            }
        }
    }

    /// Probability that `sample` picks light `i`.
    pub fn pmf(&self, i: usize) -> f32 {
        if self.count == 0 || i >= self.count {
            return 0.0;
        }
        match &self.alias {
            Some(a) => a.pmf(i),
            None => 1.0 / self.count as f32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frequencies_match_pmf_for_both_strategies() {
        let powers = [1.0, 0.0, 3.0, 6.0];
        for sel in [Selection::Uniform, Selection::Power] {
            let s = LightSelector::new(&powers, sel);
            let n = 200_000;
            let mut counts = [0usize; 4];
            for k in 0..n {
                let (i, p, _) = s.sample((k as f32 + 0.5) / n as f32).unwrap();
                assert_eq!(p, s.pmf(i));
                counts[i] += 1;
            }
            let total: f32 = (0..4).map(|i| s.pmf(i)).sum();
            assert!((total - 1.0).abs() < 1e-6);
            for (i, &c) in counts.iter().enumerate() {
                let f = c as f32 / n as f32;
                assert!(
                    (f - s.pmf(i)).abs() < 1e-3,
                    "{sel:?} light {i}: {f} vs {}",
                    s.pmf(i)
                );
            }
        }
        assert_eq!(LightSelector::new(&powers, Selection::Power).pmf(1), 0.0);
    }

    #[test]
    fn no_powered_light_selects_nothing() {
        let s = LightSelector::new(&[0.0, 0.0], Selection::Power);
        assert!(s.is_empty() && s.sample(0.3).is_none());
        assert!(
            LightSelector::new(&[], Selection::Uniform)
                .sample(0.3)
                .is_none()
        );
    }
}
