//! `state.json`: the final state of a point of a continuation chain, from which the next point
//! of the chain starts (and a resumed chain restarts). Its one owner.
//!
//! The state is the vibratory coordinates and velocities at the end of the run, which ends on
//! a whole number of excitation periods, so every excitation is back at the phase it has at
//! t = 0: the next point starts at t = 0 with the same mesh phase at any speed. Values are
//! JSON numbers written shortest-round-trip and read back exactly (serde_json's
//! `float_roundtrip`), so a resumed chain continues from the very bits an uninterrupted one
//! would.

use super::names::STATE_FILE;
use crate::error::{ArchiveError, OutputError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A state file is a few kilobytes; anything larger is not one.
const MAX_STATE_BYTES: u64 = 1 << 20;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainState {
    pub geardyn_version: String,
    /// Run id of the point that ended in this state.
    pub run_id: String,
    /// Simulated time at the end [s] (the next point restarts the clock at 0).
    pub t_end_s: f64,
    /// Reference-mesh cycles simulated: a multiple of the excitation period.
    pub cycles: u64,
    /// Degrees of freedom, in model order (a check that the next point has the same ones).
    pub dofs: Vec<String>,
    /// Vibratory displacements [m, rad].
    pub q: Vec<f64>,
    /// Vibratory velocities [m/s, rad/s].
    pub v: Vec<f64>,
}

/// A state as read from its file, with the file's SHA-256: what a point that starts from it
/// records, so a resume can tell whether its predecessor still holds that state.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredState {
    pub state: ChainState,
    pub sha256: String,
}

/// How a point of a continuation chain starts.
#[derive(Debug, Clone, PartialEq)]
pub enum ChainStart {
    /// At rest (the static solution): the first point of a chain.
    First,
    /// At rest, because the predecessor `run_id` failed and left no state.
    AfterFailure { run_id: String },
    /// From a stored final state.
    State(StoredState),
}

impl ChainStart {
    /// What the point records of its start.
    pub fn origin(&self) -> ChainOrigin {
        match self {
            ChainStart::First => ChainOrigin::First,
            ChainStart::AfterFailure { run_id } => ChainOrigin::AfterFailure {
                run_id: run_id.clone(),
            },
            ChainStart::State(s) => ChainOrigin::State {
                run_id: s.state.run_id.clone(),
                sha256: s.sha256.clone(),
            },
        }
    }
}

/// A chain point's record of its start (in its summary), serialised as `{"kind": ...}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ChainOrigin {
    First,
    AfterFailure {
        run_id: String,
    },
    /// From the final state of `run_id`, read from a state.json of this SHA-256.
    State {
        run_id: String,
        sha256: String,
    },
}

impl std::fmt::Display for ChainOrigin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChainOrigin::First => write!(f, "at rest (the first point of its chain)"),
            ChainOrigin::AfterFailure { run_id } => {
                write!(f, "at rest (its predecessor {run_id} failed)")
            }
            ChainOrigin::State { run_id, sha256 } => write!(
                f,
                "from the final state of {run_id} (state.json {})",
                sha256.get(..12).unwrap_or(sha256)
            ),
        }
    }
}

/// A chain point's links in its summary: how it started and, if it completed, the SHA-256 of
/// the state.json it wrote (which its successor must find unchanged).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainLinks {
    pub origin: ChainOrigin,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_state_sha256: Option<String>,
}

/// Why a stored state cannot start a model, or is not the one expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StateMismatch {
    #[error("it holds degrees of freedom {stored:?}, the model has {model:?}")]
    Dofs {
        stored: Vec<String>,
        model: Vec<String>,
    },
    #[error("{q} displacements and {v} velocities for {n} degrees of freedom")]
    Lengths { q: usize, v: usize, n: usize },
    #[error("it is the state of run {stored}, not of {expected}")]
    OtherRun { stored: String, expected: String },
    #[error("its SHA-256 is {found}, the run that wrote it recorded {recorded}: it was changed")]
    Changed { found: String, recorded: String },
    #[error("a value is not finite")]
    NotFinite,
}

