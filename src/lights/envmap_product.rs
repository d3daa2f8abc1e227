//! Product sampling of an environment map's warp with the receiver's cosine (`sampling =
//! "product"`): the warp's square is cut into [`CELLS_U`] × [`CELLS_V`] cells, and the
//! receiver's normal into [`BUCKETS`]² buckets of the octahedral map. Each
//! bucket has a table over the cells of mass(c) · g(b, c), g the cosine between the bucket's
//! and the cell's centres, loosened by half their angular radii (so a bright texel in a cell's
//! corner, or a normal at a bucket's edge, is not starved) and floored at [`FLOOR`] (so every
//! direction with radiance keeps a density > 0, behind the surface too: rough dielectrics
//! transmit, and nothing here knows the material). A sample picks a cell from its normal's
//! table, then a point from the warp restricted to that cell. Its density in the warp's square
//! is therefore exactly pmf_b(c) · f(u, v) / mass(c): the warp's, times a factor constant per
//! cell.
//!
//! Why: the warp alone spends a light sample on a low sun the same as on the zenith sky, while
//! a floor lit by the sun at 10° receives only sin 10° ≈ 0.17 of it; and it spends half its
//! samples behind an opaque surface.

use glam::{Vec2, Vec3};

use crate::sampling::{Bilinear2D, Cells, ONE_MINUS_EPSILON};

/// Cells across u (the warp's 2π of longitude).
pub const CELLS_U: usize = 64;
/// Cells down v (π of latitude): with [`CELLS_U`], about 5.6° on a side at the equator.
pub const CELLS_V: usize = 32;
/// Normal buckets per side of the octahedral square (angular radius 3.1° to 7.6°).
pub const BUCKETS: usize = 32;
/// Least cosine factor of a cell (behind the surface, or nearly so).
pub const FLOOR: f32 = 0.05;

/// See the module documentation.
#[derive(Clone, Debug)]
pub struct CosineProduct {
    cells: Cells,
    /// Per bucket: the cells' row CDF (nr + 1 entries) and then, per row, its column CDF
    /// (nc + 1 entries), normalised.
    tables: Vec<f32>,
    stride: usize,
}

/// The octahedral map of unit directions onto [0, 1]² (no inverse trigonometry: the bucket is
/// looked up twice per light sample, and Clarberg's equal-area map costs an `atan`).
fn octahedral(n: Vec3) -> Vec2 {
    let sign = |x: f32| if x >= 0.0 { 1.0 } else { -1.0 };
    let p = n / (n.x.abs() + n.y.abs() + n.z.abs());
    let q = if p.z >= 0.0 {
        Vec2::new(p.x, p.y)
    } else {
        Vec2::new((1.0 - p.y.abs()) * sign(p.x), (1.0 - p.x.abs()) * sign(p.y))
    };
    0.5 * (q + Vec2::ONE)
}

/// The inverse of [`octahedral`] (unit directions).
fn octahedral_inverse(uv: Vec2) -> Vec3 {
    let sign = |x: f32| if x >= 0.0 { 1.0 } else { -1.0 };
    let q = 2.0 * uv - Vec2::ONE;
    let z = 1.0 - q.x.abs() - q.y.abs();
    let q = if z >= 0.0 {
        q
    } else {
        Vec2::new((1.0 - q.y.abs()) * sign(q.x), (1.0 - q.x.abs()) * sign(q.y))
    };
    Vec3::new(q.x, q.y, z).normalize()
}

/// The largest angle between `centre` and the points `at` (a cell's or bucket's boundary).
fn radius(centre: Vec3, at: impl IntoIterator<Item = Vec3>) -> f32 {
    at.into_iter()
        .map(|d| centre.dot(d.normalize()).clamp(-1.0, 1.0).acos())
        .fold(0.0, f32::max)
}

/// The centre and angular radius of the region a map from [0, 1]² to directions makes of the
/// rectangle [lo, hi]: corners and edge midpoints bound it.
fn region(map: impl Fn(Vec2) -> Vec3, lo: Vec2, hi: Vec2) -> (Vec3, f32) {
    let centre = map(0.5 * (lo + hi)).normalize();
    let pts = [0.0, 0.5, 1.0]
        .into_iter()
        .flat_map(|a| [0.0, 0.5, 1.0].map(|b| Vec2::new(a, b)))
        .map(|t| map(lo + (hi - lo) * t));
    (centre, radius(centre, pts))
}

