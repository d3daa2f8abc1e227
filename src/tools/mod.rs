//! Tools around the render loop, each behind a `luz` subcommand. Measuring error against
//! time: image metrics ([`diff`]), reference renders with their own noise floor
//! ([`reference`]), convergence curves of render variants over seeds ([`converge`]) and their
//! plots ([`plot`]). Splitting a render over machines: part files, merges and checkpoints
//! ([`parts`]). Large meshes: the BVH cross-check against obvhs ([`bvh_check`]), the
//! large-mesh generator ([`gen_mesh`]) and the benchmarks ([`bench`]). Mitsuba 3's render
//! regression test on luz: [`mitsuba_test`]. Hostile input: the seeded fuzz harness
//! ([`fuzz`]).
//!
//! The reported error follows Celarek et al. 2019 ("Quantifying the Error of Light Transport
//! Algorithms"): the *expected* error, the mean over K independent seeds, with its standard
//! deviation, never a single run.

pub mod bench;
pub mod bvh_check;
pub mod converge;
pub mod diff;
pub mod fuzz;
pub mod gen_mesh;
pub mod mitsuba_test;
pub mod parts;
pub mod plot;
pub mod reference;
pub mod replay;
