//! The Mitsuba XML import: spectra → RGB against Mitsuba 3.9.1's own numbers (its
//! `spectrum_list_to_srgb` and `xyz_to_srgb` in the `scalar_rgb` variant) for the suite's
//! spectra; the parser's `<default>`/`$name`/`-D`, `<include>`, `<path>`, `<ref>`, value
//! forms and transform order; and the errors and warnings, which name file and line.

use luz::scene::schema::CameraType;
use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3};
use luz::mitsuba::spectrum::{SpectrumUse, list_to_srgb, read_spd, uniform_to_srgb};
use luz::mitsuba::xml::{Value, parse_file};
use luz::scene::{LoadOptions, Scene};

fn close(a: DVec3, b: [f64; 3], tol: f64) {
    for c in 0..3 {
        assert!(
            (a[c] - b[c]).abs() <= tol * b[c].abs().max(1e-3),
            "{a:?} vs Mitsuba {b:?}"
        );
    }
}

const W: [f64; 4] = [400.0, 500.0, 600.0, 700.0];

#[test]
fn reflectance_list_is_d65_weighted_and_bounded() {
    // The area light's diffuse reflectance in the sphere scenes.
    let (c, clamped) = list_to_srgb(&W, &[0.78; 4], SpectrumUse::Reflectance);
    close(c, [0.776368, 0.779809, 0.776029], 2e-5);
    assert!(!clamped);
    // A list whose RGB leaves [0, 1] is clamped to it.
    let (c, clamped) = list_to_srgb(&W, &[0.0, 0.0, 3.0, 3.0], SpectrumUse::Reflectance);
    assert!(clamped && c.max_element() <= 1.0 && c.min_element() >= 0.0);
}

#[test]
fn emitter_list_is_unweighted_and_clamped_at_zero_only() {
    // The area light's radiance ("400:0, 500:8, 600:15.6, 700:18.4").
    let (c, _) = list_to_srgb(&W, &[0.0, 8.0, 15.6, 18.4], SpectrumUse::Emitter);
    close(c, [20.7108, 10.8546, 2.77115], 2e-5);
}

#[test]
fn constant_spectrum_in_an_emitter_is_a_tint() {
    close(
        uniform_to_srgb(1.0, SpectrumUse::Emitter),
        [1.20479, 0.948291, 0.908916],
        2e-5,
    );
    close(
        uniform_to_srgb(0.789, SpectrumUse::Unbounded),
        [0.789; 3],
        1e-12,
    );
}

#[test]
fn conductor_ior_files_are_unweighted_and_unbounded() {
    let ior = Path::new("../shared/data/mitsuba/ior");
    if !ior.exists() {
        eprintln!("skipped: ../shared/data/mitsuba/ior is absent");
        return;
    }
    // The textured rough conductor's `material` = a-C.
    let (w, v) = read_spd(&ior.join("a-C.eta.spd")).unwrap();
    close(
        list_to_srgb(&w, &v, SpectrumUse::Unbounded).0,
        [2.94404, 2.22713, 1.96816],
        2e-5,
    );
    let (w, v) = read_spd(&ior.join("a-C.k.spd")).unwrap();
    close(
        list_to_srgb(&w, &v, SpectrumUse::Unbounded).0,
        [0.887464, 0.799298, 0.81529],
        2e-5,
    );
}

