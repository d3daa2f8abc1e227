//! The Sobol sampler in the renderer: its error falls faster than the independent sampler's on
//! a smooth direct-lighting integral (a diffuse plane under a sphere light, exact per pixel),
//! both stay unbiased, and the measured relMSE slopes over 4…1024 spp are printed.

mod common;

use common::scenes::load_toml;
use glam::DVec3;
use luz::render::{Control, RenderSettings, render_with};

/// Camera straight down at a diffuse plane (ρ = 0.5) under a sphere light (radius 0.5, centre
/// 2 above the origin, L = 4): pixel centres only, so each pixel's exact value is
/// ρ L sin²θmax cos α at its point.
const PLANE: &str = include_str!("scenes/sobol_plane.toml");

const CENTER: DVec3 = DVec3::new(0.4, 2.0, 0.3);

fn exact(p: DVec3) -> f64 {
    let to = CENTER - p;
    let d2 = to.length_squared();
    let sin2 = 0.25 / d2;
    0.5 * 4.0 * sin2 * (to.y / d2.sqrt())
}

const SPP: [u32; 9] = [4, 8, 16, 32, 64, 128, 256, 512, 1024];
const SEEDS: u64 = 8;

/// Mean over seeds of the relMSE at each spp of `SPP` (prefixes of one render per seed).
fn relmse_curve(sampler: &str) -> Vec<f64> {
    let ov = format!("render.sampler=\"{sampler}\"");
    let scene = load_toml("sobol-plane", PLANE, &[&ov]);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let want: Vec<f64> = (0..w * h)
        .map(|i| {
            let ray = scene
                .camera
                .generate_ray((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            // Pixels that see the light itself are left out (NaN: skipped below).
            let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3().normalize());
            let oc = CENTER - o;
            let miss = oc.length_squared() - oc.dot(d).powi(2) > 0.25;
            let t = -ray.o.y / ray.d.y;
            if miss {
                exact(ray.at(t).as_dvec3())
            } else {
                f64::NAN
            }
        })
        .collect();
    let plane: Vec<usize> = (0..want.len()).filter(|&i| want[i].is_finite()).collect();
    assert!(plane.len() > 200);
    let mut curve = vec![0.0; SPP.len()];
    for seed in 0..SEEDS {
        let settings = RenderSettings {
            spp: 1024,
            seed,
            integrator: scene.integrator,
            pass_spp: 4,
            ..Default::default()
        };
        let mut k = 0;
        render_with(&scene, &settings, None, &mut |p| {
            if k < SPP.len() && p.spp_done == SPP[k] {
                let film = p.film();
                let e: f64 = plane
                    .iter()
                    .map(|&i| ((film.mean(i).x - want[i]) / want[i]).powi(2))
                    .sum::<f64>()
                    / plane.len() as f64;
                curve[k] += e / SEEDS as f64;
                k += 1;
            }
            Control::Continue
        })
        .unwrap();
        assert_eq!(k, SPP.len());
    }
    curve
}

/// Least-squares slope of log relMSE against log spp.
fn slope(curve: &[f64]) -> f64 {
    let xs: Vec<f64> = SPP.iter().map(|&n| (n as f64).ln()).collect();
    let ys: Vec<f64> = curve.iter().map(|e| e.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn sobol_relmse_falls_faster_than_independent_on_the_plane_under_a_sphere() {
    let ind = relmse_curve("independent");
    let sob = relmse_curve("sobol");
    let (si, ss) = (slope(&ind), slope(&sob));
    for (k, n) in SPP.iter().enumerate() {
        eprintln!(
            "spp {n:>5}: relMSE independent {:.3e}, sobol {:.3e}, ratio {:.3}",
            ind[k],
            sob[k],
            sob[k] / ind[k]
        );
    }
    eprintln!("relMSE slope over 4…1024 spp: independent {si:.3}, sobol {ss:.3}");
    // Independent samples: relMSE ∝ 1/n (8 seeds × 256 pixels: the fitted slope is within a
    // few hundredths of −1).
    assert!((si + 1.0).abs() < 0.1, "independent slope {si}");
    // Sobol on this smooth 2-D integrand: measured −2.09 (seeds 0–7), against −1.00 for
    // independent samples. The bound leaves room for other seeds, not for 1/n.
    assert!(ss < -1.7, "sobol slope {ss}");
    assert!(sob[SPP.len() - 1] < 0.2 * ind[SPP.len() - 1]);
}
