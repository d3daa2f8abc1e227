//! Scene helpers for integration tests: load a scene from TOML text, render it, and compare
//! films by their means and standard errors (`Film::mean_and_se`).

use std::path::{Path, PathBuf};

use glam::DVec3;
use luz::film::Film;
use luz::render::{RenderSettings, render};
use luz::scene::{LoadOptions, Scene};

pub fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir`, recursively, sorted.
pub fn files_below(dir: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, &mut out);
    out.sort();
    out
}

/// Every `.toml` under `dir`, recursively, sorted.
pub fn scene_files(dir: &Path) -> Vec<PathBuf> {
    files_below(dir)
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect()
}

/// A fresh folder under the system temp dir for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` as `name` into a temp folder (beside `files`, written too) and loads it.
pub fn load_toml(name: &str, text: &str, overrides: &[&str]) -> Scene {
    let dir = temp_dir(name);
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    load_path(&path, overrides)
}

pub fn load_path(path: &Path, overrides: &[&str]) -> Scene {
    let opts = LoadOptions {
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    Scene::load(path, &opts).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()))
}

pub fn render_film(scene: &Scene, spp: u32, seed: u64) -> Film {
    let settings = RenderSettings {
        spp,
        seed,
        integrator: scene.integrator,
        ..Default::default()
    };
    render(scene, &settings).unwrap().film
}

/// Whether two estimates agree within `k` combined standard errors in every channel.
pub fn agree(a: (DVec3, DVec3), b: (DVec3, DVec3), k: f64) -> bool {
    let diff = (a.0 - b.0).abs();
    let tol = (a.1 * a.1 + b.1 * b.1).map(f64::sqrt) * k;
    diff.cmple(tol).all()
}

pub fn assert_finite(film: &Film, what: &str) {
    assert_eq!(film.nonfinite, 0, "{what}: non-finite samples");
    for i in 0..film.sum.len() {
        assert!(film.mean(i).is_finite(), "{what}: pixel {i} is not finite");
    }
}
