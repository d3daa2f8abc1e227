//! Area-light test helpers: exact ray–mesh hits, the density of `pdf_li` integrated over
//! direction cells (adaptive along the emitter's silhouette), and a χ² over directions.

use std::f64::consts::PI;

use glam::Vec3;
use luz::lights::{AreaLight, EmitterHit, LightSampleContext, LightSource};

use super::chi2::{Chi2Result, SphericalGrid, chi2_from_counts};

/// Möller–Trumbore in f64 over every triangle of the light: the nearest (prim, point).
pub fn intersect(light: &AreaLight, o: Vec3, d: Vec3) -> Option<EmitterHit> {
    let mesh = light.mesh();
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let mut best: Option<(f64, u32)> = None;
    for prim in 0..mesh.indices().len() as u32 {
        let [a, b, c] = mesh.triangle(prim).map(|v| v.as_dvec3());
        let (e1, e2) = (b - a, c - a);
        let pv = d.cross(e2);
        let det = e1.dot(pv);
        if det.abs() < 1e-14 {
            continue;
        }
        let tv = o - a;
        let u = tv.dot(pv) / det;
        let qv = tv.cross(e1);
        let v = d.dot(qv) / det;
        let t = e2.dot(qv) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= 0.0 {
            continue;
        }
        if best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, prim));
        }
    }
    best.map(|(t, prim)| EmitterHit {
        p: (o + d * t).as_vec3(),
        n: light.face_normal(prim),
        prim,
    })
}

const GL: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189),
    (-0.538_469_310_105_683, 0.478_628_670_499_366),
    (0.0, 0.568_888_888_888_889),
    (0.538_469_310_105_683, 0.478_628_670_499_366),
    (0.906_179_845_938_664, 0.236_926_885_056_189),
];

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
    for (xa, wa) in GL {
        for (xb, wb) in GL {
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
            m += adaptive_mass(
                grid,
                pdf,
                (a0, a1, b0, b1),
                depth - 1,
                force.saturating_sub(1),
            );
        }
    }
    m
}

/// Expected cell probabilities of `grid` from `pdf`: each cell as `sub × sub` sub-cells,
/// refined adaptively along the density's zero boundary (an emitter's silhouette).
pub fn fine_masses(grid: &SphericalGrid, sub: usize, pdf: &impl Fn(Vec3) -> f64) -> Vec<f64> {
    let (nt, np) = (grid.n_theta * sub, grid.n_phi * sub);
    let dt = (grid.omc_max - grid.omc_min) / nt as f64;
    let dp = std::f64::consts::TAU / np as f64;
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

pub fn chi2_dirs(
    grid: &SphericalGrid,
    samples: impl IntoIterator<Item = Option<Vec3>>,
    pdf: impl Fn(Vec3) -> f64,
    sub: usize,
) -> Chi2Result {
    let mut observed = vec![0.0; grid.cells()];
    let (mut n, mut outside) = (0usize, 0usize);
    for s in samples {
        n += 1;
        match s.and_then(|d| grid.cell_of(d)) {
            Some(c) => observed[c] += 1.0,
            None => outside += 1,
        }
    }
    let expected: Vec<f64> = fine_masses(grid, sub, &pdf)
        .into_iter()
        .map(|m| m * n as f64)
        .collect();
    chi2_from_counts(&observed, &expected, outside, n)
}

/// Smallest cos of the angle between `axis` and the directions from `p` to the mesh's vertices
/// (the emitter is convex per triangle, so its directions lie in that cone), with a margin.
pub fn cone_cos(light: &AreaLight, p: Vec3, axis: Vec3) -> f64 {
    let c = light
        .mesh()
        .positions()
        .iter()
        .map(|v| (Vec3::from(*v) - p).normalize().dot(axis) as f64)
        .fold(1.0, f64::min);
    (c.acos() * 1.05).min(PI).cos()
}

pub fn area_pdf_fn<'a>(
    light: &'a AreaLight,
    c: &'a LightSampleContext,
) -> impl Fn(Vec3) -> f64 + 'a {
    move |d: Vec3| match intersect(light, c.p, d) {
        Some(h) => light.pdf_li(c, d, Some(&h)) as f64,
        None => 0.0,
    }
}
