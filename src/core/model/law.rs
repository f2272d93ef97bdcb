//! The force laws of a mesh, one variant each (MODEL.md section 2, CONTACT.md section 4). A law
//! owns what only it needs: the wave its two stiffness levels, the pair laws their table of
//! tooth pairs, the eq. (5) modification only the whole-mesh laws. Every consumer matches the
//! enum without a wildcard, so a new law (helical slices, error gaps) does not compile until
//! each one says what it does with it.

use super::mesh::{BACK_SIDE, DRIVE_SIDE, MeshCommon, MeshState, SEPARATED, Segment};
use crate::gear::contact::{PairMesh, PairStiffness, SmoothTable, drive_force, touches};
use crate::gear::geometry::MAX_PAIRS;
use crate::gear::slices::Lead;
use crate::scenario::ModificationShape;

/// Cycle positions at which [`ForceLaw::k_max_n_m`] samples a pair table (beside its
/// breakpoints): a smooth table varies little between 1/256 of a cycle.
const K_MAX_SAMPLES: usize = 256;

/// How a mesh turns its deflection into a force.
#[derive(Debug, Clone, PartialEq)]
pub enum ForceLaw {
    /// MODEL.md's rectangular wave: k_single over the single-contact zone, k_double over the
    /// double, one spring on the eq. (5) gap.
    Wave(WaveLaw),
    /// One spring K(t) = sum_j k_p(sigma_j) over the tooth pairs in the zone, on the eq. (5)
    /// gap: a pair table (potential energy, a user table) used as a whole-mesh stiffness.
    WholeMeshTable(TableLaw),
    /// C3: every tooth pair its own spring on lambda - b - delta_j, with tip and root relief
    /// as the pairs' unloaded separations.
    PerPair(PerPairLaw),
    /// C3 per slice: every slice of every tooth pair its own spring (`gear::slices`), with the
    /// reliefs at its profile position and the lead crowning at its face position (the pairs'
    /// mesh has `Lead::Slices`).
    PerSlice(PerPairLaw),
}

/// The eq. (5) whole-mesh profile modification: a gap that ramps (or steps) from rho down to 0
/// over the first xi of the double-contact zone. rho = 0: none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modification {
    pub rho_m: f64,
    pub xi: f64,
    pub shape: ModificationShape,
}

#[derive(Debug, Clone, PartialEq)]
pub struct WaveLaw {
    pub k_single_n_m: f64,
    pub k_double_n_m: f64,
    pub modification: Modification,
}

/// A pair table used as one whole-mesh spring.
#[derive(Debug, Clone, PartialEq)]
pub struct TableLaw {
    pub pairs: PairModel,
    pub modification: Modification,
}

/// Every tooth pair its own spring.
#[derive(Debug, Clone, PartialEq)]
pub struct PerPairLaw {
    pub pairs: PairModel,
    /// Per-pair force columns recorded: S = [`pair_force_slots`](super::mesh::pair_force_slots)
    /// of them, or 0 for none.
    pub force_slots: usize,
}

/// The tooth pairs of a mesh along the path: their stiffness, reliefs and mean.
#[derive(Debug, Clone, PartialEq)]
pub struct PairModel {
    pub mesh: PairMesh,
    /// The smooth table, when there is one (evaluated at every right-hand side).
    pub table: Option<SmoothTable>,
    /// Time mean of K(t) over a cycle [N/m].
    pub k_mean_n_m: f64,
}

impl PairModel {
    pub fn new(mesh: PairMesh) -> Self {
        let table = SmoothTable::of(&mesh.stiffness);
        Self {
            k_mean_n_m: mesh.k_mean_n_m(),
            mesh,
            table,
        }
    }

    /// (k_j, delta_j) of the pairs in the zone at t into the first `seg.pairs.n` slots of kd.
    #[inline(always)]
    fn springs(&self, seg: &Segment, t: f64, period_s: f64, kd: &mut [(f64, f64)]) {
        for (j, x) in kd.iter_mut().enumerate().take(seg.pairs.n) {
            *x = seg.pairs.pair_at(j, t, self.table.as_ref(), period_s);
        }
    }

