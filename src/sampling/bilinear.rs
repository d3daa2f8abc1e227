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
        self.eval_in_segment(k, t, uv.x)
    }

    /// f at u on the row blend of segment k at fraction t (what [`Self::eval`] reads once it
    /// has found the segment).
    fn eval_in_segment(&self, k: usize, t: f32, u: f32) -> f32 {
        let x = u.clamp(0.0, 1.0) * (self.nu - 1) as f32;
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

/// A partition of a [`Bilinear2D`]'s square into `nc × nr` cells whose edges are vertex columns
/// and row knots, with each cell's mass. [`Bilinear2D::sample_in_cell`] samples f restricted to
/// one cell, with density f / mass there; a caller that picks cells by its own weights
/// (a product of f with a factor constant per cell) knows its density exactly.
#[derive(Clone, Debug)]
pub struct Cells {
    /// nc + 1 vertex-column indices, from 0 to nu − 1.
    cols: Vec<usize>,
    /// nr + 1 knot indices, from 0 to m − 1.
    rows: Vec<usize>,
    /// Per column segment (nu − 1 of them), its cell column.
    col_of: Vec<u32>,
    /// Per knot segment (m − 1), its cell row.
    row_of: Vec<u32>,
    /// Per cell column, m entries: ∫ over the column of row k (the units of `integral`), in f64
    /// so that a dim cell beside a bright one keeps its precision.
    row_int: Vec<f64>,
    /// Per cell column, m entries: ∫₀^{v_k} of `row_int` (piecewise linear in v).
    marginal: Vec<f64>,
    /// nc × nr masses, row-major (row = v), in the units of `integral`.
    mass: Vec<f64>,
}

impl Cells {
    /// (cell columns, cell rows).
    pub fn shape(&self) -> (usize, usize) {
        (self.cols.len() - 1, self.rows.len() - 1)
    }
    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        8 * (self.cols.len() + self.rows.len())
            + 4 * (self.col_of.len() + self.row_of.len())
            + 8 * (self.row_int.len() + self.marginal.len() + self.mass.len())
    }
    /// ∫ f over cell `c` (row-major index), in the units of [`Bilinear2D::integral`].
    pub fn mass(&self, c: usize) -> f64 {
        self.mass[c]
    }
    /// The cell's corners in the square: ((u₀, v₀), (u₁, v₁)).
    pub fn bounds(&self, f: &Bilinear2D, c: usize) -> (Vec2, Vec2) {
        let (nc, _) = self.shape();
        let (j, r) = (c % nc, c / nc);
        let du = (f.nu - 1) as f32;
        (
            Vec2::new(self.cols[j] as f32 / du, f.knots[self.rows[r]]),
            Vec2::new(self.cols[j + 1] as f32 / du, f.knots[self.rows[r + 1]]),
        )
    }
}

/// `n + 1` indices from 0 to `segments`, strictly increasing (`n ≤ segments`).
fn split(segments: usize, n: usize) -> Vec<usize> {
    (0..=n).map(|j| j * segments / n).collect()
}

/// Per segment of `edges`' range, the index of the part holding it.
fn part_of(edges: &[usize]) -> Vec<u32> {
    let mut of = vec![0u32; edges[edges.len() - 1]];
    for (p, w) in edges.windows(2).enumerate() {
        of[w[0]..w[1]].fill(p as u32);
    }
    of
}

