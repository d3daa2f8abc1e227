//! The `table` strategy's weights (luz's earlier env-map sampler, kept for comparison): per
//! cell of a grid in (u, v), an upper bound of the filtered luminance times the max of sin θ
//! over the cell's rows.

use std::f32::consts::PI;

use glam::Vec3;

use super::envmap::{RowPlacement, TableBound};
use crate::geometry::luminance;
use crate::image::ImageF32;

/// The importance weights (row-major, row = v) for a sanitised image: luminance bound per cell
/// times the max of sin θ over the cell's row.
pub fn importance_weights(img: &ImageF32, tw: usize, th: usize, bound: TableBound) -> Vec<f32> {
    importance_weights_placed(img, tw, th, bound, RowPlacement::Centres)
}

/// [`importance_weights`] for either row placement: with [`RowPlacement::Poles`] a cell's
/// rows are those whose bilinear support overlaps its v range mapped to t.
pub fn importance_weights_placed(
    img: &ImageF32,
    tw: usize,
    th: usize,
    bound: TableBound,
    rows: RowPlacement,
) -> Vec<f32> {
    let (w, h) = (img.width as i64, img.height as i64);
    let lum: Vec<f32> = img.rgb.iter().map(|p| luminance(Vec3::from(*p))).collect();
    // Texel range [lo, hi] (inclusive, unwrapped) that can influence [c0, c1] of n cells.
    let range = |c: usize, n: usize, size: i64| -> (i64, i64) {
        let (s0, s1) = (c as f64 / n as f64, (c + 1) as f64 / n as f64);
        match bound {
            TableBound::FilteredMax => (
                (s0 * size as f64 - 0.5).floor() as i64,
                (s1 * size as f64 - 0.5).floor() as i64 + 1,
            ),
            TableBound::RawTexels => {
                // Texel centres (x + ½)/size in [s0, s1).
                let lo = (s0 * size as f64 - 0.5).ceil() as i64;
                let hi = ((s1 * size as f64 - 0.5).ceil() as i64 - 1).max(lo);
                (lo, hi)
            }
        }
    };
    let mut out = vec![0.0f32; tw * th];
    for j in 0..th {
        let (y0, y1) = match rows {
            RowPlacement::Centres => range(j, th, h),
            RowPlacement::Poles => {
                // v ∈ [j/th, (j+1)/th] reads rows around y = v (h − 1).
                let s = (h - 1).max(0) as f64;
                (
                    (j as f64 / th as f64 * s).floor() as i64,
                    ((j + 1) as f64 / th as f64 * s).floor() as i64 + 1,
                )
            }
        };
        let (t0, t1) = (j as f32 / th as f32 * PI, (j + 1) as f32 / th as f32 * PI);
        let sin_max = if t0 <= PI / 2.0 && t1 >= PI / 2.0 {
            1.0
        } else {
            t0.sin().max(t1.sin())
        };
        for i in 0..tw {
            let (x0, x1) = range(i, tw, w);
            let mut m = 0.0f32;
            for y in y0..=y1 {
                let yy = y.clamp(0, h - 1) as usize;
                for x in x0..=x1 {
                    let xx = x.rem_euclid(w) as usize;
                    m = m.max(lum[yy * w as usize + xx]);
                }
            }
            out[j * tw + i] = m * sin_max;
        }
    }
    out
}