    /// The pairs' segment over the sub-step containing t.
    fn segment(&self, tt: f64, t: f64) -> Segment {
        let pairs = self.mesh.pairs(tt, t);
        Segment {
            t0_s: t,
            n_zone: pairs.n as u8,
            pairs,
            ..Default::default()
        }
    }
}

impl Modification {
    /// The eq. (5) gap over the sub-step at cycle position tt (in the double-contact zone that
    /// starts at 2 - eps) into `seg`.
    fn gap_into(&self, seg: &mut Segment, tt: f64, eps: f64, period_s: f64) {
        let start = 2.0 - eps;
        if tt < start || tt > start + self.xi {
            return;
        }
        match self.shape {
            ModificationShape::Ramp => {
                // eq. (5): g = rho (1 - (tt - (2 - c)) / xi), a ramp from rho down to 0
                seg.g_m = self.rho_m * (1.0 - (tt - start) / self.xi);
                seg.g_slope_m_s = -self.rho_m / (self.xi * period_s);
            }
            ModificationShape::Step => seg.g_m = self.rho_m,
        }
    }

    /// Where g has a kink within the cycle: the start and end of the ramp (none without one).
    pub fn breakpoints(&self, eps: f64) -> Vec<f64> {
        if self.rho_m <= 0.0 {
            return Vec::new();
        }
        let start = 2.0 - eps;
        let mut out = vec![start];
        if start + self.xi < 1.0 {
            out.push(start + self.xi);
        }
        out
    }
}

impl WaveLaw {
    /// The wave and the eq. (5) gap at cycle position tt.
    fn segment(&self, c: &MeshCommon, tt: f64, t: f64) -> Segment {
        let double = tt >= 2.0 - c.contact_ratio;
        let mut seg = Segment {
            k_n_m: if double {
                self.k_double_n_m
            } else {
                self.k_single_n_m
            },
            t0_s: t,
            n_zone: if double { 2 } else { 1 },
            ..Default::default()
        };
        self.modification
            .gap_into(&mut seg, tt, c.contact_ratio, c.period_s);
        seg
    }

    #[inline(always)]
    fn state(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        lambda: f64,
        lambda_dot: f64,
    ) -> MeshState {
        c.whole_mesh_state(seg.k_n_m, seg.gap_m(t), seg.n_zone, lambda, lambda_dot)
    }
}

impl TableLaw {
    fn segment(&self, c: &MeshCommon, tt: f64, t: f64) -> Segment {
        let mut seg = self.pairs.segment(tt, t);
        self.modification
            .gap_into(&mut seg, tt, c.contact_ratio, c.period_s);
        seg
    }

    /// One spring K(t) = sum_j k_j on the eq. (5) gap.
    #[inline(always)]
    fn state(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        lambda: f64,
        lambda_dot: f64,
    ) -> MeshState {
        let n = seg.pairs.n;
        let mut kd = [(0.0, 0.0); MAX_PAIRS];
        self.pairs.springs(seg, t, c.period_s, &mut kd);
        let k: f64 = kd[..n].iter().map(|x| x.0).sum();
        c.whole_mesh_state(k, seg.gap_m(t), n as u8, lambda, lambda_dot)
    }
}

impl PerPairLaw {
    /// C3. The reported gap is the whole-mesh equivalent sum k_j delta_j / K (R2).
    #[inline(always)]
    fn state(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        lambda: f64,
        lambda_dot: f64,
    ) -> MeshState {
        let n = seg.pairs.n;
        let mut kd = [(0.0, 0.0); MAX_PAIRS];
        self.pairs.springs(seg, t, c.period_s, &mut kd);
        let (f, touching, k) = drive_force(lambda - c.half_backlash_m, &kd[..n]);
        let springs = PairSprings {
            drive_force_n: f,
            touching: touching as u8,
            k_n_m: k,
            g_m: kd[..n].iter().map(|(k, d)| k * d).sum::<f64>() / k,
            drive_gap_m: kd[..n].iter().map(|x| x.1).fold(f64::INFINITY, f64::min),
        };
        springs.state(c, n as u8, lambda, lambda_dot)
    }

