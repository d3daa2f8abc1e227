//! The scene hash covers every file the loader opened: one changed byte in a PLY shape, a
//! `[meshes]` file, a texture or an MTL between two parts of a render, and `luz merge` refuses;
//! likewise for a Mitsuba XML scene, its included files, and the OBJ and bitmap it references.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::scenes::temp_dir;

fn luz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .output()
        .expect("run luz")
}

/// Every asset kind the loader reads, each in its own file beside the scene.
fn write_scene(dir: &Path) -> PathBuf {
    // A binary PLY (a triangle) and a `[meshes]` OBJ.
    luz::scene::ply::write_binary(
        &dir.join("tri.ply"),
        &[[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.0, 0.0, 1.0]],
        &[[0, 1, 2]],
    )
    .unwrap();
    std::fs::write(
        dir.join("named.obj"),
        "v -0.5 0 0\nv 0.5 0 0\nv 0 0.8 0\nf 1 2 3\n",
    )
    .unwrap();
    // An OBJ with an MTL, and a texture (an ASCII PPM: any one byte changed stays valid).
    std::fs::write(
        dir.join("lamp.obj"),
        "mtllib lamp.mtl\nv -1 1.5 -1\nv 1 1.5 -1\nv 0 1.5 1\nusemtl m\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(dir.join("lamp.mtl"), "newmtl m\nKd 0.5 0.5 0.5\n").unwrap();
    std::fs::write(
        dir.join("tex.ppm"),
        "P3\n2 2\n255\n200 10 10 10 200 10\n10 10 200 90 90 90\n",
    )
    .unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        r#"[camera]
from = [0, 2, 4]
to = [0, 0, 0]
resolution = [8, 6]
[materials.tex]
type = "diffuse"
reflectance = { texture = "tex.ppm" }
[meshes.named]
file = "named.obj"
[[shapes]]
type = "quad"
vertices = [[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]]
material = "tex"
[[shapes]]
type = "ply"
file = "tri.ply"
[[shapes]]
type = "instance"
mesh = "named"
[[shapes]]
type = "obj"
file = "lamp.obj"
[[lights]]
type = "point"
position = [0, 3, 1]
intensity = [5, 5, 5]
"#,
    )
    .unwrap();
    scene
}

fn render_part(scene: &Path, out: &Path, i: u32) -> Output {
    let out = luz(&[
        "render",
        &scene.display().to_string(),
        "--spp",
        "2",
        "--part",
        &format!("{i}/2"),
        "-o",
        &out.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "part {i}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn merge(dir: &Path) -> Output {
    let d = |n: &str| dir.join(n).display().to_string();
    luz(&["merge", &d("p0.exr"), &d("p1.exr"), "-o", &d("merged.exr")])
}

/// The names of the files the scene's load records (sorted).
fn recorded_files(scene: &Path) -> Vec<String> {
    let sc = luz::scene::Scene::load(scene, &Default::default()).unwrap();
    let mut names: Vec<String> = sc
        .files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Changes one byte of `file`, `at` bytes from its end, to another digit.
fn change_one_byte(file: &Path, at: usize) {
    let mut bytes = std::fs::read(file).unwrap();
    let i = bytes.len() - at;
    bytes[i] = if bytes[i] == b'1' { b'2' } else { b'1' };
    std::fs::write(file, bytes).unwrap();
}

#[test]
fn merge_refuses_parts_after_any_opened_file_changed() {
    // (file, byte position from the end): the top byte of the last vertex's z in the PLY (its
    // faces follow, 13 bytes), digits of numbers in the text files.
    let cases = [
        ("tri.ply", 14),
        ("named.obj", 10),
        ("tex.ppm", 3),
        ("lamp.mtl", 2),
    ];
    for (file, at) in cases {
        let dir = temp_dir(&format!("scene-hash-{}", file.replace('.', "-")));
        assert_merge_refuses_a_change(&dir, write_scene(&dir), file, |f| change_one_byte(f, at));
    }
}

/// Parts 0 and 1 of `scene` merge; after `change` to `file` (in `dir`) and a new part 1, the
/// merge must refuse them for their scene hashes.
fn assert_merge_refuses_a_change(dir: &Path, scene: PathBuf, file: &str, change: impl Fn(&Path)) {
    render_part(&scene, &dir.join("p0.exr"), 0);
    render_part(&scene, &dir.join("p1.exr"), 1);
    let same = merge(dir);
    assert!(
        same.status.success(),
        "unchanged files must merge: {}",
        String::from_utf8_lossy(&same.stderr)
    );
    change(&dir.join(file));
    render_part(&scene, &dir.join("p1.exr"), 1);
    let out = merge(dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{file} changed, yet merge accepted");
    assert!(err.contains("scene hash"), "{file}: {err}");
}

#[test]
fn the_load_records_every_file_it_opened() {
    let dir = temp_dir("scene-hash-files");
    let scene = write_scene(&dir);
    let names = recorded_files(&scene);
    assert_eq!(
        names,
        ["lamp.mtl", "lamp.obj", "named.obj", "tex.ppm", "tri.ply"]
    );
}

/// A Mitsuba XML scene that includes a fragment and references an OBJ and a bitmap.
fn write_xml_scene(dir: &Path) -> PathBuf {
    std::fs::write(
        dir.join("floor.obj"),
        "v -3 0 -3\nv 3 0 -3\nv 0 0 3\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("tex.ppm"),
        "P3\n2 2\n255\n200 10 10 10 200 10\n10 10 200 90 90 90\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("light.xml"),
        r#"<scene version="3.0.0">
  <emitter type="point"><point name="position" x="0" y="3" z="1"/><rgb name="intensity" value="5"/></emitter>
</scene>
"#,
    )
    .unwrap();
    let scene = dir.join("s.xml");
    std::fs::write(
        &scene,
        r#"<scene version="3.0.0">
  <sensor type="perspective">
    <float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0, 2, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj">
    <string name="filename" value="floor.obj"/>
    <bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="tex.ppm"/></texture></bsdf>
  </shape>
  <include filename="light.xml"/>
</scene>
"#,
    )
    .unwrap();
    scene
}

/// Changes the last byte of the last occurrence of `needle` in `file` (a digit) to another.
fn change_digit_after(file: &Path, needle: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    let at = text.rfind(needle).unwrap() + needle.len() - 1;
    assert!(text.as_bytes()[at].is_ascii_digit(), "{needle}");
    change_one_byte(file, text.len() - at);
}

#[test]
fn merge_refuses_xml_scene_parts_after_a_referenced_file_changed() {
    // One digit each: the OBJ's third vertex's z, a texel of the bitmap, the included
    // fragment's light position.
    let cases = [
        ("floor.obj", "v 0 0 3"),
        ("tex.ppm", "90 90"),
        ("light.xml", "z=\"1"),
    ];
    for (file, needle) in cases {
        let dir = temp_dir(&format!("scene-hash-xml-{}", file.replace('.', "-")));
        let scene = write_xml_scene(&dir);
        assert_merge_refuses_a_change(&dir, scene, file, |f| change_digit_after(f, needle));
    }
}

#[test]
fn the_xml_load_records_every_file_it_opened() {
    let dir = temp_dir("scene-hash-xml-files");
    let scene = write_xml_scene(&dir);
    let names = recorded_files(&scene);
    assert_eq!(names, ["floor.obj", "light.xml", "s.xml", "tex.ppm"]);
}
