//! The compiled model: built from a [`ValidScenario`](crate::scenario::ValidScenario) by
//! [`compile`], immutable, shared by every run that uses it (the MuJoCo split of spec, model
//! and data; the mutable data lives in the solver). The model keeps no copy of the spec: the
//! provenance (name, resolved TOML, fingerprint) travels beside it in [`Compiled`].

mod assemble;
pub mod law;
pub mod mesh;
pub mod modes;
mod tooth_errors;

pub use assemble::{Compiled, compile};
pub use law::ForceLaw;
pub use mesh::{MeshCommon, MeshModel, MeshState, PitchSteps, Segment};

use crate::scenario::SolverSettings;
use nalgebra::{DMatrix, DVector};

/// The degrees of freedom of a gear node, in DOF order (MODEL.md section 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    X,
    Y,
    Z,
    Theta,
}

impl Dof {
    pub const ALL: [Dof; 4] = [Dof::X, Dof::Y, Dof::Z, Dof::Theta];
    pub const PER_GEAR: usize = Self::ALL.len();

    /// Offset within the gear's block of q. (Inline: the right-hand side is also compiled into
    /// other crates, `geardyn bench`'s evaluation loop among them.)
    #[inline(always)]
    pub fn offset(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            Dof::X => "x",
            Dof::Y => "y",
            Dof::Z => "z",
            Dof::Theta => "theta",
        }
    }

    /// Which kind of motion the DOF is, for mode families.
    pub fn family(self) -> DofFamily {
        match self {
            Dof::X | Dof::Y => DofFamily::Lateral,
            Dof::Z => DofFamily::Axial,
            Dof::Theta => DofFamily::Torsional,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DofFamily {
    Torsional,
    Lateral,
    Axial,
}

impl DofFamily {
    /// The name in `geardyn modes` and a manifest (its serde name).
    pub fn name(self) -> String {
        crate::vocab::serde_name(&self)
    }
}

/// Index of (gear, dof) in q.
#[inline]
pub fn dof_index(gear: usize, dof: Dof) -> usize {
    gear * Dof::PER_GEAR + dof.offset()
}

/// (gear, dof) of index i of q.
#[inline]
pub fn dof_at(i: usize) -> (usize, Dof) {
    (i / Dof::PER_GEAR, Dof::ALL[i % Dof::PER_GEAR])
}

/// The structural (support + shaft) stiffness and damping, K and C, symmetric and sparse: a
/// diagonal plus the off-diagonal pairs that shafts couple. This layout is what keeps the
/// right-hand side short: one pass over the diagonal, a handful of pairs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Structure {
    pub diag_k: Vec<f64>,
    pub diag_c: Vec<f64>,
    /// (i, j, K_ij, C_ij) with i < j; K_ji = K_ij.
    pub pairs: Vec<(usize, usize, f64, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GearInfo {
    pub id: String,
    pub pitch_radius_m: f64,
    pub base_radius_m: f64,
    pub center_m: [f64; 2],
    pub teeth: u32,
    /// Nominal speed in the gear's own sense [rad/s].
    pub speed_rad_s: f64,
    /// +1 counter-clockwise, -1 clockwise (global frame).
    pub sense: f64,
    /// Run-out (eccentricity) [m]: a gear with run-out excites once per revolution.
    pub runout_m: f64,
    /// The axial support's stiffness [N/m] and damping [N s/m] (its thrust bearing).
    pub axial_support: [f64; 2],
    /// Spur, or its helix (the 3D view draws the tooth trace).
    pub trace: crate::gear::helical::Trace,
    pub face_width_m: f64,
}

/// How a static solve takes the meshes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StaticLoad {
    /// The start state (MODEL.md section 3): whole-mesh laws at their mean stiffness and the
    /// excitation's constant part; per-pair meshes with their law at t = 0.
    Mean,
    /// Quasi-static at instant t: every law with its stiffness, gap and excitation at t (the
    /// static transmission's state when the train turns slowly through that position).
    At { t_s: f64 },
}

impl StaticLoad {
    pub fn time_s(self) -> f64 {
        match self {
            StaticLoad::Mean => 0.0,
            StaticLoad::At { t_s } => t_s,
        }
    }
}

/// A numerical failure of a model-level solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error(
        "the static solve failed: the mean-stiffness system is not positive definite (check supports, shafts and mesh stiffnesses)"
    )]
    StaticSolve,
    #[error("the static solution is not finite (stiffness or load values out of range)")]
    StaticNotFinite,
    #[error("the static solution did not settle which tooth pairs touch in {0} iterations")]
    StaticActiveSet(usize),
    #[error(
        "at rest mesh {mesh} carries no load (static force {force_n:.1} N, nominally {nominal_n:.1} N): the assembly and tooth errors (clocking_error_rad, center_error_um, tooth_thickness_error_um) open it for good and its branch would idle; the static start assumes every mesh in contact, so reduce them"
    )]
    OpenAtRest {
        mesh: String,
        force_n: f64,
        nominal_n: f64,
    },
    #[error("the eigenvalue solver did not converge in {0} iterations")]
    Eigen(usize),
    #[error("modes: {n_dof} DOF exceed the {max} that a dense eigen-analysis handles")]
    TooLargeForModes { n_dof: usize, max: usize },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub gears: Vec<GearInfo>,
    pub meshes: Vec<MeshModel>,
    /// How many meshes couple the axial DOFs (their axial forces are output).
    pub helical_meshes: usize,
    /// How many meshes the right-hand side takes through its general loop (helical flanks,
    /// sliced laws); with none, it takes the spur loop, free of their branches (solver::rhs).
    pub general_meshes: usize,
    pub n_dof: usize,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// K_struct and C_struct (supports, shafts; Rayleigh values stored per element).
    pub structure: Structure,
    /// +T_in on theta_in, -T_out on theta_out.
    pub f_ext: Vec<f64>,
    /// Unit vector of the free rigid rotation in q-space (theta entries only).
    pub rigid_mode: Vec<f64>,
    pub reference_mesh: usize,
    pub input_gear: usize,
    pub output_gear: usize,
    /// Period of the reference mesh: the step, window and cycle unit [s].
    pub reference_period_s: f64,
    pub input_torque_nm: f64,
    pub input_speed_rpm: f64,
    pub output_torque_nm: f64,
    /// Common period of all excitations in reference-mesh cycles (None: none within bounds).
    pub excitation_period_cycles: Option<u64>,
    pub settings: SolverSettings,
    /// The optional analyses asked for (`[analysis]`).
    pub analysis: crate::scenario::Analysis,
    /// The stored section's clock when it is not T_e (`output.section = "mesh:<id>"`).
    pub section_mesh: Option<SectionMesh>,
    /// The grid the run steps on: the scenario's steps per mesh period, or more where RK4's
    /// stability limit on the highest mode needs them.
    pub grid: Grid,
    /// Where the inputs leave a stiffness method's validity (warned, stored in the summary).
    pub warnings: Vec<String>,
}