/// A scratch folder with the given files.
fn scratch(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-mitsuba-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (f, text) in files {
        let p = dir.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    dir
}

const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";

#[test]
fn defaults_substitution_includes_paths_refs_and_transform_order() {
    let dir = scratch(
        "parse",
        &[
            (
                "scene.xml",
                r#"<scene version="3.0.0">
  <path value="assets"/>
  <default name="alpha" value="0.25"/>
  <default name="spp" value="16"/>
  <include filename="frag.xml"/>
  <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.1, 0.27, 0.36"/></bsdf>
  <shape type="obj">
    <string name="filename" value="tri.obj"/>
    <ref id="grey"/>
    <transform name="to_world">
      <scale value="2"/>
      <translate x="1"/>
      <rotate z="1" angle="90"/>
    </transform>
  </shape>
  <float name="top" value="$alpha"/>
</scene>"#,
            ),
            (
                "frag.xml",
                r#"<scene version="2.0.0"><emitter type="constant" id="env"><float name="scale" value="$spp"/></emitter></scene>"#,
            ),
            ("assets/tri.obj", TRI_OBJ),
        ],
    );
    // A top-level parameter is the scene's own, substituted like any other (the import
    // accepts only Mitsuba's scene parameters: see the bvh_robust test below).
    let doc = parse_file(&dir.join("scene.xml"), &[]).unwrap();
    assert_eq!(doc.scene.value("top").unwrap().0, &Value::Float(0.25));
    // Without it: includes and substitutions resolve, -D beats <default>.
    let text = std::fs::read_to_string(dir.join("scene.xml")).unwrap();
    std::fs::write(
        dir.join("scene.xml"),
        text.replace(r#"  <float name="top" value="$alpha"/>"#, ""),
    )
    .unwrap();
    let doc = parse_file(&dir.join("scene.xml"), &["spp=64".into()]).unwrap();
    assert_eq!(doc.files.len(), 2);
    assert_eq!(
        doc.objects.len(),
        3,
        "emitter (from the include), bsdf, shape"
    );
    let env = &doc.objects[0];
    assert_eq!(env.plugin, "constant");
    assert_eq!(env.value("scale").unwrap().0, &Value::Float(64.0));
    let shape = &doc.objects[2];
    assert!(doc.resolve("tri.obj").unwrap().ends_with("assets/tri.obj"));
    let bsdf = shape.children_tagged("bsdf").next().unwrap();
    assert_eq!(bsdf.id.as_deref(), Some("grey"));
    assert_eq!(
        bsdf.value("reflectance").unwrap().0,
        &Value::Rgb(DVec3::new(0.1, 0.27, 0.36))
    );
    // Document order: scale, then translate, then rotate (each applied after the previous).
    let m = shape.transform("to_world").unwrap().unwrap();
    let expect = DMat4::from_rotation_z(90f64.to_radians())
        * DMat4::from_translation(DVec3::X)
        * DMat4::from_scale(DVec3::splat(2.0));
    assert!(m.abs_diff_eq(expect, 1e-12), "{m:?}");
    let p = m.transform_point3(DVec3::new(1.0, 0.0, 0.0));
    assert!((p - DVec3::new(0.0, 3.0, 0.0)).length() < 1e-12, "{p:?}");
    // A rotation axis is used as written, as Mitsuba 3.9.1's parser does: its matrix for
    // <rotate x="2" angle="90"/> (ScalarTransform4f().rotate([2, 0, 0], 90)) is
    // [[4, 0, 0], [0, 0, -2], [0, 2, 0]].
    let text = std::fs::read_to_string(dir.join("scene.xml")).unwrap();
    let text = text.replace(
        r#"<rotate z="1" angle="90"/>"#,
        r#"<rotate x="2" angle="90"/>"#,
    );
    std::fs::write(dir.join("scene.xml"), text).unwrap();
    let doc = parse_file(&dir.join("scene.xml"), &[]).unwrap();
    let m = doc.objects[2].transform("to_world").unwrap().unwrap();
    let mi = DMat4::from_cols_array_2d(&[
        [4.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 2.0, 0.0],
        [0.0, -2.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    let expect = mi * DMat4::from_translation(DVec3::X) * DMat4::from_scale(DVec3::splat(2.0));
    assert!(m.abs_diff_eq(expect, 1e-12), "{m:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn scene_with(body: &str) -> String {
    format!(
        r#"<scene version="2.0.0">
  <sensor type="perspective">
    <transform name="to_world"><lookat origin="0,0,-4" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film>
  </sensor>
{body}
</scene>"#
    )
}

fn load(dir: &Path) -> anyhow::Result<Scene> {
    Scene::load(&dir.join("scene.xml"), &LoadOptions::default())
}

/// The first warning the load logged.
fn first_warning(scene: &Scene) -> &str {
    scene
        .log
        .iter()
        .find(|l| l.starts_with("warning"))
        .expect("a warning")
}

#[test]
fn unsupported_plugins_and_parameters_are_errors_naming_file_line_and_parameter() {
    for (body, want) in [
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="diffuse"><float name="roughness" value="0.3"/></bsdf></shape>"#,
            ["scene.xml:6", "bsdf \"diffuse\"", "`roughness`"],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="hair"/></shape>"#,
            ["scene.xml:6", "bsdf \"hair\"", "not supported"],
        ),
        (
            r#"<emitter type="sunsky"/>"#,
            ["scene.xml:6", "emitter \"sunsky\"", "not supported"],
        ),
        (
            r#"<shape type="shapegroup" id="g"><shape type="obj"><string name="filename" value="tri.obj"/><emitter type="area"/></shape></shape>"#,
            [
                "scene.xml:6",
                "shapegroup `g`",
                "instancing of emitters is not supported",
            ],
        ),
        (
            r#"<shape type="shapegroup" id="g"><shape type="sphere"/></shape>"#,
            [
                "scene.xml:6",
                "shapegroup `g`",
                "luz instances obj and ply shapes only",
            ],
        ),
        (
            r#"<shape type="instance"><shape type="obj"><string name="filename" value="tri.obj"/></shape></shape>"#,
            ["scene.xml:6", "instance", "exactly one `shapegroup`"],
        ),
        (
            r#"<emitter type="spot"><float name="beam_width" value="30"/></emitter>"#,
            ["scene.xml:6", "`beam_width` is 30", "cutoff_angle = 20"],
        ),
        (
            r#"<emitter type="spot"><transform name="to_world"><scale value="2"/></transform></emitter>"#,
            [
                "scene.xml:6",
                "spot",
                "`to_world` may only rotate and translate",
            ],
        ),
        (
            r#"<emitter type="spot"><rgb name="texture" value="0.5"/></emitter>"#,
            ["scene.xml:6", "spot", "`texture` must vary"],
        ),
        (
            r#"<shape type="sdfgrid"/>"#,
            [
                "scene.xml:6",
                "shape \"sdfgrid\" is not supported",
                "luz reads obj",
            ],
        ),
        (
            r#"<shape type="linearcurve"><string name="filename" value="c.txt"/></shape>"#,
            [
                "scene.xml:6",
                "shape \"linearcurve\" is not supported",
                "luz reads obj",
            ],
        ),
        (
            r#"<shape type="bsplinecurve"><string name="filename" value="c.txt"/></shape>"#,
            [
                "scene.xml:6",
                "shape \"bsplinecurve\" is not supported",
                "luz reads obj",
            ],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="principled"/></shape>"#,
            [
                "scene.xml:6",
                "bsdf \"principled\" is not supported",
                "luz has diffuse",
            ],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="bumpmap"><bsdf type="diffuse"/></bsdf></shape>"#,
            [
                "scene.xml:6",
                "bumpmap",
                "exactly one nested texture, got 0",
            ],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="bumpmap"><float name="scale" value="2"/><texture type="checkerboard"/><bsdf type="diffuse"/><bsdf type="diffuse"/></bsdf></shape>"#,
            ["scene.xml:6", "bumpmap", "exactly one nested BSDF, got 2"],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="bumpmap"><texture type="checkerboard"/><bsdf type="diffuse"/></bsdf></shape>"#,
            ["`height`", "`bitmap` or a constant", "gradient"],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="normalmap"><bsdf type="diffuse"/></bsdf></shape>"#,
            ["scene.xml:6", "normalmap", "needs a `normalmap` texture"],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="normalmap"><texture type="checkerboard" name="normalmap"/><bsdf type="diffuse"/></bsdf></shape>"#,
            ["`normalmap`", "checkerboard", "eval_3"],
        ),
        (
            r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="dielectric"><string name="int_ior" value="unobtainium"/></bsdf></shape>"#,
            ["scene.xml:6", "`int_ior`", "bk7"],
        ),
    ] {
        let dir = scratch(
            "unsupported",
            &[("scene.xml", &scene_with(body)), ("tri.obj", TRI_OBJ)],
        );
        let msg = format!(
            "{:#}",
            load(&dir)
                .err()
                .unwrap_or_else(|| panic!("accepted: {body}"))
        );
        for w in want {
            assert!(msg.contains(w), "`{w}` not in: {msg}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Mitsuba's disk, cylinder and serialized: parameters they do not have, and values luz
/// cannot render as Mitsuba does, are errors naming file, line and parameter.
#[test]
fn disk_cylinder_and_serialized_refusals_name_file_line_and_parameter() {
    for (body, want) in [
        (
            r#"<shape type="disk"><float name="radius" value="2"/></shape>"#,
            &["scene.xml:6", "`radius`"][..],
        ),
        (
            r#"<shape type="disk"><transform name="to_world"><scale x="1" y="0" z="1"/></transform></shape>"#,
            &["scene.xml:6", "disk", "singular"],
        ),
        (
            r#"<shape type="cylinder"><float name="radius" value="-0.5"/></shape>"#,
            &["scene.xml:6", "cylinder", "`radius`"],
        ),
        (
            r#"<shape type="cylinder"><point name="p0" x="1" y="1" z="1"/><point name="p1" x="1" y="1" z="1"/></shape>"#,
            &["scene.xml:6", "`p0`", "`p1`"],
        ),
        (
            r#"<shape type="cylinder"><transform name="to_world"><scale x="1" y="3" z="1"/></transform></shape>"#,
            &["unevenly"],
        ),
        (
            r#"<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="-1"/></shape>"#,
            &["scene.xml:6", "`shape_index`", "-1"],
        ),
        (
            r#"<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="2"/></shape>"#,
            &["`shape_index` 2", "1 meshes"],
        ),
    ] {
        let one = luz::scene::serialized::SerializedMesh {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            faces: vec![[0, 1, 2]],
            ..Default::default()
        };
        let file = luz::scene::serialized::write(&[one]);
        let dir = scratch("disk-cylinder", &[("scene.xml", &scene_with(body))]);
        std::fs::write(dir.join("m.serialized"), file).unwrap();
        let msg = format!(
            "{:#}",
            load(&dir)
                .err()
                .unwrap_or_else(|| panic!("accepted: {body}"))
        );
        for w in want {
            assert!(msg.contains(w), "`{w}` not in: {msg}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn spot_follows_mitsubas_defaults_and_linear_falloff() {
    use luz::lights::Light;
    let body = r#"<emitter type="spot"><rgb name="intensity" value="4, 2, 1"/>
        <transform name="to_world"><lookat origin="0, 3, 0" target="0, 0, 0" up="0, 0, 1"/></transform>
      </emitter>"#;
    let dir = scratch("spot", &[("scene.xml", &scene_with(body))]);
    let scene = load(&dir).unwrap();
    let Some(Light::Spot(s)) = scene.lights.iter().find(|l| matches!(l, Light::Spot(_))) else {
        panic!("no spot light: {:?}", scene.lights)
    };
    assert!((s.position - glam::Vec3::new(0.0, 3.0, 0.0)).length() < 1e-6);
    assert!((s.direction + glam::Vec3::Y).length() < 1e-6);
    // cutoff 20°, beam 15° (3/4 of it): full inside 15°, half way at 17.5°, none past 20°.
    let at = |deg: f32| {
        let t = deg.to_radians();
        s.i(glam::Vec3::new(t.sin(), -t.cos(), 0.0))
    };
    assert_eq!(at(14.0), glam::Vec3::new(4.0, 2.0, 1.0));
    assert!((at(17.5).x - 2.0).abs() < 1e-3, "{}", at(17.5));
    assert_eq!(at(20.5), glam::Vec3::ZERO);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn film_without_rfilter_is_gaussian_and_no_op_parameters_are_listed() {
    use luz::sampling::filter::PixelFilter;
    let no_filter = scene_with("").replace("<rfilter type=\"box\"/>", "");
    let dir = scratch("rfilter", &[("scene.xml", &no_filter)]);
    let scene = load(&dir).unwrap();
    let f = scene.filter.as_ref().map(|f| f.filter());
    assert_eq!(
        f,
        Some(PixelFilter::Gaussian { stddev: 0.5 }),
        "Mitsuba's default"
    );
    let other = scene_with("").replace("<rfilter type=\"box\"/>", "<rfilter type=\"catmullrom\"/>");
    std::fs::write(dir.join("scene.xml"), other).unwrap();
    let msg = format!("{:#}", load(&dir).err().unwrap());
    assert!(
        msg.contains("catmullrom") && msg.contains("scene.xml:4"),
        "{msg}"
    );
    let with_formats = scene_with("").replace(
        "<rfilter type=\"box\"/>",
        "<rfilter type=\"box\"/><string name=\"pixel_format\" value=\"rgb\"/><string name=\"component_format\" value=\"float32\"/>",
    );
    std::fs::write(dir.join("scene.xml"), with_formats).unwrap();
    let scene = load(&dir).unwrap();
    for p in ["pixel_format", "component_format"] {
        assert!(
            scene
                .log
                .iter()
                .any(|l| l.contains(p) && l.contains("accepted")),
            "{:?}",
            scene.log
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn out_of_range_reflectance_is_clamped_with_a_warning_naming_the_field() {
    let body = r#"<shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="diffuse"><rgb name="reflectance" value="1.5 0.5 -0.1"/></bsdf></shape>
<emitter type="point">
  <rgb name="intensity" value="-1 2 3"/>
</emitter>"#;
    let dir = scratch(
        "clamp",
        &[("scene.xml", &scene_with(body)), ("tri.obj", TRI_OBJ)],
    );
    let scene = load(&dir).unwrap();
    let w = first_warning(&scene);
    assert!(
        w.contains("scene.xml:6") && w.contains("`reflectance`") && w.contains("clamped"),
        "{w}"
    );
    match &scene.materials[scene.shapes[0].material] {
        luz::materials::Material::Diffuse(d) => {
            assert_eq!(
                d.reflectance.eval(glam::Vec2::ZERO),
                glam::Vec3::new(1.0, 0.5, 0.0)
            )
        }
        m => panic!("{m:?}"),
    }
    // A negative emission: clamped at 0, the warning on the parameter's own line.
    let w = scene
        .log
        .iter()
        .find(|l| l.starts_with("warning") && l.contains("`intensity`"))
        .expect("a warning for the intensity");
    assert!(w.contains("scene.xml:8") && w.contains("clamped"), "{w}");
    match &scene.lights[0] {
        luz::lights::Light::Point(p) => assert_eq!(p.intensity, glam::Vec3::new(0.0, 2.0, 3.0)),
        l => panic!("{l:?}"),
    }
    // A non-finite value is an error, not a clamp.
    let nan = scene_with(&body.replace("1.5 0.5 -0.1", "nan 0.5 0.5"));
    std::fs::write(dir.join("scene.xml"), nan).unwrap();
    let msg = format!("{:#}", load(&dir).err().expect("NaN refused"));
    assert!(
        msg.contains("scene.xml:6") && msg.contains("not finite"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn negative_envmap_scale_is_clamped_to_zero_with_a_warning() {
    let body = |scale: &str| {
        format!(
            r#"<emitter type="envmap">
  <string name="filename" value="env.ppm"/>
  <float name="scale" value="{scale}"/>
</emitter>
<shape type="obj"><string name="filename" value="tri.obj"/></shape>"#
        )
    };
    let env = "P3\n4 2\n255\n200 10 10 10 200 10 10 10 200 90 90 90\n90 90 90 10 10 200 10 200 10 200 10 10\n";
    let dir = scratch(
        "envscale",
        &[
            ("scene.xml", &scene_with(&body("2"))),
            ("env.ppm", env),
            ("tri.obj", TRI_OBJ),
        ],
    );
    let scene = load(&dir).unwrap();
    assert!(!scene.log.iter().any(|l| l.starts_with("warning")));
    // (Φ of an infinite light is over the scene's bounding sphere: the triangle gives it one.)
    assert!(scene.lights[0].phi(&scene.sphere) > 0.0);
    std::fs::write(dir.join("scene.xml"), scene_with(&body("-2"))).unwrap();
    let scene = load(&dir).unwrap();
    let w = first_warning(&scene);
    assert!(
        w.contains("scene.xml:8") && w.contains("`scale`") && w.contains("clamped to 0"),
        "{w}"
    );
    assert_eq!(scene.lights[0].phi(&scene.sphere), 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn max_depth_units_and_focal_length_default() {
    let body = r#"<integrator type="path"><integer name="max_depth" value="3"/></integrator>"#;
    let dir = scratch("depth", &[("scene.xml", &scene_with(body))]);
    let scene = load(&dir).unwrap();
    assert_eq!(
        scene.integrator.max_depth, 2,
        "Mitsuba's 3 segments are luz's 2 bounces"
    );
    assert_eq!(scene.spp, Some(4), "Mitsuba's default sample_count");
    std::fs::write(dir.join("scene.xml"), scene_with("")).unwrap();
    let scene = load(&dir).unwrap();
    assert_eq!(
        scene.integrator.max_depth,
        u32::MAX,
        "default max_depth −1 is unbounded"
    );
    // 50 mm on the 36 × 24 mm diagonal, square image: fov_x = 2 atan(43.27/100/√2) ≈ 34.02°.
    // The corner pixel's ray direction follows from it.
    let r = scene.camera.generate_ray(0.0, 4.0);
    let half = (r.d.x.abs() / r.d.z).atan().to_degrees();
    assert!((2.0 * half - 34.02).abs() < 0.05, "fov_x = {}", 2.0 * half);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scene_hash_covers_included_and_referenced_files() {
    // The hash covers the loaded scene description and every file the load read: the XML
    // files and spectra of the conversion, and the meshes and images of the build.
    let body = r#"<default name="refl" value="0.5"/><include filename="frag.xml"/>"#;
    let frag = |v: &str| {
        format!(
            r#"<scene version="2.0.0"><shape type="obj"><string name="filename" value="tri.obj"/><bsdf type="diffuse"><float name="reflectance" value="{v}"/></bsdf></shape></scene>"#
        )
    };
    let dir = scratch(
        "hash",
        &[
            ("scene.xml", &scene_with(body)),
            ("frag.xml", &frag("$refl")),
            ("tri.obj", TRI_OBJ),
        ],
    );
    let load = |defines: &[&str]| {
        let opts = LoadOptions {
            defines: defines.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        };
        let scene = luz::scene::Scene::load(&dir.join("scene.xml"), &opts).unwrap();
        (luz::tools::parts::scene_hash(&scene, &opts), scene)
    };
    let hash = |defines: &[&str]| load(defines).0;
    let (h0, scene) = load(&[]);
    for f in ["scene.xml", "frag.xml", "tri.obj"] {
        assert!(
            scene.files.iter().any(|p| p.ends_with(f)),
            "{f} not recorded: {:?}",
            scene.files
        );
    }
    assert_eq!(h0, hash(&[]));
    assert_ne!(h0, hash(&["refl=0.6"]), "a -D parameter the scene uses");
    assert_eq!(
        h0,
        hash(&["unused=1"]),
        "a -D parameter no element uses leaves the loaded scene as it was"
    );
    std::fs::write(dir.join("frag.xml"), frag("0.50")).unwrap();
    let h1 = hash(&[]);
    assert_ne!(
        h0, h1,
        "an included file changed (same values, other bytes)"
    );
    std::fs::write(dir.join("tri.obj"), format!("{TRI_OBJ}# changed\n")).unwrap();
    assert_ne!(h1, hash(&[]), "a mesh changed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn samplers_map_to_independent_or_luz_low_discrepancy_sampler_with_a_note() {
    use luz::sampling::SamplerKind;
    let with_sampler = |s: &str| {
        scene_with("").replace(
            "<film ",
            &format!(
                r#"<sampler type="{s}"><integer name="sample_count" value="16"/></sampler><film "#
            ),
        )
    };
    let dir = scratch("samplers", &[("scene.xml", &with_sampler("independent"))]);
    let scene = load(&dir).unwrap();
    assert_eq!(scene.integrator.sampler, SamplerKind::Independent);
    assert_eq!(scene.spp, Some(16));
    for s in ["stratified", "multijitter", "ldsampler", "orthogonal"] {
        std::fs::write(dir.join("scene.xml"), with_sampler(s)).unwrap();
        let scene = load(&dir).unwrap();
        assert_eq!(scene.integrator.sampler, SamplerKind::Sobol, "{s}");
        assert_eq!(scene.spp, Some(16), "{s}");
        assert!(
            scene
                .log
                .iter()
                .any(|l| l.contains(&format!("sampler \"{s}\""))
                    && l.contains("low-discrepancy")
                    && l.contains("scene.xml:")),
            "{s}: no -v note in {:?}",
            scene.log
        );
    }
    std::fs::write(dir.join("scene.xml"), with_sampler("halton")).unwrap();
    let msg = format!("{:#}", load(&dir).err().expect("halton is refused"));
    assert!(
        msg.contains("sampler \"halton\"") && msg.contains("scene.xml:"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scene whose sensor is `sensor` (its film 16 × 8 with a box filter inside).
fn scene_with_sensor(sensor: &str, inner: &str, body: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
  <sensor type="{sensor}">
    {inner}
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="8"/><rfilter type="box"/></film>
  </sensor>
{body}
</scene>"#
    )
}

fn camera_of(sensor: &str, inner: &str) -> anyhow::Result<luz::scene::schema::CameraDesc> {
    let dir = scratch(
        "sensors",
        &[("scene.xml", &scene_with_sensor(sensor, inner, ""))],
    );
    let r = luz::mitsuba::convert(
        &dir.join("scene.xml"),
        &LoadOptions::default(),
        Default::default(),
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(r?.file.camera)
}

#[test]
fn thinlens_orthographic_and_principal_points_follow_mitsuba() {
    let look = r#"<transform name="to_world"><scale x="2" y="3" z="0.5"/><lookat origin="0,0,-4" target="0,0,0" up="0,1,0"/></transform>"#;
    let c = camera_of(
        "orthographic",
        &format!(
            "{look}<float name=\"near_clip\" value=\"0.4\"/><float name=\"far_clip\" value=\"9\"/>"
        ),
    )
    .unwrap();
    assert_eq!(c.kind, Some(CameraType::Orthographic));
    assert_eq!(c.scale, Some([2.0, 3.0]));
    // The z scale moves the near plane (0.5 · 0.4); rays run far − near = 8.6.
    let [n, f] = c.clip.unwrap();
    assert!(
        (n - 0.2).abs() < 1e-6 && (f - n - 8.6).abs() < 1e-5,
        "{n} {f}"
    );
    assert!((c.from[2] + 4.0).abs() < 1e-6 && c.to[2] > c.from[2]);
    let zero = r#"<transform name="to_world"><scale x="0" y="1" z="1"/></transform>"#;
    let e = format!("{:#}", camera_of("orthographic", zero).err().unwrap());
    assert!(e.contains("scene.xml:2") && e.contains("scale"), "{e}");

    let lens = r#"<float name="aperture_radius" value="0.25"/><float name="focus_distance" value="3"/><float name="fov" value="50"/>"#;
    let c = camera_of("thinlens", lens).unwrap();
    assert_eq!(
        (c.kind, c.aperture_radius, c.focus_distance),
        (Some(CameraType::Thinlens), Some(0.25), Some(3.0))
    );
    // fov_x 50° on a 2:1 film is luz's vertical fov 2·atan(tan 25° / 2).
    let v = 2.0 * (25f64.to_radians().tan() / 2.0).atan().to_degrees();
    assert!((c.fov as f64 - v).abs() < 1e-4, "{}", c.fov);
    // Mitsuba's defaults: focus at far_clip; a zero radius becomes 2⁻²⁴.
    let c = camera_of("thinlens", r#"<float name="aperture_radius" value="0.1"/>"#).unwrap();
    assert_eq!(c.focus_distance, Some(1e4));
    let c = camera_of("thinlens", r#"<float name="aperture_radius" value="0"/>"#).unwrap();
    assert_eq!(c.aperture_radius, Some(2f32.powi(-24)));
    for (inner, want) in [
        ("", "`aperture_radius` is required"),
        (
            r#"<float name="aperture_radius" value="-1"/>"#,
            "`aperture_radius` is -1",
        ),
        (
            r#"<float name="aperture_radius" value="1"/><float name="focus_distance" value="0"/>"#,
            "`focus_distance` is 0",
        ),
        // Mitsuba 3.9.1's thinlens has no principal point.
        (
            r#"<float name="aperture_radius" value="1"/><float name="principal_point_offset_x" value="0.1"/>"#,
            "principal_point_offset_x",
        ),
        (
            r#"<float name="aperture_radius" value="1"/><transform name="to_world"><scale value="2"/></transform>"#,
            "look-at",
        ),
    ] {
        let e = format!(
            "{:#}",
            camera_of("thinlens", inner)
                .err()
                .unwrap_or_else(|| panic!("accepted {inner}"))
        );
        assert!(
            e.contains(want) && e.contains("scene.xml"),
            "`{want}` not in {e}"
        );
    }
    let pp = r#"<float name="principal_point_offset_x" value="0.2"/><float name="principal_point_offset_y" value="-0.1"/>"#;
    let c = camera_of("perspective", pp).unwrap();
    assert_eq!((c.kind, c.principal_point), (None, Some([0.2, -0.1])));
    let e = format!("{:#}", camera_of("irradiancemeter", "").err().unwrap());
    assert!(e.contains("not supported") && e.contains("thinlens"), "{e}");
}

#[test]
fn ptracer_is_rendered_by_the_path_tracer_with_a_warning() {
    let body = r#"<integrator type="ptracer"><integer name="max_depth" value="4"/><integer name="rr_depth" value="3"/><integer name="samples_per_pass" value="4"/></integrator>"#;
    let dir = scratch("ptracer", &[("scene.xml", &scene_with(body))]);
    let mi = luz::mitsuba::convert(
        &dir.join("scene.xml"),
        &LoadOptions::default(),
        Default::default(),
    )
    .unwrap();
    assert!(
        mi.warnings
            .iter()
            .any(|w| w.contains("ptracer") && w.contains("path tracer")),
        "{:?}",
        mi.warnings
    );
    let r = &mi.file.render;
    // As for `path`: 4 segments are 3 bounces, roulette from segment 3 is bounce 2.
    assert_eq!(
        (r.integrator, r.max_depth, r.rr_depth),
        (Some(luz::settings::IntegratorKind::Path), Some(3), Some(2))
    );
    let hide =
        r#"<integrator type="ptracer"><boolean name="hide_emitters" value="true"/></integrator>"#;
    std::fs::write(dir.join("scene.xml"), scene_with(hide)).unwrap();
    let e = format!("{:#}", load(&dir).err().unwrap());
    assert!(e.contains("ptracer") && e.contains("hide_emitters"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Mitsuba's `obj.cpp` reads an OBJ as one mesh whatever its groups, so a vertex two groups
/// share gets one computed normal from the faces of both. A bent strip of two groups meeting
/// at a right angle: Mitsuba 3.9.1 (`mi.traverse(mi.load_dict({'type': 'obj', …}))`) gives the
/// shared edge (0.70710677, 0, 0.70710677) and the others +z or +x, as each group alone would.
#[test]
fn obj_groups_share_their_vertices_and_computed_normals_as_in_mitsuba() {
    const BENT: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 0 -1\nv 1 1 -1\n\
                        o a\ng a\nf 1 2 3 4\no b\ng b\nusemtl nothing\nf 2 5 6 3\n";
    let body = r#"<shape type="obj"><string name="filename" value="bent.obj"/></shape>"#;
    let dir = scratch(
        "obj-groups",
        &[("scene.xml", &scene_with(body)), ("bent.obj", BENT)],
    );
    let scene = load(&dir).unwrap();
    let meshes: Vec<_> = scene
        .shapes
        .iter()
        .filter_map(|s| match &s.geom {
            luz::scene::ShapeGeom::Mesh(m) => Some(m),
            _ => None,
        })
        .collect();
    assert_eq!(meshes.len(), 1, "one mesh for the whole file");
    let m = meshes[0];
    let normals = m.normals.as_ref().expect("computed normals");
    for (p, n) in m.tris.positions().iter().zip(normals) {
        let shared = p[0] == 1.0 && p[2] == 0.0;
        let want = match (shared, p[2] == 0.0) {
            (true, _) => glam::Vec3::new(0.70710677, 0.0, 0.70710677),
            (false, true) => glam::Vec3::Z,
            (false, false) => glam::Vec3::X,
        };
        assert!(
            (*n - want).length() < 1e-6,
            "{p:?}: {n} vs Mitsuba's {want}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The `<scene>` parameter `embree_use_robust_intersections` becomes `render.bvh_robust`
/// (and reaches Embree); without it luz keeps its own default (robust, where Mitsuba's is
/// not). A wrong type, any other scene parameter, or the parameter given twice (across an
/// include) is an error naming file, line and parameter.
#[test]
fn scene_parameter_embree_use_robust_intersections_maps_to_bvh_robust() {
    let param =
        |v: &str| format!(r#"<boolean name="embree_use_robust_intersections" value="{v}"/>"#);
    for (body, robust) in [
        (param("false"), false),
        (param("true"), true),
        (String::new(), true),
    ] {
        let dir = scratch("robust", &[("scene.xml", &scene_with(&body))]);
        let scene = load(&dir).unwrap_or_else(|e| panic!("{body}: {e:#}"));
        assert_eq!(scene.accel.robust(), robust, "{body}");
    }
    for (body, want) in [
        (
            r#"<float name="embree_use_robust_intersections" value="1"/>"#.to_string(),
            ["scene.xml:6", "<scene>", "must be a boolean"],
        ),
        (
            r#"<boolean name="allow_thread_reordering" value="true"/>"#.to_string(),
            ["scene.xml:6", "<scene>", "`allow_thread_reordering`"],
        ),
        (
            format!(r#"{}<include filename="more.xml"/>"#, param("false")),
            [
                "scene.xml:6",
                "embree_use_robust_intersections",
                "given twice",
            ],
        ),
    ] {
        let more = format!(r#"<scene version="2.0.0">{}</scene>"#, param("true"));
        let dir = scratch(
            "robust-bad",
            &[("scene.xml", &scene_with(&body)), ("more.xml", &more)],
        );
        let e = format!("{:#}", load(&dir).err().expect(&body));
        for w in want {
            assert!(e.contains(w), "{body}: `{w}` missing from: {e}");
        }
    }
}
