//! The light table's checks over every case (`tests/common/lights.rs`): χ² of each sampler
//! against the density it claims and that density's normalisation, per-sample consistency
//! (pdf = `pdf_li`, radiance = emission), power against the flux of the light's own samples,
//! and the planted mutants, each of which its check must reject.

mod common;

use std::collections::BTreeSet;

use common::lights::*;
use rayon::prelude::*;

/// Runs the χ² fit and normalisation of every case `keep` selects, in parallel.
fn fit_cases(keep: impl Fn(&LightCase) -> bool + Sync) {
    let cases = table();
    let alpha = alpha(cases);
    let chosen: Vec<&LightCase> = cases.iter().filter(|c| keep(c)).collect();
    assert!(!chosen.is_empty());
    chosen.par_iter().for_each(|c| assert_fit_passes(c, alpha));
}

fn is(c: &LightCase, names: &[&str]) -> bool {
    names.contains(&c.light.type_name())
}

#[test]
fn chi2_and_normalisation_sphere_and_line_lights() {
    fit_cases(|c| is(c, &["sphere", "line"]));
}

#[test]
fn chi2_and_normalisation_area_lights() {
    fit_cases(|c| is(c, &["area"]));
}

#[test]
fn chi2_and_normalisation_disk_and_cylinder_lights() {
    fit_cases(|c| is(c, &["shape"]));
}

#[test]
fn chi2_and_normalisation_environment_lights() {
    fit_cases(|c| is(c, &["envmap", "constant"]));
}

#[test]
fn every_case_is_consistent() {
    table().par_iter().for_each(|c| {
        if let Err(e) = consistency(c, &Mutation::None) {
            panic!("{e}");
        }
    });
}

#[test]
fn power_matches_the_flux_of_the_samples() {
    let cases = table();
    let alpha = alpha(cases);
    let failed: Vec<&str> = cases
        .par_iter()
        .filter(|c| phi_passes(c, &Mutation::None, alpha) == Some(false))
        .map(|c| c.name.as_str())
        .collect();
    assert!(failed.is_empty(), "Φ off the flux: {failed:?}");
}

/// Each planted mutant is rejected by its check at the level the correct cases pass.
#[test]
fn every_planted_mutant_fails_its_check() {
    let cases = table();
    let alpha = alpha(cases);
    let ms = mutants();
    let checks: BTreeSet<String> = ms.iter().map(|m| format!("{:?}", m.check)).collect();
    assert_eq!(checks.len(), 4, "a check without a mutant: {checks:?}");
    let survivors: Vec<String> = ms
        .par_iter()
        .filter_map(|m| {
            let case = cases
                .iter()
                .find(|c| c.name == m.case)
                .unwrap_or_else(|| panic!("mutant {}: no case {}", m.name, m.case));
            let passed = passes(case, m.check, &m.mutation, alpha)
                .unwrap_or_else(|| panic!("mutant {}: {:?} does not apply", m.name, m.check));
            eprintln!(
                "MUTANT {} ({}, {:?}): passed = {passed}",
                m.name, m.case, m.check
            );
            passed.then(|| m.name.to_string())
        })
        .collect();
    assert!(survivors.is_empty(), "mutants not caught: {survivors:?}");
}

/// The table has every light type and every sampling strategy, and no two cases share a name
/// or a seed.
#[test]
fn table_covers_every_light_and_strategy() {
    let cases = table();
    let types: BTreeSet<&str> = cases.iter().map(|c| c.light.type_name()).collect();
    let want = [
        "area",
        "constant",
        "directional",
        "envmap",
        "goniometric",
        "line",
        "point",
        "projector",
        "shape",
        "sphere",
        "spot",
    ];
    assert_eq!(types, want.into_iter().collect(), "light types");
    let strategies: BTreeSet<String> = cases
        .iter()
        .map(|c| format!("{} {}", c.light.type_name(), c.light.strategy_name()))
        .collect();
    for s in [
        "area area",
        "area spherical",
        "sphere solid_angle",
        "sphere area",
        "shape area",
        "line uniform",
        "line angle",
        "envmap warp",
        "envmap compensated",
        "envmap product",
        "envmap product (compensated)",
        "envmap table",
        "envmap uniform",
        "envmap cosine",
        "constant uniform",
        "constant cosine",
    ] {
        assert!(strategies.contains(s), "no case for {s}: {strategies:?}");
    }
    let names: BTreeSet<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), cases.len(), "duplicate case names");
    let seeds: BTreeSet<u64> = cases.iter().map(|c| c.seed).collect();
    assert_eq!(seeds.len(), cases.len(), "duplicate seeds");
    eprintln!(
        "{} cases, Šidák family of {} tests, per-test α = {:.2e}",
        cases.len(),
        family_size(cases),
        alpha(cases)
    );
}
