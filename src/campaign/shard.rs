//! Splitting a campaign over processes: shard K of N holds the runs whose index is K mod N
//! (balanced to one run, independent of everything but the index), and the Slurm array
//! variables that choose K and N under `--shard auto`.

use std::fmt;
use std::str::FromStr;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Does run number `run_index` belong to this shard?
    pub fn holds(&self, run_index: usize) -> bool {
        run_index % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why a shard cannot be told: from `--shard K/N`, or from a Slurm array task.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("--shard `{0}`: expected K/N (e.g. 0/4) or auto")]
    NotKOfN(String),
    #[error("--shard `{given}`: {part} is not a number")]
    NotANumber { given: String, part: &'static str },
    #[error("--shard `{0}`: need 0 <= K < N")]
    OutOfRange(String),
    #[error("--shard auto: {0} is not set (not inside a Slurm array job?)")]
    Unset(&'static str),
    #[error("--shard auto: {name} = `{value}` is not an integer")]
    NotAnInteger { name: &'static str, value: String },
    #[error(
        "--shard auto: SLURM_ARRAY_TASK_COUNT = {count} and SLURM_ARRAY_TASK_STEP = {step} must be >= 1"
    )]
    BadArray { count: i64, step: i64 },
    #[error(
        "--shard auto: array index {id} maps outside shards 0..{} (min {min}, step {step}, count {count}); \
         use a contiguous or evenly stepped --array, or --shard K/N",
        count - 1
    )]
    Unmapped {
        id: i64,
        min: i64,
        step: i64,
        count: i64,
    },
}

impl FromStr for Shard {
    type Err = ShardError;

    /// `K/N` with 0 <= K < N.
    fn from_str(s: &str) -> Result<Self, ShardError> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| ShardError::NotKOfN(s.to_string()))?;
        let number = |v: &str, part| {
            v.trim()
                .parse::<usize>()
                .map_err(|_| ShardError::NotANumber {
                    given: s.to_string(),
                    part,
                })
        };
        let (index, count) = (number(k, "K")?, number(n, "N")?);
        if count == 0 || index >= count {
            return Err(ShardError::OutOfRange(s.to_string()));
        }
        Ok(Shard { index, count })
    }
}

/// The shard of a Slurm array task: K = (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN) /
/// SLURM_ARRAY_TASK_STEP and N = SLURM_ARRAY_TASK_COUNT, so `--array=1-3`, `--array=0-30:10` and
/// any contiguous or evenly stepped range map onto 0..N-1. An index that maps elsewhere (an
/// uneven list such as `--array=1,5,7`) is refused rather than silently skipping runs.
pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
    let get = |name: &'static str| -> Result<i64, ShardError> {
        let v = var(name).ok_or(ShardError::Unset(name))?;
        v.trim()
            .parse()
            .map_err(|_| ShardError::NotAnInteger { name, value: v })
    };
    let id = get("SLURM_ARRAY_TASK_ID")?;
    let min = get("SLURM_ARRAY_TASK_MIN")?;
    let count = get("SLURM_ARRAY_TASK_COUNT")?;
    // Slurm leaves the step at 1 for ranges without one.
    let step = match var("SLURM_ARRAY_TASK_STEP") {
        Some(_) => get("SLURM_ARRAY_TASK_STEP")?,
        None => 1,
    };
    if count < 1 || step < 1 {
        return Err(ShardError::BadArray { count, step });
    }
    let offset = id.checked_sub(min).unwrap_or(-1);
    if offset < 0 || offset % step != 0 || offset / step >= count {
        return Err(ShardError::Unmapped {
            id,
            min,
            step,
            count,
        });
    }
    Ok(Shard {
        index: (offset / step) as usize,
        count: count as usize,
    })
}
