//! Solid-angle sampling of area lights in its stiff regimes, asked of the light directly: the
//! irradiance estimate E = mean(L |cos θ| / pdf) against Lambert's exact polygon formula, for
//! a point almost in a quad light's plane, a tiny far quad, a huge near quad and a huge near
//! triangle (6.19 sr, just inside the range where triangles are sampled by solid angle).

use anyhow::Result;
use glam::{DVec3, Vec3};

use super::{CheckContext, Outcome};
use crate::lights::{AreaLight, AreaSampling, LightSampleContext, LightSource};
use crate::sampling::SampleStream;

/// Lambert's formula: the irradiance at p (normal n) from a polygon of radiance L that lies
/// wholly above p's horizon, E = L/2 |Σ_i angle(u_i, u_i+1) · n · normalize(u_i × u_i+1)|.
fn polygon_irradiance(p: DVec3, n: DVec3, verts: &[DVec3], l: f64) -> f64 {
    let u: Vec<DVec3> = verts.iter().map(|v| (*v - p).normalize()).collect();
    let mut sum = 0.0;
    for (&a, &b) in u.iter().zip(u.iter().cycle().skip(1)) {
        let c = a.cross(b);
        // The angle by atan2: accurate for the tiny angles of a far polygon.
        let angle = c.length().atan2(a.dot(b));
        sum += angle * n.dot(c.normalize_or_zero());
    }
    0.5 * l * sum.abs()
}

pub fn run(_ctx: &CheckContext) -> Result<Vec<Outcome>> {
    let quad = |c: [f64; 3], ex: [f64; 3], ey: [f64; 3]| {
        let (c, ex, ey) = (DVec3::from(c), DVec3::from(ex), DVec3::from(ey));
        let light = AreaLight::quad(c.as_vec3(), ex.as_vec3(), ey.as_vec3(), Vec3::ONE, false);
        (light, vec![c, c + ex, c + ex + ey, c + ey])
    };
    let tri = |v: [[f64; 3]; 3]| {
        let v = v.map(DVec3::from);
        let light = AreaLight::triangle(
            v[0].as_vec3(),
            v[1].as_vec3(),
            v[2].as_vec3(),
            Vec3::ONE,
            false,
        );
        (light, v.to_vec())
    };
    let cases = [
        (
            "spherical: point 1e-4 off a quad's plane",
            quad([-0.5, -0.5, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            [0.9, 0.1, 1e-4],
            [-1.0, 0.0, 0.0],
        ),
        (
            "spherical: tiny far quad (1e-3 at 100)",
            quad([-5e-4, -5e-4, 0.0], [1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0]),
            [3.0, -2.0, 100.0],
            [0.0, 0.0, -1.0],
        ),
        (
            "spherical: huge near quad (1e3 at 0.01)",
            quad([-500.0, -500.0, 0.0], [1e3, 0.0, 0.0], [0.0, 1e3, 0.0]),
            [1.0, 2.0, 0.01],
            [0.0, 0.0, -1.0],
        ),
        (
            // Ω = 6.19 sr, just inside the spherical range.
            "spherical: huge near triangle (6.19 sr)",
            tri([[-1e3, -1e3, 0.0], [1e3, -1e3, 0.0], [0.0, 1e3, 0.0]]),
            [1.0, 2.0, 10.0],
            [0.0, 0.0, -1.0],
        ),
    ];
    let mut out = Vec::new();
    for (what, (light, verts), p, n) in cases {
        let light = light.with_sampling(AreaSampling::Spherical);
        let (p, n) = (DVec3::from(p), DVec3::from(n).normalize());
        let want = polygon_irradiance(p, n, &verts, 1.0);
        let lctx = LightSampleContext {
            p: p.as_vec3(),
            n: n.as_vec3(),
        };
        let n_samples = 20_000;
        let (mut sum, mut sq, mut bad) = (0.0f64, 0.0f64, 0u64);
        for i in 0..n_samples {
            let u = SampleStream::new(17, 0, 0, i).next_2d();
            let v = match light.sample_li(&lctx, u) {
                Some(s) => s.radiance.x as f64 * s.wi.as_dvec3().dot(n).max(0.0) / s.pdf as f64,
                None => 0.0,
            };
            if v.is_finite() {
                sum += v;
                sq += v * v;
            } else {
                bad += 1;
            }
        }
        let m = sum / n_samples as f64;
        let se = ((sq / n_samples as f64 - m * m).max(0.0) / (n_samples - 1) as f64).sqrt();
        out.push(Outcome::new(
            what,
            "E = mean(L cos/pdf), Lambert exact",
            want,
            m,
            4.0 * se + 1e-5 * want,
            "4σ (20000 samples) + 1e-5 E",
            bad,
        ));
    }
    Ok(out)
}
