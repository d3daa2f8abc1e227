//! Quadrature shared by the tests: Gauss–Legendre rules in one and two dimensions, cell masses
//! of a density over a [`SphericalGrid`] (plain, and adaptive along an emitter's silhouette),
//! and masses of an environment density integrated in its (u, v) chart.

use std::f64::consts::{PI, TAU};

use glam::{Vec2, Vec3};
use luz::lights::envmap::uv_to_dir;

use super::chi2::SphericalGrid;

/// 5-point Gauss–Legendre nodes and weights on [−1, 1]: exact for polynomials of degree 9 per
/// cell, and exact for the piecewise-constant densities whose steps lie on cell edges.
pub const GL5: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189),
    (-0.538_469_310_105_683, 0.478_628_670_499_366),
    (0.0, 0.568_888_888_888_889),
    (0.538_469_310_105_683, 0.478_628_670_499_366),
    (0.906_179_845_938_664, 0.236_926_885_056_189),
];

/// ∫ f over [a, b] by 5-point Gauss–Legendre.
pub fn integrate_1d(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (h, c) = (0.5 * (b - a), 0.5 * (a + b));
    h * GL5.iter().map(|&(x, w)| w * f(c + h * x)).sum::<f64>()
}

/// ∫∫ f over [x0, x1] × [y0, y1] by tensor Gauss–Legendre.
pub fn integrate_2d(
    f: &mut impl FnMut(f64, f64) -> f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
) -> f64 {
    let (hx, hy) = (0.5 * (x1 - x0), 0.5 * (y1 - y0));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let mut s = 0.0;
    for (xi, wi) in GL5 {
        for (yj, wj) in GL5 {
            s += wi * wj * f(cx + hx * xi, cy + hy * yj);
        }
    }
    s * hx * hy
}

impl SphericalGrid {
    /// Expected probability of each cell under `pdf` (per steradian), 5 × 5 Gauss–Legendre per
    /// cell in (t = 1 − cos θ, φ), where the solid-angle Jacobian is 1.
    pub fn cell_masses(&self, pdf: &impl Fn(Vec3) -> f64) -> Vec<f64> {
        let dt = (self.omc_max - self.omc_min) / self.n_theta as f64;
        let dp = TAU / self.n_phi as f64;
        let mut f = |t: f64, phi: f64| pdf(self.direction(t, phi));
        let mut m = Vec::with_capacity(self.cells());
        for it in 0..self.n_theta {
            let t0 = self.omc_min + it as f64 * dt;
            for ip in 0..self.n_phi {
                let p0 = ip as f64 * dp;
                m.push(integrate_2d(&mut f, t0, t0 + dt, p0, p0 + dp));
            }
        }
        m
    }
}

/// ∫ pdf over the (t = 1 − cos θ, φ) rectangle by 5 × 5 Gauss–Legendre, split in four while
/// the nodes disagree on whether the density is zero (the emitter's silhouette crosses).
fn adaptive_mass(
    grid: &SphericalGrid,
    pdf: &impl Fn(Vec3) -> f64,
    (t0, t1, p0, p1): (f64, f64, f64, f64),
    depth: u32,
    force: u32,
) -> f64 {
    let (ht, hp) = (0.5 * (t1 - t0), 0.5 * (p1 - p0));
    let (ct, cp) = (0.5 * (t0 + t1), 0.5 * (p0 + p1));
    let (mut sum, mut zeros) = (0.0, 0);
    for (xa, wa) in GL5 {
        for (xb, wb) in GL5 {
            let f = pdf(grid.direction(ct + ht * xa, cp + hp * xb));
            zeros += (f == 0.0) as usize;
            sum += wa * wb * f;
        }
    }
    if depth == 0 || (force == 0 && (zeros == 0 || zeros == 25)) {
        return sum * ht * hp;
    }
    let mut m = 0.0;
    for (a0, a1) in [(t0, ct), (ct, t1)] {
        for (b0, b1) in [(p0, cp), (cp, p1)] {
            let rect = (a0, a1, b0, b1);
            m += adaptive_mass(grid, pdf, rect, depth - 1, force.saturating_sub(1));
        }
    }
    m
}

