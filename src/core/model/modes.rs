//! Linearised natural frequencies (mean mesh stiffness, no backlash) with their DOF family and
//! damping ratio: `geardyn modes`.

use super::{Dof, DofFamily, MeshModel, Model, ModelError, dof_at};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Largest model `modes` analyses: dense eigen-decompositions of n and 2n DOF (1024 DOF take a
/// few seconds; a real gearbox has well under 200).
pub const MAX_MODES_DOF: usize = 1024;
/// Eigen-solver iterations before giving up (QR sweeps converge in a few dozen per eigenvalue;
/// NaN or absurd scales never do).
const MAX_EIGEN_ITERATIONS: usize = 100_000;
/// Relative convergence threshold of the eigen-solvers (near machine precision).
const EIGEN_EPS: f64 = 1e-14;
/// The rigid pair's eigenvalues sit at 0 up to the solver's round-off of the largest one: below
/// this fraction of the largest |s| an eigenvalue is the rigid mode (the lowest elastic mode of
/// a gear train is far above 1e-6 of its highest).
const RIGID_EIGENVALUE: f64 = 1e-6;
/// Meshes are listed with a mode only if they hold at least this share of its strain energy.
const MESH_LISTED: f64 = 1e-3;
/// A gear is listed with a mode when it holds this share of the mode's kinetic energy.
const GEAR_SHARE: f64 = 0.1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    pub index: usize,
    pub frequency_hz: f64,
    /// The largest kinetic-energy share.
    pub family: DofFamily,
    pub torsional_fraction: f64,
    pub lateral_fraction: f64,
    pub axial_fraction: f64,
    /// Gears holding at least 10 % of the mode's kinetic energy, largest first.
    pub gears: Vec<String>,
    /// From the complex eigenvalues of the damped linear system; None for the rigid mode.
    pub damping_ratio: Option<f64>,
    /// Share of the mode's strain energy stored in the mesh springs (the rest is in supports
    /// and shafts): the mesh stiffness variation excites a mode in proportion to it.
    pub mesh_strain_fraction: f64,
    /// Meshes holding at least 10 % of the mode's mesh strain energy, largest first.
    pub meshes: Vec<String>,
}

/// The largest eigenvalue of a symmetric matrix, if the solver converges.
pub(super) fn highest_eigenvalue(a: DMatrix<f64>) -> Option<f64> {
    nalgebra::SymmetricEigen::try_new(a, EIGEN_EPS, MAX_EIGEN_ITERATIONS).map(|e| {
        e.eigenvalues
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    })
}

pub fn modes(model: &Model) -> Result<Vec<Mode>, ModelError> {
    let n = model.n_dof;
    if n > MAX_MODES_DOF {
        return Err(ModelError::TooLargeForModes {
            n_dof: n,
            max: MAX_MODES_DOF,
        });
    }
    let (k, c) = model.dense_linearised(MeshModel::k_mean_n_m);
    let m_inv_sqrt: Vec<f64> = model.mass.iter().map(|m| 1.0 / m.sqrt()).collect();
    let kt = DMatrix::from_fn(n, n, |i, j| m_inv_sqrt[i] * k[(i, j)] * m_inv_sqrt[j]);
    if kt.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::Eigen(0));
    }
    let eig = nalgebra::SymmetricEigen::try_new(kt, EIGEN_EPS, MAX_EIGEN_ITERATIONS)
        .ok_or(ModelError::Eigen(MAX_EIGEN_ITERATIONS))?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let zetas = damping_ratios(model, &k, &c)?;

    Ok(order
        .iter()
        .enumerate()
        .map(|(rank, &e)| {
            let omega_sq = eig.eigenvalues[e].max(0.0);
            // Mass-normalised coordinates: phi_i^2 is DOF i's share of kinetic energy.
            let phi: Vec<f64> = eig.eigenvectors.column(e).iter().copied().collect();
            let (family, [t, l, a]) = family_shares(&phi);
            // Physical shape x = M^-1/2 phi; strain energy x^T K x = omega^2 (phi normalised).
            let x: Vec<f64> = phi.iter().zip(&m_inv_sqrt).map(|(p, m)| p * m).collect();
            let (mesh_strain_fraction, meshes) = mesh_strain(model, &x, omega_sq);
            Mode {
                mesh_strain_fraction,
                meshes,
                index: rank + 1,
                frequency_hz: omega_sq.sqrt() / std::f64::consts::TAU,
                family,
                torsional_fraction: t,
                lateral_fraction: l,
                axial_fraction: a,
                gears: gears_of(model, &phi),
                damping_ratio: if rank == 0 {
                    None
                } else {
                    zetas.get(rank - 1).copied()
                },
            }
        })
        .collect())
}

