//! Far from the origin: the same scene translated and scaled must render the same within the
//! noise, with ulp-scaled ray offsets alone (and camera-relative rebasing at 1e7, where the f32
//! spacing is 1); a fixed-epsilon offset must visibly fail at 1e5.

use anyhow::Result;

use super::{CheckContext, Outcome, nonfinite};
use crate::film::Film;

/// Mean over pixels and channels of (a − b)² / (σa² + σb²), without the largest 2 %: below 1
/// when two renders differ only by independent noise. Allowed up to 1.5 (the per-pixel σ are
/// themselves estimates; acne or leaks push it far higher).
const MAX_D: f64 = 1.5;

fn noise_distance(a: &Film, b: &Film) -> f64 {
    let mut terms = Vec::with_capacity(a.sum.len() * 3);
    for i in 0..a.sum.len() {
        let (ma, mb) = (a.mean(i), b.mean(i));
        let (sa, sb) = (a.std_error(i), b.std_error(i));
        for k in 0..3 {
            let var = sa[k] * sa[k] + sb[k] * sb[k];
            let d = ma[k] - mb[k];
            // Pixels without noise: any difference counts against a tiny σ.
            terms.push(d * d / var.max(1e-12));
        }
    }
    // Silhouette pixels change coverage when f32 quantises the geometry far from the origin
    // (spacing 0.0078 at 1e5): that is not acne or a leak, so the largest TRIM of the terms
    // are dropped. Acne and leaks cover whole regions and survive the trim.
    terms.sort_by(f64::total_cmp);
    let keep = ((terms.len() as f64) * (1.0 - TRIM)) as usize;
    terms[..keep].iter().sum::<f64>() / keep as f64
}

/// Fraction of the largest terms dropped by [`noise_distance`].
const TRIM: f64 = 0.02;

/// [`noise_distance`] is about 1 only for independent samples: with `sobol` (the default) the
/// film's σ overestimate the error and D falls far below 1, so both renders pin the sampler.
const INDEPENDENT: &str = "render.sampler=\"independent\"";

pub fn run(ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let spp = 64;
    let reference = ctx.render(&ctx.load("far.toml", &[INDEPENDENT.to_string()])?, spp, 1)?;
    let cases: [(&str, &[&str], bool); 6] = [
        (
            "translated by 1e3",
            &["world=[{ translate = [1e3, 1e3, 1e3] }]"],
            true,
        ),
        (
            "translated by 1e5",
            &["world=[{ translate = [1e5, 1e5, 1e5] }]"],
            true,
        ),
        ("scaled by 1e-4", &["world=[{ scale = 1e-4 }]"], true),
        ("scaled by 1e4", &["world=[{ scale = 1e4 }]"], true),
        (
            "translated by 1e7, rebased",
            &[
                "world=[{ translate = [1e7, 1e7, 1e7] }]",
                "render.rebase=true",
            ],
            true,
        ),
        (
            "1e5, fixed ε 1e-4 (must fail)",
            &[
                "world=[{ translate = [1e5, 1e5, 1e5] }]",
                "render.ray_offset=1e-4",
            ],
            false,
        ),
    ];
    let mut out = Vec::new();
    for (what, ov, should_match) in cases {
        let ov: Vec<String> = ov
            .iter()
            .chain(&[INDEPENDENT])
            .map(|s| s.to_string())
            .collect();
        let film = ctx.render(&ctx.load("far.toml", &ov)?, spp, 2)?;
        let d = noise_distance(&reference, &film);
        let mut row = Outcome::new(
            &format!("far scene {what}"),
            "D₉₈ = trimmed mean (a−b)²/(σa²+σb²)",
            1.0,
            d,
            MAX_D - 1.0,
            "D ≤ 1.5 (noise only)",
            nonfinite(&film),
        );
        if !should_match {
            // The broken variant must be caught: this row passes when D exceeds the bound.
            row.pass = d.is_finite() && d > MAX_D;
            row.bound = "must exceed 1.5: fixed ε is below an ulp at 1e5".into();
        }
        out.push(row);
    }
    Ok(out)
}
