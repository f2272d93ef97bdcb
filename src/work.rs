//! How much a run or a campaign will cost, estimated before anything runs, so a typo (a
//! 10^6-run grid, 10^9 steps per period) stops at once with the numbers instead of running for
//! days or filling a disk.

use crate::archive::format::{Format, Precision};
use crate::model::Model;

/// What an estimate is refused beyond, unless the user says `--yes`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkLimits {
    /// Integration steps in all (the Dong train takes about 0.7 us per step on one core, so
    /// 1e10 steps are about two hours of one core).
    pub max_steps: u64,
    /// Bytes of trajectory files in all.
    pub max_bytes: u64,
}

impl Default for WorkLimits {
    fn default() -> Self {
        Self {
            max_steps: 10_000_000_000,
            max_bytes: 100_000_000_000,
        }
    }
}

/// Sizes of each format per raw byte of f64 samples (rows x channels x 8), measured on the
/// standard Dong run (`geardyn bench --formats`): rounded up, so the estimate errs high.
fn bytes_per_raw_byte(format: Format) -> f64 {
    match format {
        Format::Parquet => 0.6,
        Format::Mcap => 1.1,
        Format::Rrd => 1.1,
    }
}

/// An estimate beyond the limits.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "estimated work: {} run(s), {:.3e} integration steps (about {} of one core), {} of trajectory files; \
     the limits are {:.1e} steps and {}. Check the step count, cycles and axes, or pass --yes to run it anyway",
    work.runs,
    work.steps as f64,
    human_duration(work.steps as f64 * STEP_CPU_S),
    human_bytes(work.bytes),
    limits.max_steps as f64,
    human_bytes(limits.max_bytes)
)]
pub struct TooMuchWork {
    pub work: Work,
    pub limits: WorkLimits,
}

/// CPU time of one integration step of the Dong train on one core, for the estimate [s].
const STEP_CPU_S: f64 = 0.7e-6;

/// The estimated cost of some runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Work {
    pub runs: u64,
    pub steps: u64,
    pub bytes: u64,
}

impl Work {
    /// One run of `model` writing `formats`, every `every`-th recorded step.
    pub fn of_run(model: &Model, formats: &[Format], every: u32, precision: Precision) -> Self {
        let s = &model.settings;
        // `record = "auto"` may record up to its bound: the estimate is of the most.
        let record = match s.record {
            crate::scenario::RecordMode::Fixed => s.record_cycles,
            crate::scenario::RecordMode::Auto => s
                .record_cycles
                .saturating_mul(crate::solver::MAX_AUTO_RECORD_FACTOR),
        };
        let grid = s
            .discard_cycles
            .saturating_add(record)
            .saturating_mul(model.grid.steps_per_mesh_period);
        // Every mesh adds its breakpoints (2 or 3 per mesh period) as extra sub-steps.
        let per_ref_cycle: f64 = model
            .meshes
            .iter()
            .map(|m| {
                m.common.breakpoints.len() as f64 * model.reference_period_s / m.common.period_s
            })
            .sum();
        let cycles = s.discard_cycles.saturating_add(record) as f64;
        let steps = (grid as f64 + per_ref_cycle * cycles).min(u64::MAX as f64) as u64;
        let rows = record.saturating_mul(model.grid.steps_per_mesh_period) / every.max(1) as u64;
        let factor = if precision == Precision::F32 {
            0.55
        } else {
            1.0
        };
        let raw = rows as f64 * crate::sample::ChannelLayout::of(model).len() as f64 * 8.0 * factor;
        let bytes = formats
            .iter()
            .map(|f| raw * bytes_per_raw_byte(*f))
            .sum::<f64>();
        Self {
            runs: 1,
            steps,
            bytes: bytes.min(u64::MAX as f64) as u64,
        }
    }

    /// `n` runs like this one.
    pub fn times(self, n: u64) -> Self {
        Self {
            runs: self.runs.saturating_mul(n),
            steps: self.steps.saturating_mul(n),
            bytes: self.bytes.saturating_mul(n),
        }
    }

    /// Refuse beyond `limits`, naming the estimate and how to go on.
    pub fn check(&self, limits: &WorkLimits) -> Result<(), TooMuchWork> {
        if self.steps > limits.max_steps || self.bytes > limits.max_bytes {
            return Err(TooMuchWork {
                work: *self,
                limits: *limits,
            });
        }
        Ok(())
    }
}

pub fn human_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e12 {
        format!("{:.1} TB", b / 1e12)
    } else if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}

fn human_duration(s: f64) -> String {
    if s >= 86400.0 * 365.0 {
        format!("{:.1e} years", s / (86400.0 * 365.0))
    } else if s >= 86400.0 {
        format!("{:.1} days", s / 86400.0)
    } else if s >= 3600.0 {
        format!("{:.1} hours", s / 3600.0)
    } else {
        format!("{:.0} s", s)
    }
}
