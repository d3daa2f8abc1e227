//! Helpers shared by the integration tests: goodness-of-fit checks for samplers, quadrature,
//! Monte Carlo statistics, the light test table, scene loading and film statistics.

// Each test binary compiles this module and uses only part of it.
#![allow(dead_code)]

pub mod bsdf;
pub mod camera_refs;
pub mod chi2;
pub mod fixtures;
pub mod lights;
pub mod quadrature;
pub mod scenes;
pub mod stats;
