//! Answers from the archive: peak Kv per run, stage and axis values (with the optimum), and
//! spectra of trajectory columns, and a campaign's columns as curves over one axis. Works on any campaign or run directory, wherever it ran.

pub mod bifurcation;
pub mod output;
pub mod peak_kv;
pub mod spectrum;
pub mod sweep;