/// A region's centre and the cosine and sine of half its angular radius.
#[derive(Clone, Copy)]
struct Half {
    centre: Vec3,
    cos: f32,
    sin: f32,
}

impl Half {
    fn of((centre, radius): (Vec3, f32)) -> Self {
        let (sin, cos) = (0.5 * radius).sin_cos();
        Half { centre, cos, sin }
    }
}

/// cos(max(0, α − m)), floored at [`FLOOR`], for α the angle between the centres and m the sum
/// of the half radii, by the angle-sum formulas (no inverse cosine in the 2M-pair build).
fn loosened_cos(a: Half, b: Half) -> f32 {
    let (cos_m, sin_m) = (a.cos * b.cos - a.sin * b.sin, a.sin * b.cos + a.cos * b.sin);
    let cos_a = a.centre.dot(b.centre).clamp(-1.0, 1.0);
    if cos_a >= cos_m {
        return 1.0;
    }
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    (cos_a * cos_m + sin_a * sin_m).max(FLOOR)
}

/// Bucket k's table: the row CDF of the cells' mass · g, then each row's column CDF.
fn bucket_table(k: usize, cells: &Cells, cell_regions: &[Half]) -> Vec<f32> {
    let (nc, nr) = cells.shape();
    let b = BUCKETS as f32;
    let lo = Vec2::new((k % BUCKETS) as f32, (k / BUCKETS) as f32) / b;
    let bucket = Half::of(region(octahedral_inverse, lo, lo + Vec2::splat(1.0 / b)));
    let w: Vec<f64> = cell_regions
        .iter()
        .enumerate()
        .map(|(c, &cell)| cells.mass(c) * loosened_cos(bucket, cell) as f64)
        .collect();
    let mut t = Vec::with_capacity(nr + 1 + nr * (nc + 1));
    let row_sums: Vec<f64> = w.chunks(nc).map(|r| r.iter().sum()).collect();
    push_cdf(&mut t, &row_sums);
    for (row, sum) in w.chunks(nc).zip(&row_sums) {
        if *sum > 0.0 {
            push_cdf(&mut t, row);
        } else {
            // Never chosen (zero width in the row CDF); any valid CDF.
            push_cdf(&mut t, &vec![1.0; nc]);
        }
    }
    t
}

/// A CDF over `w` (≥ 0, not all 0), normalised, with `w.len() + 1` entries.
fn push_cdf(out: &mut Vec<f32>, w: &[f64]) {
    let total: f64 = w.iter().sum();
    let mut acc = 0.0f64;
    out.push(0.0);
    for (i, x) in w.iter().enumerate() {
        acc += x;
        out.push(if i + 1 == w.len() {
            1.0
        } else {
            (acc / total) as f32
        });
    }
}

/// The entry i with cdf[i] ≤ xi < cdf[i + 1] of a normalised CDF, and xi remapped to [0, 1).
fn invert(cdf: &[f32], xi: f32) -> (usize, f32) {
    let n = cdf.len() - 1;
    let i = cdf[1..].partition_point(|&c| c <= xi).min(n - 1);
    let w = cdf[i + 1] - cdf[i];
    let r = if w > 0.0 { (xi - cdf[i]) / w } else { 0.5 };
    (i, r.clamp(0.0, ONE_MINUS_EPSILON))
}

impl CosineProduct {
    /// The tables for warp `f`, whose square point (u′, v) is the chart point (u′ + `u_shift`,
    /// v), mapped to a local direction by `uv_to_dir`.
    pub fn new(f: &Bilinear2D, u_shift: f32, uv_to_dir: impl Fn(Vec2) -> Vec3 + Sync) -> Self {
        let cells = f.cells(CELLS_U, CELLS_V);
        let (nc, nr) = cells.shape();
        let chart = |p: Vec2| uv_to_dir(Vec2::new((p.x + u_shift).rem_euclid(1.0), p.y));
        let cell_regions: Vec<Half> = (0..nc * nr)
            .map(|c| {
                let (lo, hi) = cells.bounds(f, c);
                Half::of(region(chart, lo, hi))
            })
            .collect();
        let tables: Vec<Vec<f32>> = {
            use rayon::prelude::*;
            (0..BUCKETS * BUCKETS)
                .into_par_iter()
                .map(|k| bucket_table(k, &cells, &cell_regions))
                .collect()
        };
        CosineProduct {
            cells,
            tables: tables.concat(),
            stride: nr + 1 + nr * (nc + 1),
        }
    }