/// Expected cell probabilities of `grid` from `pdf`: each cell as `sub × sub` sub-cells,
/// refined adaptively along the density's zero boundary (an emitter's silhouette).
pub fn silhouette_masses(grid: &SphericalGrid, sub: usize, pdf: &impl Fn(Vec3) -> f64) -> Vec<f64> {
    let (nt, np) = (grid.n_theta * sub, grid.n_phi * sub);
    let dt = (grid.omc_max - grid.omc_min) / nt as f64;
    let dp = TAU / np as f64;
    let rect = |it: usize, ip: usize| {
        let (t0, p0) = (grid.omc_min + it as f64 * dt, ip as f64 * dp);
        (t0, t0 + dt, p0, p0 + dp)
    };
    let fine: Vec<f64> = (0..nt * np)
        .map(|k| adaptive_mass(grid, pdf, rect(k / np, k % np), 6, 0))
        .collect();
    // A silhouette corner can slip between the nodes of a zero sub-cell: re-integrate, split
    // three levels deep, every zero sub-cell next to one with mass.
    let mut m = vec![0.0; grid.cells()];
    for it in 0..nt {
        for ip in 0..np {
            let mut v = fine[it * np + ip];
            if v == 0.0 {
                let near = (it.saturating_sub(1)..(it + 2).min(nt)).any(|a| {
                    [np - 1, 0, 1]
                        .iter()
                        .any(|&o| fine[a * np + (ip + o) % np] > 0.0)
                });
                if near {
                    v = adaptive_mass(grid, pdf, rect(it, ip), 7, 3);
                }
            }
            m[(it / sub) * grid.n_phi + ip / sub] += v;
        }
    }
    m
}

/// The midpoints of an `fu × fv` grid over the chart [0, 1)² of an environment map, each with
/// its world direction (through `to_world`) and its solid angle 2π² sin θ du dv.
pub fn chart_midpoints(
    fu: usize,
    fv: usize,
    to_world: impl Fn(Vec3) -> Vec3,
) -> impl Iterator<Item = (usize, usize, Vec3, f64)> {
    (0..fv).flat_map(move |j| {
        let v = (j as f64 + 0.5) / fv as f64;
        let dw = 2.0 * PI * PI * (PI * v).sin() / (fu * fv) as f64;
        let to_world = &to_world;
        (0..fu)
            .map(|i| {
                let u = (i as f64 + 0.5) / fu as f64;
                (i, Vec2::new(u as f32, v as f32))
            })
            .map(move |(i, uv)| (i, j, to_world(uv_to_dir(uv)), dw))
            .collect::<Vec<_>>()
    })
}

/// Chart cell masses ∫∫ p(u, v) du dv with p(u, v) = pdf(ω(u, v)) · 2π² sin θ, from the
/// centres of `sub × sub` sub-cells (exact for a table whose cells the sub-cells tile).
pub fn chart_masses(
    nu: usize,
    nv: usize,
    sub: usize,
    to_world: impl Fn(Vec3) -> Vec3,
    pdf: &impl Fn(Vec3) -> f64,
) -> Vec<f64> {
    let mut m = vec![0.0; nu * nv];
    for (i, j, d, dw) in chart_midpoints(nu * sub, nv * sub, to_world) {
        m[(j / sub) * nu + i / sub] += pdf(d) * dw;
    }
    m
}

/// Direction-grid cell probabilities of an environment density, integrated in the chart:
/// Σ over an `fu × fv` midpoint grid in (u, v) of pdf(ω) · 2π² sin θ du dv into the cell of ω.
/// Exact where the pdf's 1/sin θ would defeat quadrature in direction space.
pub fn chart_direction_masses(
    grid: &SphericalGrid,
    fu: usize,
    fv: usize,
    to_world: impl Fn(Vec3) -> Vec3,
    pdf: &impl Fn(Vec3) -> f64,
) -> Vec<f64> {
    let mut m = vec![0.0; grid.cells()];
    for (_, _, d, dw) in chart_midpoints(fu, fv, to_world) {
        if let Some(c) = grid.cell_of(d) {
            m[c] += pdf(d) * dw;
        }
    }
    m
}
