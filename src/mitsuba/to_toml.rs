//! `luz convert scene.xml -o scene.toml`: the scene description a Mitsuba XML scene is
//! interpreted into ([`plugins::interpret`]), written as the TOML scene a TOML file
//! deserialises into, so the TOML file is the same scene: the same `SceneFile`, the same
//! image. Floats are written shortest round-trip (an `f32` reads back bit for bit); file
//! paths are relative to the output's folder.

use std::path::Path;

use anyhow::{Context, Result, bail};

use super::plugins::{self, MiScene, Plant};
use super::xml;
use crate::output;
use crate::scene::schema::SceneFile;

/// Converts the XML scene `xml` (with `-D name=value` `defines`) into the TOML scene `out`,
/// written atomically; returns the interpreted scene (for its log). The output is checked
/// first: a `.toml` file, not a folder, not an input of the scene, in a writable folder.
pub fn convert_file(xml: &Path, out: &Path, defines: &[String]) -> Result<MiScene> {
    if !has_ext(xml, "xml") {
        bail!(
            "{}: luz convert reads a Mitsuba 3 XML scene (.xml)",
            xml.display()
        );
    }
    output::check_not_dir(out, ".toml")?;
    output::check_not_input(out, &[out.to_path_buf()], &[xml.to_path_buf()])?;
    if !has_ext(out, "toml") {
        bail!(
            "output {}: luz convert writes a TOML scene (.toml), not this extension",
            out.display()
        );
    }
    let doc = xml::parse_file(xml, defines)?;
    output::check_not_input(out, &[out.to_path_buf()], &doc.files)?;
    output::check_writable(out)?;
    let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new(".")).canonicalize()?;
    let mi = plugins::interpret(&doc, &dir, Plant::None)
        .with_context(|| format!("in scene file {}", xml.display()))?;
    output::check_not_input(out, &[out.to_path_buf()], &mi.files)?;
    let text = to_toml(&mi.file, xml)?;
    output::atomic_write(out, |tmp| {
        std::fs::write(tmp, &text).with_context(|| format!("writing {}", tmp.display()))
    })?;
    Ok(mi)
}

/// The TOML text of `file`, headed by a comment naming the XML scene it came from.
pub fn to_toml(file: &SceneFile, source: &Path) -> Result<String> {
    let body = toml::to_string(file)
        .with_context(|| format!("{}: cannot write as TOML", source.display()))?;
    Ok(format!(
        "# Converted by `luz convert` from the Mitsuba 3 XML scene {}.\n\n{body}",
        source.display()
    ))
}

