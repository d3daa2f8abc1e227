//! Integrators: estimate the radiance arriving along a camera ray.

pub mod direct;