/// The largest omega h the RK4 grid step may take on the train's highest mode: well inside
/// RK4's stability limit on the imaginary axis (2 sqrt 2 = 2.83), where the mode loses 0.6 % of
/// its amplitude per step to the integrator instead of growing without bound.
pub const MAX_OMEGA_H: f64 = 1.0;

/// How many grid steps a reference-mesh period takes, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub steps_per_mesh_period: u64,
    pub choice: StepChoice,
}

impl Grid {
    /// What a user should be told about the grid: nothing when it is as asked.
    pub fn note(&self) -> Option<String> {
        match self.choice {
            StepChoice::Requested => None,
            StepChoice::Stability {
                requested,
                highest_mode_hz,
            } => Some(format!(
                "{} steps per mesh period instead of the {requested} asked: RK4's step must stay within its stability limit on the highest mode ({highest_mode_hz:.0} Hz, omega h <= {MAX_OMEGA_H})",
                self.steps_per_mesh_period
            )),
        }
    }
}

/// A stored section at every period of one mesh: the mesh, and its period in reference cycles
/// as a fraction (the grid's steps per reference period are a multiple of `den`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SectionMesh {
    pub mesh: usize,
    pub num: u64,
    pub den: u64,
}

/// Why the grid has the steps it has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepChoice {
    /// The scenario's `solver.steps_per_mesh_period` (or an adaptive integrator, whose grid
    /// is only the output's).
    Requested,
    /// More than the scenario asks: with the steps asked for, omega h on the highest mode
    /// (every mesh at its stiffest) would exceed [`MAX_OMEGA_H`].
    Stability {
        requested: u64,
        highest_mode_hz: f64,
    },
}

