//! Every scene under `scenes/` renders as it is: loads, produces finite pixels and some light.

mod common;

use common::scenes::{assert_finite, load_path, render_film, repo, scene_files};

#[test]
fn every_shipped_scene_renders() {
    let files = scene_files(&repo().join("scenes"));
    assert!(
        files.len() >= 13,
        "expected the shipped scenes, found {files:?}"
    );
    for f in files
        .iter()
        .filter(|f| !f.components().any(|c| c.as_os_str() == "stiff"))
    {
        // The stiff scenes are checked by `luz check` (some are black by design).
        let scene = load_path(f, &["camera.resolution=[32,24]"]);
        let film = render_film(&scene, 4, 0);
        assert_finite(&film, &f.display().to_string());
        let (m, _) = film.mean_and_se();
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

/// Embree's tutorial Cornell box (shared data) puts its light's emission in `Ka`:
/// `emission_from_ka = true` reads it, and the box is lit; without it the scene has no light.
/// The file's light quad has its face commented out (Embree's tutorial adds the light from its
/// XML), so the test works on a temporary copy with that face restored.
#[test]
fn shared_cornell_box_reads_emission_from_ka() {
    let shared = std::env::var_os("LUZ_SHARED_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| repo().join("../shared/data"));
    let obj = shared.join("scenes/cornell-box/cornell_box.obj");
    if !obj.exists() {
        eprintln!("skipped: {} not found (set LUZ_SHARED_DATA)", obj.display());
        return;
    }
    let dir = common::scenes::temp_dir("cornell-ka-copy");
    let text = std::fs::read_to_string(&obj).unwrap();
    assert!(
        text.contains("#f -4 -3 -2 -1"),
        "the shared OBJ changed: update this test"
    );
    std::fs::write(
        dir.join("cornell_box.obj"),
        text.replace("#f -4 -3 -2 -1", "f -4 -3 -2 -1"),
    )
    .unwrap();
    std::fs::copy(obj.with_extension("mtl"), dir.join("cornell_box.mtl")).unwrap();
    let obj = dir.join("cornell_box.obj");
    let text = |ka: bool| {
        format!(
            r#"
[camera]
from = [278.0, 273.0, -800.0]
to = [278.0, 273.0, 0.0]
fov = 39.0
resolution = [24, 24]

[[shapes]]
type = "obj"
file = {}
emission_from_ka = {ka}
"#,
            toml::Value::String(obj.display().to_string())
        )
    };
    let lit = common::scenes::load_toml("cornell-ka", &text(true), &[]);
    assert!(
        lit.lights.iter().any(|l| l.type_name() == "area"),
        "no area light from Ka"
    );
    let film = render_film(&lit, 8, 1);
    assert_finite(&film, "shared cornell box");
    assert!(
        film.mean_and_se().0.max_element() > 1e-3,
        "the box is not lit"
    );
    let dark = common::scenes::load_toml("cornell-no-ka", &text(false), &[]);
    assert!(dark.lights.is_empty(), "Ka must not emit unless asked");
}

/// A TOML spot light with Mitsuba's ramp and a projected checkerboard loads, and its fields
/// are checked: `up` only with a texture, a texture must vary, and a textured cone must be
/// narrower than 90°.
#[test]
fn textured_linear_spot_lights_load_and_bad_ones_are_refused() {
    let base = r#"
[camera]
from = [0, 3, 3]
to = [0, 0, 0]
fov = 40
resolution = [8, 8]
[[shapes]]
type = "quad"
vertices = [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]]
[[lights]]
type = "spot"
position = [0, 2, 0]
to = [0, 0, 0]
intensity = [5, 5, 5]
"#;
    let ok = format!(
        "{base}cone_angle = 40\nfalloff = \"linear\"\nup = [0, 0, 1]\n\
         texture = {{ checkerboard = [[1, 0, 0], [0, 0, 1]], to_uv = [3, 0, 0, 0, 3, 0] }}\n"
    );
    let scene = common::scenes::load_toml("spot-textured", &ok, &[]);
    let film = common::scenes::render_film(&scene, 4, 1);
    common::scenes::assert_finite(&film, "textured spot");
    for (extra, want) in [
        ("up = [0, 0, 1]\n", "`up` orients a `texture`"),
        (
            "texture = [1, 1, 1]\n",
            "`texture` must be an image or a checkerboard",
        ),
        (
            "cone_angle = 95\ntexture = { checkerboard = [[1, 0, 0], [0, 0, 1]] }\n",
            "cone_angle` < 90",
        ),
        (
            "up = [0, 1, 0]\ntexture = { checkerboard = [[1, 0, 0], [0, 0, 1]] }\n",
            "parallel",
        ),
        ("falloff = \"cubic\"\n", "unknown variant `cubic`"),
    ] {
        assert_refused("spot-bad", &format!("{base}{extra}"), want);
    }
}

/// A TOML projector loads and renders; its fields are checked.
#[test]
fn projectors_load_and_bad_ones_are_refused() {
    let base = r#"
[camera]
from = [0, 3, 3]
to = [0, 0, 0]
fov = 40
resolution = [8, 8]
[[shapes]]
type = "quad"
vertices = [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]]
[[lights]]
type = "projector"
position = [0, 2, 0]
to = [0, 0, 0]
"#;
    let ok = format!(
        "{base}up = [0, 0, 1]\nfov = 40\nfov_axis = \"y\"\n\
         irradiance = {{ checkerboard = [[1, 0, 0], [0, 0, 1]] }}\n"
    );
    let scene = common::scenes::load_toml("projector", &ok, &[]);
    let film = common::scenes::render_film(&scene, 4, 1);
    common::scenes::assert_finite(&film, "projector");
    for (extra, want) in [
        ("up = [0, 0, 1]\n", "missing field `fov`"),
        ("up = [0, 0, 1]\nfov = 180\n", "`fov` is 180"),
        ("fov = 40\n", "parallel"),
        ("up = [0, 0, 1]\nfov = 40\nscale = -1\n", "`scale`"),
        (
            "up = [0, 0, 1]\nfov = 40\nirradiance = { texture = \"x.png\" }\n",
            "use `{ bitmap = \"file\" }`",
        ),
        (
            "up = [0, 0, 1]\nfov = 40\nfov_axis = \"z\"\n",
            "unknown variant `z`",
        ),
    ] {
        assert_refused("projector-bad", &format!("{base}{extra}"), want);
    }
}

/// A TOML blend loads and renders; a blend of three materials, without a weight, or holding a
/// mask is refused.
#[test]
fn blends_load_and_bad_ones_are_refused() {
    let base = r#"
[camera]
from = [0, 3, 3]
to = [0, 0, 0]
fov = 40
resolution = [8, 8]
[[shapes]]
type = "quad"
vertices = [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]]
material = "m"
[[lights]]
type = "point"
position = [0, 2, 0]
intensity = [5, 5, 5]
[materials.m]
type = "blend"
"#;
    let d = r#"{ type = "diffuse" }"#;
    let c = r#"{ type = "conductor", metal = "gold" }"#;
    let ok = format!("{base}weight = [0.3, 0.3, 0.3]\nmaterials = [{d}, {c}]\n");
    let scene = common::scenes::load_toml("blend", &ok, &[]);
    common::scenes::assert_finite(&common::scenes::render_film(&scene, 4, 1), "blend");
    let mask = r#"{ type = "mask", material = { type = "diffuse" } }"#;
    for (extra, want) in [
        (
            format!("weight = [0.3, 0.3, 0.3]\nmaterials = [{d}, {c}, {d}]\n"),
            "invalid length 3",
        ),
        (
            format!("materials = [{d}, {c}]\n"),
            "missing field `weight`",
        ),
        (
            format!("weight = [0.3, 0.3, 0.3]\nmaterials = [{d}, {mask}]\n"),
            "`materials[1]`",
        ),
        (
            format!("weight = [1.5, 1.5, 1.5]\nmaterials = [{d}, {c}]\n"),
            "`weight`",
        ),
    ] {
        assert_refused("blend-bad", &format!("{base}{extra}"), want);
    }
}

