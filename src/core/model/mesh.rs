//! One gear mesh: what every mesh has ([`MeshCommon`]: its deflection, eq. 2, the excitation,
//! the damping and backlash of eqs. 1 and 6) and its force law ([`ForceLaw`], in `law`), with
//! the sign corrections of MODEL.md section 3 (all terms follow from d lambda / d q).

use super::Dof;
pub use super::law::ForceLaw;
use crate::gear::contact::PairSet;
use crate::gear::geometry::MAX_PAIRS;

/// Contact state of a mesh: the `_contact` column.
pub const DRIVE_SIDE: i8 = 1;
pub const SEPARATED: i8 = 0;
pub const BACK_SIDE: i8 = -1;

/// Run-out of one gear seen by one mesh: e . n_s = sign E cos(omega t + beta - psi_s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunoutTerm {
    /// +E for the driver, -E for the driven gear (eq. 2 takes e_i - e_j).
    pub signed_amplitude_m: f64,
    /// Rotation rate in the global frame (positive counter-clockwise) [rad/s].
    pub omega_rad_s: f64,
    /// beta_i - psi_s [rad].
    pub phase_rad: f64,
}

/// The pitch deviations one mesh sees: per gear (driver, driven), the cumulative deviation of
/// each tooth along the line of action, signed for this mesh (+ driver, - driven, as eq. 2's
/// theta terms) [m], and the tooth in contact in mesh cycle 0. Empty: no pitch errors.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PitchSteps {
    pub teeth_m: [Vec<f64>; 2],
    pub first_tooth: [usize; 2],
}

impl PitchSteps {
    pub fn is_empty(&self) -> bool {
        self.teeth_m.iter().all(Vec::is_empty)
    }

    /// The deflection offset in mesh cycle `n` (counted from t = 0, the cycle of tt = 0): the
    /// teeth of both gears in contact then. Constant over a cycle, so it steps at tt = 0, a
    /// breakpoint of every law.
    pub fn at_cycle(&self, n: i64) -> f64 {
        self.teeth_m
            .iter()
            .zip(self.first_tooth)
            .filter(|(v, _)| !v.is_empty())
            .map(|(v, first)| v[(n + first as i64).rem_euclid(v.len() as i64) as usize])
            .sum()
    }
}

/// One harmonic term of a mesh's excitation: e = a sin(theta) + b cos(theta), theta = w t +
/// phase, and its rate w (a cos(theta) - b sin(theta)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    pub sin_coef_m: f64,
    pub cos_coef_m: f64,
    pub omega_rad_s: f64,
    pub phase_rad: f64,
}

impl Harmonic {
    pub fn is_active(&self) -> bool {
        self.sin_coef_m != 0.0 || self.cos_coef_m != 0.0
    }

    /// (sin theta, cos theta) at t.
    #[inline]
    pub fn phase_at(&self, t: f64) -> (f64, f64) {
        (self.omega_rad_s * t + self.phase_rad).sin_cos()
    }

    /// Adds this term's (e, e_dot) at phase (sin, cos) to `sum`.
    #[inline]
    pub fn add_to(&self, (s, c): (f64, f64), sum: &mut (f64, f64)) {
        sum.0 += self.sin_coef_m * s + self.cos_coef_m * c;
        sum.1 += self.omega_rad_s * (self.sin_coef_m * c - self.cos_coef_m * s);
    }
}

/// The DOFs of a gear that a spur mesh couples (eq. 2): the axial z has no term in G_s (a
/// helical mesh adds it through its [`Flank`]).
pub const COUPLED: [Dof; 3] = [Dof::X, Dof::Y, Dof::Theta];

/// How a mesh couples the gears' axial DOFs (issue 23).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Flank {
    /// Not at all: the force lies in the transverse plane.
    Spur,
    /// Through the helix: lambda gains the z terms, and the force F along the transverse line
    /// of action comes with an axial F tan(beta_b) (MODEL.md-level note in `helical`).
    Helical(Axial),
    /// Through two halves of opposite hand: half A at lambda + z terms, half B at lambda -
    /// z terms, each of half the stiffness; their axial components oppose.
    DoubleHelical(Axial),
}

