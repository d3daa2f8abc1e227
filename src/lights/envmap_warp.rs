//! The warp strategies' density (`warp`, `compensated`, `product`): Mitsuba 3's
//! piecewise-bilinear warp of luminance × sin θ over the map's texel centres, optionally
//! MIS-compensated, optionally times the receiver's cosine ([`CosineProduct`]).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::envmap::{COMPENSATION_FLOOR, RowPlacement, uv_to_dir};
use super::envmap_product::CosineProduct;
use crate::geometry::luminance;
use crate::image::ImageF32;
use crate::sampling::Bilinear2D;

/// The warp strategies' density over the chart, in the shifted coordinate u′ = u − ½/w (mod 1)
/// that puts texel column x at u′ = x/w.
#[derive(Clone, Debug)]
pub struct EnvWarp {
    dist: Bilinear2D,
    u_shift: f32,
    /// The cosine product's tables (strategy `product`).
    product: Option<CosineProduct>,
}

impl EnvWarp {
    /// The warp of a sanitised image for a row placement; `compensate_mean` (the map's mean
    /// luminance over the sphere) is subtracted when given. `None` for a black map.
    pub fn new(img: &ImageF32, rows: RowPlacement, compensate_mean: Option<f32>) -> Option<Self> {
        let (w, h) = (img.width, img.height);
        let lum: Vec<f32> = img.rgb.iter().map(|p| luminance(Vec3::from(*p))).collect();
        let lum = if let Some(mean) = compensate_mean {
            let floor = COMPENSATION_FLOOR * mean;
            lum.iter()
                .map(|&l| if l > 0.0 { (l - mean).max(floor) } else { 0.0 })
                .collect()
        } else {
            lum
        };
        let (knots, rows, sin) = warp_rows(rows, h);
        let nu = w + 1;
        let mut values = Vec::with_capacity(nu * knots.len());
        for (&y, &s) in rows.iter().zip(&sin) {
            let row = &lum[y * w..(y + 1) * w];
            values.extend(row.iter().chain(&row[..1]).map(|&l| l * s));
        }
        let dist = Bilinear2D::new(values, nu, knots)?;
        Some(EnvWarp {
            dist,
            u_shift: 0.5 / w as f32,
            product: None,
        })
    }

    /// With the cosine product's tables.
    pub fn with_product(mut self) -> Self {
        self.product = Some(CosineProduct::new(&self.dist, self.u_shift, uv_to_dir));
        self
    }

    /// The square point of chart point `uv` (the half-texel shift undone).
    fn square(&self, uv: Vec2) -> Vec2 {
        Vec2::new((uv.x - self.u_shift).rem_euclid(1.0), uv.y)
    }

    /// The chart point of square point `p`.
    fn chart(&self, p: Vec2) -> Vec2 {
        let u = p.x + self.u_shift;
        Vec2::new(if u >= 1.0 { u - 1.0 } else { u }, p.y)
    }

    /// Density in (u, v) at chart point `uv` of the product for local unit normal `n`:
    /// pmf(cell) · f / mass(cell). The plain warp's without product tables.
    pub fn pdf_product(&self, uv: Vec2, n: Vec3) -> f32 {
        let Some(prod) = &self.product else {
            return self.pdf(uv);
        };
        let p = self.square(uv);
        if !(0.0..=1.0).contains(&p.y) {
            return 0.0;
        }
        let (f, c) = self.dist.eval_in_cells(prod.cells(), p);
        let mass = prod.cells().mass(c);
        if mass <= 0.0 {
            return 0.0;
        }
        (prod.pmf(n, c) as f64 * f as f64 / mass) as f32
    }

    /// A chart point drawn from [`Self::pdf_product`] for local unit normal `n`.
    pub fn sample_product(&self, xi: Vec2, n: Vec3) -> Vec2 {
        let Some(prod) = &self.product else {
            return self.sample(xi);
        };
        let (c, xi) = prod.sample_cell(n, xi);
        self.chart(self.dist.sample_in_cell(prod.cells(), c, xi))
    }

    /// Density in (u, v) at chart point `uv`.
    pub fn pdf(&self, uv: Vec2) -> f32 {
        self.dist.pdf(self.square(uv))
    }

    /// A chart point drawn from [`Self::pdf`].
    pub fn sample(&self, xi: Vec2) -> Vec2 {
        self.chart(self.dist.sample(xi))
    }

    pub fn memory_bytes(&self) -> usize {
        self.dist.memory_bytes() + self.product.as_ref().map_or(0, |p| p.memory_bytes())
    }
}

/// The warp's row knots in v, the image row at each knot, and each knot's sin θ weight.
fn warp_rows(rows: RowPlacement, h: usize) -> (Vec<f32>, Vec<usize>, Vec<f32>) {
    match rows {
        RowPlacement::Poles if h >= 2 => {
            let n = (h - 1) as f32;
            let pole = (0.25 * PI / n).sin();
            let knots: Vec<f32> = (0..h).map(|y| y as f32 / n).collect();
            let sin = (0..h)
                .map(|y| (y as f32 / n * PI).sin().max(pole))
                .collect();
            (knots, (0..h).collect(), sin)
        }
        // Centres (or a one-row map in either placement, constant in v): row y at (y + ½)/h,
        // and the polar bands [0, ½/h] and [1 − ½/h, 1] repeat the first and last rows.
        _ => {
            let mut knots = vec![0.0f32];
            knots.extend((0..h).map(|y| (y as f32 + 0.5) / h as f32));
            knots.push(1.0);
            let mut idx = vec![0usize];
            idx.extend(0..h);
            idx.push(h - 1);
            let sin = idx
                .iter()
                .map(|&y| ((y as f32 + 0.5) / h as f32 * PI).sin())
                .collect();
            (knots, idx, sin)
        }
    }
}
