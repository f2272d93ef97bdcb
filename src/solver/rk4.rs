//! Classic fixed-step RK4 on one smooth interval (no breakpoint inside, segments fixed).

use super::rhs::{excitations, rhs};
use crate::model::{Model, Segment};

pub struct Rk4 {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    exc_mid: Vec<(f64, f64)>,
}

impl Rk4 {
    pub fn new(n_state: usize, n_mesh: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n_state]),
            tmp: vec![0.0; n_state],
            exc_mid: vec![(0.0, 0.0); n_mesh],
        }
    }

    /// One step from (t0, y) to t1 in place. `exc0` holds the excitation at t0 on entry and at
    /// t1 on return. Returns the number of right-hand-side evaluations (4).
    pub fn step(
        &mut self,
        model: &Model,
        segs: &[Segment],
        t0: f64,
        t1: f64,
        y: &mut [f64],
        exc0: &mut [(f64, f64)],
    ) -> u64 {
        let h = t1 - t0;
        let tm = t0 + 0.5 * h;
        let [k1, k2, k3, k4] = &mut self.k;
        let tmp = &mut self.tmp;
        rhs(model, segs, t0, exc0, y, k1);
        excitations(&model.meshes, tm, &mut self.exc_mid);
        for i in 0..y.len() {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        rhs(model, segs, tm, &self.exc_mid, tmp, k2);
        for i in 0..y.len() {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        rhs(model, segs, tm, &self.exc_mid, tmp, k3);
        excitations(&model.meshes, t1, exc0);
        for i in 0..y.len() {
            tmp[i] = y[i] + h * k3[i];
        }
        rhs(model, segs, t1, exc0, tmp, k4);
        let h6 = h / 6.0;
        for i in 0..y.len() {
            y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        4
    }
}
