//! Pixel reconstruction filters (Mitsuba 3's `box`, `tent`, `gaussian`, `mitchell` and
//! `lanczos`) and their filter importance sampling (FIS, pbrt-v4's `FilterSampler`).
//!
//! | filter | parameters (Mitsuba's defaults) | f(x), one axis |
//! |---|---|---|
//! | `box` | — | 1 on [−½, ½) |
//! | `tent` | `radius` (1) | max(0, 1 − \|x\|/r) |
//! | `gaussian` | `stddev` σ (0.5); r = 4σ | max(0, e^(−x²/2σ²) − e^(−r²/2σ²)) |
//! | `mitchell` | `b`, `c` (⅓, ⅓); r = 2 | Mitchell–Netravali cubic |
//! | `lanczos` | `lobes` n (3); r = n | sinc(x)·sinc(x/n) |
//!
//! The 2-D filter is f(x)·f(y). Mitsuba splats every sample into all pixels within r and
//! divides by the summed weights; its samples lie inside the film (`sample_border` false), so
//! in expectation pixel p is ∫ f(x − p) L(x) dx / ∫ f(x − p) dx over the film. FIS estimates the
//! same ratio with samples that stay in their own pixel: per axis the offset x is drawn ∝ |f|
//! (a table of 256 cells per pixel, each bounding |f| over the cell, so that no offset where
//! f ≠ 0 has density 0), restricted to the film, and carries the weight f(x) / (pdf(x) ∫ f)
//! with the exact f and the exact ∫ f over the allowed range. Its sign is f's. A sample thus
//! touches one pixel, so tiles, crops and parts stay exact; its variance differs from
//! splatting's (the README says so). Gaussian: Mitsuba 3.9's CPU variants evaluate a Remez fit
//! of the same function, within 1e-6 of it.

use glam::Vec2;

/// One axis of a separable pixel filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PixelFilter {
    Box,
    Tent { radius: f32 },
    Gaussian { stddev: f32 },
    Mitchell { b: f32, c: f32 },
    Lanczos { lobes: u32 },
}

impl PixelFilter {
    /// Half-width of the support, in pixels.
    pub fn radius(self) -> f64 {
        match self {
            PixelFilter::Box => 0.5,
            PixelFilter::Tent { radius } => radius as f64,
            PixelFilter::Gaussian { stddev } => 4.0 * stddev as f64,
            PixelFilter::Mitchell { .. } => 2.0,
            PixelFilter::Lanczos { lobes } => lobes as f64,
        }
    }

    /// f(x) at offset `x` (pixels) from the pixel centre.
    pub fn eval(self, x: f64) -> f64 {
        let a = x.abs();
        match self {
            PixelFilter::Box => f64::from(u8::from((-0.5..0.5).contains(&x))),
            PixelFilter::Tent { radius } => (1.0 - a / radius as f64).max(0.0),
            PixelFilter::Gaussian { stddev } => {
                let alpha = -1.0 / (2.0 * (stddev as f64).powi(2));
                let r = self.radius();
                ((alpha * a * a).exp() - (alpha * r * r).exp()).max(0.0)
            }
            PixelFilter::Mitchell { b, c } => mitchell(a, b as f64, c as f64),
            PixelFilter::Lanczos { lobes } => {
                let n = lobes as f64;
                if a > n {
                    return 0.0;
                }
                let x1 = std::f64::consts::PI * a;
                if x1 < 1e-12 {
                    return 1.0;
                }
                let x2 = x1 / n;
                x1.sin() * x2.sin() / (x1 * x2)
            }
        }
    }

    /// Checks the parameters (Mitsuba's ranges): a positive radius and σ, at least one lobe.
    pub fn check(self) -> Result<(), String> {
        let ok = match self {
            PixelFilter::Box | PixelFilter::Mitchell { .. } => true,
            PixelFilter::Tent { radius } => radius.is_finite() && radius > 0.0 && radius <= 64.0,
            PixelFilter::Gaussian { stddev } => {
                stddev.is_finite() && stddev > 0.0 && stddev <= 16.0
            }
            PixelFilter::Lanczos { lobes } => (1..=64).contains(&lobes),
        };
        let finite = match self {
            PixelFilter::Mitchell { b, c } => b.is_finite() && c.is_finite(),
            _ => true,
        };
        if ok && finite {
            Ok(())
        } else {
            Err(format!(
                "{self:?}: a radius, stddev or lobe count out of range"
            ))
        }
    }
}

