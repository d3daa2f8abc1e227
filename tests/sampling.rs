//! χ² goodness-of-fit tests of the sampling warps and distributions, and power checks that the
//! harness in `tests/common/chi2.rs` rejects samplers whose claimed density is wrong.

mod common;

use common::chi2::{
    Chi2Result, SphericalGrid, chi2_1d, chi2_chart, chi2_directions, one_minus_cos,
};
use common::stats::sidak_alpha;
use glam::{Vec2, Vec3};
use luz::geometry::Frame;
use luz::sampling::warp::*;
use luz::sampling::{Distribution1D, Distribution2D, SampleStream};
use std::f64::consts::{FRAC_1_PI, PI, TAU};

const N: usize = 1_000_000;
/// Tests that a correct sampler must pass; α is Šidák-corrected over all of them.
const N_PASS_TESTS: usize = 11;

fn alpha() -> f64 {
    sidak_alpha(0.01, N_PASS_TESTS)
}

/// The i-th sample's 2-D uniform, from its own counter-based stream (as the renderer will).
fn u2(seed: u64, i: usize) -> Vec2 {
    SampleStream::new(seed, 0, 0, i as u32).next_2d()
}

fn tilted() -> Vec3 {
    Vec3::new(0.3, -0.5, 0.8).normalize()
}

fn directions(
    seed: u64,
    frame: Frame,
    warp: impl Fn(Vec2) -> Vec3,
) -> impl Iterator<Item = Option<Vec3>> {
    (0..N).map(move |i| Some(frame.to_world(warp(u2(seed, i)))))
}

fn cos_theta(frame: &Frame, d: Vec3) -> f64 {
    1.0 - one_minus_cos(frame, d)
}

// ---------------------------------------------------------------- correct samplers must pass

#[test]
fn cosine_hemisphere_passes() {
    let grid = SphericalGrid::hemisphere(tilted(), 16, 32);
    let f = grid.frame;
    let r = chi2_directions(&grid, directions(1, f, cosine_hemisphere), |d| {
        cos_theta(&f, d).max(0.0) * FRAC_1_PI
    });
    r.assert_passes("cosine hemisphere", alpha());
    // And the claimed pdf is the one the module exports.
    assert!((cosine_hemisphere_pdf(0.5) as f64 - 0.5 * FRAC_1_PI).abs() < 1e-7);
}

#[test]
fn uniform_hemisphere_passes() {
    let grid = SphericalGrid::hemisphere(-Vec3::Z, 16, 32);
    let pdf = uniform_hemisphere_pdf() as f64;
    let r = chi2_directions(&grid, directions(2, grid.frame, uniform_hemisphere), |d| {
        if cos_theta(&grid.frame, d) >= 0.0 {
            pdf
        } else {
            0.0
        }
    });
    r.assert_passes("uniform hemisphere", alpha());
}

#[test]
fn uniform_sphere_passes() {
    let grid = SphericalGrid::sphere(tilted(), 24, 32);
    let pdf = uniform_sphere_pdf() as f64;
    let r = chi2_directions(
        &grid,
        directions(3, Frame::from_normal(Vec3::Z), uniform_sphere),
        |_| pdf,
    );
    r.assert_passes("uniform sphere", alpha());
    assert!(r.mass_outside_support.abs() < 1e-6, "{r:?}");
}

fn cone_pdf(frame: Frame, omc_max: f64) -> impl Fn(Vec3) -> f64 {
    // The support test tolerates f32 rounding of samples on the cone's edge.
    move |d| {
        if one_minus_cos(&frame, d) <= omc_max * (1.0 + 1e-6) {
            1.0 / (TAU * omc_max)
        } else {
            0.0
        }
    }
}

#[test]
fn uniform_cone_passes() {
    let cos_max = 0.6f32;
    // Grid on the whole sphere: the sampler must leave everything outside the cone empty.
    let grid = SphericalGrid::sphere(tilted(), 40, 16);
    let r = chi2_directions(
        &grid,
        directions(4, grid.frame, |u| uniform_cone(u, cos_max)),
        cone_pdf(grid.frame, 1.0 - cos_max as f64),
    );
    r.assert_passes("uniform cone (cos θmax 0.6)", alpha());
}

#[test]
fn tiny_cone_passes() {
    // cos θmax = 1 − 1e-6 in f32; the grid covers only the cone (1 − cos θ ≤ 1e-6), so the
    // test resolves its inside. Pole along z so that the f32 frame change adds no rounding.
    let cos_max = 1.0f32 - 1e-6;
    let omc = 1.0 - cos_max as f64;
    let grid = SphericalGrid::cone(Vec3::Z, cos_max as f64, 32, 16);
    let r = chi2_directions(
        &grid,
        directions(5, grid.frame, |u| uniform_cone(u, cos_max)),
        cone_pdf(grid.frame, omc),
    );
    r.assert_passes("uniform cone (1 − cos θmax = 1e-6)", alpha());
    assert_eq!(r.observed_outside, 0);
}

