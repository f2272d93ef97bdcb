//! geardyn's physics layer: nonlinear dynamics of gear transmissions (Dong, Wang, Guo, Lin 2016
//! and any other train given as a topology), with no file format and no I/O stack.
//!
//! Flow, one direction: [`scenario`] (TOML, overrides, validation: a `ValidScenario`) ->
//! [`model`] (compiled, immutable) -> [`solver`] (integration) -> [`sample`] and [`metrics`];
//! [`analysis`] computes spectra of samples. [`topology`] and [`gear`] (geometry, stiffness,
//! contact) sit below the model; [`names`], [`vocab`] and [`rows`] below everything.
//!
//! The `geardyn` crate above it owns files, formats, campaigns, queries and plots; nothing here
//! may use it (the compiler enforces it: this crate does not depend on that one).

pub mod analysis;
pub mod gear;
pub mod load_sharing;
pub mod metrics;
pub mod model;
pub mod names;
pub mod random;
pub mod response;
pub mod rows;
pub mod sample;
pub mod scenario;
pub mod solver;
pub mod topology;
pub mod vocab;

/// Models for the unit tests, from the test trains in tests/data/trains.
#[cfg(test)]
pub(crate) mod testing {
    pub const SINGLE_PAIR: &str = include_str!("../../tests/data/trains/single_pair.toml");

    pub fn model(text: &str, sets: &[&str]) -> crate::model::Model {
        let o: Vec<crate::scenario::Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
        crate::model::compile(crate::scenario::from_str(text, "test.toml", &o).unwrap()).model
    }
}
