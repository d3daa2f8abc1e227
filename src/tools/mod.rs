//! Command-line tools built on the library (each a `luz` subcommand).

pub mod bench;
pub mod bvh_check;
pub mod gen_mesh;
