//! Points on emitters, grazing geometry and extreme intensities.

use anyhow::Result;

use super::{CheckContext, Outcome, nonfinite, pixel};

pub fn run(ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let mut out = Vec::new();

    // The camera sees an emissive diffuse quad: exactly its radiance (NEE from the emitter's
    // own plane contributes cos θ = 0).
    let scene = ctx.load("emitter_surface.toml", &[])?;
    let film = ctx.render(&scene, 16, 1)?;
    let (m, _) = pixel(&film, 2, 2);
    out.push(Outcome::new(
        "point on an emissive quad",
        "L = Le (own plane adds 0)",
        3.0,
        m,
        3.0 * 1e-6,
        "f32 rounding",
        nonfinite(&film),
    ));

    // Shading point in the plane of an area light.
    let scene = ctx.load("coplanar_area.toml", &[])?;
    let film = ctx.render(&scene, 256, 2)?;
    let (m, _) = pixel(&film, 0, 0);
    out.push(Outcome::new(
        "shading point in an area light's plane",
        "L_o",
        0.0,
        m,
        0.0,
        "exact: cos θ = 0",
        nonfinite(&film),
    ));

    // Point lights: at 89.99° from the normal, and at 1e30 and 1e-30 W/sr.
    let point_cases: [(&str, f64, f64); 4] = [
        ("point light 89.99° from the normal", 89.99, 1.0),
        ("point light 1e30 W/sr", 30.0, 1e30),
        ("point light 1e-30 W/sr", 30.0, 1e-30),
        ("point light 89.99° and 1e30 W/sr", 89.99, 1e30),
    ];
    for (what, angle, intensity) in point_cases {
        let a = angle.to_radians();
        let (x, y) = (a.sin(), a.cos());
        let ov = vec![
            format!("lights.0.position=[{x:e}, {y:e}, 0.0]"),
            format!("lights.0.intensity=[{intensity:e}, {intensity:e}, {intensity:e}]"),
        ];
        let scene = ctx.load("grazing_point.toml", &ov)?;
        let film = ctx.render(&scene, 1, 3)?;
        let (m, _) = pixel(&film, 0, 0);
        // ρ/π · I cos θ / d², d = 1. In f32 the direction's y component carries an absolute
        // error of a few ulps of 1: relative 16·2^-24 / cos θ.
        let expected = intensity * y / std::f64::consts::PI;
        let rel = 16.0 * f32::EPSILON as f64 / 2.0 / y + 1e-6;
        out.push(Outcome::new(
            what,
            "L_o = ρ I cosθ/(π d²)",
            expected,
            m,
            rel * expected,
            "16 ulp(1)/cos θ + 1e-6 (f32)",
            nonfinite(&film),
        ));
    }
    Ok(out)
}
