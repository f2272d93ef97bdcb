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
#[inline]
pub fn rhs(model: &Model, segs: &[Segment], t: f64, exc: &[(f64, f64)], y: &[f64], dy: &mut [f64]) {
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
    for &(i, j, k, c) in &st.pairs {
        acc[i] -= k * q[j] + c * v[j];
        acc[j] -= k * q[i] + c * v[i];
    }
    for (s, m) in model.meshes.iter().enumerate() {
        let st = m.state(&segs[s], t, exc[s], q, v);
        m.scatter_force(st.force_n, acc);
    }
    for (a, im) in acc.iter_mut().zip(&model.inv_mass) {
        *a *= im;
    }
}

/// Mesh states at (t, y): for output and metrics.
pub fn mesh_states(
    model: &Model,
    segs: &[Segment],
    t: f64,
    exc: &[(f64, f64)],
    y: &[f64],
    out: &mut [MeshState],
) {
    let (q, v) = y.split_at(model.n_dof);
    for (s, m) in model.meshes.iter().enumerate() {
        out[s] = m.state(&segs[s], t, exc[s], q, v);
    }
}
