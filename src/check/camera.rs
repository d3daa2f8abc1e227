//! Extreme cameras and films, and camera rays tangent to a sphere: a white sphere under a
//! constant sky renders exactly 1 everywhere (zero-variance cosine sampling).

use anyhow::Result;

use super::{CheckContext, Outcome, nonfinite};

pub fn run(ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let cases: [(&str, &[&str], u32); 6] = [
        ("rays tangent to a sphere", &[], 16),
        ("fov 0.01°", &["camera.fov=0.01"], 4),
        (
            "fov 179°",
            &["camera.fov=179.0", "camera.to=[0.0, 0.0, 0.0]"],
            4,
        ),
        ("1×1 image", &["camera.resolution=[1, 1]"], 4),
        ("16384×1 image", &["camera.resolution=[16384, 1]"], 1),
        (
            "1 spp",
            &["camera.resolution=[64, 64]", "camera.fov=60.0"],
            1,
        ),
    ];
    let mut out = Vec::new();
    for (what, ov, spp) in cases {
        let ov: Vec<String> = ov.iter().map(|s| s.to_string()).collect();
        let scene = ctx.load("white_furnace.toml", &ov)?;
        let film = ctx.render(&scene, spp, 5)?;
        let max_dev = (0..film.sum.len())
            .map(|i| (film.mean(i) - glam::DVec3::ONE).abs().max_element())
            .fold(0.0, f64::max);
        out.push(Outcome::new(
            &format!("white furnace, {what}"),
            &format!("max |L − 1| over pixels, {spp} spp"),
            0.0,
            max_dev,
            1e-5,
            "f32 rounding (zero-variance estimator)",
            nonfinite(&film),
        ));
    }
    Ok(out)
}
