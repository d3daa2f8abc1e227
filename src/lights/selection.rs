//! Choosing one light among many for next-event estimation: `uniform` (every light equally)
//! or `power` (an alias table on each light's power Φ). The probability of the choice is part
//! of every pdf the integrator uses, for sampling and for MIS weights alike.

use crate::sampling::AliasTable;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Selection {
    Uniform,
    #[default]
    Power,
}

impl Selection {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "uniform" => Some(Selection::Uniform),
            "power" => Some(Selection::Power),
            _ => None,
        }
    }
}

#[derive(Clone, Debug)]
pub struct LightSelector {
    count: usize,
    /// `None` with uniform selection, or when no light has power (then nothing is sampled).
    alias: Option<AliasTable>,
    selection: Selection,
}

impl LightSelector {
    /// `powers[i]` is light i's Φ; lights with zero power are never chosen by `power`.
    pub fn new(powers: &[f32], selection: Selection) -> Self {
        debug_assert!(powers.iter().all(|p| p.is_finite() && *p >= 0.0));
        let alias = match selection {
            Selection::Power => AliasTable::new(powers),
            Selection::Uniform => None,
        };
        let count = match (selection, &alias) {
            (Selection::Power, None) => 0,
            _ => powers.len(),
        };
        LightSelector {
            count,
            alias,
            selection,
        }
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