/// The z terms of a helical mesh's deflection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axial {
    /// The z DOFs of driver and driven.
    pub dofs: [usize; 2],
    /// d lambda / d z of driver and driven (of the first half): -/+ h sigma tan(beta_b), h
    /// the driven gear's hand (+1 right), sigma its running sense (+1 counter-clockwise).
    pub coef: [f64; 2],
}

impl Axial {
    /// The z part of lambda and of its rate.
    #[inline(always)]
    fn deflection(&self, q: &[f64], v: &[f64]) -> (f64, f64) {
        let [i, j] = self.dofs;
        let [ci, cj] = self.coef;
        (ci * q[i] + cj * q[j], ci * v[i] + cj * v[j])
    }
}

/// What a mesh is whatever its force law: identity, the kinematics of eq. (2) (G_s, period,
/// phase), the excitation, the contact's damping and backlash, the static load and the
/// breakpoints of its cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshCommon {
    pub id: String,
    pub stage: u32,
    pub driver: usize,
    pub driven: usize,
    /// The six non-zero entries of G_s (x, y, theta of driver and driven; z does not couple).
    pub dofs: [usize; 6],
    pub coef: [f64; 6],
    /// The same G_s by gear (driver, driven): the coefficients of each gear's [`COUPLED`]
    /// DOFs. The right-hand side reads q as blocks of 4 per gear (x, y, z, theta) and these,
    /// one bounds check per block instead of one per entry, and no term for z.
    pub gear_coef: [[f64; 3]; 2],
    pub period_s: f64,
    pub phase: f64,
    pub contact_ratio: f64,
    pub damping_ns_m: f64,
    pub half_backlash_m: f64,
    pub te_amplitude_m: f64,
    pub te_phase_rad: f64,
    /// Nominal static force, the Kv denominator (MODEL.md section 5).
    pub static_force_n: f64,
    pub runout: [RunoutTerm; 2],
    /// Spur, or how the helix couples the axial DOFs.
    pub flank: Flank,
    /// A constant part of lambda from assembly errors (a gear clocked off on its shaft) [m].
    pub assembly_offset_m: f64,
    /// Pitch errors: a part of lambda that steps from tooth to tooth.
    pub pitch: PitchSteps,
    /// Breakpoints of k and g within one period, as fractions tt in [0, 1), ascending.
    pub breakpoints: Vec<f64>,
}

/// Everything the right-hand side needs of a mesh, fixed at compile time: what every mesh has,
/// and its force law.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshModel {
    pub common: MeshCommon,
    pub law: ForceLaw,
}

/// Columns that hold every tooth pair of a mesh of contact ratio eps: S = ceil(eps), the most
/// pairs in the zone at once. The n-th pair to enter (counted from t = 0) writes column n mod
/// S; it stays in the zone eps < S mesh periods, so it has left before pair n + S enters, and
/// each column follows one pair through the whole zone, then the S-th next, and so on.
pub fn pair_force_slots(eps: f64) -> usize {
    (eps.ceil() as usize).clamp(1, MAX_PAIRS)
}

/// The stiffness and modification gap held fixed over one sub-step (between breakpoints):
/// k is constant there and g is affine in t.
#[derive(Debug, Clone, Copy, Default)]
pub struct Segment {
    /// The rectangular wave's stiffness over the sub-step (the pair laws sum their pairs
    /// instead, and leave it 0).
    pub k_n_m: f64,
    /// The eq. (5) gap at t0 and its rate (0 for the per-pair law, whose reliefs are per pair).
    pub g_m: f64,
    pub g_slope_m_s: f64,
    pub t0_s: f64,
    /// Tooth pairs in the zone.
    pub n_zone: u8,
    /// The pitch errors' part of lambda over the sub-step [m] (0 without them).
    pub pitch_m: f64,
    /// The pairs of a pair-table mesh (empty for the rectangular wave).
    pub pairs: PairSet,
}

