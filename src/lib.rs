//! geardyn: nonlinear dynamics of gear transmissions (Dong, Wang, Guo, Lin 2016 and any other
//! train given as a topology) and a data-logging pipeline for simulation campaigns.
//!
//! Flow, one direction: [`scenario`] (TOML, overrides, validation) -> [`model`] (compiled,
//! immutable) -> [`solver`] (integration) -> [`sample`] -> [`sinks`] and [`metrics`].

pub mod analysis;
pub mod archive;
pub mod campaign;
pub mod metrics;
pub mod model;
pub mod plot;
pub mod query;
pub mod run;
pub mod sample;
pub mod scenario;
pub mod sinks;
pub mod solver;

/// Version stored in every output's provenance.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
