//! Classic fixed-step RK4 on one smooth interval (no breakpoint inside, segments fixed).

use super::rhs::{excitations, rhs, rhs_at_states};
use crate::model::MeshState;
use crate::model::mesh::Harmonic;
use crate::model::{Model, Segment};

/// A regular step re-evaluates sin and cos of every excitation phase exactly after this many
/// steps and rotates them in between: the rotation's round-off (~1e-16 per step) stays below
/// 1e-14 of the amplitude, far under the integration error.
const ANCHOR_EVERY: u32 = 64;
/// A step is regular (a whole grid step) when its length is the grid step to this fraction.
const REGULAR_STEP: f64 = 1e-9;

pub struct Rk4 {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    exc_mid: Vec<(f64, f64)>,
    clock: PhaseClock,
}

/// The excitation phases (sin, cos of every active harmonic term) at the end of the last step,
/// advanced over a regular step by a fixed rotation instead of two sin_cos calls per term: the
/// libm calls were a fifth of the run.
struct PhaseClock {
    /// Grid step [s]; NaN: no regular steps (every step evaluates its phases).
    h_grid_s: f64,
    /// Active terms, with their mesh.
    terms: Vec<(usize, Harmonic)>,
    /// (sin, cos) of omega h_grid / 2, per term.
    half_step: Vec<(f64, f64)>,
    /// (sin, cos) of each term's phase at `at_s`.
    phase: Vec<(f64, f64)>,
    /// Time of `phase`; NaN: unknown.
    at_s: f64,
    since_anchor: u32,
}

impl PhaseClock {
    fn new(model: Option<(&Model, f64)>) -> Self {
        let terms: Vec<(usize, Harmonic)> = model
            .map(|(m, _)| {
                m.meshes
                    .iter()
                    .enumerate()
                    .flat_map(|(s, mesh)| mesh.common.harmonics().into_iter().map(move |h| (s, h)))
                    .filter(|(_, h)| h.is_active())
                    .collect()
            })
            .unwrap_or_default();
        let h_grid_s = model.map_or(f64::NAN, |(_, h)| h);
        Self {
            half_step: terms
                .iter()
                .map(|(_, t)| (0.5 * t.omega_rad_s * h_grid_s).sin_cos())
                .collect(),
            phase: vec![(0.0, 1.0); terms.len()],
            terms,
            h_grid_s,
            at_s: f64::NAN,
            since_anchor: 0,
        }
    }

    fn is_regular(&self, t0: f64, h: f64) -> bool {
        t0 == self.at_s && (h - self.h_grid_s).abs() <= REGULAR_STEP * self.h_grid_s
    }

    /// Advance every phase by half a grid step.
    fn rotate_half(&mut self) {
        for ((s, c), (sr, cr)) in self.phase.iter_mut().zip(&self.half_step) {
            (*s, *c) = (*s * cr + *c * sr, *c * cr - *s * sr);
        }
    }

    /// The phases at t, exactly.
    fn anchor(&mut self, t: f64) {
        for (p, (_, h)) in self.phase.iter_mut().zip(&self.terms) {
            *p = h.phase_at(t);
        }
        self.at_s = t;
        self.since_anchor = 0;
    }

    /// Every mesh's (e, e_dot) at t, evaluated: what `MeshModel::excitation` gives, bit for bit
    /// (the same terms summed in the same order), from the terms the clock already holds
    /// instead of rebuilding every mesh's harmonics (a step of its own off the grid: events).
    /// Out of line, as the call it replaces was.
    #[inline(never)]
    fn evaluate(&self, t: f64, out: &mut [(f64, f64)]) {
        out.fill((0.0, 0.0));
        for (s, h) in &self.terms {
            h.add_to(h.phase_at(t), &mut out[*s]);
        }
    }

    /// Every mesh's (e, e_dot) from the phases, in the order `MeshModel::excitation` sums.
    fn excitations(&self, out: &mut [(f64, f64)]) {
        out.fill((0.0, 0.0));
        for (p, (s, h)) in self.phase.iter().zip(&self.terms) {
            h.add_to(*p, &mut out[*s]);
        }
    }
}

impl Rk4 {
    /// An integrator that evaluates every step's excitations (tests of single steps).
    #[cfg(test)]
    pub fn new(n_state: usize, n_mesh: usize) -> Self {
        Self::with_grid(n_state, n_mesh, None)
    }

    /// An integrator whose whole grid steps of `model` rotate the excitation phases.
    pub fn for_grid(model: &Model, h_grid_s: f64) -> Self {
        Self::with_grid(2 * model.n_dof, model.meshes.len(), Some((model, h_grid_s)))
    }

