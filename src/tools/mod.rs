//! Tools around the render loop. Measuring error against time: image metrics ([`diff`]),
//! reference renders with their own noise floor ([`reference`]), convergence curves of render
//! variants over seeds ([`converge`]) and their plots ([`plot`]); and splitting a render over
//! machines: part files, merges and checkpoints ([`parts`]).
//!
//! The reported error follows Celarek et al. 2019 ("Quantifying the Error of Light Transport
//! Algorithms"): the *expected* error, the mean over K independent seeds, with its standard
//! deviation, never a single run.

pub mod converge;
pub mod diff;
pub mod parts;
pub mod plot;
pub mod reference;