    /// C3 over the slices of every pair (`gear::slices`): a pair touches when one of its
    /// slices does. Out of line: inlined, its loop changed how the other laws compiled (1.8 %
    /// more instructions on the spur standard run).
    #[inline(never)]
    fn sliced_state(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        lambda: f64,
        lambda_dot: f64,
    ) -> MeshState {
        let u = lambda - c.half_backlash_m;
        let (mut f, mut k, mut kd, mut gap, mut touching) = (0.0, 0.0, 0.0, f64::INFINITY, 0);
        for j in 0..seg.pairs.n {
            let mut any = false;
            let sigma = seg.pairs.sigma_at(j, t, c.period_s);
            self.pairs.mesh.for_each_spring(sigma, |k_i, d_i| {
                k += k_i;
                kd += k_i * d_i;
                gap = gap.min(d_i);
                if touches(u, d_i) {
                    f += k_i * (u - d_i);
                    any = true;
                }
            });
            touching += u8::from(any);
        }
        let springs = PairSprings {
            drive_force_n: f,
            touching,
            k_n_m: k,
            g_m: if k > 0.0 { kd / k } else { 0.0 },
            drive_gap_m: gap,
        };
        springs.state(c, seg.pairs.n as u8, lambda, lambda_dot)
    }

    /// Every spring of the pairs in the zone at t, in order: `f(pair, k, delta)` (a pair's one
    /// spring, or one per slice on the path). The static solve and the output's.
    fn for_each_spring(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        mut f: impl FnMut(usize, f64, f64),
    ) {
        for j in 0..seg.pairs.n {
            match self.pairs.mesh.lead {
                Lead::Whole => {
                    let (k, d) = seg
                        .pairs
                        .pair_at(j, t, self.pairs.table.as_ref(), c.period_s);
                    f(j, k, d);
                }
                Lead::Slices { .. } => {
                    let sigma = seg.pairs.sigma_at(j, t, c.period_s);
                    self.pairs.mesh.for_each_spring(sigma, |k, d| f(j, k, d));
                }
            }
        }
    }

    /// The force on every tooth pair in state `st` at t, by column. A pair's spring
    /// k_j (lambda - b - delta_j)^+ on the drive side, k_j (lambda + b) on the back side (for
    /// a sliced pair, the sum over its slices), plus the mesh damping c lambda' (one term for
    /// the mesh, C3) shared in proportion to the touching stiffness: the columns sum to the
    /// mesh force.
    pub(super) fn pair_forces(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        st: &MeshState,
    ) -> [f64; MAX_PAIRS] {
        let mut out = [0.0; MAX_PAIRS];
        if self.force_slots == 0 {
            return out;
        }
        let b = c.half_backlash_m;
        // Each pair's spring force and touching stiffness.
        let mut spring = [(0.0, 0.0); MAX_PAIRS];
        self.for_each_spring(c, seg, t, |j, k, d| {
            let f = match st.contact {
                DRIVE_SIDE if touches(st.lambda_m - b, d) => k * (st.lambda_m - b - d),
                BACK_SIDE => k * (st.lambda_m + b),
                _ => return,
            };
            spring[j].0 += f;
            spring[j].1 += k;
        });
        let n = seg.pairs.n;
        let k_touching: f64 = spring[..n].iter().map(|x| x.1).sum();
        let damping = c.damping_ns_m * st.lambda_dot_m_s;
        // Pair j of the segment (sigma ascending) is the (m - j)-th to have entered, m the
        // entries up to the segment's time (its midpoint, never an entry).
        let entered = (seg.pairs.t0_s / c.period_s + c.phase + c.contact_ratio).floor();
        for (j, (f, k)) in spring[..n].iter().enumerate() {
            if *k > 0.0 {
                let slot = (entered - j as f64).rem_euclid(self.force_slots as f64) as usize;
                out[slot.min(MAX_PAIRS - 1)] = f + damping * k / k_touching;
            }
        }
        out
    }