/// A mass-normalised mode shape's kinetic-energy shares (torsional, lateral, axial), and the
/// family of the largest.
fn family_shares(phi: &[f64]) -> (DofFamily, [f64; 3]) {
    let share = |family: DofFamily| -> f64 {
        (0..phi.len())
            .filter(|&i| dof_at(i).1.family() == family)
            .map(|i| phi[i] * phi[i])
            .sum()
    };
    let (t, l, a) = (
        share(DofFamily::Torsional),
        share(DofFamily::Lateral),
        share(DofFamily::Axial),
    );
    let family = if t >= l && t >= a {
        DofFamily::Torsional
    } else if l >= a {
        DofFamily::Lateral
    } else {
        DofFamily::Axial
    };
    (family, [t, l, a])
}

/// The gears holding at least [`GEAR_SHARE`] of the mode's kinetic energy, largest first.
fn gears_of(model: &Model, phi: &[f64]) -> Vec<String> {
    let mut per_gear: Vec<(usize, f64)> = (0..model.gears.len())
        .map(|g| {
            let energy = Dof::ALL
                .iter()
                .map(|&d| phi[super::dof_index(g, d)].powi(2))
                .sum();
            (g, energy)
        })
        .collect();
    per_gear.sort_by(|a, b| b.1.total_cmp(&a.1));
    per_gear
        .iter()
        .filter(|(_, s)| *s >= GEAR_SHARE)
        .map(|(g, _)| model.gears[*g].id.clone())
        .collect()
}

/// The share of the mode's strain energy (omega^2 for a mass-normalised shape) in the mesh
/// springs, and the meshes holding at least [`GEAR_SHARE`] of it, largest first; none for a
/// mode the meshes barely deform (its split would be round-off).
fn mesh_strain(model: &Model, x: &[f64], strain: f64) -> (f64, Vec<String>) {
    let mesh_energy: Vec<f64> = model
        .meshes
        .iter()
        .map(|m| {
            let c = &m.common;
            let deformation = |rows: &[(usize, f64)]| -> f64 {
                let delta: f64 = rows.iter().map(|&(d, g)| g * x[d]).sum();
                delta * delta
            };
            // A double-helical mesh's halves add their axial deformation on its own.
            let axial = c.axial_rows().map_or(0.0, |r| deformation(&r));
            m.k_mean_n_m() * (deformation(&c.rows()) + axial)
        })
        .collect();
    let in_meshes: f64 = mesh_energy.iter().sum();
    let fraction = if strain > 0.0 {
        in_meshes / strain
    } else {
        0.0
    };
    let mut per_mesh: Vec<(usize, f64)> = mesh_energy
        .iter()
        .map(|&e| if in_meshes > 0.0 { e / in_meshes } else { 0.0 })
        .enumerate()
        .collect();
    per_mesh.sort_by(|a, b| b.1.total_cmp(&a.1));
    let meshes = per_mesh
        .iter()
        .filter(|(_, s)| *s >= GEAR_SHARE && fraction >= MESH_LISTED)
        .map(|(m, _)| model.meshes[*m].common.id.clone())
        .collect();
    (fraction, meshes)
}

/// zeta = -Re(s)/|s| of the oscillatory eigenvalues of the first-order system, in ascending |s|
/// (the rigid pair at s = 0 excluded). Lightly damped modes keep the order of the undamped ones.
fn damping_ratios(
    model: &Model,
    k: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<Vec<f64>, ModelError> {
    let n = model.n_dof;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -k[(i, j)] * model.inv_mass[i];
            a[(n + i, n + j)] = -c[(i, j)] * model.inv_mass[i];
        }
    }
    let all = nalgebra::linalg::Schur::try_new(a, EIGEN_EPS, MAX_EIGEN_ITERATIONS)
        .ok_or(ModelError::Eigen(MAX_EIGEN_ITERATIONS))?
        .complex_eigenvalues();
    let scale = all.iter().map(|s| s.norm()).fold(0.0, f64::max);
    // The rigid pair sits at s = 0 up to rounding: drop it by size, not by sign.
    let mut s: Vec<_> = all
        .iter()
        .filter(|s| s.im > 0.0 && s.norm() > RIGID_EIGENVALUE * scale)
        .copied()
        .collect();
    s.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    Ok(s.iter().map(|s| -s.re / s.norm()).collect())
}
