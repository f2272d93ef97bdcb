//! The compiled model: built once from a validated scenario, immutable, shared by every run of a
//! campaign (the MuJoCo split of model and data; the mutable data lives in the solver).

mod assemble;
pub mod mesh;
pub mod modes;
pub mod topology;

pub use assemble::compile;
pub use mesh::{MeshModel, MeshState, Segment};

use crate::scenario::{Scenario, SolverSettings};

/// DOFs per gear node, in this order.
pub const DOF_NAMES: [&str; 4] = ["x", "y", "z", "theta"];
pub const DOFS_PER_GEAR: usize = 4;

/// The structural (support + shaft) stiffness and damping, K and C, symmetric and sparse: a
/// diagonal plus the off-diagonal pairs that shafts couple. This layout is what keeps the
/// right-hand side short: one pass over the diagonal, a handful of pairs.
#[derive(Debug, Clone, Default)]
pub struct Structure {
    pub diag_k: Vec<f64>,
    pub diag_c: Vec<f64>,
    /// (i, j, K_ij, C_ij) with i < j; K_ji = K_ij.
    pub pairs: Vec<(usize, usize, f64, f64)>,
}

#[derive(Debug, Clone)]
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
}

#[derive(Debug, Clone)]
pub struct Model {
    pub scenario: Scenario,
    /// Resolved scenario text (overrides applied): the provenance stored with every output.
    pub resolved_toml: String,
    pub gears: Vec<GearInfo>,
    pub meshes: Vec<MeshModel>,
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
    pub output_torque_nm: f64,
    pub settings: SolverSettings,
}

impl Model {
    pub fn dof(gear: usize, dof: usize) -> usize {
        gear * DOFS_PER_GEAR + dof
    }

    /// Dense K_struct + sum_s k_s G_s^T G_s, and the matching damping (mesh damping included).
    pub fn dense_linearised(
        &self,
        mesh_k: impl Fn(&MeshModel) -> f64,
    ) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        let n = self.n_dof;
        let mut k = nalgebra::DMatrix::zeros(n, n);
        let mut c = nalgebra::DMatrix::zeros(n, n);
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
            for a in 0..6 {
                for b in 0..6 {
                    let g = m.coef[a] * m.coef[b];
                    k[(m.dofs[a], m.dofs[b])] += km * g;
                    c[(m.dofs[a], m.dofs[b])] += m.damping_ns_m * g;
                }
            }
        }
        (k, c)
    }

    /// Mean-stiffness static solution with no rigid component (MODEL.md section 3): solves
    /// (K + sum k G^T G + alpha r r^T) q = f_ext + sum k b G^T. The r r^T term pins the free rigid
    /// rotation; since K r = 0 and r . f = 0 the solution is the minimum-norm one.
    pub fn static_solution(&self) -> Vec<f64> {
        let (mut k, _) = self.dense_linearised(MeshModel::k_mean_n_m);
        let mut f = nalgebra::DVector::from_column_slice(&self.f_ext);
        for m in &self.meshes {
            let kb = m.k_mean_n_m() * m.half_backlash_m;
            for a in 0..6 {
                f[m.dofs[a]] += kb * m.coef[a];
            }
        }
        let alpha = k.diagonal().max();
        let r = nalgebra::DVector::from_column_slice(&self.rigid_mode);
        k += alpha * &r * r.transpose();
        let q = k
            .cholesky()
            .expect("supports and meshes make the pinned stiffness positive definite")
            .solve(&f);
        q.as_slice().to_vec()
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
        num / den * self.rigid_mode[Self::dof(self.input_gear, 3)]
    }

    /// Column names of the state, per gear: `<gear>_<dof>`.
    pub fn dof_label(&self, i: usize) -> String {
        format!(
            "{}_{}",
            self.gears[i / DOFS_PER_GEAR].id,
            DOF_NAMES[i % DOFS_PER_GEAR]
        )
    }
}
