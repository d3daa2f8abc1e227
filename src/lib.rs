//! luz — a physically based CPU renderer whose subject is light sources and light transport.
//!
//! The pipeline, in the order a render runs through it:
//! scene loading ([`scene`]) → acceleration ([`accel`]: Embree, and obvhs for checks) →
//! lights ([`lights`]) → integrator ([`integrator`]) → film and output ([`film`]) → CLI
//! (`src/cli`). [`mitsuba`] reads Mitsuba 3 XML scenes into the same scene.

pub mod accel;
pub mod camera;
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
pub mod tools;