fn has_ext(p: &Path, e: &str) -> bool {
    p.extension().is_some_and(|x| x.eq_ignore_ascii_case(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(file: &SceneFile) -> SceneFile {
        let text = to_toml(file, Path::new("t.xml")).unwrap();
        crate::scene::parse(&text, &[]).unwrap_or_else(|e| panic!("{text}: {e:#}"))
    }

    /// Every f32 reads back bit for bit, extremes included, as shortest decimals.
    #[test]
    fn floats_are_written_shortest_and_read_back_exactly() {
        let mut f =
            crate::scene::parse("[camera]\nfrom = [0, 0, 1]\nto = [0, 0, 0]\n", &[]).unwrap();
        f.camera.from = [0.1, 1.0 / 3.0, f32::MIN_POSITIVE];
        f.camera.to = [f32::from_bits(1), f32::MAX, -0.0];
        f.camera.up = Some([16_777_215.0, 1e-7, -2.5e-38]);
        f.camera.fov = 33.333_332;
        let back = round_trip(&f);
        let bits = |c: &crate::scene::schema::CameraDesc| {
            let up = c.up.unwrap();
            [c.from, c.to, up]
                .concat()
                .into_iter()
                .map(f32::to_bits)
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&back.camera), bits(&f.camera));
        assert_eq!(back.camera.fov.to_bits(), f.camera.fov.to_bits());
        let text = to_toml(&f, Path::new("t.xml")).unwrap();
        assert!(text.contains("fov = 33.333332\n"), "{text}");
        assert!(text.contains("from = [0.1, 0.33333334, "), "{text}");
    }

    /// Every type and enum form of the scene format survives writing and reading back:
    /// each light, material and shape type, the colour forms, transform and offset forms.
    #[test]
    fn every_desc_type_round_trips() {
        let text = r#"
world = [{ translate = [1, 2, 3] }, { rotate = { axis = [0, 1, 0], angle = 30 } }]
[camera]
from = [0, 0, 5]
to = [0, 0, 0]
clip = [0.5, 100]
[film]
spp = 4
output = "o.exr"
jitter = false
aovs = ["albedo"]
[render]
seed = 3
integrator = "direct"
ray_offset = 0.001
rebase = true
bvh_compact = true
bvh_robust = false
[materials.d]
type = "diffuse"
reflectance = { texture = "t.png" }
[materials.c]
type = "conductor"
metal = "gold"
roughness_u = 0.1
roughness_v = 0.2
[materials.g]
type = "dielectric"
ior = 1.33
[materials.p]
type = "plastic"
reflectance = { bitmap = "b.png", filter = "nearest", wrap = "clamp", raw = true, to_uv = [2, 0, 0, 0, 2, 0] }
[materials.mc]
type = "mitsuba_conductor"
roughness = { distribution = "ggx", alpha = { checkerboard = [[0.1, 0.1, 0.1], { bitmap = "a.png" }] } }
[materials.ma]
type = "diffuse"
reflectance = { checkerboard = [{ mesh_attribute = "vertex_color", scale = 0.5 }, { mesh_attribute = "face_w" }] }
[materials.rd]
type = "mitsuba_roughdielectric"
specular_transmittance = [0.9, 0.8, 0.7]
[materials.sp]
type = "mitsuba_plastic"
nonlinear = true
[materials.rp]
type = "mitsuba_roughplastic"
distribution = "beckmann"
alpha = 0.3
[materials.t]
type = "twosided"
front = { type = "diffuse" }
back = { type = "mask", opacity = [0.2, 0.2, 0.2], material = { type = "dielectric" } }
[meshes.m]
file = "m.ply"
transform = [{ scale = 2 }, { scale = [1, 2, 3] }]
[[shapes]]
type = "obj"
file = "x.obj"
mtl = false
face_normals = true
emitter = { emission = [1, 2, 3], name = "e", sampling = "area", two_sided = true }
[[shapes]]
type = "ply"
file = "y.ply"
material = "d"
[[shapes]]
type = "instance"
mesh = "m"
transform = [{ matrix = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1] }]
[[shapes]]
type = "sphere"
radius = 0.25
emitter = { emission = { texture = "e.exr" }, emission_scale = 3 }
[[shapes]]
type = "quad"
vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
[[lights]]
type = "point"
position = [1, 1, 1]
power = [10, 10, 10]
[[lights]]
type = "spot"
position = [0, 1, 0]
direction = [0, -1, 0]
intensity = [1, 1, 1]
falloff_start = 20
[[lights]]
type = "directional"
from = [0, 1, 0]
to = [0, 0, 0]
irradiance = [2, 2, 2]
[[lights]]
type = "envmap"
file = "sky.exr"
sampling = "cosine"
table = [64, 32]
texel_placement = "mitsuba"
[[lights]]
type = "constant"
radiance = [0.5, 0.5, 0.5]
sampling = "cosine"
[[lights]]
type = "line"
p0 = [0, 0, 0]
p1 = [1, 0, 0]
intensity = [1, 1, 1]
sampling = "uniform"
[[lights]]
type = "goniometric"
name = "g"
position = [0, 2, 0]
file = "g.ies"
scale = 2
[[lights]]
type = "projector"
position = [0, 2, 0]
to = [0, 0, 0]
up = [0, 0, 1]
irradiance = { bitmap = "slide.exr", filter = "nearest" }
scale = 0.5
fov = 30
fov_axis = "diagonal"
[[lights]]
type = "spot"
position = [0, 2, 0]
direction = [0, -1, 0]
intensity = [1, 1, 1]
falloff = "linear"
texture = { checkerboard = [[1, 0, 0], [0, 1, 0]] }
up = [0, 0, 1]
"#;
        let f = crate::scene::parse(text, &[]).unwrap();
        assert_eq!(round_trip(&f), f);
        for cam in [
            "type = \"thinlens\"\naperture_radius = 0.1\nfocus_distance = 3\nprincipal_point = [0.1, -0.2]",
            "type = \"orthographic\"\nscale = [2.2, 1.8]",
            "principal_point = [0.3, 0]",
        ] {
            let t = text.replace("clip = [0.5, 100]", &format!("clip = [0.5, 100]\n{cam}"));
            let c = crate::scene::parse(&t, &[]).unwrap();
            assert_ne!(c.camera, f.camera, "{cam}");
            assert_eq!(round_trip(&c), c, "{cam}");
        }
        let g = crate::scene::parse(
            &text.replace("ray_offset = 0.001", "ray_offset = \"scaled\""),
            &[],
        )
        .unwrap();
        assert_eq!(round_trip(&g), g);
        // The comparison sees a change.
        let h = crate::scene::parse(&text.replace("alpha = 0.3", "alpha = 0.31"), &[]).unwrap();
        assert_ne!(round_trip(&h), f);
    }
}
