//! Answers from the archive: peak Kv per run, stage and axis values (with the optimum), and
//! spectra of trajectory columns, a campaign's columns as curves over one axis, and the
//! distribution of a metric over random axes. Works on any campaign or run directory, wherever it ran.

pub mod bifurcation;
pub mod output;
pub mod peak_kv;
pub mod quantiles;
pub mod spectrum;
pub mod sweep;
