//! The largest Lyapunov exponent of a run (`[analysis] lyapunov = true`), by Benettin's
//! method: a twin trajectory starts [`SEPARATION_M`] from the run's own and is integrated
//! beside it on the same grid; at the end of every reference mesh period the distance d of the
//! two is measured, ln(d / d0) kept, and the twin pulled back to d0 along the direction it
//! has taken. The mean growth rate over the record is the exponent: negative where nearby
//! trajectories converge (a stable periodic response), positive where they separate (chaos).
//!
//! Distances are in the energy norm of the linearised train (mean mesh stiffness), sqrt((dq^T K
//! dq + dv^T M dv) / k_ref), in metres through the reference mesh's mean stiffness k_ref: in it
//! a lightly damped mode's free vibration decays smoothly at its rate zeta omega instead of
//! swinging between position and velocity every half period, so the estimate converges in
//! fewer intervals (any norm gives the same exponent in the limit). The free rigid rotation of
//! the train is neutral (a rigid offset neither grows nor decays, and K does not see it), so it
//! is taken out of every difference: the exponent is that of the vibration.

use super::{ErasedObserver, RunError, Simulation, Stopped};
pub use crate::metrics::Lyapunov;
use crate::model::Model;

/// The twin's distance from the run after every pull-back [m]: far above round-off of a
/// micrometre-sized vibration (1e-16 x 1e-5 m), far below the backlash and the deflections
/// (1e-6 m and more), so the separation grows linearly between pull-backs.
pub const SEPARATION_M: f64 = 1e-10;

/// Run `sim` to its end beside a twin, one reference mesh period at a time. None: the record
/// holds no whole interval.
pub(super) fn run_with_twin(
    sim: &mut Simulation,
    isa: super::Isa,
    observer: &mut ErasedObserver,
) -> Result<Option<Lyapunov>, RunError<Stopped>> {
    let model = sim.model;
    let mut metric = Metric::of(model);
    let direction = metric.seed(model);
    let start: Vec<f64> = sim
        .y
        .iter()
        .zip(&direction)
        .map(|(y, u)| y + SEPARATION_M * u)
        .collect();
    let mut twin = Simulation::start_at(model, Some(&start))?;
    let interval = model.grid.steps_per_mesh_period.max(1);
    // ln(d / d0) of every interval in the record (allocated once, before the loop).
    let record_intervals = (sim.k_end - sim.k_record).div_ceil(interval);
    let mut growth = Vec::with_capacity(record_intervals as usize);
    let mut quiet = |_: &crate::sample::Sample| Ok(());
    let mut k = 0;
    while k < sim.k_end {
        k = (k + interval).min(sim.k_end);
        sim.k_stop = k;
        sim.advance_erased(isa, observer)?;
        twin.k_stop = k;
        twin.advance_erased(isa, &mut quiet)?;
        let d = metric.pull_back(model, &sim.y, &mut twin.y);
        match d {
            Some(d) if k > sim.k_record => growth.push((d / SEPARATION_M).ln()),
            Some(_) => {}
            // The two met to round-off (or the twin left the finite numbers): start it again.
            None => {
                for ((t, y), u) in twin.y.iter_mut().zip(&sim.y).zip(&direction) {
                    *t = y + SEPARATION_M * u;
                }
            }
        }
    }
    let interval_s = interval as f64 * sim.h;
    Ok(estimate(&growth, interval_s))
}

/// The exponent from the log growth of consecutive intervals of `interval_s`.
fn estimate(growth: &[f64], interval_s: f64) -> Option<Lyapunov> {
    let rate = |g: &[f64]| g.iter().sum::<f64>() / (g.len() as f64 * interval_s);
    if growth.is_empty() {
        return None;
    }
    let halves = (growth.len() >= 2).then(|| growth.split_at(growth.len() / 2));
    Some(Lyapunov {
        exponent_per_s: rate(growth),
        first_half_per_s: halves.map(|(a, _)| rate(a)),
        second_half_per_s: halves.map(|(_, b)| rate(b)),
        intervals: growth.len() as u64,
        interval_s,
    })
}