impl Bilinear2D {
    /// The partition into at most `nc × nr` cells (fewer where the grid has fewer segments).
    pub fn cells(&self, nc: usize, nr: usize) -> Cells {
        let (nu, m) = (self.nu, self.knots.len());
        let cols = split(nu - 1, nc.clamp(1, nu - 1));
        let rows = split(m - 1, nr.clamp(1, m - 1));
        let nc = cols.len() - 1;
        let mut row_int = vec![0.0f64; nc * m];
        let mut marginal = vec![0.0f64; nc * m];
        for j in 0..nc {
            let (ri, cm) = (
                &mut row_int[j * m..(j + 1) * m],
                &mut marginal[j * m..(j + 1) * m],
            );
            for (k, r) in ri.iter_mut().enumerate() {
                let row = &self.values[k * nu..(k + 1) * nu];
                let sum: f64 = (cols[j]..cols[j + 1])
                    .map(|i| 0.5 * (row[i] as f64 + row[i + 1] as f64))
                    .sum();
                *r = sum / (nu - 1) as f64;
            }
            for k in 1..m {
                let dv = (self.knots[k] - self.knots[k - 1]) as f64;
                cm[k] = cm[k - 1] + 0.5 * (ri[k - 1] + ri[k]) * dv;
            }
        }
        let mut mass = Vec::with_capacity(nc * (rows.len() - 1));
        for w in rows.windows(2) {
            for j in 0..nc {
                mass.push(marginal[j * m + w[1]] - marginal[j * m + w[0]]);
            }
        }
        Cells {
            col_of: part_of(&cols),
            row_of: part_of(&rows),
            cols,
            rows,
            row_int,
            marginal,
            mass,
        }
    }

    /// f at (u, v) and the index of the cell holding it.
    pub fn eval_in_cells(&self, cells: &Cells, uv: Vec2) -> (f32, usize) {
        let (k, t) = self.row_segment(uv.y);
        let x = uv.x.clamp(0.0, 1.0) * (self.nu - 1) as f32;
        let i = (x as usize).min(self.nu - 2);
        let (nc, _) = cells.shape();
        let c = cells.row_of[k] as usize * nc + cells.col_of[i] as usize;
        (self.eval_in_segment(k, t, uv.x), c)
    }

