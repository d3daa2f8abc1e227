//! Tiny and far sphere lights (r/d from 1e-1 to 1e-7 at fixed power), and shading points on,
//! inside and at the centre of a sphere light.

use anyhow::Result;
use glam::{Vec2, Vec3};

use super::{CheckContext, Outcome, nonfinite, pixel};
use crate::lights::{LightSampleContext, LightSource, SphereLight, SphereSampling};
use crate::sampling::rng::SampleStream;

/// Relative f32 rounding allowance of the estimate (a few ulps through direction, cosine and
/// radiance products).
const F32_REL: f64 = 2e-5;

pub fn run(ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let mut out = Vec::new();
    let phi = 1.0f64;
    // The light is 60° above the horizon: 30° from the normal.
    let cos_theta = 0.8660254037844386f64;
    let expected = phi * cos_theta / (4.0 * std::f64::consts::PI.powi(2));
    for k in 1..=7 {
        let r = 10f64.powi(-k);
        let l = phi / (4.0 * std::f64::consts::PI.powi(2) * r * r);
        for (strategy, spp) in [("solid_angle", 256u32), ("area", 65_536)] {
            let seed = k as u64;
            let ov = vec![
                format!("shapes.1.radius={r:e}"),
                format!("shapes.1.emitter.emission=[{l:e}, {l:e}, {l:e}]"),
                format!("shapes.1.emitter.sampling=\"{strategy}\""),
            ];
            let scene = ctx.load("tiny_sphere.toml", &ov)?;
            let film = ctx.render(&scene, spp, seed)?;
            let (m, se) = pixel(&film, 0, 0);
            let stat = 4.0 * se + F32_REL * expected;
            let (tol, bound) = if strategy == "solid_angle" {
                (stat.min(1e-3 * expected), "min(4σ + 2e-5·E, 1e-3·E)")
            } else {
                (stat, "4σ + 2e-5·E (unbiased, noisier)")
            };
            out.push(Outcome::new(
                &format!("tiny sphere r/d=1e-{k}"),
                &format!("L_o = ρE/π, {strategy}, {spp} spp"),
                expected,
                m,
                tol,
                bound,
                nonfinite(&film),
            ));
        }
    }
    // MIS squares light pdfs of order 1/(π (r/d)²): 3e13 at r/d = 1e-7, and 3e19 at 1e-10,
    // whose square overflows f32 (the heuristic is computed as a ratio, so it stays finite).
    // The last row also makes the radiance huge (L·r² fixed, so L = 2.5e18 and 2.5e28).
    for (r, what) in [(1e-7f64, "1e-7"), (1e-10, "1e-10"), (1e-15, "1e-15")] {
        let l = phi / (4.0 * std::f64::consts::PI.powi(2) * r * r);
        let ov = vec![
            format!("shapes.1.radius={r:e}"),
            format!("shapes.1.emitter.emission=[{l:e}, {l:e}, {l:e}]"),
            "render.strategy=\"mis\"".to_string(),
        ];
        let scene = ctx.load("tiny_sphere.toml", &ov)?;
        let film = ctx.render(&scene, 256, 2)?;
        let (m, se) = pixel(&film, 0, 0);
        out.push(Outcome::new(
            &format!("tiny sphere r/d={what}, MIS"),
            "L_o, solid_angle + BSDF, power heur.",
            expected,
            m,
            (4.0 * se + F32_REL * expected).min(1e-3 * expected),
            "min(4σ + 2e-5·E, 1e-3·E)",
            nonfinite(&film),
        ));
    }

    // Inside the light: outward emission is invisible from inside, so exactly 0 everywhere.
    let scene = ctx.load("inside_sphere.toml", &[])?;
    let film = ctx.render(&scene, 64, 3)?;
    let max = (0..film.sum.len())
        .map(|i| film.mean(i).max_element())
        .fold(0.0, f64::max);
    out.push(Outcome::new(
        "points inside a sphere light",
        "max pixel over the plane",
        0.0,
        max,
        0.0,
        "exact: no emission reaches inside",
        nonfinite(&film),
    ));

    // The light API at points on the surface, inside, and at the centre exactly.
    let light = SphereLight::new(
        Vec3::new(0.3, -0.2, 0.1),
        0.5,
        Vec3::splat(4.0),
        SphereSampling::SolidAngle,
    );
    let c = light.center;
    let cases = [
        ("on surface, n outwards", c + Vec3::X * 0.5, Vec3::X),
        ("on surface, n tangent", c + Vec3::Y * 0.5, Vec3::X),
        ("inside", c + Vec3::new(0.1, 0.2, -0.05), Vec3::Y),
        ("at the centre", c, Vec3::Z),
    ];
    for (what, p, n) in cases {
        let lctx = LightSampleContext { p, n };
        let (mut sum, mut bad) = (0.0f64, 0u64);
        let n_samples = 20_000;
        let mut stream = SampleStream::new(7, 0, 0, 0);
        for _ in 0..n_samples {
            let u: Vec2 = stream.next_2d();
            if let Some(s) = light.sample_li(&lctx, u) {
                let pdf_again = light.pdf_li(&lctx, s.wi, None);
                let v = s.radiance.x as f64 * (s.wi.dot(n).max(0.0) as f64) / s.pdf as f64;
                if !v.is_finite() || !s.wi.is_finite() || !pdf_again.is_finite() {
                    bad += 1;
                } else {
                    sum += v;
                }
            }
        }
        // From the surface or inside, every visible point of the sphere faces away: E = 0.
        out.push(Outcome::new(
            &format!("sphere light: p {what}"),
            "E from 20000 light samples",
            0.0,
            sum / n_samples as f64,
            0.0,
            "exact: emission faces away",
            bad,
        ));
    }
    Ok(out)
}
