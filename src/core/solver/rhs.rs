//! The right-hand side of M q'' + C q' + K q = F_ext - sum_s F_s G_s^T (MODEL.md section 3), as
//! a first-order system y = [q, v]. Allocation-free: the caller owns every buffer.

use crate::model::{MeshModel, MeshState, Model, Segment};

/// Excitation (lambda offset and rate) of every mesh at one time, computed once per distinct
/// stage time and shared by the right-hand side and the output.
pub fn excitations(meshes: &[MeshModel], t: f64, out: &mut [(f64, f64)]) {
    for (m, e) in meshes.iter().zip(out.iter_mut()) {
        *e = m.excitation(t);
    }
}

/// dy = f(t, y) with the segments `segs` held fixed. Returns nothing; counts nothing.
#[inline(always)]
pub fn rhs(model: &Model, segs: &[Segment], t: f64, exc: &[(f64, f64)], y: &[f64], dy: &mut [f64]) {
    let (q, v) = y.split_at(model.n_dof);
    let acc = structure(model, y, dy);
    if model.general_meshes == 0 {
        // A spur train without sliced laws: no branch on each mesh's flank, no sliced law.
        for (s, m) in model.meshes.iter().enumerate() {
            let st = m.spur_state(&segs[s], t, exc[s], q, v);
            m.common.scatter_force(st.force_n, acc);
        }
    } else {
        helical_mesh_forces(model, segs, t, exc, (q, v), acc);
    }
    scale_by_inverse_mass(model, acc);
}

/// The meshes' forces of a train with a helical or sliced mesh, into `acc`. Out of line:
/// inlined, its loop changed how the spur loop beside it compiled (6 % more instructions on a
/// spur run).
#[inline(never)]
fn helical_mesh_forces(
    model: &Model,
    segs: &[Segment],
    t: f64,
    exc: &[(f64, f64)],
    (q, v): (&[f64], &[f64]),
    acc: &mut [f64],
) {
    for (s, m) in model.meshes.iter().enumerate() {
        let (st, axial_n) = m.helical_state(&segs[s], t, exc[s], q, v);
        m.scatter(st.force_n, axial_n, acc);
    }
}

/// dy at a state whose mesh states are known already: the start of a step, where the solver has
/// them from the contact check of the step before. The same forces as [`rhs`] would compute,
/// bit for bit, one mesh-state evaluation per step fewer. A spur train's only: the states do
/// not carry a helical mesh's axial force (the caller takes [`rhs`] for a helical train).
#[inline(always)]
pub fn rhs_at_states(model: &Model, states: &[MeshState], y: &[f64], dy: &mut [f64]) {
    let acc = structure(model, y, dy);
    for (m, st) in model.meshes.iter().zip(states) {
        m.common.scatter_force(st.force_n, acc);
    }
    scale_by_inverse_mass(model, acc);
}

/// dq = v, and the supports' and shafts' forces plus the external ones into the accelerations
/// (returned, still to be divided by the masses).
#[inline(always)]
fn structure<'a>(model: &Model, y: &[f64], dy: &'a mut [f64]) -> &'a mut [f64] {
    let n = model.n_dof;
    let (q, v) = y.split_at(n);
    let (dq, acc) = dy.split_at_mut(n);
    dq.copy_from_slice(v);
    let st = &model.structure;
    // Zipped, so the compiler sees equal lengths and drops the bounds checks.
    for ((((a, f), (k, c)), q), v) in acc
        .iter_mut()
        .zip(&model.f_ext)
        .zip(st.diag_k.iter().zip(&st.diag_c))
        .zip(q)
        .zip(v)
    {
        *a = f - k * q - c * v;
    }
    // All three cut to n, so once q[i] and q[j] are in bounds the compiler drops the checks
    // on v and acc (two checks per pair instead of six).
    let (v, acc) = (&v[..n], &mut acc[..n]);
    for &(i, j, k, c) in &st.pairs {
        let (qi, qj) = (q[i], q[j]);
        acc[i] -= k * qj + c * v[j];
        acc[j] -= k * qi + c * v[i];
    }
    acc
}

#[inline(always)]
fn scale_by_inverse_mass(model: &Model, acc: &mut [f64]) {
    for (a, im) in acc.iter_mut().zip(&model.inv_mass) {
        *a *= im;
    }
}

/// Mesh states at (t, y): for output and metrics.
#[inline(always)]
pub fn mesh_states(
    model: &Model,
    segs: &[Segment],
    t: f64,
    exc: &[(f64, f64)],
    y: &[f64],
    out: &mut [MeshState],
) {
    let (q, v) = y.split_at(model.n_dof);
    if model.general_meshes == 0 {
        for (s, m) in model.meshes.iter().enumerate() {
            out[s] = m.spur_state(&segs[s], t, exc[s], q, v);
        }
    } else {
        for (s, m) in model.meshes.iter().enumerate() {
            out[s] = m.state(&segs[s], t, exc[s], q, v);
        }
    }
}
