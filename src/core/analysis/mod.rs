//! Analysis of recorded signals: spectra.

pub mod spectrum;