impl Segment {
    #[inline(always)]
    pub fn gap_m(&self, t: f64) -> f64 {
        self.g_m + self.g_slope_m_s * (t - self.t0_s)
    }
}

/// Deflection, gap and force of a mesh at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct MeshState {
    pub lambda_m: f64,
    pub lambda_dot_m_s: f64,
    pub k_n_m: f64,
    pub g_m: f64,
    pub force_n: f64,
    pub contact: i8,
    /// Tooth pairs in contact (0 when separated).
    pub pairs: u8,
    /// Where drive-side contact begins, lambda = b + this: g for the wave, the smallest pair
    /// separation for a per-pair mesh (event location's contact distance).
    pub drive_gap_m: f64,
}

impl MeshCommon {
    /// Position in the mesh cycle, tt = frac(t / T + p).
    #[inline]
    pub fn cycle_position(&self, t: f64) -> f64 {
        let x = t / self.period_s + self.phase;
        x - x.floor()
    }

    /// The pitch errors' part of lambda at t (inside a sub-step): that of the cycle t is in.
    pub fn pitch_at(&self, t: f64) -> f64 {
        if self.pitch.is_empty() {
            return 0.0;
        }
        self.pitch
            .at_cycle((t / self.period_s + self.phase).floor() as i64)
    }

    /// Excitation part of lambda and its rate: run-out projections minus the transmission error.
    #[inline]
    pub fn excitation(&self, t: f64) -> (f64, f64) {
        let mut sum = (0.0, 0.0);
        for h in self.harmonics().iter().filter(|h| h.is_active()) {
            h.add_to(h.phase_at(t), &mut sum);
        }
        sum
    }

    /// The excitation as harmonic terms: the transmission error at the mesh frequency, each
    /// gear's run-out at its rotation rate, and the assembly offset as a term of frequency 0
    /// (inactive terms have zero amplitudes, and are skipped: a model without them computes
    /// what it did before, bit for bit).
    pub fn harmonics(&self) -> [Harmonic; 4] {
        let w = std::f64::consts::TAU / self.period_s;
        let te = Harmonic {
            sin_coef_m: -self.te_amplitude_m,
            cos_coef_m: 0.0,
            omega_rad_s: w,
            phase_rad: std::f64::consts::TAU * self.phase + self.te_phase_rad,
        };
        let runout = |r: &RunoutTerm| Harmonic {
            sin_coef_m: 0.0,
            cos_coef_m: r.signed_amplitude_m,
            omega_rad_s: r.omega_rad_s,
            phase_rad: r.phase_rad,
        };
        let assembly = Harmonic {
            sin_coef_m: 0.0,
            cos_coef_m: self.assembly_offset_m,
            omega_rad_s: 0.0,
            phase_rad: 0.0,
        };
        [
            te,
            runout(&self.runout[0]),
            runout(&self.runout[1]),
            assembly,
        ]
    }

    /// eq. (2): lambda and its rate for displacements q, velocities v and the excitation.
    #[inline(always)]
    fn deflection(&self, exc: (f64, f64), q: &[f64], v: &[f64]) -> (f64, f64) {
        let mut lambda = exc.0;
        let mut lambda_dot = exc.1;
        let (q, v) = (gear_blocks(q), gear_blocks(v));
        for (&gear, c) in [self.driver, self.driven].iter().zip(&self.gear_coef) {
            let (qg, vg) = (&q[gear], &v[gear]);
            for (c, d) in c.iter().zip(COUPLED) {
                lambda += c * qg[d.offset()];
                lambda_dot += c * vg[d.offset()];
            }
        }
        (lambda, lambda_dot)
    }

