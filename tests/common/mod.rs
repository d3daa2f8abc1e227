//! Helpers shared by the integration tests: statistical goodness-of-fit checks for samplers.

// Each test binary compiles this module and uses only part of it.
#![allow(dead_code)]

pub mod chi2;