    /// The active-set terms of the static solve at instant t (t = 0 for the start state,
    /// CONTACT.md section 4): the active springs' sum of k_i, and sum k_i (b + delta_i) minus
    /// K_a e(t) (the excitation shifts lambda off G q). `active` is by spring, in the order of
    /// [`Self::touching_at`].
    pub(super) fn static_terms(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        exc: (f64, f64),
        active: &[bool],
    ) -> (f64, f64) {
        let (mut k_a, mut offset, mut i) = (0.0, 0.0, 0);
        self.for_each_spring(c, seg, t, |_, k, d| {
            if active.get(i).copied().unwrap_or(true) {
                k_a += k;
                offset += k * (c.half_backlash_m + d);
            }
            i += 1;
        });
        (k_a, offset - k_a * exc.0)
    }

    /// Which springs touch at deflection lambda (at instant t), in order; all of them if none
    /// would (the static load has to go somewhere: the next solve moves it into contact).
    pub(super) fn touching_at(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        lambda: f64,
    ) -> Vec<bool> {
        let mut on = Vec::new();
        self.for_each_spring(c, seg, t, |_, _, d| {
            on.push(touches(lambda - c.half_backlash_m, d));
        });
        if !on.iter().any(|x| *x) {
            on.fill(true);
        }
        on
    }
}

/// What the springs of a per-pair mesh sum to at one deflection.
struct PairSprings {
    drive_force_n: f64,
    /// Pairs touching on the drive side.
    touching: u8,
    k_n_m: f64,
    /// The whole-mesh equivalent gap sum k_i delta_i / K (R2).
    g_m: f64,
    /// The smallest separation: where the drive side closes.
    drive_gap_m: f64,
}

impl PairSprings {
    /// C3's mesh state: the drive-side springs' force when a pair touches, else the back side's
    /// k (lambda + b) past the backlash, else none; the mesh damping while in contact.
    #[inline(always)]
    fn state(&self, c: &MeshCommon, n_zone: u8, lambda: f64, lambda_dot: f64) -> MeshState {
        let b = c.half_backlash_m;
        let damping = c.damping_ns_m * lambda_dot;
        let (force, contact, pairs) = if self.touching > 0 {
            (self.drive_force_n + damping, DRIVE_SIDE, self.touching)
        } else if lambda < -b {
            (self.k_n_m * (lambda + b) + damping, BACK_SIDE, n_zone)
        } else {
            (0.0, SEPARATED, 0)
        };
        MeshState {
            lambda_m: lambda,
            lambda_dot_m_s: lambda_dot,
            k_n_m: self.k_n_m,
            g_m: self.g_m,
            force_n: force,
            contact,
            pairs,
            drive_gap_m: self.drive_gap_m,
        }
    }
}

impl ForceLaw {
    /// Time mean of the mesh stiffness over a cycle (of the wave, or of K(t) over the pairs).
    pub fn k_mean_n_m(&self, eps: f64) -> f64 {
        match self {
            ForceLaw::Wave(w) => {
                let single = 2.0 - eps;
                w.k_single_n_m * single + w.k_double_n_m * (1.0 - single)
            }
            ForceLaw::WholeMeshTable(l) => l.pairs.k_mean_n_m,
            ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => l.pairs.k_mean_n_m,
        }
    }

    /// The largest mesh stiffness over a cycle: the wave's larger level, or the largest sum
    /// of the pairs' stiffness (sampled at [`K_MAX_SAMPLES`] cycle positions and at every
    /// breakpoint from both sides, where the pair tables jump).
    pub fn k_max_n_m(&self, eps: f64) -> f64 {
        let pairs = match self {
            ForceLaw::Wave(w) => return w.k_single_n_m.max(w.k_double_n_m),
            ForceLaw::WholeMeshTable(l) => &l.pairs,
            ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => &l.pairs,
        };
        let sum = |tt: f64| {
            let mut sigma = [0.0; MAX_PAIRS];
            let n = crate::gear::geometry::pairs_at(tt, eps, &mut sigma);
            sigma[..n].iter().map(|&s| pairs.mesh.k_at(s)).sum::<f64>()
        };
        let near = 1e-9;
        let samples = (0..K_MAX_SAMPLES).map(|i| i as f64 / K_MAX_SAMPLES as f64);
        let edges = pairs
            .mesh
            .breakpoints()
            .into_iter()
            .flat_map(|b| [b + near, (b - near).rem_euclid(1.0)]);
        samples
            .chain(edges)
            .map(|tt| sum(tt.min(1.0 - near)))
            .fold(0.0, f64::max)
    }

