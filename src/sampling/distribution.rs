//! Piecewise-constant 1-D and 2-D distributions (PBRT3 §13.3.1, §13.6.7): sampling by CDF
//! inversion, with densities that equal what the samplers draw.

use crate::sampling::ONE_MINUS_EPSILON;
use glam::Vec2;

/// Weights are clamped to finite, non-negative values: a NaN or negative texel in an
/// environment map must not poison the CDF in release builds.
#[inline]
fn sanitize(w: f32) -> f32 {
    debug_assert!(
        w.is_finite() && w >= 0.0,
        "distribution weight must be finite and ≥ 0: {w}"
    );
    if w.is_finite() && w > 0.0 { w } else { 0.0 }
}

/// A piecewise-constant density on [0, 1) with `count()` equal-width buckets.
///
/// If every weight is zero, `integral()` is 0 and sampling falls back to uniform (pdf 1, pmf
/// 1/n) so no NaN escapes; callers that must not sample such a distribution check `integral()`.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    func: Vec<f32>,
    /// n + 1 entries, `cdf[0] = 0`, `cdf[n] = 1`; accumulated in f64, stored in f32.
    cdf: Vec<f32>,
    /// ∫₀¹ f = Σ f / n.
    func_int: f32,
    /// 1 / Σ f (or 0 when the sum is 0): the pmf of bucket i is f[i] · inv_sum.
    inv_sum: f64,
    /// Guide table (Chen & Wu's cutpoint method): `guide[j]` = [`Self::find_slow`] of j/n.
    /// A search for u starts at `guide[⌊u·n⌋]` and steps forward: O(1) expected steps, and the
    /// same bucket as the binary search (so the same samples).
    guide: Vec<u32>,
}

impl Distribution1D {
    pub fn new(weights: &[f32]) -> Self {
        assert!(
            !weights.is_empty(),
            "Distribution1D needs at least one bucket"
        );
        let func: Vec<f32> = weights.iter().map(|&w| sanitize(w)).collect();
        let n = func.len();
        let sum: f64 = func.iter().map(|&f| f as f64).sum();
        let mut cdf = Vec::with_capacity(n + 1);
        cdf.push(0.0f32);
        if sum > 0.0 {
            let mut acc = 0.0f64;
            for &f in &func {
                acc += f as f64;
                cdf.push((acc / sum) as f32);
            }
        } else {
            cdf.extend((1..=n).map(|i| (i as f64 / n as f64) as f32));
        }
        cdf[n] = 1.0;
        let func_int = (sum / n as f64) as f32;
        let inv_sum = if sum > 0.0 { 1.0 / sum } else { 0.0 };
        let mut guide = Vec::with_capacity(n);
        let mut i = 0usize;
        for j in 0..n {
            // Last i with cdf[i] ≤ j/n (compared exactly in f64), found by a forward sweep.
            let x = j as f64 / n as f64;
            while i + 1 < n && cdf[i + 1] as f64 <= x {
                i += 1;
            }
            guide.push(i as u32);
        }
        Distribution1D {
            func,
            cdf,
            func_int,
            inv_sum,
            guide,
        }
    }

    /// Number of buckets.
    #[inline]
    pub fn count(&self) -> usize {
        self.func.len()
    }

    /// ∫₀¹ of the (sanitised) step function; 0 means "all-zero, sampling is uniform".
    #[inline]
    pub fn integral(&self) -> f32 {
        self.func_int
    }

    /// The sanitised weights.
    #[inline]
    pub fn func(&self) -> &[f32] {
        &self.func
    }

    /// Bucket containing `u`: the last i with cdf[i] ≤ u, so zero-width buckets are skipped.
    /// Through the guide table: u·n is exact in f64 (a 24-bit u times n < 2²⁹), so j/n ≤ u
    /// and the guide's bucket is at or before the answer.
    #[inline]
    fn find(&self, u: f32) -> usize {
        let n = self.count();
        if !(0.0..1.0).contains(&u) {
            return self.find_slow(u);
        }
        let j = ((u as f64 * n as f64) as usize).min(n - 1);
        let mut i = self.guide[j] as usize;
        while i + 1 < n && self.cdf[i + 1] <= u {
            i += 1;
        }
        i
    }

    /// [`Self::find`] by binary search (the definition the guide table reproduces).
    fn find_slow(&self, u: f32) -> usize {
        let n = self.count();
        self.cdf
            .partition_point(|&c| c <= u)
            .saturating_sub(1)
            .min(n - 1)
    }

    /// Sample x ∈ [0, 1) by inverting the CDF: `(x, pdf(x), bucket)`.
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let i = self.find(u);
        let width = self.cdf[i + 1] - self.cdf[i];
        let du = if width > 0.0 {
            ((u - self.cdf[i]) / width).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let x = ((i as f32 + du) / self.count() as f32).min(ONE_MINUS_EPSILON);
        (x, self.bucket_pdf(i), i)
    }