    /// The state of one spring k on the eq. (5) gap g (the whole-mesh laws), `n_zone` pairs in
    /// the zone.
    #[inline(always)]
    pub(super) fn whole_mesh_state(
        &self,
        k: f64,
        g: f64,
        n_zone: u8,
        lambda: f64,
        lambda_dot: f64,
    ) -> MeshState {
        let (force, contact) = self.whole_mesh_force(k, g, lambda, lambda_dot);
        MeshState {
            lambda_m: lambda,
            lambda_dot_m_s: lambda_dot,
            k_n_m: k,
            g_m: g,
            force_n: force,
            contact,
            pairs: if contact == SEPARATED { 0 } else { n_zone },
            drive_gap_m: g,
        }
    }

    /// One spring k on the eq. (5) gap g with backlash (the wave, and a whole-mesh pair table):
    /// the force and the contact side. Mesh damping acts only while the teeth touch (MODEL.md
    /// section 2).
    #[inline(always)]
    fn whole_mesh_force(&self, k: f64, g: f64, lambda: f64, lambda_dot: f64) -> (f64, i8) {
        let b = self.half_backlash_m;
        let c = self.damping_ns_m;
        if lambda > b + g {
            (k * (lambda - b - g) + c * lambda_dot, DRIVE_SIDE)
        } else if lambda < -b {
            (k * (lambda + b) + c * lambda_dot, BACK_SIDE)
        } else {
            (0.0, SEPARATED)
        }
    }

    /// d lambda / d q as (DOF, coefficient) rows, for the linearised models (static solve,
    /// modes): x, y, theta of both gears (G_s), and a single helix's z terms. A
    /// double-helical mesh's z terms are [`Self::axial_rows`]: the halves' cross terms cancel.
    pub fn rows(&self) -> Vec<(usize, f64)> {
        let mut rows: Vec<(usize, f64)> = self.dofs.into_iter().zip(self.coef).collect();
        if let Flank::Helical(a) = &self.flank {
            rows.extend(a.dofs.into_iter().zip(a.coef));
        }
        rows
    }

    /// A double-helical mesh's z rows: each half adds k/2 (G q +- z q)^2, which sums to k (G q)^2
    /// + k (z q)^2.
    pub fn axial_rows(&self) -> Option<Vec<(usize, f64)>> {
        match &self.flank {
            Flank::DoubleHelical(a) => Some(a.dofs.into_iter().zip(a.coef).collect()),
            Flank::Spur | Flank::Helical(_) => None,
        }
    }

    /// Adds the generalised force of this mesh, -F G_s, to `acc` (before division by the mass).
    #[inline(always)]
    pub fn scatter_force(&self, force: f64, acc: &mut [f64]) {
        let acc = acc.as_chunks_mut::<{ Dof::PER_GEAR }>().0;
        for (&gear, c) in [self.driver, self.driven].iter().zip(&self.gear_coef) {
            let a = &mut acc[gear];
            for (c, d) in c.iter().zip(COUPLED) {
                a[d.offset()] -= force * c;
            }
        }
    }
}

impl MeshModel {
    /// Time mean of the mesh stiffness.
    pub fn k_mean_n_m(&self) -> f64 {
        self.law.k_mean_n_m(self.common.contact_ratio)
    }

    /// Position in the mesh cycle, tt = frac(t / T + p).
    #[inline]
    pub fn cycle_position(&self, t: f64) -> f64 {
        self.common.cycle_position(t)
    }

    /// Excitation part of lambda and its rate ([`MeshCommon::excitation`]).
    #[inline]
    pub fn excitation(&self, t: f64) -> (f64, f64) {
        self.common.excitation(t)
    }

    /// The segment containing time `t` (a time strictly inside a sub-step, never a breakpoint).
    pub fn segment_at(&self, t: f64) -> Segment {
        let tt = self.common.cycle_position(t);
        let mut seg = self.law.segment_at(&self.common, tt, t);
        seg.pitch_m = self.common.pitch_at(t);
        seg
    }