    /// The segment over the sub-step containing t, at cycle position tt.
    pub(super) fn segment_at(&self, c: &MeshCommon, tt: f64, t: f64) -> Segment {
        match self {
            ForceLaw::Wave(w) => w.segment(c, tt, t),
            ForceLaw::WholeMeshTable(l) => l.segment(c, tt, t),
            ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => l.pairs.segment(tt, t),
        }
    }

    /// The mesh state at deflection lambda and its rate.
    #[inline(always)]
    pub(super) fn state(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        lambda: f64,
        lambda_dot: f64,
    ) -> MeshState {
        match self {
            ForceLaw::PerSlice(l) => l.sliced_state(c, seg, t, lambda, lambda_dot),
            _ => self.unsliced_state(c, seg, t, lambda, lambda_dot),
        }
    }

    /// [`Self::state`] for the spur loop of the right-hand side, which never sees a sliced law:
    /// a model routes its sliced meshes through the general loop (`Model::general_meshes`).
    /// Kept free of the sliced law's call, which changed how the loop compiled (0.8 % more
    /// instructions on the spur standard run, 2.8 % as an arm of this match).
    #[inline(always)]
    pub(super) fn unsliced_state(
        &self,
        c: &MeshCommon,
        seg: &Segment,
        t: f64,
        lambda: f64,
        lambda_dot: f64,
    ) -> MeshState {
        match self {
            ForceLaw::Wave(w) => w.state(c, seg, t, lambda, lambda_dot),
            ForceLaw::WholeMeshTable(l) => l.state(c, seg, t, lambda, lambda_dot),
            ForceLaw::PerPair(l) => l.state(c, seg, t, lambda, lambda_dot),
            ForceLaw::PerSlice(_) => {
                unreachable!("a sliced mesh in the spur loop: Model::general_meshes is wrong")
            }
        }
    }

    /// Breakpoints of k and g in a cycle as fractions tt in [0, 1), ascending, equal ones
    /// merged: the wave's jumps or the pairs' (C4), and the ends of an eq. (5) ramp.
    pub fn breakpoints(&self, eps: f64) -> Vec<f64> {
        let mut out = match self {
            ForceLaw::Wave(w) => {
                let mut b = vec![0.0, 2.0 - eps];
                b.extend(w.modification.breakpoints(eps));
                b
            }
            ForceLaw::WholeMeshTable(l) => {
                let mut b = l.pairs.mesh.breakpoints();
                b.extend(l.modification.breakpoints(eps));
                b
            }
            ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => l.pairs.mesh.breakpoints(),
        };
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        out
    }

    /// The mesh as tooth pairs along the path: a pair law's own, or the wave's stepped table
    /// (R1, which needs 1 < eps < 2; None otherwise). The eq. (5) modification of a whole-mesh
    /// law is not a tooth relief and is not part of it.
    pub fn tooth_pairs(&self, eps: f64, period_s: f64) -> Option<PairMesh> {
        match self {
            ForceLaw::Wave(w) => (eps > 1.0 && eps < 2.0).then(|| PairMesh {
                eps,
                stiffness: PairStiffness::Stepped {
                    k_single_n_m: w.k_single_n_m,
                    k_double_n_m: w.k_double_n_m,
                },
                reliefs: Vec::new(),
                period_s,
                lead: Lead::Whole,
            }),
            ForceLaw::WholeMeshTable(l) => Some(l.pairs.mesh.clone()),
            ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => Some(l.pairs.mesh.clone()),
        }
    }

