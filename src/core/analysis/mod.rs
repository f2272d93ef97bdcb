//! Analysis of recorded signals: spectra.

pub mod lines;
pub mod spectrum;
