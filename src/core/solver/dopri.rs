//! Adaptive Dormand-Prince 5(4) with FSAL, the ode45 equivalent, on one smooth interval.
//! Coefficients: Dormand & Prince (1980), as in Hairer, Norsett, Wanner, Solving ODEs I, table 5.2.

use super::SimError;
use super::rhs::{excitations, rhs};
use crate::model::{Model, Segment};

/// A step is "too small" below this fraction of the grid step, or below this many ulps of the
/// current time (below that, t + h == t and the integration would not advance).
pub const MIN_STEP_FRACTION: f64 = 1e-9;
pub const MIN_STEP_ULPS: f64 = 64.0;
/// Consecutive rejected steps before giving up (a healthy run rejects one or two in a row).
pub const MAX_CONSECUTIVE_REJECTIONS: u32 = 50;
/// The step budget: steps (accepted and rejected) per grid step reached, plus a slack for the
/// start. The Dong train takes 3.6 per grid step and the spur pair 6; a train whose stiffest
/// mode needs 100 times that is too stiff for an explicit integrator at this grid, and would
/// otherwise run for days (g1 of 1e-6 kg took over 120 s per mesh cycle).
pub const MAX_STEPS_PER_GRID_STEP: u64 = 100;
pub const STEP_BUDGET_SLACK: u64 = 100_000;

/// Why Dormand-Prince gave up, and where.
#[derive(Debug, Clone, Copy)]
pub struct Failure {
    t_s: f64,
    h_s: f64,
    /// State component with the largest scaled error of the last attempt.
    component: usize,
    rejections: Option<u32>,
    /// The step budget ran out: the steps taken.
    budget: Option<u64>,
}

impl Failure {
    pub fn into_error(self, model: &Model) -> SimError {
        let n = model.n_dof;
        let place = if self.component < n {
            format!("displacement {}", model.dof_label(self.component))
        } else {
            format!("velocity of {}", model.dof_label(self.component - n))
        };
        if let Some(steps) = self.budget {
            return SimError::StepBudget {
                t_s: self.t_s,
                h_s: self.h_s,
                steps,
                place,
            };
        }
        match self.rejections {
            Some(count) => SimError::TooManyErrorTestFailures {
                t_s: self.t_s,
                count,
                place,
            },
            None => SimError::StepSizeTooSmall {
                t_s: self.t_s,
                h_s: self.h_s,
                place,
            },
        }
    }
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights (= A[6], FSAL) minus the embedded 4th-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

pub struct Dopri5 {
    k: [Vec<f64>; 7],
    y_new: Vec<f64>,
    exc: Vec<(f64, f64)>,
    /// k[0] holds f(t, y) for the current (t, y, segments).
    fsal_valid: bool,
    /// Step size carried between intervals.
    pub h: f64,
    rtol: f64,
    /// Per-component absolute tolerance (displacements, then velocities).
    atol: Vec<f64>,
    pub rejected: u64,
    pub accepted: u64,
    /// Smallest step allowed, from the grid step.
    h_floor: f64,
}

impl Dopri5 {
    pub fn new(n_dof: usize, n_mesh: usize, rtol: f64, atol_q: f64, atol_v: f64, h0: f64) -> Self {
        let n = 2 * n_dof;
        let mut atol = vec![atol_q; n];
        atol[n_dof..].iter_mut().for_each(|a| *a = atol_v);
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            y_new: vec![0.0; n],
            exc: vec![(0.0, 0.0); n_mesh],
            fsal_valid: false,
            h: h0,
            rtol,
            atol,
            rejected: 0,
            accepted: 0,
            h_floor: MIN_STEP_FRACTION * h0,
        }
    }

    /// The segments changed: k[0] no longer matches the right-hand side.
    pub fn invalidate(&mut self) {
        self.fsal_valid = false;
    }