fn mitchell(x: f64, b: f64, c: f64) -> f64 {
    let (x2, x3) = (x * x, x * x * x);
    let v = if x < 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x3 + (-18.0 + 12.0 * b + 6.0 * c) * x2 + (6.0 - 2.0 * b)
    } else if x < 2.0 {
        (-b - 6.0 * c) * x3
            + (6.0 * b + 30.0 * c) * x2
            + (-12.0 * b - 48.0 * c) * x
            + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    v / 6.0
}

/// Cells of the sampling table per pixel of filter support.
const CELLS_PER_PIXEL: f64 = 256.0;

/// The sampling table of one axis: a piecewise-constant density over [−r, r] that bounds
/// |f| cell by cell, with its CDF at the cell edges.
#[derive(Clone, Debug)]
struct AxisTable {
    filter: PixelFilter,
    r: f64,
    cell: f64,
    /// Unnormalised density per cell (the max of |f| over the cell).
    weight: Vec<f64>,
    /// Unnormalised CDF at the cell edges (`weight.len() + 1` entries, from 0).
    cdf: Vec<f64>,
}

impl AxisTable {
    fn new(filter: PixelFilter) -> Self {
        let r = filter.radius();
        let n = ((2.0 * r * CELLS_PER_PIXEL).ceil() as usize).max(1);
        let cell = 2.0 * r / n as f64;
        let weight: Vec<f64> = (0..n)
            .map(|i| {
                let x0 = -r + i as f64 * cell;
                // Ends and interior points: the pieces are smooth within a cell (1/256 pixel),
                // so their maximum over it is bounded by these samples times 1 + 1e-3.
                (0..=8)
                    .map(|k| filter.eval(x0 + cell * k as f64 / 8.0).abs())
                    .fold(0.0, f64::max)
                    * 1.001
            })
            .collect();
        let mut cdf = Vec::with_capacity(n + 1);
        cdf.push(0.0);
        for w in &weight {
            cdf.push(cdf.last().unwrap() + w * cell);
        }
        AxisTable {
            filter,
            r,
            cell,
            weight,
            cdf,
        }
    }

    /// The CDF at offset `x` (clamped to the support).
    fn cdf_at(&self, x: f64) -> f64 {
        let t = ((x + self.r) / self.cell).clamp(0.0, self.weight.len() as f64);
        let i = (t as usize).min(self.weight.len() - 1);
        self.cdf[i] + (t - i as f64) * self.weight[i] * self.cell
    }

    /// ∫ f over [lo, hi]: Simpson's rule between the filter's kinks (0 and ±1), where every
    /// piece is a polynomial of degree ≤ 3 (exact) or smooth (error ~1e-13 at 512 panels per
    /// pixel).
    fn integral(&self, lo: f64, hi: f64) -> f64 {
        if self.filter == PixelFilter::Box {
            // A step at the ends: Simpson's rule would see the half-open end's 0.
            return hi.min(0.5) - lo.max(-0.5);
        }
        let mut cuts = vec![lo];
        cuts.extend([-1.0, 0.0, 1.0].into_iter().filter(|&k| k > lo && k < hi));
        cuts.push(hi);
        cuts.windows(2).map(|w| self.simpson(w[0], w[1])).sum()
    }

