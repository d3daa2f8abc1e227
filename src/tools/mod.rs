//! Measuring error against time: image metrics ([`diff`]), reference renders with their own
//! noise floor ([`reference`]), convergence curves of render variants over seeds
//! ([`converge`]) and their plots ([`plot`]).
//!
//! The reported figure follows Celarek et al. 2019 ("Quantifying the Error of Light Transport
//! Algorithms"): the *expected* error, the mean over K independent seeds, with its standard
//! deviation, never a single run.

pub mod converge;
pub mod diff;
pub mod plot;
pub mod reference;
