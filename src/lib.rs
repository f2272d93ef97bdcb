//! geardyn: nonlinear dynamics of gear transmissions (Dong, Wang, Guo, Lin 2016 and any other
//! train given as a topology) and a data-logging pipeline for simulation campaigns.
//!
//! Flow, one direction: [`scenario`] (TOML, overrides, validation: a `ValidScenario`) ->
//! [`model`] (compiled, immutable) -> [`solver`] (integration) -> [`sample`] -> [`sinks`] and
//! [`metrics`] -> [`archive`] -> [`query`] and [`plot`]. The physics (scenario to metrics and
//! spectra) is the `geardyn-core` crate (`src/core/`), which knows no file format; this crate
//! owns files, formats, campaigns, queries and plots. [`error`] holds the typed errors of the
//! library surface.

/// A line to standard error that never fails: `eprintln!` panics when stderr is closed or
/// full (`geardyn ... 2>&1 | head -1`, `2>/dev/full`), and a message must never cost a run.
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

pub mod archive;
pub mod campaign;
pub mod error;
pub mod palette;
pub mod plot;
pub mod progress;
pub mod query;
pub mod rerun;
pub mod run;
pub mod scale;
pub mod sinks;
pub mod work;

// The physics layer, re-exported under its own names: `geardyn::model` is `geardyn_core::model`.
pub use geardyn_core::{
    analysis, gear, load_sharing, metrics, model, names, response, rows, sample, scenario, solver,
    topology, vocab,
};

pub use error::{Error, Result};

/// Version stored in every output's provenance.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