    /// eq. (2) and the force law without the axial terms: the state of a spur mesh (what
    /// [`Self::state`] computes for one, bit for bit, without the branch on its flank).
    #[inline(always)]
    pub fn transverse_state(
        &self,
        seg: &Segment,
        t: f64,
        exc: (f64, f64),
        q: &[f64],
        v: &[f64],
    ) -> MeshState {
        let c = &self.common;
        let (lambda, lambda_dot) = c.deflection(exc, q, v);
        // The pitch steps move both flanks of the tooth in contact: they add to lambda.
        self.law.state(c, seg, t, lambda + seg.pitch_m, lambda_dot)
    }

    /// [`Self::transverse_state`] for the right-hand side's spur loop: a spur mesh whose law is
    /// not sliced (`Model::general_meshes`), bit for bit the same.
    #[inline(always)]
    pub fn spur_state(
        &self,
        seg: &Segment,
        t: f64,
        exc: (f64, f64),
        q: &[f64],
        v: &[f64],
    ) -> MeshState {
        let c = &self.common;
        let (lambda, lambda_dot) = c.deflection(exc, q, v);
        self.law
            .unsliced_state(c, seg, t, lambda + seg.pitch_m, lambda_dot)
    }

    /// Whether the right-hand side takes this mesh through its general loop: a helical flank
    /// or a sliced law.
    pub fn needs_general_loop(&self) -> bool {
        self.is_helical() || matches!(self.law, ForceLaw::PerSlice(_))
    }

    /// eq. (2) and the force law: the mesh state for displacements q, velocities v.
    #[inline(always)]
    pub fn state(&self, seg: &Segment, t: f64, exc: (f64, f64), q: &[f64], v: &[f64]) -> MeshState {
        if let Flank::Spur = self.common.flank {
            return self.transverse_state(seg, t, exc, q, v);
        }
        self.helical_state(seg, t, exc, q, v).0
    }

    /// The state of a mesh of any flank, and the force its axial coefficients carry: F for a
    /// helical mesh, (F_A - F_B) / 2 over the halves of a double-helical one, 0 for spur. Not
    /// a field of [`MeshState`]: a spur train's states stay as small as they were (the stepping
    /// loop copies them).
    #[inline(always)]
    pub fn helical_state(
        &self,
        seg: &Segment,
        t: f64,
        exc: (f64, f64),
        q: &[f64],
        v: &[f64],
    ) -> (MeshState, f64) {
        let c = &self.common;
        let a = match &c.flank {
            Flank::Spur => return (self.transverse_state(seg, t, exc, q, v), 0.0),
            Flank::Helical(a) | Flank::DoubleHelical(a) => a,
        };
        let (lambda, lambda_dot) = c.deflection(exc, q, v);
        let lambda = lambda + seg.pitch_m;
        let (z, z_dot) = a.deflection(q, v);
        match &c.flank {
            Flank::DoubleHelical(_) => {
                let (half_a, half_b) = self.halves(seg, t, (lambda, lambda_dot), (z, z_dot));
                let axial = 0.5 * (half_a.force_n - half_b.force_n);
                (
                    double_helical_state((lambda, lambda_dot), z, &half_a, &half_b),
                    axial,
                )
            }
            Flank::Spur | Flank::Helical(_) => {
                let st = self.law.state(c, seg, t, lambda + z, lambda_dot + z_dot);
                (st, st.force_n)
            }
        }
    }

    /// The two halves of a double-helical mesh at transverse deflection `lambda` (and rate)
    /// and the z part of it `z` (and rate): half A at lambda + z, half B at lambda - z, each
    /// a full-width law (taken at half by the caller).
    #[inline(always)]
    fn halves(
        &self,
        seg: &Segment,
        t: f64,
        (lambda, lambda_dot): (f64, f64),
        (z, z_dot): (f64, f64),
    ) -> (MeshState, MeshState) {
        let c = &self.common;
        (
            self.law.state(c, seg, t, lambda + z, lambda_dot + z_dot),
            self.law.state(c, seg, t, lambda - z, lambda_dot - z_dot),
        )
    }