/// Active-set iterations of the per-pair static solve: each changes at least one pair of at
/// most 4 per mesh, and in practice it settles in 2-3; the cap stops a cycling set.
const STATIC_ACTIVE_SET_ITERATIONS: usize = 64;

impl Model {
    #[inline]
    pub fn dof(gear: usize, dof: Dof) -> usize {
        dof_index(gear, dof)
    }

    /// Dense K_struct + sum_s k_s G_s^T G_s, and the matching damping (mesh damping included).
    pub fn dense_linearised(
        &self,
        mut mesh_k: impl FnMut(&MeshModel) -> f64,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.n_dof;
        let mut k = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(n, n);
        let st = &self.structure;
        for i in 0..n {
            k[(i, i)] += st.diag_k[i];
            c[(i, i)] += st.diag_c[i];
        }
        for &(i, j, kij, cij) in &st.pairs {
            k[(i, j)] += kij;
            k[(j, i)] += kij;
            c[(i, j)] += cij;
            c[(j, i)] += cij;
        }
        for m in &self.meshes {
            let km = mesh_k(m);
            let m = &m.common;
            let rows = m.rows();
            let axial = m.axial_rows().unwrap_or_default();
            for block in [&rows, &axial] {
                for &(da, ca) in block.iter() {
                    for &(db, cb) in block.iter() {
                        let g = ca * cb;
                        k[(da, db)] += km * g;
                        c[(da, db)] += m.damping_ns_m * g;
                    }
                }
            }
        }
        (k, c)
    }

    /// Static solution with no rigid component (MODEL.md section 3). Meshes with the
    /// rectangular wave enter with their mean stiffness: (K + sum k G^T G + alpha r r^T) q =
    /// f_ext + sum k b G^T; the r r^T term pins the free rigid rotation (K r = 0, r . f = 0, so
    /// the solution is the minimum-norm one). Per-pair meshes enter with their force law at
    /// t = 0 (CONTACT.md section 4): the pairs that touch are found by iterating the active set
    /// from all pairs touching, each solve exact for its set (the force is piecewise linear).
    pub fn static_solution(&self) -> Result<Vec<f64>, ModelError> {
        self.static_solution_for(StaticLoad::Mean)
    }

    /// The start state: the static solution, refused if errors leave a loaded mesh open at
    /// rest (the linear solve takes every mesh in contact, so its answer would be false).
    pub fn static_start(&self) -> Result<Vec<f64>, ModelError> {
        let q = self.static_solution()?;
        let forces = self.static_mesh_forces_n(StaticLoad::Mean, &q);
        for (m, f) in self.meshes.iter().zip(forces) {
            let nominal_n = m.common.static_force_n;
            if nominal_n > 0.0 && f <= 0.0 {
                return Err(ModelError::OpenAtRest {
                    mesh: m.common.id.clone(),
                    force_n: f,
                    nominal_n,
                });
            }
        }
        Ok(q)
    }

    /// The static solution as `load` takes the meshes (the start state, or the quasi-static
    /// state at an instant).
    pub fn static_solution_for(&self, load: StaticLoad) -> Result<Vec<f64>, ModelError> {
        let (segs, exc) = self.static_inputs(load);
        // Which springs of each per-pair mesh touch (by spring: a pair, or a slice of one):
        // all, to begin with (those an infinite deflection closes).
        let mut active = self.touching_pairs_at(load.time_s(), &segs, |_, _| f64::INFINITY);
        let mut q = self.static_solve(load, &segs, &exc, &active)?;
        let any_per_pair = self.meshes.iter().any(|m| match m.law {
            ForceLaw::PerPair(_) | ForceLaw::PerSlice(_) => true,
            ForceLaw::Wave(_) | ForceLaw::WholeMeshTable(_) => false,
        });
        if !any_per_pair {
            return Ok(q);
        }
        for _ in 0..STATIC_ACTIVE_SET_ITERATIONS {
            let next = self.touching_pairs(load.time_s(), &segs, &exc, &q);
            if next == active {
                return Ok(q);
            }
            active = next;
            q = self.static_solve(load, &segs, &exc, &active)?;
        }
        Err(ModelError::StaticActiveSet(STATIC_ACTIVE_SET_ITERATIONS))
    }