    fn simpson(&self, lo: f64, hi: f64) -> f64 {
        let n = (((hi - lo) * 256.0).ceil() as usize).max(1) * 2;
        let h = (hi - lo) / n as f64;
        let f = |x: f64| self.filter.eval(x);
        let mut s = f(lo) + f(hi);
        for k in 1..n {
            s += f(lo + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    /// The window of offsets [lo, hi], with ∫ f over it and the CDF at its ends.
    fn window(&self, lo: f64, hi: f64) -> Window {
        Window {
            lo,
            hi,
            integral: self.integral(lo, hi),
            c0: self.cdf_at(lo),
            c1: self.cdf_at(hi),
        }
    }

    /// Draws an offset in the window ∝ the table with `u` ∈ [0, 1); returns it and its density.
    fn sample(&self, w: &Window, u: f64) -> (f64, f64) {
        let (lo, hi, c0, c1) = (w.lo, w.hi, w.c0, w.c1);
        let target = c0 + u * (c1 - c0);
        let i = self
            .cdf
            .partition_point(|&c| c <= target)
            .clamp(1, self.weight.len())
            - 1;
        let w = self.weight[i];
        let x0 = -self.r + i as f64 * self.cell;
        let x = if w > 0.0 {
            x0 + (target - self.cdf[i]) / w
        } else {
            x0
        };
        let x = x.clamp(lo, hi);
        (x, w / (c1 - c0))
    }
}

/// The range of offsets of one axis whose samples stay inside the film, and what it needs:
/// ∫ f over it.
#[derive(Clone, Copy, Debug)]
struct Window {
    lo: f64,
    hi: f64,
    integral: f64,
    /// The table's CDF at `lo` and `hi`.
    c0: f64,
    c1: f64,
}

/// The windows of the `n` pixels of one axis of the region: pixel i may move down to −(i + ½)
/// and up to n − i − ½, each clipped to the support.
fn axis_windows(table: &AxisTable, n: u32) -> Vec<Window> {
    let r = table.r;
    let interior = table.window(-r, r);
    (0..n)
        .map(|i| {
            let lo = (-(i as f64 + 0.5)).max(-r);
            let hi = ((n - 1 - i) as f64 + 0.5).min(r);
            if lo == -r && hi == r {
                interior
            } else {
                table.window(lo, hi)
            }
        })
        .collect()
}

/// Filter importance sampling of a separable filter over a film of `width` × `height`.
#[derive(Clone, Debug)]
pub struct FilterSampler {
    table: AxisTable,
    /// The sampled region `[x0, y0, x1, y1)`: the film, or its crop window (Mitsuba samples
    /// only inside the crop of an `hdrfilm`).
    region: [u32; 4],
    /// Each column's and each row's window, computed once (the pixels within r of the
    /// region's edges have their own; the rest share the interior's).
    columns: Vec<Window>,
    rows: Vec<Window>,
}

impl FilterSampler {
    pub fn new(filter: PixelFilter, width: u32, height: u32) -> Self {
        Self::with_region(filter, [0, 0, width, height])
    }

    /// Samples that stay inside `region` = `[x0, y0, x1, y1)`.
    pub fn with_region(filter: PixelFilter, region: [u32; 4]) -> Self {
        let table = AxisTable::new(filter);
        let [x0, y0, x1, y1] = region;
        let columns = axis_windows(&table, x1 - x0);
        let rows = axis_windows(&table, y1 - y0);
        FilterSampler {
            table,
            region,
            columns,
            rows,
        }
    }

    /// The window of column `x` (an image coordinate inside the region).
    fn column(&self, x: u32) -> &Window {
        &self.columns[(x - self.region[0]) as usize]
    }

    /// The window of row `y` (an image coordinate inside the region).
    fn row(&self, y: u32) -> &Window {
        &self.rows[(y - self.region[1]) as usize]
    }

    /// One axis: the offset drawn with `u` and its weight f(x) / (pdf(x) ∫ f).
    fn axis(&self, w: &Window, u: f32) -> (f64, f64) {
        let (x, pdf) = self.table.sample(w, u as f64);
        let weight = if pdf > 0.0 && w.integral != 0.0 {
            self.table.filter.eval(x) / (pdf * w.integral)
        } else {
            0.0
        };
        (x, weight)
    }

    /// The offset from the centre of pixel (`x`, `y`) and the sample's weight, for the pixel
    /// 2-D sample `u`. The weight's expectation over `u` is 1 for any radiance that is constant
    /// over the filter's support.
    pub fn sample(&self, x: u32, y: u32, u: Vec2) -> (Vec2, f32) {
        let (ox, wx) = self.axis(self.column(x), u.x);
        let (oy, wy) = self.axis(self.row(y), u.y);
        let weight = (wx * wy) as f32;
        debug_assert!(weight.is_finite(), "filter weight {weight}");
        (Vec2::new(ox as f32, oy as f32), weight)
    }

    /// The density with which [`FilterSampler::sample`] draws `offset` for pixel (`x`, `y`)
    /// (for tests: the χ² of the offsets and the weights' mean).
    pub fn pdf(&self, x: u32, y: u32, offset: Vec2) -> f64 {
        self.axis_pdf(self.column(x), offset.x as f64) * self.axis_pdf(self.row(y), offset.y as f64)
    }

    /// The density of one axis' offset `o` in window `w`.
    fn axis_pdf(&self, w: &Window, o: f64) -> f64 {
        if o < w.lo || o > w.hi {
            return 0.0;
        }
        let t = ((o + self.table.r) / self.table.cell) as usize;
        self.table.weight[t.min(self.table.weight.len() - 1)] / (w.c1 - w.c0)
    }

    pub fn filter(&self) -> PixelFilter {
        self.table.filter
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [PixelFilter; 5] = [
        PixelFilter::Box,
        PixelFilter::Tent { radius: 1.3 },
        PixelFilter::Gaussian { stddev: 0.5 },
        PixelFilter::Mitchell {
            b: 1.0 / 3.0,
            c: 1.0 / 3.0,
        },
        PixelFilter::Lanczos { lobes: 3 },
    ];

    #[test]
    fn known_values() {
        let m = PixelFilter::Mitchell {
            b: 1.0 / 3.0,
            c: 1.0 / 3.0,
        };
        // (6 − 2B)/6 at 0; 0 at 2; continuous at 1.
        assert!((m.eval(0.0) - (6.0 - 2.0 / 3.0) / 6.0).abs() < 1e-7);
        assert!(m.eval(2.0).abs() < 1e-12);
        assert!((m.eval(1.0 - 1e-9) - m.eval(1.0 + 1e-9)).abs() < 1e-6);
        let g = PixelFilter::Gaussian { stddev: 0.5 };
        assert_eq!(g.eval(2.0), 0.0);
        assert!((g.eval(0.0) - (1.0 - (-8.0f64).exp())).abs() < 1e-12);
        let l = PixelFilter::Lanczos { lobes: 3 };
        assert!((l.eval(0.0) - 1.0).abs() < 1e-12 && l.eval(1.0).abs() < 1e-12);
        assert_eq!(PixelFilter::Tent { radius: 1.0 }.eval(0.5), 0.5);
    }

    #[test]
    fn the_table_bounds_the_filter() {
        for f in ALL {
            let t = AxisTable::new(f);
            for k in 0..100_000 {
                let x = -t.r + 2.0 * t.r * (k as f64 + 0.5) / 100_000.0;
                let i = (((x + t.r) / t.cell) as usize).min(t.weight.len() - 1);
                assert!(t.weight[i] >= f.eval(x).abs(), "{f:?} at {x}");
            }
        }
    }

    #[test]
    fn integrals_match_closed_forms() {
        let t = AxisTable::new(PixelFilter::Tent { radius: 1.3 });
        let r = 1.3f32 as f64;
        assert!((t.integral(-r, r) - r).abs() < 1e-12);
        // The part below −0.5 is a triangle of base r − 0.5 and height (r − 0.5) / r.
        let below = (r - 0.5) * (r - 0.5) / (2.0 * r);
        assert!((t.integral(-0.5, r) - (r - below)).abs() < 1e-12);
        // Mitchell–Netravali integrates to 1 for any B, C.
        let m = AxisTable::new(PixelFilter::Mitchell { b: 0.2, c: 0.6 });
        assert!((m.integral(-2.0, 2.0) - 1.0).abs() < 1e-12);
    }

    /// xorshift64*: the tests' own uniform stream.
    fn uniforms(seed: u64) -> impl FnMut() -> f32 {
        let mut s = seed.max(1);
        move || {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            ((s.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / (1u64 << 24) as f32
        }
    }

    /// ∫ f(x) xᵏ dx / ∫ f over the window (Simpson's rule, 40 000 panels).
    fn moment(f: PixelFilter, w: Window, k: i32) -> f64 {
        let n = 40_000;
        let h = (w.hi - w.lo) / n as f64;
        let mut acc = 0.0;
        for i in 0..=n {
            let t = w.lo + i as f64 * h;
            let c = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            acc += c * t.powi(k) * f.eval(t);
        }
        acc * h / 3.0 / w.integral
    }

    /// Mean and standard error of `g(offset) · weight` over `n` samples of pixel (x, y).
    fn weighted_mean(
        s: &FilterSampler,
        x: u32,
        y: u32,
        n: usize,
        g: impl Fn(Vec2) -> f64,
    ) -> (f64, f64) {
        let mut u = uniforms(7 + x as u64 * 31 + y as u64);
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let (o, w) = s.sample(x, y, Vec2::new(u(), u()));
            let v = g(o) * w as f64;
            s1 += v;
            s2 += v * v;
        }
        let m = s1 / n as f64;
        (m, ((s2 / n as f64 - m * m).max(0.0) / n as f64).sqrt())
    }

    /// E[g(x)·w] = ∫ f g / ∫ f over the pixel's window: checked for g = 1 and for a ramp, in
    /// the interior, at an edge and at a corner, within 4 standard errors (a family of 5 × 3 ×
    /// 2 = 30 checks at 4σ: a false alarm has probability < 2e-3).
    #[test]
    fn the_weighted_estimate_is_the_filtered_value() {
        for f in ALL {
            let s = FilterSampler::new(f, 16, 9);
            for (x, y) in [(8, 4), (0, 4), (15, 8)] {
                let (wx, wy) = (*s.column(x), *s.row(y));
                let ramp = |o: Vec2| 1.0 + 0.3 * o.x as f64 - 0.2 * o.y as f64;
                let want_ramp = 1.0 + 0.3 * moment(f, wx, 1) - 0.2 * moment(f, wy, 1);
                for (name, g, want) in [
                    (
                        "one",
                        Box::new(|_: Vec2| 1.0) as Box<dyn Fn(Vec2) -> f64>,
                        1.0,
                    ),
                    ("ramp", Box::new(ramp), want_ramp),
                ] {
                    let (m, se) = weighted_mean(&s, x, y, 200_000, g);
                    let tol = 4.0 * se + 1e-9;
                    assert!(
                        (m - want).abs() <= tol,
                        "{f:?} ({x},{y}) {name}: {m} vs {want} ± {tol}"
                    );
                }
            }
        }
    }

    /// The offsets follow the reported density: χ² over 40 equal-width bins of each axis of an
    /// edge pixel, α = 1e-3 per filter (Šidák over the 5 filters: 5e-3 overall).
    #[test]
    fn offsets_follow_the_reported_density() {
        for f in ALL {
            let s = FilterSampler::new(f, 16, 9);
            assert!(chi2_p(&s, false) > 1e-3, "{f:?}");
        }
    }

    /// Planted mutation: a density that ignores the edge truncation must fail the χ² test.
    #[test]
    fn the_chi2_test_catches_a_wrong_density() {
        let s = FilterSampler::new(PixelFilter::Gaussian { stddev: 0.5 }, 16, 9);
        assert!(chi2_p(&s, true) < 1e-6);
    }

    /// χ² p-value of pixel (0, 4)'s x offsets against the reported density of one axis (or,
    /// `mutated`, against the interior pixel's, which ignores the film's edge).
    fn chi2_p(s: &FilterSampler, mutated: bool) -> f64 {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        let (bins, n) = (40usize, 200_000usize);
        let r = s.table.r;
        let mut counts = vec![0f64; bins];
        let mut u = uniforms(99);
        for _ in 0..n {
            let (o, _) = s.sample(0, 4, Vec2::new(u(), u()));
            let b = (((o.x as f64 + r) / (2.0 * r)) * bins as f64) as usize;
            counts[b.min(bins - 1)] += 1.0;
        }
        let px = if mutated { 8 } else { 0 };
        let (mut stat, mut dof) = (0.0, 0usize);
        for (b, &c) in counts.iter().enumerate() {
            // Expected count: the density integrated over the bin (midpoint rule, 256 points).
            let (a, w) = (-r + 2.0 * r * b as f64 / bins as f64, 2.0 * r / bins as f64);
            let p: f64 = (0..256)
                .map(|k| s.axis_pdf(s.column(px), a + w * (k as f64 + 0.5) / 256.0))
                .sum::<f64>()
                * w
                / 256.0;
            let e = p * n as f64;
            if e > 5.0 {
                stat += (c - e) * (c - e) / e;
                dof += 1;
            } else if c > 0.0 && e == 0.0 {
                return 0.0;
            }
        }
        1.0 - ChiSquared::new((dof - 1) as f64).unwrap().cdf(stat)
    }

    /// The second moment E[w·x²] = ∫ f x² / ∫ f at an interior pixel: the first moment of a
    /// symmetric filter is 0 whatever its width, so this is what checks the width.
    #[test]
    fn the_weighted_second_moment_is_the_filters() {
        for f in ALL {
            let s = FilterSampler::new(f, 64, 64);
            let want = moment(f, *s.column(32), 2);
            let (m, se) = weighted_mean(&s, 32, 32, 400_000, |o| (o.x as f64).powi(2));
            assert!((m - want).abs() <= 4.0 * se, "{f:?}: {m} vs {want} ± {se}");
        }
    }

    /// A region's windows are the whole film's, moved: pixel x of a crop starting at x0 has the
    /// window of pixel x − x0 of a film as wide as the crop.
    #[test]
    fn a_region_is_a_film_of_its_own() {
        let f = PixelFilter::Gaussian { stddev: 0.7 };
        let (crop, film) = (
            FilterSampler::with_region(f, [4, 2, 12, 8]),
            FilterSampler::new(f, 8, 6),
        );
        for x in 4..12 {
            let (a, b) = (crop.column(x), film.column(x - 4));
            assert_eq!(
                (a.lo, a.hi, a.integral),
                (b.lo, b.hi, b.integral),
                "x = {x}"
            );
        }
        let u = Vec2::new(0.3, 0.8);
        assert_eq!(crop.sample(4, 7, u), film.sample(0, 5, u));
    }
}