impl ChainState {
    /// Consistent in itself: as many displacements and velocities as degrees of freedom, all
    /// finite.
    fn check(&self) -> Result<(), StateMismatch> {
        let n = self.dofs.len();
        if n == 0 || self.q.len() != n || self.v.len() != n {
            return Err(StateMismatch::Lengths {
                q: self.q.len(),
                v: self.v.len(),
                n,
            });
        }
        if self.q.iter().chain(&self.v).any(|x| !x.is_finite()) {
            return Err(StateMismatch::NotFinite);
        }
        Ok(())
    }

    /// `q` then `v`, as the solver takes them, if the state has the `dofs` given.
    pub fn start_vector(&self, dofs: &[String]) -> Result<Vec<f64>, StateMismatch> {
        self.check()?;
        if self.dofs != dofs {
            return Err(StateMismatch::Dofs {
                stored: self.dofs.clone(),
                model: dofs.to_vec(),
            });
        }
        Ok(self.q.iter().chain(&self.v).copied().collect())
    }

    /// Write `dir/state.json` atomically; returns the file's SHA-256.
    pub fn write(&self, dir: &Path) -> Result<String, OutputError> {
        let path = dir.join(STATE_FILE);
        let json = serde_json::to_vec(self).map_err(|e| OutputError::new(&path, e))?;
        crate::archive::atomic::write(&path, &json)?;
        Ok(crate::scenario::sha256_hex(&json))
    }
}

impl StoredState {
    /// This is the state run `run_id` wrote, as its summary recorded it (`sha256`; None for a
    /// run of an older geardyn, which recorded none).
    pub fn check_is(&self, run_id: &str, sha256: Option<&str>) -> Result<(), StateMismatch> {
        if self.state.run_id != run_id {
            return Err(StateMismatch::OtherRun {
                stored: self.state.run_id.clone(),
                expected: run_id.into(),
            });
        }
        match sha256 {
            Some(r) if r != self.sha256 => Err(StateMismatch::Changed {
                found: self.sha256.clone(),
                recorded: r.into(),
            }),
            _ => self.state.check(),
        }
    }
}

/// The stored state of the run in `dir`: None if there is none (a failed or cold-only run).
pub fn read_chain_state(dir: &Path) -> Result<Option<StoredState>, ArchiveError> {
    let path = dir.join(STATE_FILE);
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        _ => read_state_file(&path).map(Some),
    }
}

/// A state file named on the command line (`run --start-state`): a regular file of at most
/// `MAX_STATE_BYTES`, consistent in itself.
pub fn read_state_file(path: &Path) -> Result<StoredState, ArchiveError> {
    let meta = std::fs::symlink_metadata(path).map_err(|e| ArchiveError::io(path, &e))?;
    if !meta.is_file() {
        return Err(ArchiveError::invalid(path, "not a regular file"));
    }
    let (state, bytes): (ChainState, _) =
        super::read_bounded_json_bytes(path, meta.len(), MAX_STATE_BYTES, "chain state")?;
    state
        .check()
        .map_err(|e| ArchiveError::invalid(path, e.to_string()))?;
    Ok(StoredState {
        state,
        sha256: crate::scenario::sha256_hex(&bytes),
    })
}