    /// Bytes the tables and cells take for a warp of `knots` row knots (for the memory limit,
    /// before they are built).
    pub fn claim_bytes(knots: u128) -> u128 {
        let (b, nc, nr) = (BUCKETS as u128, CELLS_U as u128, CELLS_V as u128);
        4 * b * b * (nr + 1 + nr * (nc + 1)) + 16 * nc * knots
    }

    pub fn cells(&self) -> &Cells {
        &self.cells
    }

    pub fn memory_bytes(&self) -> usize {
        4 * self.tables.len() + self.cells.memory_bytes()
    }

    /// The table of the bucket holding unit normal `n` (local frame).
    fn table(&self, n: Vec3) -> &[f32] {
        let q = octahedral(n) * BUCKETS as f32;
        let (i, j) = (q.x as usize, q.y as usize);
        let k = j.min(BUCKETS - 1) * BUCKETS + i.min(BUCKETS - 1);
        &self.tables[k * self.stride..(k + 1) * self.stride]
    }

    /// A cell for normal `n` and `xi`, and `xi` remapped within the choice.
    pub fn sample_cell(&self, n: Vec3, xi: Vec2) -> (usize, Vec2) {
        let (nc, nr) = self.cells.shape();
        let t = self.table(n);
        let (r, yr) = invert(&t[..nr + 1], xi.y);
        let cols = &t[nr + 1 + r * (nc + 1)..nr + 1 + (r + 1) * (nc + 1)];
        let (j, xr) = invert(cols, xi.x);
        (r * nc + j, Vec2::new(xr, yr))
    }

    /// The probability that [`Self::sample_cell`] picks cell `c` for normal `n`.
    pub fn pmf(&self, n: Vec3, c: usize) -> f32 {
        let (nc, nr) = self.cells.shape();
        let t = self.table(n);
        let (j, r) = (c % nc, c / nc);
        let cols = &t[nr + 1 + r * (nc + 1)..];
        (t[r + 1] - t[r]) * (cols[j + 1] - cols[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lights::envmap::uv_to_dir;
    use crate::sampling::SampleStream;
    use crate::sampling::warp::uniform_sphere;

    #[test]
    fn octahedral_map_round_trips() {
        let mut r = SampleStream::new(21, 0, 0, 0);
        for _ in 0..100_000 {
            let n = uniform_sphere(r.next_2d());
            let q = octahedral(n);
            assert!(
                q.cmpge(Vec2::ZERO).all() && q.cmple(Vec2::ONE).all(),
                "{n} → {q}"
            );
            let back = octahedral_inverse(q);
            assert!(back.dot(n) > 1.0 - 1e-5, "{n} → {q} → {back}");
        }
    }

    /// A warp with bright, dim and black columns: for normals all around, the cells' pmf sums
    /// to 1, and every cell with mass has pmf > 0 (the floor), however far behind the normal.
    /// With `FLOOR = 0` it fails (checked once by hand: cells behind the normal get pmf 0).
    #[test]
    fn every_cell_with_mass_keeps_a_probability() {
        let (nu, m) = (97, 41);
        let values: Vec<f32> = (0..nu * m)
            .map(|i| match i % nu {
                0..=9 => 0.0,
                40 => 1e5,
                x => 0.01 * x as f32,
            })
            .collect();
        let knots: Vec<f32> = (0..m).map(|k| k as f32 / (m - 1) as f32).collect();
        let f = Bilinear2D::new(values, nu, knots).unwrap();
        let p = CosineProduct::new(&f, 0.5 / (nu - 1) as f32, uv_to_dir);
        let (nc, nr) = p.cells().shape();
        let mut r = SampleStream::new(22, 0, 0, 0);
        for _ in 0..200 {
            let n = uniform_sphere(r.next_2d());
            let pmf: Vec<f32> = (0..nc * nr).map(|c| p.pmf(n, c)).collect();
            let sum: f64 = pmf.iter().map(|&x| x as f64).sum();
            assert!((sum - 1.0).abs() < 1e-5, "normal {n}: Σ pmf = {sum}");
            for (c, &x) in pmf.iter().enumerate() {
                let mass = p.cells().mass(c);
                assert_eq!(
                    x > 0.0,
                    mass > 0.0,
                    "normal {n}, cell {c}: pmf {x}, mass {mass}"
                );
            }
        }
    }
}
