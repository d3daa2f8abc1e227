//! A piecewise-bilinear density on [0, 1]² (after Mitsuba 3's `MarginalContinuous2D`): vertex
//! values on a grid, sampled by inverting the piecewise-linear marginal in v, then the
//! piecewise-linear conditional in u at the sampled v. The density it reports is exactly the
//! bilinear interpolation of the vertex values divided by their integral.
//!
//! Columns are uniform: vertex i sits at u = i/(nu − 1). Rows sit at caller-given knots
//! v₀ = 0 < … < v_{m−1} = 1, so a band in which the density does not change in v (a polar
//! half-texel band of an environment map) is two knots with the same row of values.

use glam::Vec2;

/// See the module documentation.
#[derive(Clone, Debug)]
pub struct Bilinear2D {
    /// Vertex values, `knots.len()` rows of `nu` values (row k at v = `knots[k]`).
    values: Vec<f32>,
    /// Per row, nu entries: `cdf[k·nu + i]` = ∫₀^{u_i} of row k's piecewise-linear function,
    /// in units of the column spacing (so the row's integral is `cdf[k·nu + nu − 1] / (nu − 1)`).
    cdf: Vec<f32>,
    nu: usize,
    knots: Vec<f32>,
    /// m entries: `marginal[k]` = ∫₀^{v_k} ∫ f du dv (unnormalised, accumulated in f64).
    marginal: Vec<f64>,
}

/// t ∈ [0, 1] with ∫₀ᵗ ((1 − s)a + s b) ds = ξ · (a + b)/2: the inverse CDF of a linear
/// density with end values a, b ≥ 0 (a + b > 0). The form without a − b in the denominator
/// is stable when a ≈ b.
#[inline]
fn invert_linear(a: f64, b: f64, xi: f64) -> f64 {
    let s = ((1.0 - xi) * a * a + xi * b * b).max(0.0).sqrt();
    let d = a + s;
    if d > 0.0 {
        (xi * (a + b) / d).clamp(0.0, 1.0)
    } else {
        xi
    }
}