    /// The force on every tooth pair of the mesh in state `st` at t, by column
    /// ([`pair_force_slots`]; zeros unless the mesh records them). Output only, never in the
    /// stepping loop.
    pub fn pair_forces(&self, seg: &Segment, t: f64, st: &MeshState) -> [f64; MAX_PAIRS] {
        match &self.law {
            ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => l.pair_forces(&self.common, seg, t, st),
            ForceLaw::Wave(_) | ForceLaw::WholeMeshTable(_) => [0.0; MAX_PAIRS],
        }
    }

    /// Per-pair force columns this mesh records ([`pair_force_slots`]; 0: none).
    pub fn pair_force_columns(&self) -> usize {
        match &self.law {
            ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => l.force_slots,
            ForceLaw::Wave(_) | ForceLaw::WholeMeshTable(_) => 0,
        }
    }

    /// Adds the generalised force of this mesh, -F G_s and the axial terms of the force
    /// `axial_n` ([`Self::helical_state`]), to `acc` (before division by the mass).
    #[inline(always)]
    pub fn scatter(&self, force_n: f64, axial_n: f64, acc: &mut [f64]) {
        self.common.scatter_force(force_n, acc);
        match &self.common.flank {
            Flank::Spur => {}
            Flank::Helical(a) | Flank::DoubleHelical(a) => {
                for (d, c) in a.dofs.iter().zip(a.coef) {
                    acc[*d] -= axial_n * c;
                }
            }
        }
    }

    /// Whether the mesh couples the axial DOFs (a helical or double-helical pair).
    pub fn is_helical(&self) -> bool {
        match self.common.flank {
            Flank::Spur => false,
            Flank::Helical(_) | Flank::DoubleHelical(_) => true,
        }
    }

    /// The axial force of this mesh on its driven gear along +z [N] (the driver's is its
    /// opposite) in state `st` at t: 0 for spur, the net of both halves for a double-helical
    /// mesh (re-evaluated from st's deflection and the gears' z: output only).
    pub fn axial_force_n(
        &self,
        st: &MeshState,
        seg: &Segment,
        t: f64,
        q: &[f64],
        v: &[f64],
    ) -> f64 {
        let (a, axial) = match &self.common.flank {
            Flank::Spur => return 0.0,
            Flank::Helical(a) => (a, st.force_n),
            Flank::DoubleHelical(a) => {
                let lambda = (st.lambda_m, st.lambda_dot_m_s);
                let (half_a, half_b) = self.halves(seg, t, lambda, a.deflection(q, v));
                (a, 0.5 * (half_a.force_n - half_b.force_n))
            }
        };
        -axial * a.coef[1]
    }
}

/// A double-helical mesh's state from its halves' (each a full-width law, taken at half):
/// lambda the transverse deflection, the force and stiffness their mean, in contact where
/// either half is, and the contact distance that of the half that closes first.
fn double_helical_state(
    (lambda, lambda_dot): (f64, f64),
    z: f64,
    a: &MeshState,
    b: &MeshState,
) -> MeshState {
    let contact = if a.contact == DRIVE_SIDE || b.contact == DRIVE_SIDE {
        DRIVE_SIDE
    } else if a.contact == BACK_SIDE || b.contact == BACK_SIDE {
        BACK_SIDE
    } else {
        SEPARATED
    };
    MeshState {
        lambda_m: lambda,
        lambda_dot_m_s: lambda_dot,
        k_n_m: 0.5 * (a.k_n_m + b.k_n_m),
        g_m: 0.5 * (a.g_m + b.g_m),
        force_n: 0.5 * (a.force_n + b.force_n),
        contact,
        pairs: a.pairs.max(b.pairs),
        // Half A closes at lambda = b + gap_A - z, half B at b + gap_B + z.
        drive_gap_m: (a.drive_gap_m - z).min(b.drive_gap_m + z),
    }
}