    /// The mesh forces [N] of the static state `q` (from [`Self::static_solution`]), each
    /// from its linearised law as the static solve took it: k (G q) - offset, with the pairs
    /// touching at q for a per-pair mesh.
    pub fn static_mesh_forces_n(&self, load: StaticLoad, q: &[f64]) -> Vec<f64> {
        let (segs, exc) = self.static_inputs(load);
        let active = self.touching_pairs(load.time_s(), &segs, &exc, q);
        self.meshes
            .iter()
            .enumerate()
            .map(|(s, m)| {
                let (k, offset) = self.static_terms(load, m, &segs[s], exc[s], &active[s]);
                let gq: f64 = m.common.rows().iter().map(|&(d, c)| c * q[d]).sum();
                k * gq - offset
            })
            .collect()
    }

    /// Each mesh's segment and excitation at the instant of `load`.
    fn static_inputs(&self, load: StaticLoad) -> (Vec<Segment>, Vec<(f64, f64)>) {
        let t = load.time_s();
        let segs = self.meshes.iter().map(|m| m.segment_at(t)).collect();
        let exc = self.meshes.iter().map(|m| m.excitation(t)).collect();
        (segs, exc)
    }

    /// Per mesh: stiffness and force offset of the linearised law. A whole-mesh law: k_mean
    /// and k_mean b (the start state), or its stiffness and gap at the instant; a per-pair
    /// mesh: its active pairs' terms.
    fn static_terms(
        &self,
        load: StaticLoad,
        m: &MeshModel,
        seg: &Segment,
        exc: (f64, f64),
        active: &[bool],
    ) -> (f64, f64) {
        match (&m.law, load) {
            (ForceLaw::PerPair(l) | ForceLaw::PerSlice(l), _) => {
                let exc = (exc.0 + seg.pitch_m, exc.1);
                l.static_terms(&m.common, seg, load.time_s(), exc, active)
            }
            (ForceLaw::Wave(_) | ForceLaw::WholeMeshTable(_), StaticLoad::At { t_s }) => {
                // The law's spring and gap at t, read in drive-side contact (lambda past b + g).
                let c = &m.common;
                let probe = c.half_backlash_m + seg.gap_m(t_s) + 1.0;
                let st = m.law.state(c, seg, t_s, probe, 0.0);
                let exc_m = exc.0 + seg.pitch_m;
                (st.k_n_m, st.k_n_m * (c.half_backlash_m + st.g_m - exc_m))
            }
            // The assembly offset is the excitation's constant part: it shifts the static
            // deflection (the zero-mean terms do not enter the mean-stiffness solve).
            (ForceLaw::Wave(_) | ForceLaw::WholeMeshTable(_), StaticLoad::Mean) => (
                m.k_mean_n_m(),
                m.k_mean_n_m() * (m.common.half_backlash_m - m.common.assembly_offset_m),
            ),
        }
    }