/// The first j in [lo, hi) with `above(j)` (hi if none), for `above` monotone in j.
#[inline]
fn first_above(mut lo: usize, mut hi: usize, above: impl Fn(usize) -> bool) -> usize {
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if above(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

impl Bilinear2D {
    /// `values`: `knots.len()` rows of `nu ≥ 2` finite, non-negative values; `knots` increasing
    /// from 0 to 1. Returns `None` when the function integrates to 0.
    pub fn new(values: Vec<f32>, nu: usize, knots: Vec<f32>) -> Option<Self> {
        let m = knots.len();
        assert!(nu >= 2 && m >= 2, "a bilinear grid needs 2 × 2 vertices");
        assert_eq!(values.len(), nu * m, "values must be nu × knots");
        assert!(knots[0] == 0.0 && knots[m - 1] == 1.0);
        debug_assert!(knots.windows(2).all(|k| k[1] > k[0]), "knots must increase");
        debug_assert!(values.iter().all(|v| v.is_finite() && *v >= 0.0));
        let mut cdf = vec![0.0f32; nu * m];
        let mut row_int = vec![0.0f64; m];
        for k in 0..m {
            let row = &values[k * nu..(k + 1) * nu];
            let mut acc = 0.0f64;
            for i in 1..nu {
                acc += 0.5 * (row[i - 1] as f64 + row[i] as f64);
                cdf[k * nu + i] = acc as f32;
            }
            row_int[k] = acc / (nu - 1) as f64;
        }
        let mut marginal = vec![0.0f64; m];
        for k in 1..m {
            let dv = (knots[k] - knots[k - 1]) as f64;
            marginal[k] = marginal[k - 1] + 0.5 * (row_int[k - 1] + row_int[k]) * dv;
        }
        (marginal[m - 1] > 0.0).then_some(Bilinear2D {
            values,
            cdf,
            nu,
            knots,
            marginal,
        })
    }

    /// ∫∫ f over [0, 1]².
    pub fn integral(&self) -> f64 {
        self.marginal[self.knots.len() - 1]
    }

    /// Bytes held (vertex values, row CDFs, knots, marginal).
    pub fn memory_bytes(&self) -> usize {
        4 * (self.values.len() + self.cdf.len() + self.knots.len()) + 8 * self.marginal.len()
    }

    /// The row segment [k, k + 1] holding v, and the fraction of v in it.
    fn row_segment(&self, v: f32) -> (usize, f32) {
        let m = self.knots.len();
        let k = self.knots.partition_point(|&x| x <= v).clamp(1, m - 1) - 1;
        let (v0, v1) = (self.knots[k], self.knots[k + 1]);
        (k, ((v - v0) / (v1 - v0)).clamp(0.0, 1.0))
    }

    /// Unnormalised f at (u, v) ∈ [0, 1]².
    pub fn eval(&self, uv: Vec2) -> f32 {
        let (k, t) = self.row_segment(uv.y);
        let x = uv.x.clamp(0.0, 1.0) * (self.nu - 1) as f32;
        let i = (x as usize).min(self.nu - 2);
        let s = x - i as f32;
        let (r0, r1) = (
            &self.values[k * self.nu..],
            &self.values[(k + 1) * self.nu..],
        );
        let a = (1.0 - s) * r0[i] + s * r0[i + 1];
        let b = (1.0 - s) * r1[i] + s * r1[i + 1];
        (1.0 - t) * a + t * b
    }

    /// The density at (u, v): f / ∫∫ f; 0 outside [0, 1]².
    pub fn pdf(&self, uv: Vec2) -> f32 {
        if !(0.0..=1.0).contains(&uv.x) || !(0.0..=1.0).contains(&uv.y) {
            return 0.0;
        }
        (self.eval(uv) as f64 / self.integral()) as f32
    }

    /// Samples (u, v) from the density; `pdf(uv)` is its density.
    pub fn sample(&self, xi: Vec2) -> Vec2 {
        let (v, k) = self.sample_v(xi.y as f64);
        // The segment is known: no second search. Where v rounded onto the next knot this is
        // the row of t = 1 in segment k, the same values as t = 0 in segment k + 1 (which
        // `row_segment` would pick), so the sample is the same either way.
        let (v0, v1) = (self.knots[k], self.knots[k + 1]);
        let t = ((v - v0) / (v1 - v0)).clamp(0.0, 1.0);
        Vec2::new(self.sample_u(k, t, xi.x as f64), v)
    }

    /// v by the marginal's inverse, and the row segment [k, k + 1] it lies in.
    fn sample_v(&self, xi: f64) -> (f32, usize) {
        let m = self.knots.len();
        let target = xi.clamp(0.0, 1.0) * self.integral();
        // Segment k: marginal[k] ≤ target < marginal[k + 1], skipping empty segments.
        let k = (self
            .marginal
            .partition_point(|&c| c <= target)
            .clamp(1, m - 1)
            - 1)
        .min(m - 2);
        let seg = self.marginal[k + 1] - self.marginal[k];
        let xi_s = if seg > 0.0 {
            ((target - self.marginal[k]) / seg).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let row_int = |k: usize| self.cdf[k * self.nu + self.nu - 1] as f64;
        let t = invert_linear(row_int(k), row_int(k + 1), xi_s);
        let (v0, v1) = (self.knots[k], self.knots[k + 1]);
        ((v0 as f64 + t * (v1 - v0) as f64).min(v1 as f64) as f32, k)
    }

    fn sample_u(&self, k: usize, t: f32, xi: f64) -> f32 {
        let nu = self.nu;
        let (c0, c1) = (&self.cdf[k * nu..(k + 1) * nu], &self.cdf[(k + 1) * nu..]);
        let (v0, v1) = (&self.values[k * nu..], &self.values[(k + 1) * nu..]);
        let t = t as f64;
        let blend = |c: &[f32], d: &[f32], i: usize| (1.0 - t) * c[i] as f64 + t * d[i] as f64;
        let target = xi.clamp(0.0, 1.0) * blend(c0, c1, nu - 1);
        // Column segment i: cdf(i) ≤ target < cdf(i + 1).
        let i = first_above(1, nu, |j| blend(c0, c1, j) > target)
            .saturating_sub(1)
            .min(nu - 2);
        let (lo, hi) = (blend(c0, c1, i), blend(c0, c1, i + 1));
        let xi_s = if hi > lo {
            ((target - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let s = invert_linear(blend(v0, v1, i), blend(v0, v1, i + 1), xi_s);
        (((i as f64 + s) / (nu - 1) as f64) as f32).min(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    /// f(u, v) = u (pdf 2u): the sampler is u = √ξ₁, v = ξ₂.
    #[test]
    fn linear_ramp_inverts_exactly() {
        let d = Bilinear2D::new(vec![0.0, 1.0, 0.0, 1.0], 2, vec![0.0, 1.0]).unwrap();
        for &(a, b) in &[(0.25f32, 0.5f32), (0.81, 0.1), (0.0, 1.0), (1.0, 0.0)] {
            let p = d.sample(Vec2::new(a, b));
            assert!(
                (p.x - a.sqrt()).abs() < 1e-6 && (p.y - b).abs() < 1e-6,
                "{p}"
            );
            assert!((d.pdf(p) - 2.0 * p.x).abs() < 1e-5);
        }
    }

    /// ∫∫ pdf = 1 (midpoints of a grid whose edges hold every kink are exact), and every
    /// sample lands where the density is > 0, with repeated knots (a constant band).
    #[test]
    fn normalised_and_samples_only_where_positive() {
        let nu = 5;
        let knots = vec![0.0, 0.1, 0.4, 0.9, 1.0];
        let values: Vec<f32> = (0..nu * knots.len())
            .map(|i| [0.0, 2.0, 0.5, 0.0, 3.0, 1.0, 0.0][i % 7])
            .collect();
        let d = Bilinear2D::new(values, nu, knots.clone()).unwrap();
        let mut total = 0.0f64;
        for w in knots.windows(2) {
            for j in 0..8 {
                let v = w[0] + (w[1] - w[0]) * (j as f32 + 0.5) / 8.0;
                for i in 0..(nu - 1) * 8 {
                    let u = (i as f32 + 0.5) / ((nu - 1) * 8) as f32;
                    total += d.pdf(Vec2::new(u, v)) as f64 * (w[1] - w[0]) as f64
                        / (8 * (nu - 1) * 8) as f64;
                }
            }
        }
        assert!((total - 1.0).abs() < 1e-5, "{total}");
        let mut r = SampleStream::new(3, 0, 0, 0);
        for _ in 0..100_000 {
            let p = d.sample(r.next_2d());
            assert!((0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y));
            assert!(d.pdf(p) > 0.0, "sample {p} where the density is 0");
        }
    }

    #[test]
    fn zero_function_has_no_distribution() {
        assert!(Bilinear2D::new(vec![0.0; 6], 3, vec![0.0, 1.0]).is_none());
    }
}
