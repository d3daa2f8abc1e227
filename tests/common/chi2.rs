//! Pearson χ² goodness-of-fit tests for samplers (after Mitsuba's `ChiSquareTest`): histogram the
//! samples, integrate the density the sampler *claims* over the same cells, and compare.
//!
//! Every mass that a cell-based test cannot see goes to one extra "outside" bin: samples that
//! failed (`None`), landed off the grid or are not finite, against `1 − ∫grid pdf`. So a density
//! that integrates to more or less than the samples' share fails, not only a misshapen one.

use glam::{DVec3, Vec2, Vec3};
use luz::geometry::Frame;
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::TAU;

use super::quadrature::{integrate_1d, integrate_2d};

/// Cells expecting fewer samples than this are pooled (Pearson's rule of thumb).
pub const MIN_EXPECTED: f64 = 5.0;
/// A cell expecting fewer samples than this is "empty": any sample in it fails the test.
pub const ZERO_EXPECTED: f64 = 1e-3;

/// Outcome of one χ² test. `passes(α)` requires `p_value ≥ α` and no sample in an empty cell.
#[derive(Clone, Debug)]
pub struct Chi2Result {
    pub p_value: f64,
    pub statistic: f64,
    /// Bins after pooling, minus one.
    pub dof: usize,
    pub n_samples: usize,
    /// Σ expected counts over the grid cells (N · ∫grid pdf).
    pub expected_total: f64,
    /// `1 − ∫grid pdf`: the density's mass off the grid (negative if it integrates above 1).
    pub mass_outside_support: f64,
    /// Samples off the grid, non-finite, or failed (`None`).
    pub observed_outside: usize,
    /// Samples in cells (or the outside bin) whose expected count is below [`ZERO_EXPECTED`].
    pub zero_expected_hits: usize,
}

impl Chi2Result {
    /// One line for `--nocapture` runs: how far from the threshold each case is.
    pub fn report(&self, name: &str) {
        eprintln!(
            "{name}: p = {:.3e}, χ² = {:.1} / {} dof, outside {} (mass {:.2e}), empty-cell hits {}",
            self.p_value,
            self.statistic,
            self.dof,
            self.observed_outside,
            self.mass_outside_support,
            self.zero_expected_hits
        );
    }

    pub fn passes(&self, alpha: f64) -> bool {
        self.zero_expected_hits == 0 && self.p_value >= alpha
    }

    pub fn assert_passes(&self, name: &str, alpha: f64) {
        self.report(name);
        assert!(
            self.passes(alpha),
            "{name}: χ² test rejected at α = {alpha:e}: {self:#?}"
        );
    }

    /// For power checks: a deliberately wrong sampler/pdf pair must be rejected.
    pub fn assert_fails(&self, name: &str, alpha: f64) {
        self.report(name);
        assert!(
            !self.passes(alpha),
            "{name}: broken sampler was not detected at α = {alpha:e}: {self:#?}"
        );
    }
}

/// Pearson's test over grid cells plus the "outside" bin (`observed`/`expected` as counts).
/// Cells expecting < [`MIN_EXPECTED`] are pooled, smallest first, into one bin.
pub fn chi2_from_counts(
    cells_observed: &[f64],
    cells_expected: &[f64],
    observed_outside: usize,
    n_samples: usize,
) -> Chi2Result {
    assert_eq!(cells_observed.len(), cells_expected.len());
    let expected_total: f64 = cells_expected.iter().sum();
    let mass_outside_support = 1.0 - expected_total / n_samples as f64;
    let mut obs = cells_observed.to_vec();
    let mut exp = cells_expected.to_vec();
    obs.push(observed_outside as f64);
    exp.push((n_samples as f64 - expected_total).max(0.0));

    let mut zero_expected_hits = 0usize;
    let mut bins: Vec<(f64, f64)> = Vec::new();
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for (o, e) in obs.into_iter().zip(exp) {
        if e < ZERO_EXPECTED {
            zero_expected_hits += o as usize;
        } else if e < MIN_EXPECTED {
            pool_o += o;
            pool_e += e;
        } else {
            bins.push((o, e));
        }
    }
    if pool_e > 0.0 {
        if pool_e >= MIN_EXPECTED || bins.is_empty() {
            bins.push((pool_o, pool_e));
        } else {
            // Still too small alone: merge into the smallest regular bin.
            let k = (0..bins.len())
                .min_by(|&a, &b| bins[a].1.total_cmp(&bins[b].1))
                .unwrap();
            bins[k].0 += pool_o;
            bins[k].1 += pool_e;
        }
    }
    let statistic: f64 = bins.iter().map(|&(o, e)| (o - e) * (o - e) / e).sum();
    assert!(
        bins.len() >= 2,
        "χ² test needs at least two bins with expected mass"
    );
    let dof = bins.len() - 1;
    let p_value = ChiSquared::new(dof as f64).expect("dof > 0").sf(statistic);
    Chi2Result {
        p_value,
        statistic,
        dof,
        n_samples,
        expected_total,
        mass_outside_support,
        observed_outside,
        zero_expected_hits,
    }
}

