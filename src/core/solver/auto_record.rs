//! `[solver] record = "auto"`: a non-periodic run's record peak is a sample, but the
//! distribution of its per-cycle peaks settles with the record's length. So such a run goes on
//! recording, a chunk at a time, until the 95th percentile of every mesh's per-cycle peaks
//! changes by less than [`AUTO_RECORD_TOLERANCE`] from one chunk to the next, or the record
//! reaches [`MAX_AUTO_RECORD_FACTOR`] times `record_cycles` (then the run says so).

use super::{ErasedObserver, RunError, Simulation, Stopped};
pub use crate::metrics::AutoRecord;
use crate::response::ResponseKind;

pub use crate::scenario::{AUTO_RECORD_TOLERANCE, MAX_AUTO_RECORD_FACTOR};

/// Record on while the response is non-periodic and the p95 moves (the record so far is
/// done). None: the first record was enough (not non-periodic).
pub(super) fn extend_until_settled(
    sim: &mut Simulation,
    isa: super::Isa,
    observer: &mut ErasedObserver,
) -> Result<Option<AutoRecord>, RunError<Stopped>> {
    let model = sim.model;
    let s = &model.settings;
    if sim.response.finish().class.kind() != ResponseKind::NonPeriodic {
        return Ok(None);
    }
    // Whole excitation periods, so a chained point still ends in phase.
    let chunk = match model.excitation_period_cycles {
        Some(p) if p > 0 => s.record_cycles.div_ceil(p) * p,
        _ => s.record_cycles,
    };
    let most = s.record_cycles * MAX_AUTO_RECORD_FACTOR;
    let mut p95 = p95s(sim);
    let mut cycles = s.record_cycles;
    let mut change = f64::INFINITY;
    while cycles + chunk <= most {
        sim.extend_record(chunk);
        sim.advance_erased(isa, observer)?;
        cycles += chunk;
        let next = p95s(sim);
        change = p95
            .iter()
            .zip(&next)
            .map(|(a, b)| ((b - a) / a).abs())
            .fold(0.0, f64::max);
        p95 = next;
        let periodic = sim.response.finish().class.kind() != ResponseKind::NonPeriodic;
        if change < AUTO_RECORD_TOLERANCE || periodic {
            return Ok(Some(AutoRecord {
                record_cycles: cycles,
                settled: true,
                p95_change: change,
            }));
        }
    }
    Ok(Some(AutoRecord {
        record_cycles: cycles,
        settled: false,
        p95_change: change,
    }))
}

/// Every mesh's per-cycle peak p95 so far (a mesh without a whole cycle counts as 1).
fn p95s(sim: &Simulation) -> Vec<f64> {
    // Sorted once for all meshes (each mesh's distribution is a sort of its cycle peaks).
    let peaks = sim.metrics.cycle_peaks(sim.model);
    sim.model
        .meshes
        .iter()
        .map(|m| {
            peaks
                .iter()
                .find(|c| c.id == m.common.id)
                .map_or(1.0, |c| c.p95)
        })
        .collect()
}