    /// The eq. (5) modification, for the laws that have one.
    pub fn modification(&self) -> Option<&Modification> {
        match self {
            ForceLaw::Wave(w) => Some(&w.modification),
            ForceLaw::WholeMeshTable(l) => Some(&l.modification),
            ForceLaw::PerPair(_) | ForceLaw::PerSlice(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1.6;
    const PERIOD_S: f64 = 1e-3;

    fn modification(rho_m: f64) -> Modification {
        Modification {
            rho_m,
            xi: 0.3,
            shape: ModificationShape::Ramp,
        }
    }

    fn wave(rho_m: f64) -> ForceLaw {
        ForceLaw::Wave(WaveLaw {
            k_single_n_m: 3e8,
            k_double_n_m: 5e8,
            modification: modification(rho_m),
        })
    }

    /// The wave's stepped pair table (R1) under either pair law.
    fn stepped() -> PairModel {
        PairModel::new(wave(0.0).tooth_pairs(EPS, PERIOD_S).unwrap())
    }

    #[test]
    fn breakpoints_of_each_law() {
        let start = 2.0 - EPS;
        assert_eq!(wave(0.0).breakpoints(EPS), vec![0.0, start]);
        // The ramp adds its end; its start is the double-contact zone's.
        let b = wave(1e-6).breakpoints(EPS);
        assert_eq!(b.len(), 3);
        assert!((b[2] - (start + 0.3)).abs() < 1e-15, "{b:?}");
        let table = ForceLaw::WholeMeshTable(TableLaw {
            pairs: stepped(),
            modification: modification(1e-6),
        });
        let per_pair = ForceLaw::PerPair(PerPairLaw {
            pairs: stepped(),
            force_slots: 0,
        });
        // R1's pair table jumps where the wave does; the per-pair law has no eq. (5) ramp.
        let near = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
        };
        assert!(
            near(&table.breakpoints(EPS), &b),
            "{:?}",
            table.breakpoints(EPS)
        );
        assert!(
            near(&per_pair.breakpoints(EPS), &[0.0, start]),
            "{:?}",
            per_pair.breakpoints(EPS)
        );
    }

    #[test]
    fn the_stepped_table_has_the_waves_mean_and_the_wave_needs_two_zones() {
        let k_wave = wave(0.0).k_mean_n_m(EPS);
        let k_pairs = stepped().k_mean_n_m;
        assert!(
            (k_wave - k_pairs).abs() < 1e-9 * k_wave,
            "{k_wave} {k_pairs}"
        );
        assert!(wave(0.0).tooth_pairs(2.1, PERIOD_S).is_none());
        assert!(wave(0.0).modification().is_some());
        let per_pair = ForceLaw::PerPair(PerPairLaw {
            pairs: stepped(),
            force_slots: 2,
        });
        assert!(per_pair.modification().is_none());
    }

    #[test]
    fn the_ramp_runs_from_rho_to_zero_over_xi() {
        let w = match wave(2e-6) {
            ForceLaw::Wave(w) => w,
            _ => unreachable!(),
        };
        let c = crate::testing::model(crate::testing::SINGLE_PAIR, &[]).meshes[0]
            .common
            .clone();
        let start = 2.0 - c.contact_ratio;
        let at = |tt: f64| w.segment(&c, tt, 0.0);
        assert_eq!(at(start - 1e-9).g_m, 0.0, "single-contact zone: no gap");
        assert!((at(start).g_m - 2e-6).abs() < 1e-18, "rho at the start");
        assert!(at(start + 0.15).g_m > 0.9e-6 && at(start + 0.15).g_m < 1.1e-6);
        assert_eq!(at(start + 0.3 + 1e-9).g_m, 0.0, "ends at xi");
        // The slope carries the ramp across a sub-step.
        let s = at(start + 0.1);
        let dt = 0.05 * c.period_s;
        assert!((s.gap_m(dt) - at(start + 0.15).g_m).abs() < 1e-18);
    }
}