    /// Sample a bucket: `(index, pmf(index), u remapped to [0, 1) within the bucket)`.
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let i = self.find(u);
        let width = self.cdf[i + 1] - self.cdf[i];
        let ur = if width > 0.0 {
            (u - self.cdf[i]) / width
        } else {
            0.0
        };
        (i, self.pmf(i), ur.clamp(0.0, ONE_MINUS_EPSILON))
    }

    #[inline]
    fn bucket_pdf(&self, i: usize) -> f32 {
        if self.func_int > 0.0 {
            self.func[i] / self.func_int
        } else {
            1.0
        }
    }

    /// Density at x ∈ [0, 1) of [`Self::sample_continuous`]; 0 outside [0, 1].
    pub fn pdf(&self, x: f32) -> f32 {
        if !(0.0..=1.0).contains(&x) {
            return 0.0;
        }
        let i = ((x * self.count() as f32) as usize).min(self.count() - 1);
        self.bucket_pdf(i)
    }

    /// Probability of bucket `i` under [`Self::sample_discrete`].
    pub fn pmf(&self, i: usize) -> f32 {
        if self.inv_sum > 0.0 {
            (self.func[i] as f64 * self.inv_sum) as f32
        } else {
            1.0 / self.count() as f32
        }
    }
}

/// A piecewise-constant density on [0, 1)² from an `nu × nv` row-major grid (row = v): a
/// marginal over rows, then the chosen row's conditional over columns. For an environment
/// map the caller folds sin θ into the weights.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    conditional: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    pub fn new(weights: &[f32], nu: usize, nv: usize) -> Self {
        assert!(nu > 0 && nv > 0, "Distribution2D needs a non-empty grid");
        assert_eq!(weights.len(), nu * nv, "weights must be nu × nv");
        let conditional: Vec<Distribution1D> =
            weights.chunks_exact(nu).map(Distribution1D::new).collect();
        let row_integrals: Vec<f32> = conditional.iter().map(|d| d.integral()).collect();
        let marginal = Distribution1D::new(&row_integrals);
        Distribution2D {
            conditional,
            marginal,
        }
    }

    /// ∫ over [0, 1)²; 0 for an all-zero grid, which then samples uniformly.
    #[inline]
    pub fn integral(&self) -> f32 {
        self.marginal.integral()
    }

    /// Bytes held by the conditional and marginal tables.
    pub fn memory_bytes(&self) -> usize {
        let one = |d: &Distribution1D| 4 * (d.func.len() + d.cdf.len() + d.guide.len());
        self.conditional.iter().map(one).sum::<usize>() + one(&self.marginal)
    }

    /// `(nu, nv)`.
    pub fn resolution(&self) -> (usize, usize) {
        (self.conditional[0].count(), self.marginal.count())
    }

    /// Sample (u, v) ∈ [0, 1)²: `(uv, pdf(uv))`.
    pub fn sample_continuous(&self, u: Vec2) -> (Vec2, f32) {
        let (v, pdf_v, iv) = self.marginal.sample_continuous(u.y);
        let (x, pdf_u, _) = self.conditional[iv].sample_continuous(u.x);
        (Vec2::new(x, v), pdf_u * pdf_v)
    }

    /// Density of [`Self::sample_continuous`] at `uv`: f(u, v) / ∫f, which equals the product
    /// of the conditional and marginal densities the sampler reports.
    pub fn pdf(&self, uv: Vec2) -> f32 {
        if !(0.0..=1.0).contains(&uv.x) || !(0.0..=1.0).contains(&uv.y) {
            return 0.0;
        }
        let (nu, nv) = self.resolution();
        let iu = ((uv.x * nu as f32) as usize).min(nu - 1);
        let iv = ((uv.y * nv as f32) as usize).min(nv - 1);
        if self.marginal.integral() > 0.0 {
            self.conditional[iv].func()[iu] / self.marginal.integral()
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    #[test]
    fn pdf_equals_the_density_the_1d_sampler_reports() {
        let d = Distribution1D::new(&[0.0, 1.0, 3.0, 0.0, 0.5, 2.0, 0.0]);
        assert!((d.integral() - 6.5 / 7.0).abs() < 1e-6);
        let mut r = SampleStream::new(1, 0, 0, 0);
        for _ in 0..100_000 {
            let (x, pdf, i) = d.sample_continuous(r.next_f32());
            assert!((0.0..1.0).contains(&x));
            assert!(pdf > 0.0, "zero-weight bucket {i} sampled");
            assert_eq!(pdf, d.pdf(x));
            assert_eq!(i, (x * 7.0) as usize);
        }
        let s: f32 = (0..7).map(|i| d.pmf(i)).sum();
        assert!((s - 1.0).abs() < 1e-6);
    }

    /// The guide table finds the binary search's bucket for every u, including u on a CDF
    /// step, in runs of zero-weight buckets, and next to 0 and 1.
    #[test]
    fn guide_table_finds_the_binary_search_bucket() {
        let mut w: Vec<f32> = (0..997).map(|i| ((i * 7919) % 13) as f32).collect();
        w[0] = 0.0;
        w[996] = 0.0;
        w[400..520].iter_mut().for_each(|x| *x = 0.0);
        w[600] = 1e6;
        for weights in [w, vec![1.0], vec![0.0, 0.0, 5.0], vec![0.0; 5]] {
            let d = Distribution1D::new(&weights);
            let mut us: Vec<f32> = d.cdf.clone();
            us.extend(d.cdf.iter().map(|c| c.next_down()).filter(|c| *c >= 0.0));
            us.extend([0.0, f32::MIN_POSITIVE, 0.5, ONE_MINUS_EPSILON]);
            let mut r = SampleStream::new(9, 0, 0, 0);
            us.extend((0..100_000).map(|_| r.next_f32()));
            for u in us {
                assert_eq!(d.find(u), d.find_slow(u), "u = {u}");
            }
        }
    }

    #[test]
    fn discrete_sampling_frequencies_match_pmf() {
        let w = [5.0, 0.0, 1.0, 2.0, 0.0, 0.0, 8.0];
        let d = Distribution1D::new(&w);
        let mut counts = [0usize; 7];
        let mut r = SampleStream::new(2, 0, 0, 0);
        const N: usize = 1_000_000;
        let mut ur_sum = 0.0f64;
        for _ in 0..N {
            let (i, pmf, ur) = d.sample_discrete(r.next_f32());
            assert_eq!(pmf, d.pmf(i));
            assert!((0.0..1.0).contains(&ur));
            ur_sum += ur as f64;
            counts[i] += 1;
        }
        for (i, &c) in counts.iter().enumerate() {
            let p = d.pmf(i) as f64;
            let sigma = (N as f64 * p * (1.0 - p)).sqrt();
            assert!(
                (c as f64 - N as f64 * p).abs() <= 5.0 * sigma + 1e-9,
                "bucket {i}: {c}"
            );
        }
        // The remapped uniform is itself uniform: mean ½ within 5σ (σ = √(1/12N)).
        assert!((ur_sum / N as f64 - 0.5).abs() < 5.0 * (1.0 / (12.0 * N as f64)).sqrt());
    }

    #[test]
    fn all_zero_input_samples_uniformly_without_nan() {
        let d = Distribution1D::new(&[0.0; 4]);
        assert_eq!(d.integral(), 0.0);
        let (x, pdf, i) = d.sample_continuous(0.6);
        assert!((x - 0.6).abs() < 1e-6 && pdf == 1.0 && i == 2);
        let (i, pmf, ur) = d.sample_discrete(0.6);
        assert!(
            i == 2 && pmf == 0.25 && (ur - 0.4).abs() < 1e-5,
            "{i} {pmf} {ur}"
        );
        let d2 = Distribution2D::new(&[0.0; 6], 3, 2);
        assert_eq!(d2.integral(), 0.0);
        let (uv, pdf) = d2.sample_continuous(Vec2::new(0.3, 0.7));
        assert!(uv.is_finite() && pdf == 1.0 && d2.pdf(uv) == 1.0);
    }

    #[test]
    fn single_bucket_and_extreme_u() {
        let d = Distribution1D::new(&[3.0]);
        assert_eq!(d.sample_continuous(0.0), (0.0, 1.0, 0));
        let (x, _, _) = d.sample_continuous(ONE_MINUS_EPSILON);
        assert!(x < 1.0);
        // Trailing zero buckets are unreachable even at u → 1.
        let d = Distribution1D::new(&[1.0, 1.0, 0.0, 0.0]);
        assert_eq!(d.sample_continuous(ONE_MINUS_EPSILON).2, 1);
    }

    #[test]
    fn pdf_2d_equals_the_density_the_sampler_reports() {
        let (nu, nv) = (8, 5);
        let w: Vec<f32> = (0..nu * nv)
            .map(|k| {
                if k % 7 == 3 {
                    0.0
                } else {
                    ((k * 37) % 11) as f32 + 0.25
                }
            })
            .collect();
        let d = Distribution2D::new(&w, nu, nv);
        let total: f32 = w.iter().sum::<f32>() / (nu * nv) as f32;
        assert!((d.integral() - total).abs() < 1e-5 * total);
        let mut r = SampleStream::new(3, 0, 0, 0);
        for _ in 0..100_000 {
            let (uv, pdf) = d.sample_continuous(r.next_2d());
            assert!(pdf > 0.0);
            let q = d.pdf(uv);
            assert!(
                (pdf - q).abs() <= 1e-5 * q,
                "sampler {pdf} vs pdf {q} at {uv}"
            );
            let (iu, iv) = ((uv.x * nu as f32) as usize, (uv.y * nv as f32) as usize);
            assert!((q - w[iv * nu + iu] / total).abs() <= 1e-5 * q);
        }
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "finite and ≥ 0")]
    fn negative_weights_are_rejected_in_debug() {
        let _ = Distribution1D::new(&[1.0, -1.0]);
    }

    #[test]
    #[cfg(not(debug_assertions))]
    fn bad_weights_count_as_zero_in_release() {
        let d = Distribution1D::new(&[1.0, -1.0, f32::NAN, f32::INFINITY]);
        assert_eq!(d.pmf(0), 1.0);
    }
}