/// `1 − cos θ` between a direction and the frame's pole, in f64 and without cancellation
/// (sin² θ / (1 + cos θ) when cos θ > 0), so cones of 1 − cos θmax ≈ 1e-12 still bin correctly.
pub fn one_minus_cos(frame: &Frame, dir: Vec3) -> f64 {
    let d = dir.as_dvec3();
    let (s, t, n) = (frame.s.as_dvec3(), frame.t.as_dvec3(), frame.n.as_dvec3());
    let (x, y, z) = (d.dot(s), d.dot(t), d.dot(n));
    let r2 = x * x + y * y;
    let len = (r2 + z * z).sqrt();
    if z > 0.0 {
        r2 / ((len + z) * len)
    } else {
        1.0 - z / len
    }
}

/// Azimuth of `dir` about the frame's pole, in [0, 2π).
pub fn azimuth(frame: &Frame, dir: Vec3) -> f64 {
    let d = dir.as_dvec3();
    let phi = d.dot(frame.t.as_dvec3()).atan2(d.dot(frame.s.as_dvec3()));
    if phi < 0.0 { phi + TAU } else { phi }
}

/// Cells of equal solid angle over a polar cap or band about `frame.n`: uniform in
/// `t = 1 − cos θ ∈ [omc_min, omc_max]` (the Jacobian of (t, φ) → ω is 1) and in φ.
///
/// The support is kept as `1 − cos θ` rather than cos θ: in f64, cos θmax = 1 − 1e-12 keeps only
/// ~4 significant digits of the cone it bounds.
#[derive(Clone, Copy, Debug)]
pub struct SphericalGrid {
    pub frame: Frame,
    pub omc_min: f64,
    pub omc_max: f64,
    pub n_theta: usize,
    pub n_phi: usize,
}

impl SphericalGrid {
    pub fn sphere(n: Vec3, n_theta: usize, n_phi: usize) -> Self {
        Self::band(n, 0.0, 2.0, n_theta, n_phi)
    }
    pub fn hemisphere(n: Vec3, n_theta: usize, n_phi: usize) -> Self {
        Self::band(n, 0.0, 1.0, n_theta, n_phi)
    }
    /// The cone cos θ ≥ `cos_theta_max` (pass the f32 value the sampler sees, widened).
    pub fn cone(n: Vec3, cos_theta_max: f64, n_theta: usize, n_phi: usize) -> Self {
        Self::band(n, 0.0, 1.0 - cos_theta_max, n_theta, n_phi)
    }
    /// The cone 1 − cos θ ≤ `omc_max`, for cones too narrow to describe by cos θmax.
    pub fn cone_omc(n: Vec3, omc_max: f64, n_theta: usize, n_phi: usize) -> Self {
        Self::band(n, 0.0, omc_max, n_theta, n_phi)
    }
    pub fn band(n: Vec3, omc_min: f64, omc_max: f64, n_theta: usize, n_phi: usize) -> Self {
        assert!(0.0 <= omc_min && omc_min < omc_max && omc_max <= 2.0);
        assert!(n_theta > 0 && n_phi > 0);
        SphericalGrid {
            frame: Frame::from_normal(n.normalize()),
            omc_min,
            omc_max,
            n_theta,
            n_phi,
        }
    }

    pub fn cells(&self) -> usize {
        self.n_theta * self.n_phi
    }

    /// Cell of `dir`, or `None` off the grid. Directions within 1e-5 of the grid's width past
    /// its polar edges are clamped in: f32 rounding of a sample exactly on the edge of the
    /// support is not a sampler bug.
    pub fn cell_of(&self, dir: Vec3) -> Option<usize> {
        if !dir.is_finite() || dir.length_squared() == 0.0 {
            return None;
        }
        let width = self.omc_max - self.omc_min;
        let x = (one_minus_cos(&self.frame, dir) - self.omc_min) / width;
        if !(-1e-5..=1.0 + 1e-5).contains(&x) {
            return None;
        }
        let it = ((x * self.n_theta as f64) as isize).clamp(0, self.n_theta as isize - 1) as usize;
        let ip =
            ((azimuth(&self.frame, dir) / TAU * self.n_phi as f64) as usize).min(self.n_phi - 1);
        Some(it * self.n_phi + ip)
    }

    /// World direction at (t = 1 − cos θ, φ), built in f64 with sin θ = √(t(2 − t)).
    pub fn direction(&self, t: f64, phi: f64) -> Vec3 {
        let sin_theta = (t * (2.0 - t)).max(0.0).sqrt();
        let (s, n) = (self.frame.s.as_dvec3(), self.frame.n.as_dvec3());
        let tt = self.frame.t.as_dvec3();
        let d: DVec3 = s * (sin_theta * phi.cos()) + tt * (sin_theta * phi.sin()) + n * (1.0 - t);
        d.as_vec3()
    }
}

/// Counts of samples per cell, and the number of samples off the cells, not finite or failed.
pub struct Histogram {
    pub observed: Vec<f64>,
    pub outside: usize,
    pub n: usize,
}

