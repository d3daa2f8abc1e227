//! Every scene under `scenes/` renders as it is: loads, produces finite pixels and some light.

mod common;

use common::scenes::{assert_finite, image_mean, load_path, render_film, repo};

fn scene_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            scene_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

#[test]
fn every_shipped_scene_renders() {
    let mut files = Vec::new();
    scene_files(&repo().join("scenes"), &mut files);
    files.sort();
    assert!(
        files.len() >= 13,
        "expected the shipped scenes, found {files:?}"
    );
    for f in &files {
        let scene = load_path(f, &["camera.resolution=[32,24]"]);
        let film = render_film(&scene, 4, 0);
        assert_finite(&film, &f.display().to_string());
        let (m, _) = image_mean(&film);
        assert!(
            m.max_element() > 1e-4,
            "{}: the image is black ({m})",
            f.display()
        );
    }
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for light in [
        "point",
        "spot",
        "directional",
        "area",
        "sphere",
        "line",
        "textured",
        "envmap",
        "constant",
    ] {
        assert!(
            names.iter().any(|n| n == light),
            "no scene for the {light} light"
        );
    }
}
