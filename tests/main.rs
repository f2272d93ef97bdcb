//! The integration tests, one binary (one link, one harness): each module below is a former
//! test file, `common` is the shared harness and its catalogue of test trains.

mod common;

mod alloc;
mod campaign;
mod cli_run;
mod contact;
mod helical;
mod hostile;
mod isa;
mod live;
mod load_sharing;
mod lyapunov;
mod physics;
mod query_plot;
mod reproduction;
mod response;
mod scenario;
mod schemas;
mod shard;
mod stability;
mod sweep;
mod tolerance;
mod tooth_errors;