    /// Samples (u, v) in cell `c` from f restricted to it: density f(u, v) / `cells.mass(c)`.
    /// The cell must have mass > 0.
    pub fn sample_in_cell(&self, cells: &Cells, c: usize, xi: Vec2) -> Vec2 {
        let m = self.knots.len();
        let (nc, _) = cells.shape();
        let (j, r) = (c % nc, c / nc);
        let (k0, k1) = (cells.rows[r], cells.rows[r + 1]);
        let cm = &cells.marginal[j * m..(j + 1) * m];
        let ri = &cells.row_int[j * m..(j + 1) * m];
        let target = cm[k0] + (xi.y as f64).clamp(0.0, 1.0) * (cm[k1] - cm[k0]);
        // Segment k in [k0, k1): cm[k] ≤ target < cm[k + 1], skipping empty segments.
        let k = (k0 + cm[k0..=k1].partition_point(|&x| x <= target)).clamp(k0 + 1, k1) - 1;
        let seg = cm[k + 1] - cm[k];
        let xi_s = if seg > 0.0 {
            ((target - cm[k]) / seg).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let t = invert_linear(ri[k], ri[k + 1], xi_s);
        let (v0, v1) = (self.knots[k], self.knots[k + 1]);
        let v = (v0 as f64 + t * (v1 - v0) as f64).min(v1 as f64) as f32;
        let t = ((v - v0) / (v1 - v0)).clamp(0.0, 1.0) as f64;
        let total = ((1.0 - t) * ri[k] + t * ri[k + 1]) * (self.nu - 1) as f64;
        let u = self.sample_u_between(k, t, (cells.cols[j], cells.cols[j + 1]), total, xi.x);
        Vec2::new(u, v)
    }

    /// u in the columns [i0, i1] of the row blend (1 − t)·row k + t·row k + 1, whose integral
    /// there is `total` (in units of the column spacing), by a scan in f64: the row CDFs are
    /// f32 sums from column 0, too coarse for a dim cell to the right of a bright one.
    fn sample_u_between(
        &self,
        k: usize,
        t: f64,
        (i0, i1): (usize, usize),
        total: f64,
        xi: f32,
    ) -> f32 {
        let nu = self.nu;
        let (r0, r1) = (&self.values[k * nu..], &self.values[(k + 1) * nu..]);
        let val = |i: usize| (1.0 - t) * r0[i] as f64 + t * r1[i] as f64;
        let target = (xi as f64).clamp(0.0, 1.0) * total;
        let (mut acc, mut i) = (0.0, i0);
        let mut seg = 0.5 * (val(i) + val(i + 1));
        while i + 1 < i1 && acc + seg <= target {
            acc += seg;
            i += 1;
            seg = 0.5 * (val(i) + val(i + 1));
        }
        let xi_s = if seg > 0.0 {
            ((target - acc) / seg).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let s = invert_linear(val(i), val(i + 1), xi_s);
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

    /// Cells of a grid with a constant band: the masses sum to the integral, and each cell's
    /// samples stay in it and carry f / mass, whose integral over the cell (midpoints, exact
    /// for bilinear pieces) is 1.
    #[test]
    fn cells_partition_the_mass_and_sample_inside() {
        let nu = 7;
        let knots = vec![0.0, 0.05, 0.3, 0.55, 0.8, 0.95, 1.0];
        let values: Vec<f32> = (0..nu * knots.len())
            .map(|i| [0.0, 2.0, 0.5, 0.0, 3.0, 1e-6, 1e4, 0.0][i % 8])
            .collect();
        let d = Bilinear2D::new(values, nu, knots.clone()).unwrap();
        let cells = d.cells(4, 3);
        assert_eq!(cells.shape(), (4, 3));
        let (nc, nr) = cells.shape();
        let total: f64 = (0..nc * nr).map(|c| cells.mass(c)).sum();
        assert!((total / d.integral() - 1.0).abs() < 1e-12, "{total}");
        let mut r = SampleStream::new(5, 0, 0, 0);
        for c in (0..nc * nr).filter(|&c| cells.mass(c) > 0.0) {
            let (lo, hi) = cells.bounds(&d, c);
            for _ in 0..2000 {
                let p = d.sample_in_cell(&cells, c, r.next_2d());
                assert!(p.cmpge(lo).all() && p.cmple(hi).all(), "cell {c}: {p}");
                let (f, cc) = d.eval_in_cells(&cells, p);
                assert!(f > 0.0, "cell {c}: sample {p} where f = 0");
                // On an edge the point may be read as the neighbour's.
                let inside = p.cmpgt(lo).all() && p.cmplt(hi).all();
                assert!(!inside || cc == c, "cell {c}: {p} read as {cc}");
            }
            // ∫ f / mass over the cell, by midpoints on a grid holding the vertices' kinks.
            let (k0, k1) = (cells.rows[c / nc], cells.rows[c / nc + 1]);
            let (i0, i1) = (cells.cols[c % nc], cells.cols[c % nc + 1]);
            let mut acc = 0.0f64;
            for k in k0..k1 {
                let (v0, v1) = (knots[k], knots[k + 1]);
                for i in i0..i1 {
                    let u = (i as f32 + 0.5) / (nu - 1) as f32;
                    let v = 0.5 * (v0 + v1);
                    acc += d.eval(Vec2::new(u, v)) as f64 * (v1 - v0) as f64 / (nu - 1) as f64;
                }
            }
            assert!((acc / cells.mass(c) - 1.0).abs() < 1e-5, "cell {c}: {acc}");
        }
    }

    /// The cells' conditional sampler in u is the global one's restricted: with one cell the
    /// two agree (to f32 rounding of the global row CDFs).
    #[test]
    fn one_cell_samples_as_the_whole() {
        let values: Vec<f32> = (0..5 * 4)
            .map(|i| 0.1 + (i % 5) as f32 * (i / 5) as f32)
            .collect();
        let d = Bilinear2D::new(values, 5, vec![0.0, 0.2, 0.7, 1.0]).unwrap();
        let cells = d.cells(1, 1);
        let mut r = SampleStream::new(9, 0, 0, 0);
        for _ in 0..10_000 {
            let xi = r.next_2d();
            let (a, b) = (d.sample(xi), d.sample_in_cell(&cells, 0, xi));
            assert!((a - b).abs().max_element() < 1e-5, "{xi}: {a} vs {b}");
        }
    }

    #[test]
    fn zero_function_has_no_distribution() {
        assert!(Bilinear2D::new(vec![0.0; 6], 3, vec![0.0, 1.0]).is_none());
    }
}
