//! `--help` lists every value of every choice a subcommand takes: the values come from the
//! enums ([`clap::ValueEnum`]), and the enums' serde names (the scene file) are the same.

use std::process::Command;

use clap::ValueEnum;
use serde::Serialize;

use luz::accel::embree::BuildQuality;
use luz::lights::constant::ConstantSampling;
use luz::lights::envmap::EnvmapSampling;
use luz::lights::selection::Selection;
use luz::lights::{AreaSampling, EmitterSampling, LightStrategy, LineSampling, SphereSampling};
use luz::materials::mi_microfacet::MicrofacetKind;
use luz::materials::textures::{TextureFilter, WrapMode};
use luz::output::preview::Tonemap;
use luz::sampling::SamplerKind;
use luz::settings::{Heuristic, IntegratorKind, Strategy, name};
use luz::tools::parts::Split;

fn help(sub: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_luz"))
        .args([sub, "--help"])
        .output()
        .expect("run luz");
    assert!(out.status.success(), "luz {sub} --help");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Every name of `T`, as clap spells it, appears in `text`.
fn lists_all<T: ValueEnum>(text: &str, what: &str) -> usize {
    for v in T::value_variants() {
        let n = name(v);
        assert!(
            text.contains(&format!(" {n}")) || text.contains(&format!("`{n}`")),
            "{what}: the help does not list `{n}`:\n{text}"
        );
    }
    T::value_variants().len()
}

/// serde (the scene file) spells every value of `T` as clap (the command line) does.
fn same_names<T: ValueEnum + Serialize>() {
    for v in T::value_variants() {
        let toml = toml::Value::try_from(v).expect("a choice serialises");
        assert_eq!(toml.as_str(), Some(name(v).as_str()));
    }
}

#[test]
fn scene_and_command_line_spell_choices_alike() {
    same_names::<IntegratorKind>();
    same_names::<Strategy>();
    same_names::<Heuristic>();
    same_names::<Selection>();
    same_names::<SamplerKind>();
    same_names::<BuildQuality>();
    same_names::<Tonemap>();
    same_names::<SphereSampling>();
    same_names::<AreaSampling>();
    same_names::<LineSampling>();
    same_names::<ConstantSampling>();
    same_names::<EnvmapSampling>();
    same_names::<EmitterSampling>();
    same_names::<LightStrategy>();
    same_names::<MicrofacetKind>();
    same_names::<TextureFilter>();
    same_names::<WrapMode>();
}

#[test]
fn help_lists_every_value_of_every_choice() {
    for sub in ["render", "reference"] {
        let h = help(sub);
        let mut n = 0;
        n += lists_all::<IntegratorKind>(&h, "--integrator");
        n += lists_all::<Strategy>(&h, "--strategy");
        n += lists_all::<Heuristic>(&h, "--heuristic");
        n += lists_all::<Selection>(&h, "--light-selection");
        n += lists_all::<SamplerKind>(&h, "--sampler");
        n += lists_all::<BuildQuality>(&h, "--bvh-quality");
        n += lists_all::<Split>(&h, "--split");
        n += lists_all::<Tonemap>(&h, "--tonemap");
        n += lists_all::<SphereSampling>(&h, "--light-sampling sphere");
        n += lists_all::<AreaSampling>(&h, "--light-sampling area");
        n += lists_all::<LineSampling>(&h, "--light-sampling line");
        n += lists_all::<ConstantSampling>(&h, "--light-sampling constant");
        n += lists_all::<EnvmapSampling>(&h, "--light-sampling envmap");
        assert!(n >= 33, "{sub}: {n} values checked");
    }
    lists_all::<BuildQuality>(&help("bench"), "bench --bvh-quality");
}

/// The union enums (`--light-sampling`'s strategy, an emitter's `sampling`) hold exactly the
/// names of the per-light enums they narrow to.
#[test]
fn union_strategies_are_the_per_light_ones() {
    fn names<T: ValueEnum>() -> Vec<String> {
        T::value_variants().iter().map(|v| name(v)).collect()
    }
    let mut per_light: Vec<String> = [
        names::<SphereSampling>(),
        names::<AreaSampling>(),
        names::<LineSampling>(),
        names::<ConstantSampling>(),
        names::<EnvmapSampling>(),
    ]
    .concat();
    per_light.sort();
    per_light.dedup();
    let mut union = names::<LightStrategy>();
    union.sort();
    assert_eq!(union, per_light);
    let mut emitter = names::<EmitterSampling>();
    emitter.sort();
    let mut mesh_and_sphere = [names::<SphereSampling>(), names::<AreaSampling>()].concat();
    mesh_and_sphere.sort();
    mesh_and_sphere.dedup();
    assert_eq!(emitter, mesh_and_sphere);
}
