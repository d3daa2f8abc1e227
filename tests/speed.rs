//! The per-sample savings change no pixel: skipping a path's last ray where no emission can be
//! reached, and adaptive pass sizes. (Their speed lives in `benches/peers.py`, not here.)

mod common;

use common::scenes::load_toml;
use luz::render::{RenderSettings, next_pass_spp, render};

const POINT_LIT: &str = include_str!("scenes/speed_point_lit.toml");

fn settings(spp: u32, pass_spp: u32, integrator: luz::integrator::PathSettings) -> RenderSettings {
    RenderSettings {
        spp,
        seed: 5,
        threads: 2,
        pass_spp,
        integrator,
        ..Default::default()
    }
}

/// With only a point light, no BSDF-sampled ray can find emission: the last ray is not traced
/// (fewer rays), and the image is bit-identical to the one that traces it.
#[test]
fn last_ray_is_skipped_without_reachable_emission_and_the_image_is_unchanged() {
    for depth in ["1", "4"] {
        let mut scene = load_toml(
            "speed-point",
            POINT_LIT,
            &[&format!("render.max_depth={depth}"), "render.rr_depth=2"],
        );
        assert!(!scene.emission_reachable, "a point light cannot be hit");
        let s = settings(4, 1, scene.integrator);
        let skipped = render(&scene, &s).unwrap();
        scene.emission_reachable = true;
        let traced = render(&scene, &s).unwrap();
        assert!(
            skipped.rays < traced.rays,
            "depth {depth}: {} rays with the skip, {} without",
            skipped.rays,
            traced.rays
        );
        assert_eq!(skipped.film.sum, traced.film.sum, "depth {depth}");
        assert_eq!(skipped.film.sum_sq, traced.film.sum_sq, "depth {depth}");
    }
    let lit = POINT_LIT.replace(
        "[[lights]]",
        "[[shapes]]\ntype = \"sphere\"\ncenter = [-1, 1, 0]\nradius = 0.2\n\
         material = \"white\"\n[shapes.emitter]\nemission = [3, 3, 3]\n\n[[lights]]",
    );
    let scene = load_toml("speed-area", &lit, &[]);
    assert!(scene.emission_reachable, "a sphere light can be hit");
}

/// Adaptive passes (the default) give the same image as one sample per pass.
#[test]
fn adaptive_passes_match_single_sample_passes() {
    let scene = load_toml("speed-pass", POINT_LIT, &[]);
    let a = render(&scene, &settings(9, 0, scene.integrator)).unwrap();
    let b = render(&scene, &settings(9, 1, scene.integrator)).unwrap();
    assert_eq!(a.spp, 9);
    assert_eq!(a.film.sum, b.film.sum);
    assert_eq!(a.film.sum_sq, b.film.sum_sq);
    assert_eq!(a.film.count, b.film.count);
}

/// The pass-size rule: fixed sizes are kept; adaptive passes aim at 0.25 s, grow at most 2×
/// per pass, fit the time left, and are never empty.
#[test]
fn pass_size_rule() {
    assert_eq!(next_pass_spp(3, 1, 10.0, None), 3);
    assert_eq!(next_pass_spp(0, 1, 0.001, None), 2, "growth is at most 2×");
    assert_eq!(next_pass_spp(0, 8, 0.01, None), 16);
    assert_eq!(next_pass_spp(0, 16, 0.1, None), 32);
    assert_eq!(next_pass_spp(0, 64, 0.32, None), 50, "0.25 s at 5 ms/spp");
    assert_eq!(next_pass_spp(0, 4, 2.0, None), 1, "never below 1 spp");
    assert_eq!(
        next_pass_spp(0, 64, 0.32, Some(0.05)),
        10,
        "fits the time left"
    );
    assert_eq!(next_pass_spp(0, 64, 0.32, Some(-1.0)), 1);
    assert_eq!(
        next_pass_spp(0, 5, 0.0, None),
        10,
        "an unmeasurably fast pass doubles"
    );
}

/// Embree's device configuration follows `--threads` and the kernel's transparent huge pages.
#[test]
fn embree_device_config_from_threads_and_huge_pages() {
    use luz::accel::embree::{Device, device_config};
    let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled");
    let huge = thp.is_ok_and(|t| !t.contains("[never]"));
    let c = device_config(2);
    assert!(c.starts_with("threads=2"), "{c}");
    assert_eq!(c.contains("hugepages=1"), huge, "{c}");
    assert!(!device_config(0).contains("threads"));
    assert!(Device::for_threads(2).is_ok(), "Embree accepts `{c}`");
}
