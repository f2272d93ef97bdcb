//! Contact events inside an RK4 step. The force law (eqs. 1 and 6) has kinks where a mesh
//! separates, re-contacts or touches on the back side; a step across one loses RK4's order. The
//! step is re-integrated to just after the first change, found by regula falsi (Illinois) on
//! the contact distance of the mesh that changes first, inside a bracket kept by the contact
//! test of all meshes (bisection wherever the distances do not bracket).

use super::rhs;
use super::rk4::Rk4;
use crate::model::mesh::DRIVE_SIDE;
use crate::model::{MeshState, Model, Segment};

/// Changes are located to this fraction of the grid step (4 ns at the default step of the
/// Dong train): the step that ends just after a change carries the new state that long at most.
pub const TOLERANCE: f64 = 1e-3;
/// Trial steps per event at most: regula falsi needs 3-4, bisection of a 1e-3 bracket 10; the
/// cap only matters where rounding stops the bracket from shrinking (huge t, tiny steps).
pub const MAX_PROBES: u32 = 64;

/// Did any mesh change its contact state (drive side, separated, back side)?
pub fn contact_changed(a: &[MeshState], b: &[MeshState]) -> bool {
    a.iter().zip(b).any(|(x, y)| x.contact != y.contact)
}

/// Signed distance of mesh `s` from the boundary it crosses between `start` and `end`: the
/// drive-side boundary lambda = b + gap (g, or the smallest pair separation) if either end is
/// in drive contact, else lambda = -b.
fn contact_distance(
    model: &Model,
    s: usize,
    start: &[MeshState],
    end: &[MeshState],
    at: &[MeshState],
) -> f64 {
    let b = model.meshes[s].common.half_backlash_m;
    if start[s].contact == DRIVE_SIDE || end[s].contact == DRIVE_SIDE {
        at[s].lambda_m - b - at[s].drive_gap_m
    } else {
        at[s].lambda_m + b
    }
}

/// Of the meshes whose contact changed over the step, the one whose crossing comes first by
/// linear interpolation of its contact distance.
fn first_change(model: &Model, start: &[MeshState], end: &[MeshState]) -> usize {
    (0..start.len())
        .filter(|&s| start[s].contact != end[s].contact)
        .map(|s| {
            let (f0, f1) = (
                contact_distance(model, s, start, end, start),
                contact_distance(model, s, start, end, end),
            );
            (
                s,
                if f0 != f1 {
                    (f0 / (f0 - f1)).clamp(0.0, 1.0)
                } else {
                    0.5
                },
            )
        })
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map_or(0, |(s, _)| s)
}

/// A state reached by a trial step: y, the excitation and the mesh states at its end.
#[derive(Default)]
struct Probe {
    y: Vec<f64>,
    exc: Vec<(f64, f64)>,
    states: Vec<MeshState>,
}

impl Probe {
    fn new(n_state: usize, n_mesh: usize) -> Self {
        Self {
            y: vec![0.0; n_state],
            exc: vec![(0.0, 0.0); n_mesh],
            states: vec![MeshState::default(); n_mesh],
        }
    }
}

/// Scratch for probes and the probe at the upper end of the bracket, allocated once per run.
/// The step's start is the caller's: the out-of-place step leaves it untouched.
pub struct EventLocator {
    probe: Probe,
    /// The last probe on the new side of the change: the state at the time `locate` returns,
    /// so the step need not be integrated to it once more.
    after: Probe,
}

impl EventLocator {
    pub fn new(n_state: usize, n_mesh: usize) -> Self {
        Self {
            probe: Probe::new(n_state, n_mesh),
            after: Probe::new(n_state, n_mesh),
        }
    }

    /// The state at the time the last [`locate`](Self::locate) returned, when that time is a
    /// probe's (earlier than the step's end): what [`restep`] to it would give, bit for bit,
    /// without the trial step. Swapped in (the buffers' old contents become scratch).
    pub fn take_after(
        &mut self,
        y: &mut Vec<f64>,
        exc: &mut Vec<(f64, f64)>,
        states: &mut Vec<MeshState>,
    ) {
        std::mem::swap(y, &mut self.after.y);
        std::mem::swap(exc, &mut self.after.exc);
        std::mem::swap(states, &mut self.after.states);
    }