/// The smallest discard count >= `discard` for which `discard + record` cycles is a whole
/// number of excitation periods of `period` cycles (so the run ends at the phase it began).
pub fn whole_period_discard(discard: u64, record: u64, period: u64) -> Option<u64> {
    let period = period.max(1);
    let total = discard.checked_add(record)?;
    let rem = total % period;
    if rem == 0 {
        Some(discard)
    } else {
        discard.checked_add(period - rem)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discard_rounds_up_to_whole_excitation_periods() {
        assert_eq!(whole_period_discard(100, 20, 1), Some(100));
        assert_eq!(whole_period_discard(100, 20, 27), Some(115));
        assert_eq!((115 + 20) % 27, 0);
        assert_eq!(whole_period_discard(0, 27, 27), Some(0));
        assert_eq!(whole_period_discard(u64::MAX, 1, 2), None);
    }

    #[test]
    fn state_round_trips_to_the_bit() {
        let s = ChainState {
            geardyn_version: "x".into(),
            run_id: "r00001".into(),
            t_end_s: 0.1,
            cycles: 120,
            dofs: vec!["g1_x".into()],
            q: vec![1.234_567_890_123_456_7e-7],
            v: vec![-3.0e-300],
        };
        let back: ChainState = serde_json::from_slice(&serde_json::to_vec(&s).unwrap()).unwrap();
        assert_eq!(back, s);
        assert!(s.start_vector(&["g2_x".into()]).is_err());
        assert_eq!(s.start_vector(&["g1_x".into()]).unwrap().len(), 2);
    }

    #[test]
    fn a_state_is_checked_against_the_run_that_wrote_it() {
        let state = ChainState {
            geardyn_version: "x".into(),
            run_id: "r00001".into(),
            t_end_s: 0.1,
            cycles: 120,
            dofs: vec!["g1_x".into(), "g1_y".into()],
            q: vec![0.0, 1e-6],
            v: vec![0.0, 0.0],
        };
        let stored = StoredState {
            state: state.clone(),
            sha256: "aa".into(),
        };
        assert_eq!(stored.check_is("r00001", Some("aa")), Ok(()));
        assert_eq!(stored.check_is("r00001", None), Ok(()));
        assert!(matches!(
            stored.check_is("r00002", Some("aa")),
            Err(StateMismatch::OtherRun { .. })
        ));
        assert!(matches!(
            stored.check_is("r00001", Some("bb")),
            Err(StateMismatch::Changed { .. })
        ));
        let truncated = ChainState {
            q: vec![0.0],
            ..state.clone()
        };
        assert!(matches!(
            truncated.start_vector(&state.dofs),
            Err(StateMismatch::Lengths { .. })
        ));
        let infinite = ChainState {
            v: vec![0.0, f64::INFINITY],
            ..state
        };
        assert_eq!(infinite.check(), Err(StateMismatch::NotFinite));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"))), ..Default::default() })]

        /// Any edit of a valid state file is refused, or read as a state consistent in itself
        /// whose fingerprint differs from the original's unless the bytes are the same.
        #[test]
        fn edited_states_are_refused_or_consistent_and_fingerprinted(
            at in 0usize..400, byte in proptest::num::u8::ANY, cut in proptest::option::of(0usize..400),
        ) {
            let s = ChainState {
                geardyn_version: "x".into(),
                run_id: "r00001".into(),
                t_end_s: 0.1,
                cycles: 120,
                dofs: vec!["g1_x".into(), "g1_theta".into()],
                q: vec![1.5e-6, -2.25e-5],
                v: vec![0.125, -3.0],
            };
            let dir = std::env::temp_dir().join(format!(
                "geardyn-state-prop-{}-{at}-{byte}-{cut:?}",
                std::process::id()
            ));
            std::fs::create_dir_all(&dir).unwrap();
            let sha = s.write(&dir).unwrap();
            let path = dir.join(STATE_FILE);
            let mut bytes = std::fs::read(&path).unwrap();
            let original = bytes.clone();
            let i = at % bytes.len();
            bytes[i] = byte;
            if let Some(c) = cut {
                bytes.truncate(c.min(bytes.len()));
            }
            std::fs::write(&path, &bytes).unwrap();
            if let Ok(read) = read_state_file(&path) {
                proptest::prop_assert!(read.state.check().is_ok());
                proptest::prop_assert_eq!(read.sha256 == sha, bytes == original);
            }
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
