//! geardyn: nonlinear dynamics of gear transmissions (Dong, Wang, Guo, Lin 2016 and any other
//! train given as a topology) and a data-logging pipeline for simulation campaigns.
//!
//! Flow, one direction: [`scenario`] (TOML, overrides, validation: a `ValidScenario`) ->
//! [`model`] (compiled, immutable) -> [`solver`] (integration) -> [`sample`] -> [`sinks`] and
//! [`metrics`] -> [`archive`] -> [`query`] and [`plot`]. [`topology`] and [`names`] sit below
//! all of them; [`error`] holds the typed errors of the library surface.

pub mod analysis;
pub mod archive;
pub mod campaign;
pub mod error;
pub mod gear;
pub mod metrics;
pub mod model;
pub mod names;
pub mod plot;
pub mod query;
pub mod run;
pub mod sample;
pub mod scenario;
pub mod sinks;
pub mod solver;
pub mod topology;
pub mod view;
pub mod vocab;
pub mod work;

pub use error::{Error, Result};

/// Version stored in every output's provenance.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Models for the unit tests, from the test trains in tests/data/trains.
#[cfg(test)]
pub(crate) mod testing {
    pub const SINGLE_PAIR: &str = include_str!("../tests/data/trains/single_pair.toml");

    pub fn model(text: &str, sets: &[&str]) -> crate::model::Model {
        let o: Vec<crate::scenario::Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
        crate::model::compile(crate::scenario::from_str(text, "test.toml", &o).unwrap()).model
    }
}
