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
/// Dormand-Prince steps per grid step for the estimate: 3.6 on the Dong train, 6 on the spur
/// pair (measured), rounded up.
const DOPRI_STEPS_PER_GRID_STEP: f64 = 6.0;
/// |h omega| up to which Dormand-Prince 5(4) is stable on the imaginary axis (about 3.3, Hairer
/// & Wanner II, fig. IV.2.1): no stable step of a mode of angular frequency omega is longer than
/// this / omega, so a run of duration T takes at least T omega_max / 3.3 steps.
const DOPRI_STABILITY_LIMIT: f64 = 3.3;
/// A run is refused up front when that least step count exceeds the integrator's step budget
/// this many times over (the mean-stiffness modes are a linearisation: a margin keeps a train
/// that separates, and so is softer, from being refused).
const STIFF_REFUSAL_MARGIN: f64 = 4.0;

/// The estimated cost of some runs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Work {
    pub runs: u64,
    pub steps: u64,
    pub bytes: u64,
    /// A run that Dormand-Prince cannot finish within its step budget.
    pub too_stiff: Option<TooStiff>,
}

/// A train too stiff for Dormand-Prince at its grid: its stiffest mode alone needs more steps
/// than the integrator's budget.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "too stiff for dopri5: the stiffest linearised mode ({frequency_hz:.4e} Hz) needs at least {least_steps:.3e} stable steps (T omega / {DOPRI_STABILITY_LIMIT}), more than {STIFF_REFUSAL_MARGIN} times the integrator's budget of {budget_steps:.3e} ({} per grid step); check the masses, inertias and stiffnesses (`geardyn modes`), or use rk4 with a grid step below 2.8 / omega = {:.3e} s",
    crate::solver::MAX_STEPS_PER_GRID_STEP,
    2.8 / (std::f64::consts::TAU * frequency_hz)
)]
pub struct TooStiff {
    pub frequency_hz: f64,
    pub least_steps: f64,
    pub budget_steps: f64,
}

/// Why a piece of work is refused before it runs.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum WorkRefusal {
    #[error(transparent)]
    TooMuch(#[from] TooMuchWork),
    #[error(transparent)]
    TooStiff(#[from] TooStiff),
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
        let mut steps_f = grid as f64 + per_ref_cycle * cycles;
        let mut too_stiff = None;
        if s.integrator == crate::scenario::IntegratorKind::Dopri5 {
            let least = dopri_least_steps(model, cycles);
            let budget = grid as f64 * crate::solver::MAX_STEPS_PER_GRID_STEP as f64
                + crate::solver::STEP_BUDGET_SLACK as f64;
            if let Some((frequency_hz, least_steps)) = least
                && least_steps > STIFF_REFUSAL_MARGIN * budget
            {
                too_stiff = Some(TooStiff {
                    frequency_hz,
                    least_steps,
                    budget_steps: budget,
                });
            }
            let typical = grid as f64 * DOPRI_STEPS_PER_GRID_STEP;
            steps_f = typical.max(least.map_or(0.0, |l| l.1)).min(budget);
        }
        let steps = steps_f.min(u64::MAX as f64) as u64;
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
            too_stiff,
        }
    }

    /// `n` runs like this one.
    pub fn times(self, n: u64) -> Self {
        Self {
            runs: self.runs.saturating_mul(n),
            steps: self.steps.saturating_mul(n),
            bytes: self.bytes.saturating_mul(n),
            too_stiff: self.too_stiff,
        }
    }

    /// Refuse what cannot finish (too stiff), then anything beyond `limits` (None: `--yes`,
    /// run whatever it costs), naming the estimate and how to go on.
    pub fn check(&self, limits: Option<&WorkLimits>) -> Result<(), WorkRefusal> {
        if let Some(stiff) = self.too_stiff {
            return Err(stiff.into());
        }
        if let Some(limits) = limits
            && (self.steps > limits.max_steps || self.bytes > limits.max_bytes)
        {
            return Err(TooMuchWork {
                work: *self,
                limits: *limits,
            }
            .into());
        }
        Ok(())
    }
}

/// The least Dormand-Prince steps of a run of `cycles` reference cycles, from the stiffest
/// linearised mode, with that mode's frequency [Hz]; None if the model is too large for modes.
fn dopri_least_steps(model: &Model, cycles: f64) -> Option<(f64, f64)> {
    let modes = crate::model::modes::modes(model).ok()?;
    let f_max = modes
        .iter()
        .map(|m| m.frequency_hz)
        .filter(|f| f.is_finite())
        .fold(0.0, f64::max);
    let duration_s = cycles * model.reference_period_s;
    Some((
        f_max,
        duration_s * std::f64::consts::TAU * f_max / DOPRI_STABILITY_LIMIT,
    ))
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
    } else if s >= 1.0 {
        format!("{:.0} s", s)
    } else {
        format!("{:.0} ms", s * 1e3)
    }
}