    fn static_solve(
        &self,
        load: StaticLoad,
        segs: &[Segment],
        exc: &[(f64, f64)],
        active: &[Vec<bool>],
    ) -> Result<Vec<f64>, ModelError> {
        let terms: Vec<(f64, f64)> = (0..self.meshes.len())
            .map(|s| self.static_terms(load, &self.meshes[s], &segs[s], exc[s], &active[s]))
            .collect();
        let mut index = 0;
        let (mut k, _) = self.dense_linearised(|_| {
            index += 1;
            terms[index - 1].0
        });
        let mut f = DVector::from_column_slice(&self.f_ext);
        for (m, (_, offset)) in self.meshes.iter().zip(&terms) {
            for (d, c) in m.common.rows() {
                f[d] += offset * c;
            }
        }
        let alpha = k.diagonal().max();
        let r = DVector::from_column_slice(&self.rigid_mode);
        k += alpha * &r * r.transpose();
        let q = k.cholesky().ok_or(ModelError::StaticSolve)?.solve(&f);
        if q.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::StaticNotFinite);
        }
        Ok(q.as_slice().to_vec())
    }

    /// The springs that touch at q (at instant t), per mesh (none listed for a whole-mesh law).
    fn touching_pairs(
        &self,
        t: f64,
        segs: &[Segment],
        exc: &[(f64, f64)],
        q: &[f64],
    ) -> Vec<Vec<bool>> {
        let zero = vec![0.0; q.len()];
        self.touching_pairs_at(t, segs, |s, m| {
            m.state(&segs[s], t, exc[s], q, &zero).lambda_m
        })
    }

    /// The springs of each per-pair mesh s that touch at the deflection `lambda(s, mesh)`.
    fn touching_pairs_at(
        &self,
        t: f64,
        segs: &[Segment],
        lambda: impl Fn(usize, &MeshModel) -> f64,
    ) -> Vec<Vec<bool>> {
        self.meshes
            .iter()
            .enumerate()
            .map(|(s, m)| match &m.law {
                ForceLaw::PerPair(l) | ForceLaw::PerSlice(l) => {
                    l.touching_at(&m.common, &segs[s], t, lambda(s, m))
                }
                ForceLaw::Wave(_) | ForceLaw::WholeMeshTable(_) => Vec::new(),
            })
            .collect()
    }

    /// Euclidean component of q along the rigid rotation (0 for the static solution).
    pub fn rigid_coordinate(&self, q: &[f64]) -> f64 {
        self.rigid_mode.iter().zip(q).map(|(r, x)| r * x).sum()
    }

    /// Modal coordinate of the rigid rotation, r^T M q / r^T M r, scaled to radians of the
    /// input gear. Elastic modes are M-orthogonal to r, so only rigid motion changes it.
    pub fn rigid_modal_coordinate_rad(&self, q: &[f64]) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for ((r, m), x) in self.rigid_mode.iter().zip(&self.mass).zip(q) {
            num += r * m * x;
            den += r * m * r;
        }
        num / den * self.rigid_mode[dof_index(self.input_gear, Dof::Theta)]
    }

    /// Name of DOF i: `<gear>_<dof>`.
    pub fn dof_label(&self, i: usize) -> String {
        let (g, d) = dof_at(i);
        format!("{}_{}", self.gears[g].id, d.name())
    }

    /// Integration steps of the grid (discarded plus recorded cycles), overflow-checked.
    pub fn grid_steps(&self) -> Option<u64> {
        let s = &self.settings;
        s.discard_cycles
            .checked_add(s.record_cycles)?
            .checked_mul(self.grid.steps_per_mesh_period)
    }

    /// Grid step [s]: reference mesh period / steps per mesh period.
    pub fn grid_step_s(&self) -> f64 {
        self.reference_period_s / self.grid.steps_per_mesh_period as f64
    }

    /// Angular frequency of the highest mode of the linearised train with every mesh at its
    /// stiffest [rad/s]: what bounds an explicit integrator's step. From the dense symmetric
    /// eigenproblem of M^-1/2 K M^-1/2 up to [`modes::MAX_MODES_DOF`] DOF; beyond that, or if
    /// it does not converge, Gershgorin's bound (the largest absolute row sum), which is never
    /// below it.
    pub fn highest_mode_rad_s(&self) -> f64 {
        let n = self.n_dof;
        let (k, _) = self.dense_linearised(|m| m.law.k_max_n_m(m.common.contact_ratio));
        let s: Vec<f64> = self.mass.iter().map(|m| 1.0 / m.sqrt()).collect();
        let kt = DMatrix::from_fn(n, n, |i, j| s[i] * k[(i, j)] * s[j]);
        let gershgorin = kt
            .row_iter()
            .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let exact = (n <= modes::MAX_MODES_DOF && kt.iter().all(|x| x.is_finite()))
            .then(|| modes::highest_eigenvalue(kt))
            .flatten();
        exact
            .filter(|l| l.is_finite() && *l > 0.0)
            .unwrap_or(gershgorin)
            .sqrt()
    }

    /// Mesh frequencies of every stage [Hz], ascending by stage.
    pub fn stage_mesh_hz(&self) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = Vec::new();
        for m in self.meshes.iter().map(|m| &m.common) {
            if !out.iter().any(|(s, _)| *s == m.stage) {
                out.push((m.stage, 1.0 / m.period_s));
            }
        }
        out.sort_by_key(|(s, _)| *s);
        out
    }
}