/// The norm the separation is measured in, and the rigid rotation taken out of it.
struct Metric {
    /// K / k_ref, dense, row-major; M / k_ref on the diagonal [s^2].
    stiffness: Vec<f64>,
    mass_s2: Vec<f64>,
    /// Scratch for the twin's difference (2 n_dof).
    diff: Vec<f64>,
}

impl Metric {
    fn of(model: &Model) -> Self {
        let (k, _) = model.dense_linearised(crate::model::MeshModel::k_mean_n_m);
        let k_ref = model.meshes[model.reference_mesh].k_mean_n_m();
        let k_ref = if k_ref > 0.0 { k_ref } else { 1.0 };
        let n = model.n_dof;
        Self {
            stiffness: (0..n * n).map(|i| k[(i / n, i % n)] / k_ref).collect(),
            mass_s2: model.mass.iter().map(|m| m / k_ref).collect(),
            diff: Vec::with_capacity(2 * n),
        }
    }

    /// The first direction of the twin: every DOF moved (a fixed pattern, so a run is
    /// reproducible), without rigid rotation, of unit length.
    fn seed(&self, model: &Model) -> Vec<f64> {
        let n = model.n_dof;
        let mut u: Vec<f64> = (0..2 * n).map(|i| ((i + 1) as f64).sin()).collect();
        let (q, v) = u.split_at_mut(n);
        remove_rigid(model, q);
        remove_rigid(model, v);
        let norm = self.norm(&u, n);
        u.iter_mut().for_each(|x| *x /= norm);
        u
    }

    fn norm(&self, d: &[f64], n: usize) -> f64 {
        let (q, v) = d.split_at(n);
        let potential: f64 = self
            .stiffness
            .chunks_exact(n)
            .zip(q)
            .map(|(row, qi)| qi * row.iter().zip(q).map(|(k, qj)| k * qj).sum::<f64>())
            .sum();
        let kinetic: f64 = self.mass_s2.iter().zip(v).map(|(m, v)| m * v * v).sum();
        (potential.max(0.0) + kinetic).sqrt()
    }

    /// The twin's distance from the run (rigid rotation taken out), and the twin moved back
    /// to [`SEPARATION_M`] along it. None, the twin untouched: no usable distance.
    fn pull_back(&mut self, model: &Model, y: &[f64], twin: &mut [f64]) -> Option<f64> {
        let n = model.n_dof;
        // The difference in a buffer kept from one interval to the next: no allocation.
        let mut diff = std::mem::take(&mut self.diff);
        diff.clear();
        diff.extend(twin.iter().zip(y).map(|(t, y)| t - y));
        let (dq, dv) = diff.split_at_mut(n);
        remove_rigid(model, dq);
        remove_rigid(model, dv);
        let d = self.norm(&diff, n);
        let usable = d.is_finite() && d > 0.0;
        if usable {
            for ((t, y), x) in twin.iter_mut().zip(y).zip(&diff) {
                *t = y + x * (SEPARATION_M / d);
            }
        }
        self.diff = diff;
        usable.then_some(d)
    }
}

/// Take the free rigid rotation out of a displacement (or velocity) difference: its modal
/// component r^T M x / r^T M r along the rigid mode r.
fn remove_rigid(model: &Model, x: &mut [f64]) {
    let r = &model.rigid_mode;
    let (num, den) = r
        .iter()
        .zip(&model.mass)
        .zip(x.iter())
        .fold((0.0, 0.0), |(a, b), ((r, m), x)| {
            (a + r * m * x, b + r * m * r)
        });
    if den > 0.0 {
        let c = num / den;
        x.iter_mut().zip(r).for_each(|(x, r)| *x -= c * r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_is_the_mean_growth_rate_and_its_halves() {
        // Growth e^1 per interval in the first half, e^3 in the second: exponents 1 and 3 per
        // interval of 0.5 s, 4 per s over all.
        let g = [1.0, 1.0, 3.0, 3.0];
        let l = estimate(&g, 0.5).unwrap();
        assert_eq!(l.exponent_per_s, 4.0);
        assert_eq!(l.first_half_per_s, Some(2.0));
        assert_eq!(l.second_half_per_s, Some(6.0));
        assert_eq!(l.intervals, 4);
        assert!(estimate(&[], 0.5).is_none());
        assert_eq!(estimate(&[1.0], 1.0).unwrap().first_half_per_s, None);
    }
}
