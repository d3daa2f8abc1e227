//! Helpers shared by the integration tests: goodness-of-fit checks for samplers, scene loading
//! and film statistics.

// Each test binary compiles this module and uses only part of it.
#![allow(dead_code)]

pub mod area;
pub mod chi2;
pub mod scenes;
