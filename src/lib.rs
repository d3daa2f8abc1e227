//! luz — a physically based CPU renderer whose subject is light sources and light transport.
//!
//! The pipeline, in the order a render runs through it:
//! scene loading ([`scene`]) → acceleration ([`accel`]: Embree, and obvhs for checks) →
//! lights ([`lights`]) → integrator ([`integrator`]) → film and output ([`film`]) → CLI
//! (`src/cli`). [`mitsuba`] reads Mitsuba 3 XML scenes into the same scene.

// `unsafe` is allowed only in the modules that need it (FFI, libc, memory mapping), each of
// which opts in with `#[allow(unsafe_code)]`.
#![deny(unsafe_code)]

pub mod accel;
pub mod camera;
#[cfg(feature = "tools")]
pub mod check;
pub mod film;
pub mod geometry;
pub mod image;
pub mod integrator;
pub mod lights;
pub mod limits;
pub mod materials;
pub mod mitsuba;
pub mod output;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod settings;
pub mod sky;
#[allow(unsafe_code)] // libc
pub mod sys;
#[cfg(feature = "tools")]
pub mod tools;
