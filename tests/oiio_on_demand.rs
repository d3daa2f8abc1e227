//! OpenImageIO is loaded only when a scene asks for an image: inspect the memory map of the
//! rendering `luz` process itself (not of this test harness) once its scene is loaded.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Starts `luz render -v`, waits for its "loaded" line (everything the scene needs is built by
/// then), reads `/proc/PID/maps`, and stops the render.
fn maps_of_rendering_process(scene: &Path, out: &Path) -> String {
    let mut child = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(["render", "-v", "--spp", "100000", "--threads", "1", "-o"])
        .arg(out)
        .arg(scene)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let loaded = lines
        .by_ref()
        .map_while(Result::ok)
        .find(|l| l.contains("luz: loaded"));
    let maps = std::fs::read_to_string(format!("/proc/{}/maps", child.id()));
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        loaded.is_some(),
        "luz exited before loading {}",
        scene.display()
    );
    maps.expect("the render was still running when its maps were read")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn texture_free_scene_never_maps_openimageio() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("no-oiio");
    let maps = maps_of_rendering_process(&root.join("scenes/cornell.toml"), &dir.join("c.exr"));
    assert!(
        maps.contains("libembree3"),
        "sanity: Embree should be mapped:\n{maps}"
    );
    assert!(
        !maps.contains("libOpenImageIO"),
        "OpenImageIO mapped without any image:\n{maps}"
    );
    assert!(
        !maps.contains("luz-oiio-shim"),
        "the shim was loaded without any image"
    );
}

#[test]
fn textured_scene_maps_openimageio() {
    let dir = temp_dir("oiio");
    let tex = image::RgbImage::from_fn(8, 8, |x, y| {
        image::Rgb([(x * 30) as u8, (y * 30) as u8, 128])
    });
    tex.save(dir.join("checker.png")).unwrap();
    let scene = dir.join("textured.toml");
    std::fs::write(
        &scene,
        r#"
[camera]
from = [0, 0, 3]
to = [0, 0, 0]
resolution = [64, 64]

[materials.tex]
type = "diffuse"
reflectance = { texture = "checker.png" }

[[shapes]]
type = "quad"
material = "tex"

[[lights]]
type = "point"
position = [0, 0, 2]
intensity = [4, 4, 4]
"#,
    )
    .unwrap();
    let maps = maps_of_rendering_process(&scene, &dir.join("t.exr"));
    assert!(
        maps.contains("libOpenImageIO"),
        "a textured scene must load OpenImageIO:\n{maps}"
    );
}
