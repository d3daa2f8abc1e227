//! Walker's alias method with Vose's O(n) construction: O(1) sampling of a discrete
//! distribution, e.g. choosing a light by power.

use crate::sampling::ONE_MINUS_EPSILON;

#[derive(Clone, Copy, Debug)]
struct Bin {
    /// Probability of keeping this bin rather than jumping to `alias`, in [0, 1].
    q: f32,
    alias: u32,
    pmf: f32,
}

/// An alias table over `len()` outcomes. Entries of weight zero are never sampled.
///
/// [`AliasTable::new`] returns `None` when there is nothing to sample (no entries, or all
/// weights zero), so a table that exists always has a valid outcome.
#[derive(Clone, Debug)]
pub struct AliasTable {
    bins: Vec<Bin>,
}

impl AliasTable {
    /// Negative or non-finite weights trip a `debug_assert!` and count as zero in release.
    pub fn new(weights: &[f32]) -> Option<Self> {
        let w: Vec<f64> = weights
            .iter()
            .map(|&w| {
                debug_assert!(
                    w.is_finite() && w >= 0.0,
                    "alias weight must be finite, ≥ 0: {w}"
                );
                if w.is_finite() && w > 0.0 {
                    w as f64
                } else {
                    0.0
                }
            })
            .collect();
        let sum: f64 = w.iter().sum();
        if w.is_empty() || sum <= 0.0 || u32::try_from(w.len()).is_err() {
            return None;
        }
        let n = w.len();
        // Scaled probabilities p·n in f64, so the small/large split suffers little rounding.
        let mut scaled: Vec<f64> = w.iter().map(|&x| x / sum * n as f64).collect();
        let mut bins: Vec<Bin> = w
            .iter()
            .map(|&x| Bin {
                q: 0.0,
                alias: 0,
                pmf: (x / sum) as f32,
            })
            .collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            bins[s].q = scaled[s] as f32;
            bins[s].alias = l as u32;
            // The large entry gives away 1 − p_s of its mass to fill bin s.
            scaled[l] = (scaled[l] + scaled[s]) - 1.0;
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // Leftovers should be exactly 1 and only differ by rounding: they keep their own bin,
        // except a zero-weight leftover (possible only through rounding) which must never be
        // chosen, so it defers entirely to the heaviest entry.
        let heaviest = (0..n).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap_or(0) as u32;
        for i in small.into_iter().chain(large) {
            if w[i] > 0.0 {
                bins[i].q = 1.0;
                bins[i].alias = i as u32;
            } else {
                bins[i].q = 0.0;
                bins[i].alias = heaviest;
            }
        }
        Some(AliasTable { bins })
    }

    /// Number of outcomes (including zero-weight ones).
    #[inline]
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// Always false: an empty or all-zero table is never built (see [`AliasTable::new`]).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// Probability of outcome `i`.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.bins[i].pmf
    }

    /// `(index, pmf(index), u remapped to [0, 1))`: one uniform picks the bin and the coin.
    pub fn sample(&self, u: f32) -> (usize, f32, f32) {
        let n = self.bins.len();
        let scaled = u * n as f32;
        let i = (scaled as usize).min(n - 1);
        let up = (scaled - i as f32).clamp(0.0, ONE_MINUS_EPSILON);
        let b = self.bins[i];
        if up < b.q {
            (i, b.pmf, (up / b.q).min(ONE_MINUS_EPSILON))
        } else {
            let a = b.alias as usize;
            let ur = ((up - b.q) / (1.0 - b.q)).clamp(0.0, ONE_MINUS_EPSILON);
            (a, self.bins[a].pmf, ur)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    #[test]
    fn frequencies_match_pmf_and_zero_weights_are_never_drawn() {
        let w = [0.0, 3.0, 0.0, 1.0, 0.001, 7.5, 0.0, 2.0, 0.0];
        let t = AliasTable::new(&w).expect("nonzero weights");
        assert_eq!(t.len(), w.len());
        let sum: f32 = w.iter().sum();
        let mut counts = vec![0usize; w.len()];
        let mut r = SampleStream::new(5, 0, 0, 0);
        const N: usize = 2_000_000;
        let mut ur_hist = [0usize; 10];
        for _ in 0..N {
            let (i, pmf, ur) = t.sample(r.next_f32());
            assert!(w[i] > 0.0, "zero-weight entry {i} sampled");
            assert_eq!(pmf, t.pmf(i));
            assert!((0.0..1.0).contains(&ur));
            ur_hist[(ur * 10.0) as usize] += 1;
            counts[i] += 1;
        }
        for (i, &c) in counts.iter().enumerate() {
            let p = (w[i] / sum) as f64;
            assert!((t.pmf(i) as f64 - p).abs() < 1e-7);
            let sigma = (N as f64 * p * (1.0 - p)).sqrt();
            assert!(
                (c as f64 - N as f64 * p).abs() <= 5.0 * sigma,
                "entry {i}: {c} vs {p}"
            );
        }
        // The remapped uniform is uniform: each decile within 5σ.
        let (e, s) = (N as f64 / 10.0, (N as f64 * 0.09).sqrt());
        assert!(
            ur_hist.iter().all(|&h| (h as f64 - e).abs() < 5.0 * s),
            "{ur_hist:?}"
        );
    }

    #[test]
    fn zero_weights_unreachable_at_every_u() {
        // Sweep u over every bin boundary neighbourhood too.
        let w = [0.0, 1e-8, 0.0, 1.0, 0.0];
        let t = AliasTable::new(&w).unwrap();
        for k in 0..=100_000 {
            let u = (k as f32 / 100_000.0).min(ONE_MINUS_EPSILON);
            let (i, _, _) = t.sample(u);
            assert!(w[i] > 0.0, "u = {u} drew zero-weight entry {i}");
        }
    }

    #[test]
    fn all_zero_or_empty_input_gives_none() {
        assert!(AliasTable::new(&[]).is_none());
        assert!(AliasTable::new(&[0.0, 0.0, 0.0]).is_none());
        let t = AliasTable::new(&[0.0, 2.0]).unwrap();
        assert!(!t.is_empty());
        assert_eq!(t.sample(0.1).0, 1);
        assert_eq!(t.sample(0.9).0, 1);
    }
}