/// q (or v, or the accelerations) as one block of [`Dof::PER_GEAR`] values per gear.
#[inline(always)]
fn gear_blocks(q: &[f64]) -> &[[f64; Dof::PER_GEAR]] {
    q.as_chunks().0
}

/// Walks the breakpoints of one mesh in time order without accumulating rounding: time =
/// (cycle + tt_b - p) T.
#[derive(Debug, Clone, Copy)]
pub struct BreakpointCursor {
    cycle: i64,
    index: usize,
}

impl BreakpointCursor {
    /// The first breakpoint strictly after `t + tol`.
    pub fn after(mesh: &MeshCommon, t: f64, tol: f64) -> Self {
        let cycle = (t / mesh.period_s + mesh.phase).floor() as i64 - 1;
        let mut c = Self { cycle, index: 0 };
        while c.time(mesh) <= t + tol {
            c.advance(mesh);
        }
        c
    }

    #[inline]
    pub fn time(&self, mesh: &MeshCommon) -> f64 {
        (self.cycle as f64 + mesh.breakpoints[self.index] - mesh.phase) * mesh.period_s
    }

    #[inline]
    pub fn advance(&mut self, mesh: &MeshCommon) {
        self.index += 1;
        if self.index == mesh.breakpoints.len() {
            self.index = 0;
            self.cycle += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{SINGLE_PAIR, model};

    #[test]
    fn cursor_walks_breakpoints_in_order_without_drift() {
        let m = model(
            SINGLE_PAIR,
            &[
                "meshes.m1.phase=0.3",
                "meshes.m1.modification.rho_um=5",
                "meshes.m1.modification.xi=0.4",
            ],
        );
        let mesh = &m.meshes[0].common;
        assert_eq!(
            mesh.breakpoints.len(),
            3,
            "stiffness jumps and the end of the ramp"
        );
        let mut c = BreakpointCursor::after(mesh, 0.0, 0.0);
        let mut last = 0.0;
        for k in 0..30_000 {
            let t = c.time(mesh);
            assert!(
                t > last || k == 0 && t > 0.0,
                "breakpoint {k} at {t} after {last}"
            );
            // Every breakpoint sits at its cycle position exactly (no accumulated rounding):
            // tt(t) is one of the breakpoints to round-off of t / T.
            let tt = mesh.cycle_position(t);
            let off = mesh
                .breakpoints
                .iter()
                .map(|b| (b - tt).abs().min(1.0 - (b - tt).abs()))
                .fold(1.0, f64::min);
            assert!(off < 1e-9, "breakpoint {k}: tt = {tt}");
            last = t;
            c.advance(mesh);
        }
        // `after` skips everything up to t + tol.
        let t = 10.3 * mesh.period_s;
        assert!(BreakpointCursor::after(mesh, t, 0.0).time(mesh) > t);
    }

    #[test]
    fn force_law_is_continuous_at_contact_and_zero_in_free_flight() {
        let m = model(SINGLE_PAIR, &[]);
        let mesh = &m.meshes[0];
        let seg = mesh.segment_at(0.1 * mesh.common.period_s);
        let b = mesh.common.half_backlash_m;
        let q = vec![0.0; m.n_dof];
        let state = |lambda: f64| mesh.state(&seg, 0.0, (lambda, 0.0), &q, &q);
        assert_eq!(state(0.0).force_n, 0.0);
        assert_eq!(state(0.0).contact, SEPARATED);
        assert!(
            state(b * (1.0 + 1e-12)).force_n.abs() < 1e-3,
            "continuous at the drive flank"
        );
        assert_eq!(state(-b * (1.0 + 1e-9)).contact, BACK_SIDE);
        assert!((state(b + 1e-6).force_n - seg.k_n_m * 1e-6).abs() < 1e-6 * seg.k_n_m * 1e-9);
    }
}
