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

/// Why a stored state cannot start a model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StateMismatch {
    #[error("it holds degrees of freedom {stored:?}, the model has {model:?}")]
    Dofs {
        stored: Vec<String>,
        model: Vec<String>,
    },
    #[error("{q} displacements and {v} velocities for {n} degrees of freedom")]
    Lengths { q: usize, v: usize, n: usize },
}

impl ChainState {
    /// `q` then `v`, as the solver takes them, if the state has the `dofs` given.
    pub fn start_vector(&self, dofs: &[String]) -> Result<Vec<f64>, StateMismatch> {
        if self.dofs != dofs {
            return Err(StateMismatch::Dofs {
                stored: self.dofs.clone(),
                model: dofs.to_vec(),
            });
        }
        if self.q.len() != dofs.len() || self.v.len() != dofs.len() {
            return Err(StateMismatch::Lengths {
                q: self.q.len(),
                v: self.v.len(),
                n: dofs.len(),
            });
        }
        Ok(self.q.iter().chain(&self.v).copied().collect())
    }

    /// Write `dir/state.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), OutputError> {
        let path = dir.join(STATE_FILE);
        let json = serde_json::to_vec(self).map_err(|e| OutputError::new(&path, e))?;
        crate::archive::atomic::write(&path, &json)
    }
}

/// The stored state of the run in `dir`: None if there is none (a failed or cold-only run).
pub fn read_chain_state(dir: &Path) -> Result<Option<ChainState>, ArchiveError> {
    let path = dir.join(STATE_FILE);
    let meta = match std::fs::metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(ArchiveError::io(&path, &e)),
    };
    let state: ChainState =
        super::read_bounded_json(&path, meta.len(), MAX_STATE_BYTES, "chain state")?;
    if state.q.iter().chain(&state.v).any(|x| !x.is_finite()) {
        return Err(ArchiveError::invalid(&path, "a value is not finite"));
    }
    Ok(Some(state))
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
}
