//! The scene-file side of materials: every `[materials.NAME]` type parses and maps, and bad
//! parameters are refused naming the field.

use super::*;
use crate::scene::{LoadCtx, parse};
use anyhow::Result;
use glam::Mat4;

const CAMERA: &str = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\n";

fn materials_of(toml: &str) -> Result<Vec<(String, Material)>> {
    let file = parse(&format!("{CAMERA}{toml}"), &[])?;
    let cx = LoadCtx::new(Mat4::IDENTITY, std::path::Path::new("."), &[]);
    file.materials
        .iter()
        .map(|(n, d)| Ok((n.clone(), d.desc().build(&cx)?)))
        .collect()
}

#[test]
fn every_material_type_parses_and_maps() {
    let ms = materials_of(
        r#"
[materials.a_gold]
type = "conductor"
metal = "gold"
roughness = 0.2
[materials.b_complex]
type = "conductor"
eta = [0.2, 0.9, 1.1]
k = [3.9, 2.4, 2.1]
roughness_u = 0.1
roughness_v = 0.4
[materials.c_schlick]
type = "conductor"
specular = [0.9, 0.8, 0.7]
[materials.d_glass]
type = "dielectric"
[materials.e_plastic]
type = "plastic"
reflectance = [0.6, 0.1, 0.1]
roughness = 0.3
ior = 1.4
"#,
    )
    .unwrap();
    match &ms[0].1 {
        Material::Conductor(c) => {
            assert_eq!(c.distrib, TrowbridgeReitz::isotropic(0.2));
            let (eta, _) = Metal::Gold.eta_k();
            assert!(matches!(c.fresnel, ConductorFresnel::Complex { eta: e, .. } if e == eta));
        }
        m => panic!("{m:?}"),
    }
    match &ms[1].1 {
        Material::Conductor(c) => assert_eq!(c.distrib, TrowbridgeReitz::new(0.1, 0.4)),
        m => panic!("{m:?}"),
    }
    match &ms[2].1 {
        Material::Conductor(c) => {
            assert_eq!(c.distrib, TrowbridgeReitz::isotropic(0.1));
            assert!(matches!(c.fresnel, ConductorFresnel::Schlick(_)));
        }
        m => panic!("{m:?}"),
    }
    assert!(matches!(&ms[3].1, Material::Dielectric(d) if d.eta == 1.5));
    assert!(matches!(&ms[4].1, Material::Plastic(p) if p.eta == 1.4 && p.distrib.alpha_x == 0.3));
}

#[test]
fn normal_and_bump_maps_parse_with_mitsubas_defaults_and_refuse_textures_without_a_gradient() {
    let ms = materials_of(
        r#"
[materials.a]
type = "normalmap"
normalmap = [0.6, 0.5, 0.9]
material = { type = "diffuse" }
[materials.b]
type = "bumpmap"
height = [0.5, 0.5, 0.5]
scale = 0.25
use_shadowing_function = false
material = { type = "diffuse" }
"#,
    )
    .unwrap();
    match &ms[0].1 {
        Material::NormalMap(m) => {
            assert!(m.flip_invalid_normals && m.inner.shadowing);
            assert!(matches!(m.inner.nested, Material::Diffuse(_)));
        }
        m => panic!("{m:?}"),
    }
    match &ms[1].1 {
        Material::BumpMap(m) => {
            assert!(m.flip_invalid_normals && !m.inner.shadowing && m.scale == 0.25)
        }
        m => panic!("{m:?}"),
    }
    assert!(ms[0].1.needs_tangent_frame() && ms[1].1.needs_tangent_frame());
    for (toml, what) in [
        (
            "type = \"bumpmap\"\nheight = { checkerboard = [[0, 0, 0], [1, 1, 1]] }\nmaterial = { type = \"diffuse\" }",
            "must be a `bitmap` or a constant",
        ),
        (
            "type = \"bumpmap\"\nheight = [1, 1, 1]\nscale = inf\nmaterial = { type = \"diffuse\" }",
            "must be finite",
        ),
        (
            "type = \"normalmap\"\nnormalmap = { checkerboard = [[0, 0, 0], [1, 1, 1]] }\nmaterial = { type = \"diffuse\" }",
            "cannot be a checkerboard",
        ),
        (
            "type = \"normalmap\"\nmaterial = { type = \"diffuse\" }",
            "missing field `normalmap`",
        ),
    ] {
        let err = materials_of(&format!("[materials.m]\n{toml}\n"))
            .err()
            .unwrap_or_else(|| panic!("`{toml}` was accepted"));
        let msg = format!("{err:#}");
        assert!(msg.contains(what), "`{toml}`: {msg}");
    }
}

#[test]
fn a_colour_may_be_one_number_a_grey() {
    let ms = materials_of("[materials.m]\ntype = \"diffuse\"\nreflectance = 0.25\n").unwrap();
    match &ms[0].1 {
        Material::Diffuse(d) => assert_eq!(d.reflectance.mean(), Rgb::splat(0.25)),
        m => panic!("{m:?}"),
    }
}

#[test]
fn bad_material_parameters_are_errors() {
    for (toml, what) in [
        (
            "type = \"conductor\"\nmetal = \"gold\"\nspecular = [1, 1, 1]",
            "exactly one",
        ),
        ("type = \"conductor\"", "exactly one"),
        (
            "type = \"conductor\"\nmetal = \"unobtainium\"",
            "unknown metal",
        ),
        (
            "type = \"conductor\"\nmetal = \"gold\"\nroughness = 0.1\nroughness_u = 0.2",
            "either `roughness`",
        ),
        ("type = \"plastic\"\nroughness = -1", "must be ≥ 0"),
        ("type = \"dielectric\"\nior = 0", "must be positive"),
        ("type = \"dielectric\"\nroughness = 0.1", "unknown field"),
        (
            "type = \"diffuse\"\nreflectance = { bitmp = \"x.png\" }",
            "expected a colour (a number, [r, g, b]",
        ),
        (
            "type = \"diffuse\"\nreflectance = [1, 0.5]",
            "an RGB colour is 3 numbers",
        ),
        (
            "type = \"diffuse\"\nreflectance = { bitmap = \"x.png\", fliter = \"nearest\" }",
            "unknown field `fliter`",
        ),
    ] {
        let err = materials_of(&format!("[materials.m]\n{toml}\n"))
            .err()
            .unwrap_or_else(|| panic!("`{toml}` was accepted"));
        let msg = format!("{err:#}");
        assert!(msg.contains(what), "`{toml}`: {msg}");
    }
}