    fn with_grid(n_state: usize, n_mesh: usize, grid: Option<(&Model, f64)>) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n_state]),
            tmp: vec![0.0; n_state],
            exc_mid: vec![(0.0, 0.0); n_mesh],
            clock: PhaseClock::new(grid),
        }
    }

    /// One step from (t0, y0) to t1: y1 the state and exc1 the excitation at t1, `exc0` the
    /// excitation at t0. Out of place, so the start stays where it was: the step's caller keeps
    /// it for event location without copying it. Returns the right-hand-side evaluations (4).
    #[inline(always)]
    pub fn step(
        &mut self,
        model: &Model,
        segs: &[Segment],
        (t0, t1): (f64, f64),
        from: (&[f64], &[(f64, f64)]),
        to: (&mut [f64], &mut [(f64, f64)]),
    ) -> u64 {
        self.step_from(model, segs, (t0, t1), from, to, None)
    }

    /// [`step`](Self::step), given the mesh states at (t0, y0) when the caller has them.
    #[inline(always)]
    pub fn step_from(
        &mut self,
        model: &Model,
        segs: &[Segment],
        (t0, t1): (f64, f64),
        (y0, exc0): (&[f64], &[(f64, f64)]),
        (y1, exc1): (&mut [f64], &mut [(f64, f64)]),
        start: Option<&[MeshState]>,
    ) -> u64 {
        let h = t1 - t0;
        let tm = t0 + 0.5 * h;
        let [k1, k2, k3, k4] = &mut self.k;
        match start {
            // A helical train's states lack the axial forces: its first stage is evaluated.
            Some(states) if model.helical_meshes == 0 => rhs_at_states(model, states, y0, k1),
            _ => rhs(model, segs, t0, exc0, y0, k1),
        }
        if self.clock.h_grid_s.is_nan() {
            excitations(&model.meshes, tm, &mut self.exc_mid);
            excitations(&model.meshes, t1, exc1);
        } else {
            step_excitations(&mut self.clock, (t0, t1), &mut self.exc_mid, exc1);
        }
        let tmp = &mut self.tmp;
        axpy(tmp, y0, 0.5 * h, k1);
        rhs(model, segs, tm, &self.exc_mid, tmp, k2);
        axpy(tmp, y0, 0.5 * h, k2);
        rhs(model, segs, tm, &self.exc_mid, tmp, k3);
        axpy(tmp, y0, h, k3);
        rhs(model, segs, t1, exc1, tmp, k4);
        let h6 = h / 6.0;
        for ((((y1, y0), a), (b, c)), d) in y1
            .iter_mut()
            .zip(y0)
            .zip(k1.iter())
            .zip(k2.iter().zip(k3.iter()))
            .zip(k4.iter())
        {
            *y1 = y0 + h6 * (a + 2.0 * (b + c) + d);
        }
        4
    }
}

/// out = y + a x, element by element.
#[inline(always)]
fn axpy(out: &mut [f64], y: &[f64], a: f64, x: &[f64]) {
    for ((o, y), x) in out.iter_mut().zip(y).zip(x) {
        *o = y + a * x;
    }
}

/// The excitations at the middle and the end of a step, by rotation on a regular step and from
/// sin_cos otherwise; the phases at t1 are kept for the next step.
#[inline(always)]
fn step_excitations(
    clock: &mut PhaseClock,
    (t0, t1): (f64, f64),
    exc_mid: &mut [(f64, f64)],
    exc1: &mut [(f64, f64)],
) {
    let h = t1 - t0;
    if clock.terms.is_empty() {
        exc_mid.fill((0.0, 0.0));
        exc1.fill((0.0, 0.0));
        return;
    }
    if clock.is_regular(t0, h) {
        clock.rotate_half();
        clock.excitations(exc_mid);
        clock.since_anchor += 1;
        if clock.since_anchor >= ANCHOR_EVERY {
            clock.anchor(t1);
        } else {
            clock.rotate_half();
            clock.at_s = t1;
        }
    } else {
        clock.evaluate(t0 + 0.5 * h, exc_mid);
        clock.anchor(t1);
    }
    clock.excitations(exc1);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{SINGLE_PAIR, model};

    #[test]
    fn rotated_phases_match_the_evaluated_excitations() {
        // TE and run-out on both gears (three harmonic terms of different rates): over 1000
        // regular steps (anchored every 64) the rotated excitations stay on the evaluated
        // ones to 1e-12 of their amplitude, and the trajectories to 1e-12 relative.
        const ROTATION_REL: f64 = 1e-12;
        let m = model(
            SINGLE_PAIR,
            &[
                "gears.g1.runout_m=2e-6",
                "gears.g2.runout_m=1e-6",
                "gears.g2.runout_phase_rad=0.4",
            ],
        );
        let n = m.n_dof;
        let h = m.grid_step_s();
        let segs = vec![m.meshes[0].segment_at(0.5 * h)];
        let mut fast = Rk4::for_grid(&m, h);
        let mut plain = Rk4::new(2 * n, 1);
        let mut y0 = vec![0.0; 2 * n];
        y0[..n].copy_from_slice(&m.static_solution().unwrap());
        let (mut ya, mut yb) = (y0.clone(), y0);
        let mut ea = vec![m.meshes[0].excitation(0.0)];
        let mut eb = ea.clone();
        let amplitude = 3e-6 + 2e-6 + 1e-6;
        let (mut ya1, mut yb1, mut ea1, mut eb1) = (ya.clone(), yb.clone(), ea.clone(), eb.clone());
        for k in 0..1000u32 {
            let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
            fast.step(&m, &segs, (t0, t1), (&ya, &ea), (&mut ya1, &mut ea1));
            plain.step(&m, &segs, (t0, t1), (&yb, &eb), (&mut yb1, &mut eb1));
            (ya, ya1, ea, ea1) = (ya1, ya, ea1, ea);
            (yb, yb1, eb, eb1) = (yb1, yb, eb1, eb);
            assert!(
                (ea[0].0 - eb[0].0).abs() < ROTATION_REL * amplitude,
                "step {k}"
            );
        }
        let scale = yb.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let worst = ya
            .iter()
            .zip(&yb)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(worst < ROTATION_REL * scale, "{worst:e} of {scale:e}");
        assert!(fast.clock.terms.len() == 3, "three active terms");
    }
}
