//! luz — a physically based CPU renderer whose subject is light sources and light transport.
//!
//! The pipeline, in the order a render runs through it:
//! scene loading ([`scene`]) → acceleration ([`accel`]: Embree, and obvhs for checks) →
//! lights ([`lights`]) → integrator ([`integrator`]) → film and output ([`film`]) → CLI
//! (`src/main.rs`).

pub mod geometry;
pub mod image;
pub mod sampling;