impl Histogram {
    /// Counts `cells` cells from each sample's cell (`None`: outside).
    pub fn of_cells(cells: usize, samples: impl IntoIterator<Item = Option<usize>>) -> Self {
        let mut h = Histogram {
            observed: vec![0.0; cells],
            outside: 0,
            n: 0,
        };
        for s in samples {
            h.n += 1;
            match s {
                Some(c) => h.observed[c] += 1.0,
                None => h.outside += 1,
            }
        }
        h
    }

    /// Direction samples on the cells of `grid` (`None` samples are failures).
    pub fn of_directions(
        grid: &SphericalGrid,
        samples: impl IntoIterator<Item = Option<Vec3>>,
    ) -> Self {
        let cells = samples.into_iter().map(|s| s.and_then(|d| grid.cell_of(d)));
        Self::of_cells(grid.cells(), cells)
    }

    /// Points of the chart [0, 1)² on `nu × nv` cells (row-major, u fastest).
    pub fn of_chart(samples: impl IntoIterator<Item = Vec2>, nu: usize, nv: usize) -> Self {
        let cell = |p: Vec2| {
            let inside = p.is_finite() && (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y);
            inside.then(|| {
                let iu = ((p.x as f64 * nu as f64) as usize).min(nu - 1);
                let iv = ((p.y as f64 * nv as f64) as usize).min(nv - 1);
                iv * nu + iu
            })
        };
        Self::of_cells(nu * nv, samples.into_iter().map(cell))
    }

    /// Values on [a, b) in `bins` equal bins.
    pub fn of_line(samples: impl IntoIterator<Item = f64>, a: f64, b: f64, bins: usize) -> Self {
        assert!(a < b && bins > 0);
        let w = (b - a) / bins as f64;
        let cell = |x: f64| {
            let k = (x - a) / w;
            (x.is_finite() && (0.0..bins as f64).contains(&k)).then_some(k as usize)
        };
        Self::of_cells(bins, samples.into_iter().map(cell))
    }

    /// The χ² test of these counts against cell probabilities `masses` (of the same cells).
    pub fn test(&self, masses: &[f64]) -> Chi2Result {
        let n = self.n as f64;
        let expected: Vec<f64> = masses.iter().map(|m| m * n).collect();
        chi2_from_counts(&self.observed, &expected, self.outside, self.n)
    }
}

/// χ² test of a direction sampler against the solid-angle density it claims (cell masses by
/// [`SphericalGrid::cell_masses`]). `None` samples are failures: they count as mass the
/// density must leave off the grid.
pub fn chi2_directions(
    grid: &SphericalGrid,
    samples: impl IntoIterator<Item = Option<Vec3>>,
    pdf: impl Fn(Vec3) -> f64,
) -> Chi2Result {
    Histogram::of_directions(grid, samples).test(&grid.cell_masses(&pdf))
}

/// Probabilities of `bins` equal bins of [a, b] under the density `pdf`.
pub fn line_masses(pdf: impl Fn(f64) -> f64, a: f64, b: f64, bins: usize) -> Vec<f64> {
    let w = (b - a) / bins as f64;
    (0..bins)
        .map(|i| integrate_1d(&pdf, a + i as f64 * w, a + (i + 1) as f64 * w))
        .collect()
}

/// χ² test of samples on [a, b] against a density `pdf` on the real line, with `bins` equal bins.
pub fn chi2_1d(
    samples: &[f64],
    pdf: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    bins: usize,
) -> Chi2Result {
    let h = Histogram::of_line(samples.iter().copied(), a, b, bins);
    h.test(&line_masses(pdf, a, b, bins))
}

/// χ² test of points in the chart [0, 1)² (env-map (u, v), warped squares) on an `nu × nv`
/// grid, given each cell's expected probability `mass(iu, iv)`.
pub fn chi2_chart_mass(
    samples: &[Vec2],
    mass: impl Fn(usize, usize) -> f64,
    nu: usize,
    nv: usize,
) -> Chi2Result {
    let masses: Vec<f64> = (0..nv)
        .flat_map(|iv| (0..nu).map(move |iu| (iu, iv)))
        .map(|(iu, iv)| mass(iu, iv))
        .collect();
    Histogram::of_chart(samples.iter().copied(), nu, nv).test(&masses)
}

/// [`chi2_chart_mass`] with cell masses integrated from a density over [0, 1)².
pub fn chi2_chart(samples: &[Vec2], pdf: impl Fn(Vec2) -> f64, nu: usize, nv: usize) -> Chi2Result {
    let (du, dv) = (1.0 / nu as f64, 1.0 / nv as f64);
    let mass = |iu: usize, iv: usize| {
        let (u0, v0) = (iu as f64 * du, iv as f64 * dv);
        let mut f = |u: f64, v: f64| pdf(Vec2::new(u as f32, v as f32));
        integrate_2d(&mut f, u0, u0 + du, v0, v0 + dv)
    };
    chi2_chart_mass(samples, mass, nu, nv)
}