    /// Integrate from t0 to t1 in place with error control. `exc0` holds the excitation at t0
    /// on entry and at t1 on return. Returns the number of right-hand-side evaluations, or why
    /// it gave up: a step below the floor, too many rejections in a row, or more steps in all
    /// than `budget`.
    pub fn advance(
        &mut self,
        model: &Model,
        segs: &[Segment],
        (t0, t1): (f64, f64),
        y: &mut [f64],
        exc0: &mut [(f64, f64)],
        budget: u64,
    ) -> Result<u64, Failure> {
        let mut evals = 0;
        let mut t = t0;
        let mut rejections = 0u32;
        if !self.fsal_valid {
            rhs(model, segs, t, exc0, y, &mut self.k[0]);
            evals += 1;
            self.fsal_valid = true;
        }
        while t < t1 {
            let last = t + self.h >= t1;
            let h = if last { t1 - t } else { self.h };
            evals += self.stages(model, segs, t, h, y);
            let (err, worst_at) = self.error_norm(h, y);
            let fail = move |rejections| Failure {
                t_s: t,
                h_s: h,
                component: worst_at,
                rejections,
                budget: None,
            };
            if self.accepted + self.rejected >= budget {
                return Err(Failure {
                    budget: Some(self.accepted + self.rejected),
                    ..fail(None)
                });
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                y.copy_from_slice(&self.y_new);
                self.k.swap(0, 6);
                self.accepted += 1;
                rejections = 0;
                // A shortened last step says little about the step size the solution allows.
                if !last || h >= self.h {
                    self.h = h * factor;
                }
            } else {
                // NaN errors land here too (err <= 1 is false): they shrink the step until
                // the floor or the rejection limit ends the run.
                self.rejected += 1;
                rejections += 1;
                if rejections >= MAX_CONSECUTIVE_REJECTIONS {
                    return Err(fail(Some(rejections)));
                }
                self.h = h * if factor.is_finite() {
                    factor.min(1.0)
                } else {
                    0.2
                };
            }
            let floor = self.h_floor.max(MIN_STEP_ULPS * f64::EPSILON * t.abs());
            // The last step of an interval may be short because the interval is.
            if self.h < floor && t + self.h < t1 {
                return Err(fail(None));
            }
        }
        excitations(&model.meshes, t1, exc0);
        Ok(evals)
    }

    /// Stages 2 to 7 of a step of size h from (t, y), into k[1..7]; y_new holds the 5th-order
    /// solution (stage 7 is evaluated at it: FSAL). Returns the evaluations (6).
    #[inline(always)]
    fn stages(&mut self, model: &Model, segs: &[Segment], t: f64, h: f64, y: &[f64]) -> u64 {
        for stage in 1..7 {
            let ts = if stage == 6 { t + h } else { t + C[stage] * h };
            let (done, rest) = self.k.split_at_mut(stage);
            for i in 0..y.len() {
                let mut acc = y[i];
                for (j, kj) in done.iter().enumerate() {
                    acc += h * A[stage][j] * kj[i];
                }
                self.y_new[i] = acc;
            }
            excitations(&model.meshes, ts, &mut self.exc);
            rhs(model, segs, ts, &self.exc, &self.y_new, &mut rest[0]);
        }
        6
    }

    /// The RMS error of the step against the tolerances, and the component with the largest
    /// (the first NaN one, if any is NaN).
    #[inline(always)]
    fn error_norm(&self, h: f64, y: &[f64]) -> (f64, usize) {
        let (mut err2, mut worst, mut worst_at) = (0.0, 0.0, 0);
        for i in 0..y.len() {
            let mut e = 0.0;
            for (j, kj) in self.k.iter().enumerate() {
                e += E[j] * kj[i];
            }
            let sc = self.atol[i] + self.rtol * y[i].abs().max(self.y_new[i].abs());
            let r = (h * e / sc).powi(2);
            err2 += r;
            // `>` is false for NaN: a NaN error is reported at the first NaN component.
            if r > worst || (r.is_nan() && !worst.is_nan()) {
                (worst, worst_at) = (r, i);
            }
        }
        ((err2 / y.len() as f64).sqrt(), worst_at)
    }
}
