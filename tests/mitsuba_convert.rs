//! `luz convert scene.xml -o scene.toml`: every Mitsuba suite scene converts into a TOML
//! scene that reads back into the same scene description and renders the same image, bit
//! for bit; file paths are rebased to the output's folder; bad outputs are refused (exit 2)
//! without writing anything.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use luz::mitsuba::{Plant, plugins, xml};

const SUITE: &str = "../shared/data/mitsuba/tests/scenes";

fn luz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) {
    let out = luz(args);
    assert!(
        out.status.success(),
        "luz {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-convert-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The suite's scenes, `SUITE/*/*.xml`, sorted; `None` when the data is absent.
fn suite_scenes() -> Option<Vec<PathBuf>> {
    let mut scenes = Vec::new();
    for dir in std::fs::read_dir(SUITE).ok()? {
        for f in std::fs::read_dir(dir.unwrap().path()).into_iter().flatten() {
            let p = f.unwrap().path();
            if p.extension().is_some_and(|e| e == "xml") {
                scenes.push(p);
            }
        }
    }
    scenes.sort();
    Some(scenes)
}

/// The 16×16 window at the centre of the scene's image (`res`), at 2 spp, 1 thread, seed
/// `seed`, as f32 bits.
fn render_bits(scene: &Path, res: [u32; 2], exr: &Path, seed: u64) -> Vec<u32> {
    let s = seed.to_string();
    let (x, y) = (res[0].saturating_sub(16) / 2, res[1].saturating_sub(16) / 2);
    let crop = format!("{x},{y},{},{}", x + 16, y + 16);
    let (scene, exr) = (scene.to_str().unwrap(), exr.to_str().unwrap());
    ok(&[
        "render",
        scene,
        "--spp",
        "2",
        "--threads",
        "1",
        "--seed",
        &s,
        "--crop",
        &crop,
        "-o",
        exr,
    ]);
    let (img, _) = luz::output::read_exr(Path::new(exr)).unwrap();
    assert_eq!(img.pixels.len(), 256);
    img.pixels.iter().flatten().map(|v| v.to_bits()).collect()
}

/// The XML interpreted for output folder `dir` (as `luz convert` does) and the TOML read back.
fn both_descs(
    xml: &Path,
    toml: &Path,
) -> (luz::scene::schema::SceneFile, luz::scene::schema::SceneFile) {
    let doc = xml::parse_file(xml, &[]).unwrap();
    let dir = toml.parent().unwrap().canonicalize().unwrap();
    let want = plugins::interpret(&doc, &dir, Plant::None).unwrap().file;
    let text = std::fs::read_to_string(toml).unwrap();
    (want, luz::scene::parse(&text, &[]).unwrap())
}

#[test]
fn every_suite_scene_converts_to_the_same_desc_and_the_same_image() {
    let Some(scenes) = suite_scenes() else {
        eprintln!("skipped: {SUITE} is absent");
        return;
    };
    assert!(!scenes.is_empty(), "no scenes in {SUITE}");
    let out = fresh_dir("suite");
    for (i, xml) in scenes.iter().enumerate() {
        let stem = xml.file_stem().unwrap().to_str().unwrap();
        let toml = out.join("converted").join(format!("{stem}.toml"));
        ok(&[
            "convert",
            xml.to_str().unwrap(),
            "-o",
            toml.to_str().unwrap(),
        ]);
        let (want, got) = both_descs(xml, &toml);
        assert_eq!(
            got,
            want,
            "{}: the TOML reads back differently",
            xml.display()
        );
        let res = got.camera.resolution;
        let a = render_bits(xml, res, &out.join(format!("{stem}-xml.exr")), 7);
        let b = render_bits(&toml, res, &out.join(format!("{stem}-toml.exr")), 7);
        assert!(a.iter().any(|&v| v != 0), "{stem}: the window is black");
        assert!(
            a == b,
            "{}: the converted scene renders differently",
            xml.display()
        );
        if i == 0 {
            // The comparison sees a difference: another seed's image is not the same.
            let c = render_bits(&toml, res, &out.join(format!("{stem}-seed8.exr")), 8);
            assert!(a != c, "{stem}: seeds 7 and 8 render the same image");
        }
        eprintln!("{stem}: same description, same image");
    }
}

const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// A small XML scene in `dir/a/` with a mesh below it and an awkward float.
fn small_scene(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("a/meshes")).unwrap();
    std::fs::write(dir.join("a/meshes/tri.obj"), TRI_OBJ).unwrap();
    let xml = dir.join("a/scene.xml");
    std::fs::write(
        &xml,
        r#"<scene version="2.0.0">
  <sensor type="perspective">
    <float name="fov" value="33.333333"/>
    <transform name="to_world"><lookat origin="0.1,0.2,4" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj"><string name="filename" value="meshes/tri.obj"/>
    <emitter type="area"><rgb name="radiance" value="0.3, 1e-7, 3"/></emitter>
  </shape>
</scene>"#,
    )
    .unwrap();
    xml
}

#[test]
fn paths_are_rebased_to_the_output_folder_and_floats_survive() {
    let dir = fresh_dir("rebase");
    let xml = small_scene(&dir);
    let toml = dir.join("b/c/out.toml");
    ok(&[
        "convert",
        xml.to_str().unwrap(),
        "-o",
        toml.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&toml).unwrap();
    assert!(text.contains("file = \"../../a/meshes/tri.obj\""), "{text}");
    assert!(text.contains("fov = 33.333332"), "shortest f32: {text}");
    let (want, got) = both_descs(&xml, &toml);
    assert_eq!(got, want);
    let a = render_bits(&xml, [16, 16], &dir.join("xml.exr"), 1);
    assert!(a.iter().any(|&v| v != 0), "the image is black");
    assert!(a == render_bits(&toml, [16, 16], &dir.join("toml.exr"), 1));
}

fn refused(args: &[&str], want: &str) {
    let out = luz(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "luz {args:?}: {err}");
    assert!(err.contains(want), "luz {args:?}: `{want}` not in {err}");
}

#[test]
fn bad_outputs_are_refused_with_exit_2_and_nothing_written() {
    let dir = fresh_dir("refuse");
    let xml = small_scene(&dir);
    let x = xml.to_str().unwrap();
    let before = std::fs::read(&xml).unwrap();
    refused(&["convert", x, "-o", x], "would overwrite");
    let same = dir.join("a/./scene.xml");
    refused(
        &["convert", x, "-o", same.to_str().unwrap()],
        "would overwrite",
    );
    assert_eq!(std::fs::read(&xml).unwrap(), before, "the input changed");
    refused(
        &["convert", x, "-o", dir.join("a").to_str().unwrap()],
        "is a directory",
    );
    let png = dir.join("out.png");
    refused(
        &["convert", x, "-o", png.to_str().unwrap()],
        "writes a TOML scene",
    );
    // A folder that cannot be made (its parent is a file), whoever runs the test.
    let blocked = dir.join("a/meshes/tri.obj/out.toml");
    refused(
        &["convert", x, "-o", blocked.to_str().unwrap()],
        "cannot create",
    );
    refused(
        &[
            "convert",
            dir.join("a/meshes/tri.obj").to_str().unwrap(),
            "-o",
            "x.toml",
        ],
        "reads a Mitsuba 3 XML scene",
    );
    // A scene that fails to interpret leaves no output and no temporary file.
    std::fs::write(dir.join("bad.xml"), "<scene version=\"2.0.0\"><shape type=\"obj\"><string name=\"filename\" value=\"missing.obj\"/></shape></scene>").unwrap();
    let out = dir.join("bad/out.toml");
    refused(
        &[
            "convert",
            dir.join("bad.xml").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        "missing.obj",
    );
    let left: Vec<_> = std::fs::read_dir(dir.join("bad")).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    assert!(!png.exists());
}