#[test]
fn stable_cone_from_sin2_1e_12_passes() {
    // A sphere light at r/d = 1e-6: sin² θmax = 1e-12, far below what cos θ resolves in f32.
    let omc = one_minus_cos_from_sin2(1e-12);
    let grid = SphericalGrid::cone_omc(Vec3::Z, omc as f64, 32, 16);
    let r = chi2_directions(
        &grid,
        directions(6, grid.frame, |u| uniform_cone_stable(u, omc).dir),
        cone_pdf(grid.frame, omc as f64),
    );
    r.assert_passes("stable cone (sin² θmax = 1e-12)", alpha());
    assert_eq!(r.observed_outside, 0);
}

#[test]
fn concentric_disk_passes() {
    // (r², φ/2π) of a uniform disk point is uniform on the unit square.
    let pts: Vec<Vec2> = (0..N)
        .map(|i| {
            let d = concentric_disk(u2(7, i));
            let phi = (d.y as f64).atan2(d.x as f64).rem_euclid(TAU);
            Vec2::new(d.length_squared(), (phi / TAU) as f32)
        })
        .collect();
    chi2_chart(&pts, |_| 1.0, 16, 32).assert_passes("concentric disk", alpha());
}

/// (w², b0/w) with w = b0 + b1: uniform on the square exactly when (b0, b1) is uniform on the
/// triangle (w has density 2w, b0/w is uniform and independent of it).
fn triangle_chart(b: (f32, f32, f32)) -> Vec2 {
    let w = b.0 as f64 + b.1 as f64;
    Vec2::new(
        (w * w) as f32,
        if w > 0.0 {
            (b.0 as f64 / w) as f32
        } else {
            0.0
        },
    )
}

#[test]
fn uniform_triangle_passes() {
    let pts: Vec<Vec2> = (0..N)
        .map(|i| triangle_chart(uniform_triangle(u2(8, i))))
        .collect();
    chi2_chart(&pts, |_| 1.0, 32, 32).assert_passes("uniform triangle", alpha());
}

/// An environment-map-like luminance on an equirectangular (u = φ/2π, v = θ/π) chart.
fn env_weights(nu: usize, nv: usize, with_sin_theta: bool) -> Vec<f32> {
    let mut w = Vec::with_capacity(nu * nv);
    for iv in 0..nv {
        let theta = PI * (iv as f64 + 0.5) / nv as f64;
        for iu in 0..nu {
            let phi = TAU * (iu as f64 + 0.5) / nu as f64;
            let sun = (-40.0 * ((phi - 2.0).powi(2) + (theta - 0.7).powi(2))).exp();
            let l = 0.2
                + 0.8 * theta.cos().max(0.0)
                + 30.0 * sun
                + if iu % 9 == 0 { 0.0 } else { 0.05 };
            let s = if with_sin_theta { theta.sin() } else { 1.0 };
            w.push((l * s) as f32);
        }
    }
    w
}

#[test]
fn distribution_2d_passes() {
    let (nu, nv) = (32, 16);
    let d = Distribution2D::new(&env_weights(nu, nv, true), nu, nv);
    let pts: Vec<Vec2> = (0..N).map(|i| d.sample_continuous(u2(9, i)).0).collect();
    chi2_chart(&pts, |uv| d.pdf(uv) as f64, nu, nv).assert_passes("Distribution2D", alpha());
}

#[test]
fn distribution_1d_passes() {
    let w = [0.5f32, 0.0, 2.0, 3.0, 0.1, 0.0, 0.0, 1.0, 4.0, 0.25];
    let d = Distribution1D::new(&w);
    let xs: Vec<f64> = (0..N)
        .map(|i| d.sample_continuous(u2(10, i).x).0 as f64)
        .collect();
    // Two histogram bins per bucket: the sampler must also be uniform within buckets.
    chi2_1d(&xs, |x| d.pdf(x as f32) as f64, 0.0, 1.0, 2 * w.len())
        .assert_passes("Distribution1D", alpha());
}

#[test]
fn uniform_cone_on_its_own_grid_passes() {
    // A wide cone (beyond the hemisphere) on a cone-only grid.
    let cos_max = -0.3f32;
    let grid = SphericalGrid::cone(tilted(), cos_max as f64, 24, 24);
    let r = chi2_directions(
        &grid,
        directions(11, grid.frame, |u| uniform_cone(u, cos_max)),
        cone_pdf(grid.frame, 1.0 - cos_max as f64),
    );
    r.assert_passes("uniform cone (cos θmax −0.3)", alpha());
}