/// `single_mesh` reads an OBJ as one mesh, which has one material: it needs `mtl = false`.
#[test]
fn obj_single_mesh_needs_the_mtl_ignored() {
    let dir = common::scenes::temp_dir("obj-single");
    std::fs::write(dir.join("t.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let text = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\n\
                [[shapes]]\ntype = \"obj\"\nfile = \"t.obj\"\nsingle_mesh = true\n";
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let err = luz::scene::Scene::load(&dir.join("s.toml"), &Default::default())
        .err()
        .expect("accepted single_mesh with the MTL read");
    assert!(
        format!("{err:#}").contains("`single_mesh` needs `mtl = false`"),
        "{err:#}"
    );
    let ok = text.replace("single_mesh = true", "single_mesh = true\nmtl = false");
    std::fs::write(dir.join("s.toml"), ok).unwrap();
    luz::scene::Scene::load(&dir.join("s.toml"), &Default::default()).unwrap();
}

/// Writes `text` as a scene into a temp folder and checks that loading it fails with an error
/// whose chain contains `want`.
fn assert_refused(name: &str, text: &str, want: &str) {
    let path = common::scenes::temp_dir(name).join("s.toml");
    std::fs::write(&path, text).unwrap();
    let err = luz::scene::Scene::load(&path, &Default::default())
        .err()
        .unwrap_or_else(|| panic!("accepted: {text}"));
    let msg = format!("{err:#}");
    assert!(msg.contains(want), "`{want}` not in: {msg}");
}

/// A TOML scene whose materials read the PLY attributes of tests/mitsuba_cameras/meshes
/// (an icosphere): a ray at each face's centroid, on the mesh and on an instance of it, finds
/// the face's colour (times its scale) and the mean of its vertices' colours; the refusals
/// name the attribute and why.
#[test]
fn mesh_attributes_are_read_at_hits_and_bad_uses_are_refused() {
    use glam::Vec3;
    use luz::geometry::Ray;
    let ply = repo().join("tests/mitsuba_cameras/meshes/attributes.ply");
    let base = format!(
        r#"
[camera]
from = [0, 0, 6]
to = [0, 0, 0]
[[lights]]
type = "point"
position = [0, 4, 4]
intensity = [5, 5, 5]
[materials.v]
type = "diffuse"
reflectance = {{ mesh_attribute = "vertex_color", scale = 0.002 }}
[materials.f]
type = "diffuse"
reflectance = {{ checkerboard = [{{ mesh_attribute = "face_color", scale = 0.5 }}, {{ mesh_attribute = "face_color", scale = 0.5 }}] }}
[meshes.m]
file = "{}"
"#,
        ply.display()
    );
    let ok = format!(
        "{base}[[shapes]]\ntype = \"ply\"\nfile = \"{}\"\nmaterial = \"v\"\n\
         [[shapes]]\ntype = \"instance\"\nmesh = \"m\"\nmaterial = \"f\"\n\
         transform = [{{ translate = [5, 0, 0] }}]\n",
        ply.display()
    );
    let scene = common::scenes::load_toml("mesh-attr", &ok, &[]);
    let wanted = ["vertex_color".to_string(), "face_color".to_string()];
    let mesh = luz::scene::ply::read_with(&ply, &wanted).unwrap();
    let attr = |n: &str| &mesh.attributes.iter().find(|a| a.name == n).unwrap().data;
    let (vcol, fcol) = (attr("vertex_color"), attr("face_color"));
    let rgb = |d: &[f32], i: usize| Vec3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
    for (k, tri) in mesh.indices.iter().enumerate() {
        let c = tri.map(|i| Vec3::from(mesh.positions[i as usize]));
        let centroid = (c[0] + c[1] + c[2]) / 3.0;
        let want_v = tri.iter().map(|&i| rgb(vcol, i as usize)).sum::<Vec3>() / 3.0 * 0.002;
        for (shift, want) in [(Vec3::ZERO, want_v), (Vec3::X * 5.0, rgb(fcol, k) * 0.5)] {
            let ray = Ray::new(centroid * 3.0 + shift, -centroid);
            let hit = scene.intersect(&ray).expect("the ray hits the icosphere");
            assert_eq!(hit.prim as usize, k);
            let m = scene.material_of(&hit);
            let got = m.albedo_hint(&scene.shading_point(&hit, m));
            assert!(
                (got - want).abs().max_element() < 1e-4,
                "face {k}: {got} vs {want}"
            );
        }
    }
    let ply_shape = |material: &str| {
        format!(
            "[[shapes]]\ntype = \"ply\"\nfile = \"{}\"\nmaterial = \"{material}\"\n",
            ply.display()
        )
    };
    let with = |m: &str| format!("{base}[materials.x]\n{m}\n{}", ply_shape("x"));
    for (text, want) in [
        (
            with("type = \"diffuse\"\nreflectance = { mesh_attribute = \"vertex_foo\" }"),
            "\"vertex_foo\", which this mesh does not have (its attributes: vertex_color, vertex_w, face_color, face_w;",
        ),
        (
            with("type = \"diffuse\"\nreflectance = { mesh_attribute = \"color\" }"),
            "field `mesh_attribute` is \"color\"",
        ),
        (
            with(
                "type = \"blend\"\nweight = { mesh_attribute = \"face_color\" }\n\
                 materials = [{ type = \"diffuse\" }, { type = \"diffuse\" }]",
            ),
            "\"face_color\" as a scalar",
        ),
        (
            with(
                "type = \"mitsuba_plastic\"\ndiffuse_reflectance = { mesh_attribute = \"face_w\" }",
            ),
            "the mean of `diffuse_reflectance`",
        ),
        (
            format!("{base}[[shapes]]\ntype = \"sphere\"\nradius = 1\nmaterial = \"v\"\n"),
            "this shape is not a mesh",
        ),
        (
            format!(
                "{base}[[shapes]]\ntype = \"ply\"\nfile = \"{}\"\n\
                 emitter = {{ emission = {{ mesh_attribute = \"vertex_color\" }} }}\n",
                ply.display()
            ),
            "field `emitter.emission` is { mesh_attribute = \"vertex_color\" }",
        ),
        (
            format!(
                "{base}[[lights]]\ntype = \"spot\"\nposition = [0, 2, 0]\n\
                 direction = [0, -1, 0]\nintensity = [1, 1, 1]\nfalloff = \"linear\"\n\
                 texture = {{ mesh_attribute = \"vertex_color\" }}\n"
            ),
            "mesh attributes are read by materials only",
        ),
    ] {
        assert_refused("mesh-attr-bad", &text, want);
    }
}