    /// The time within `tol` after the first contact change in `(t0, t1)`, where `start` and
    /// `end` are the mesh states at the two ends; and the right-hand-side evaluations spent.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn locate(
        &mut self,
        rk: &mut Rk4,
        (model, segs): (&Model, &[Segment]),
        (t0, t1): (f64, f64),
        from: (&[f64], &[(f64, f64)]),
        start: &[MeshState],
        end: &[MeshState],
        tol: f64,
    ) -> (f64, u64) {
        let track = first_change(model, start, end);
        let (mut lo, mut hi) = (t0, t1);
        let mut f_lo = contact_distance(model, track, start, end, start);
        let mut f_hi = contact_distance(model, track, start, end, end);
        let (mut last, mut evals, mut probes) = (0i8, 0, 0);
        while hi - lo > tol && probes < MAX_PROBES {
            probes += 1;
            let brackets = (f_lo > 0.0) != (f_hi > 0.0) && f_lo.is_finite() && f_hi.is_finite();
            let estimate = if brackets {
                lo + f_lo * (hi - lo) / (f_lo - f_hi)
            } else {
                0.5 * (lo + hi)
            };
            // Keep away from the ends, so the bracket shrinks every time.
            let mid = estimate.clamp(lo + 0.25 * tol, hi - 0.25 * tol);
            let mut p = std::mem::take(&mut self.probe);
            evals += restep(rk, (model, segs), (t0, mid), from, &mut p);
            let f_mid = contact_distance(model, track, start, end, &p.states);
            // Illinois: halve the kept end's distance when the same end is kept twice.
            if contact_changed(start, &p.states) {
                (hi, f_hi) = (mid, f_mid);
                if last == 1 {
                    f_lo *= 0.5;
                }
                last = 1;
                // Keep this probe as the state at hi; the old one becomes scratch.
                std::mem::swap(&mut p, &mut self.after);
            } else {
                (lo, f_lo) = (mid, f_mid);
                if last == -1 {
                    f_hi *= 0.5;
                }
                last = -1;
            }
            self.probe = p;
        }
        (hi, evals)
    }
}

/// Integrate from `from` (the step's start, at t0) to t1 into the probe: its state, excitation
/// and mesh states at t1.
#[inline(always)]
fn restep(
    rk: &mut Rk4,
    (model, segs): (&Model, &[Segment]),
    (t0, t1): (f64, f64),
    from: (&[f64], &[(f64, f64)]),
    p: &mut Probe,
) -> u64 {
    let evals = rk.step(model, segs, (t0, t1), from, (&mut p.y, &mut p.exc));
    rhs::mesh_states(model, segs, t1, &p.exc, &p.y, &mut p.states);
    evals
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{SINGLE_PAIR, model};

    #[test]
    fn a_separation_inside_a_step_is_located_to_the_tolerance() {
        // From the static state, a transmission error far larger than the static deflection
        // (50 um against 9 um) throws the teeth apart within a mesh cycle: take the first step
        // whose contact state changes and locate the change in it.
        let m = model(SINGLE_PAIR, &["meshes.m1.te_amplitude_m=5e-5"]);
        let n = m.n_dof;
        let h = m.grid_step_s();
        let mut rk = Rk4::new(2 * n, 1);
        let mut loc = EventLocator::new(2 * n, 1);
        let segs = vec![m.meshes[0].segment_at(0.5 * h)];
        let mut y = vec![0.0; 2 * n];
        y[..n].copy_from_slice(&m.static_solution().unwrap());
        let mut exc = vec![(0.0, 0.0)];
        rhs::excitations(&m.meshes, 0.0, &mut exc);
        let (mut a, mut b) = (vec![MeshState::default()], vec![MeshState::default()]);
        let mut t = 0.0;
        rhs::mesh_states(&m, &segs, t, &exc, &y, &mut a);
        assert_eq!(a[0].contact, DRIVE_SIDE, "the static state is in contact");
        let (mut y1, mut exc1) = (y.clone(), exc.clone());
        for _ in 0..200 {
            rk.step(&m, &segs, (t, t + h), (&y, &exc), (&mut y1, &mut exc1));
            rhs::mesh_states(&m, &segs, t + h, &exc1, &y1, &mut b);
            if contact_changed(&a, &b) {
                let tol = TOLERANCE * h;
                let from = (&y[..], &exc[..]);
                let (after, evals) =
                    loc.locate(&mut rk, (&m, &segs), (t, t + h), from, &a, &b, tol);
                assert!(after > t && after <= t + h, "inside the step");
                assert!(evals <= 4 * MAX_PROBES as u64);
                // Just before `after - tol` the state is still the old one, at `after` the new.
                let mut probe = |t1: f64| {
                    let mut p = Probe::new(2 * n, 1);
                    restep(&mut rk, (&m, &segs), (t, t1), from, &mut p);
                    p.states[0].contact
                };
                assert_eq!(probe(after), b[0].contact);
                let before = (after - tol).max(t + 1e-3 * tol);
                assert_eq!(probe(before), a[0].contact);
                return;
            }
            t += h;
            std::mem::swap(&mut a, &mut b);
            std::mem::swap(&mut y, &mut y1);
            std::mem::swap(&mut exc, &mut exc1);
        }
        panic!("no contact change in 200 steps");
    }
}