// ------------------------------------------------------- power: broken samplers must fail

fn must_fail(name: &str, r: Chi2Result) {
    r.assert_fails(name, alpha());
}

#[test]
fn power_pdf_off_by_five_percent_fails() {
    let grid = SphericalGrid::sphere(tilted(), 24, 32);
    let pdf = 1.05 * uniform_sphere_pdf() as f64;
    let r = chi2_directions(
        &grid,
        directions(101, Frame::from_normal(Vec3::Z), uniform_sphere),
        |_| pdf,
    );
    must_fail("uniform sphere with pdf × 1.05", r);
}

#[test]
fn power_cosine_sampler_claiming_uniform_fails() {
    let grid = SphericalGrid::hemisphere(tilted(), 16, 32);
    let pdf = uniform_hemisphere_pdf() as f64;
    let r = chi2_directions(
        &grid,
        directions(102, grid.frame, cosine_hemisphere),
        |_| pdf,
    );
    must_fail("cosine sampler, uniform pdf", r);
}

#[test]
fn power_distribution_2d_missing_sin_theta_fails() {
    // The sampler forgets the sin θ row weight; the pdf is the correct one.
    let (nu, nv) = (32, 16);
    let good = Distribution2D::new(&env_weights(nu, nv, true), nu, nv);
    let bad = Distribution2D::new(&env_weights(nu, nv, false), nu, nv);
    let pts: Vec<Vec2> = (0..N)
        .map(|i| bad.sample_continuous(u2(103, i)).0)
        .collect();
    must_fail(
        "Distribution2D without sin θ",
        chi2_chart(&pts, |uv| good.pdf(uv) as f64, nu, nv),
    );
}

#[test]
fn power_naive_f32_tiny_cone_fails() {
    // cos θ = 1 − u(1 − cos θmax) then sin θ = √(1 − cos² θ) in f32: cos θ takes ~17 values
    // inside a 1e-6 cone, so the samples collapse onto rings.
    let cos_max = 1.0f32 - 1e-6;
    let grid = SphericalGrid::cone(Vec3::Z, cos_max as f64, 32, 16);
    let naive = |u: Vec2| {
        let c = 1.0 - u.x * (1.0 - cos_max);
        let s = (1.0 - c * c).max(0.0).sqrt();
        let (sp, cp) = (TAU as f32 * u.y).sin_cos();
        Vec3::new(s * cp, s * sp, c)
    };
    let r = chi2_directions(
        &grid,
        directions(104, grid.frame, naive),
        cone_pdf(grid.frame, 1.0 - cos_max as f64),
    );
    must_fail("naive f32 tiny cone", r);
}

#[test]
fn power_failed_samples_are_counted() {
    // A sampler that silently drops 2% of its samples while claiming the full density.
    let grid = SphericalGrid::hemisphere(Vec3::Z, 16, 32);
    let f = grid.frame;
    let samples = (0..N).map(|i| {
        if i % 50 == 0 {
            None
        } else {
            Some(cosine_hemisphere(u2(105, i)))
        }
    });
    let r = chi2_directions(&grid, samples, |d| cos_theta(&f, d).max(0.0) * FRAC_1_PI);
    assert_eq!(r.observed_outside, N / 50);
    must_fail("2% dropped samples", r);
}

#[test]
fn power_samples_outside_the_support_fail() {
    // A cone sampler that leaks 0.1% of samples just past θmax: cells outside the cone expect 0.
    let cos_max = 0.6f32;
    let grid = SphericalGrid::sphere(tilted(), 40, 16);
    // Leaked samples sit on the rim of the cos θ = 0.57 cone, inside the (0.40, 0.45) grid band.
    let leaky = |u: Vec2| {
        if u.x < 0.001 {
            uniform_cone(Vec2::new(1.0, u.y), 0.57)
        } else {
            uniform_cone(u, cos_max)
        }
    };
    let r = chi2_directions(
        &grid,
        directions(106, grid.frame, leaky),
        cone_pdf(grid.frame, 1.0 - cos_max as f64),
    );
    assert!(r.zero_expected_hits > 0, "{r:?}");
    must_fail("leaky cone", r);
}

#[test]
fn sidak_alpha_is_the_exact_correction() {
    let a = sidak_alpha(0.01, 10);
    assert!(((1.0 - a).powi(10) - 0.99).abs() < 1e-12);
    assert!((sidak_alpha(0.05, 1) - 0.05).abs() < 1e-15);
}
