//! Physics checks of MODEL.md section 6. Every tolerance is named with the reason for its size.

use crate::common;

use common::{constant_stiffness, model, model_from_str, s, series, simulate};
use geardyn::model::modes::modes;

/// Natural frequencies of PARAMETERS.md section 12 (reference set), Hz.
const REFERENCE_HZ: [f64; 24] = [
    0.0, 491.32, 597.39, 790.16, 889.18, 1135.50, 1151.04, 1151.04, 1697.38, 1725.63, 1757.40,
    1973.22, 2265.62, 2536.46, 2603.06, 2992.23, 2998.28, 3582.26, 5342.10, 5647.49, 6340.36,
    6340.36, 7164.92, 7497.60,
];

/// PARAMETERS.md section 13 (calibrated set), Hz.
const CALIBRATED_HZ: [f64; 24] = [
    0.0, 403.3, 491.3, 493.2, 725.3, 777.9, 1065.8, 1081.6, 1133.1, 1151.0, 1151.0, 1278.0, 2149.4,
    2202.1, 2235.7, 2265.6, 2465.4, 2478.1, 5995.9, 6340.4, 6340.4, 6399.2, 7688.7, 8746.6,
];

#[test]
fn natural_frequencies_match_parameters_md() {
    // 0.1 % (the bound); the table is printed to 0.01 Hz, far finer.
    for (name, table) in [("reference", REFERENCE_HZ), ("calibrated", CALIBRATED_HZ)] {
        let m = modes(&model(name, &[])).unwrap();
        assert_eq!(m.len(), 24);
        assert!(
            m[0].frequency_hz.abs() < 1e-2,
            "{name}: rigid mode at {} Hz",
            m[0].frequency_hz
        );
        for (mode, f) in m.iter().zip(table).skip(1) {
            let rel = (mode.frequency_hz - f).abs() / f;
            assert!(
                rel < 1e-3,
                "{name} mode {}: {} Hz vs {f} Hz",
                mode.index,
                mode.frequency_hz
            );
        }
    }
}

#[test]
fn modal_damping_and_families_match_parameters_md() {
    let m = modes(&model("reference", &[])).unwrap();
    // zeta printed to 4 decimals; allow one unit in the last place plus rounding.
    let zeta = [(2, 0.0200), (3, 0.0070), (4, 0.0135), (24, 0.0967)];
    for (i, z) in zeta {
        let got = m[i - 1].damping_ratio.unwrap();
        assert!((got - z).abs() < 1.5e-4, "mode {i}: zeta {got} vs {z}");
    }
    assert_eq!(m[1].family, geardyn::model::DofFamily::Axial);
    assert_eq!(m[2].family, geardyn::model::DofFamily::Torsional);
    assert_eq!(m[3].family, geardyn::model::DofFamily::Lateral);
}

#[test]
fn static_solution_matches_parameters_md() {
    // Section 12 prints micrometres to 3 decimals: 1.5e-3 um is half a printed unit plus margin.
    let expected_um = [
        (-0.589, -0.214),
        (4.843, 0.089),
        (-11.680, -8.620),
        (-8.423, -10.438),
        (1.392, -18.733),
        (14.457, 37.916),
    ];
    let m = model("reference", &[]);
    let q = m.static_solution().unwrap();
    for (g, (x, y)) in expected_um.iter().enumerate() {
        assert!(
            (q[4 * g] * 1e6 - x).abs() < 1.5e-3,
            "g{} x = {} um",
            g + 1,
            q[4 * g] * 1e6
        );
        assert!(
            (q[4 * g + 1] * 1e6 - y).abs() < 1.5e-3,
            "g{} y = {} um",
            g + 1,
            q[4 * g + 1] * 1e6
        );
    }
    assert!(
        m.rigid_coordinate(&q).abs() < 1e-12,
        "static solution has a rigid component"
    );
    // Mesh deflections lambda - b of section 12 [um].
    for (mesh, d) in m.meshes.iter().zip([13.022, 12.515, 15.462, 14.860]) {
        let lambda: f64 = (0..6)
            .map(|a| mesh.common.coef[a] * q[mesh.common.dofs[a]])
            .sum();
        assert!(
            ((lambda - mesh.common.half_backlash_m) * 1e6 - d).abs() < 1.5e-3,
            "{}: {}",
            mesh.common.id,
            lambda
        );
    }
}

/// Constant stiffness k_mean, no transmission error, no modification.
fn unexcited(name: &str) -> geardyn::model::Model {
    let base = model(name, &[]);
    let mut sets = constant_stiffness(&base, |m| m.k_mean_n_m());
    sets.extend(s(&[
        "meshes.*.te_amplitude_m=0.0",
        "meshes.*.modification.rho_um=0.0",
    ]));
    model(name, &sets)
}

#[test]
fn symmetric_variant_shares_load_exactly_without_excitation() {
    // The static start is the exact equilibrium of an unexcited train, so Kv stays 1 to
    // rounding; 1e-9 leaves room for the static solve and 10^5 steps of round-off.
    let r = simulate(&unexcited("symmetric"));
    for m in &r.meshes {
        assert!(
            (m.peak_kv - 1.0).abs() < 1e-9 && (m.min_kv - 1.0).abs() < 1e-9,
            "{}: {:?}",
            m.id,
            m
        );
    }
}

#[test]
fn reference_without_excitation_keeps_static_load_sharing() {
    let r = simulate(&unexcited("reference"));
    let kv: Vec<f64> = r.meshes.iter().map(|m| m.mean_kv).collect();
    // Gear 1 and gear 6 torque balance: Kv1 + Kv2 = 2 and Kv3 + Kv4 = 2 (to rounding).
    assert!((kv[0] + kv[1] - 2.0).abs() < 1e-9, "{kv:?}");
    assert!((kv[2] + kv[3] - 2.0).abs() < 1e-9, "{kv:?}");
    // PARAMETERS.md section 4: F1..F4 = 8039.5, 7726.1, 13024.0, 12516.3 N (printed to 0.1 N).
    for (m, f) in r.meshes.iter().zip([8039.5, 7726.1, 13024.0, 12516.3]) {
        assert!(
            (m.mean_force_n - f).abs() < 0.1,
            "{}: {} N",
            m.id,
            m.mean_force_n
        );
        assert!(m.peak_kv - m.min_kv < 1e-9, "{}: not constant", m.id);
    }
}

#[test]
fn rigid_rotation_does_not_drift() {
    // The balanced output torque puts no force on the free rotation, so its modal coordinate
    // (momentum-weighted, in radians of the input gear) keeps its start value. Elastic twists
    // are ~1e-3 rad; 1e-9 rad after 508 cycles is round-off.
    let r = simulate(&model("reference", &[]));
    assert!(
        r.rigid_mode_drift_rad.abs() < 1e-9,
        "rigid drift {} rad",
        r.rigid_mode_drift_rad
    );
}

#[test]
fn peak_kv_converges_under_step_halving() {
    // MODEL.md section 4: with breakpoint splitting, N = 100 steps per stage-1 mesh period gives
    // peak Kv to ~0.03 %; the bound is 0.1 % between N and 2N.
    for rho in ["0.0", "9.0"] {
        let set = format!("meshes.*.modification.rho_um={rho}");
        let a = simulate(&model("reference", std::slice::from_ref(&set)));
        let b = simulate(&model(
            "reference",
            &[set, "solver.steps_per_mesh_period=200".into()],
        ));
        for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
            let rel = (ma.peak_kv - mb.peak_kv).abs() / mb.peak_kv;
            assert!(
                rel < 1e-3,
                "rho {rho} {}: N {} vs 2N {} ({rel:e})",
                ma.id,
                ma.peak_kv,
                mb.peak_kv
            );
        }
    }
}

fn max_kv_difference(name: &str, sets: &[&str], mesh: &str) -> f64 {
    common::max_kv_difference(&|sets| model(name, sets), sets, mesh)
}

#[test]
fn rk4_and_dormand_prince_agree() {
    // Two independent integrators on the same breakpoint grid, compared on every recorded Kv
    // sample. Without separation the solution is smooth between breakpoints and MODEL.md
    // expects ~1e-3: bound 1e-3.
    let window = [
        "solver.discard_cycles=200",
        "solver.record_cycles=27",
        "meshes.*.modification.rho_um=6.0",
    ];
    for mesh in ["m1", "m3"] {
        let d = max_kv_difference("calibrated", &window, mesh);
        assert!(d < 1e-3, "calibrated {mesh}: max |Kv_rk4 - Kv_dp5| = {d}");
    }
    // With tooth separation (reference, rho = 0: 9 % free flight and impacts), RK4 locates the
    // contact changes inside its steps; measured 2.0e-3 (m1) and 7e-4 (m2) away from the
    // changes themselves (9.7e-3 before event location). Bound 5e-3.
    let window = ["solver.discard_cycles=200", "solver.record_cycles=27"];
    for mesh in ["m1", "m2"] {
        let d = max_kv_difference("reference", &window, mesh);
        assert!(d < 5e-3, "reference {mesh}: max |Kv_rk4 - Kv_dp5| = {d}");
    }
}

#[test]
fn low_speed_peak_is_the_stiffness_jump() {
    // Quasi-static at 200 rpm (mesh frequency 90 Hz, far below the first elastic mode), no TE,
    // no modification: just after the single -> double jump the deflection is still the
    // single-contact one, so F jumps by k_double / k_single = 1.75 and relaxes. The split is
    // statically indeterminate, so each jump also shifts load between the two paths (and the
    // paths share 51/49 %): 6 % covers that; at full speed the same train peaks at 3.1.
    let sets = s(&[
        "operating.input_speed_rpm=200.0",
        "meshes.*.te_amplitude_m=0.0",
        "meshes.*.modification.rho_um=0.0",
        "solver.steps_per_mesh_period=5500",
        "solver.discard_cycles=10",
        "solver.record_cycles=4",
    ]);
    let m = model("reference", &sets);
    let ratio = common::wave(&m.meshes[0]).k_double_n_m / common::wave(&m.meshes[0]).k_single_n_m;
    let r = simulate(&m);
    for mesh in &r.meshes {
        assert!(
            (mesh.peak_kv / ratio - 1.0).abs() < 0.06,
            "{}: peak {} vs {ratio}",
            mesh.id,
            mesh.peak_kv
        );
    }
}

/// Amplitude of the first harmonic of `x` over its (integer number of) periods of `per` samples.
fn harmonic_amplitude(x: &[f64], per: usize) -> f64 {
    let n = x.len() / per * per;
    let w = std::f64::consts::TAU / per as f64;
    let (mut a, mut b) = (0.0, 0.0);
    for (i, v) in x[..n].iter().enumerate() {
        a += v * (w * i as f64).cos();
        b += v * (w * i as f64).sin();
    }
    2.0 * (a * a + b * b).sqrt() / n as f64
}

#[test]
fn linear_single_pair_matches_closed_form() {
    // Constant stiffness, harmonic TE: m_e d'' + c d' + k d = m_e A w^2 sin(w t), so the dynamic
    // force has amplitude m_e A w^2 |k + i c w| / |k - m_e w^2 + i c w|.
    let m = model_from_str(common::trains::SINGLE_PAIR, &[]);
    let mesh = &m.meshes[0];
    let (i1, i2) = (m.mass[3], m.mass[7]);
    let (r1, r2) = (m.gears[0].base_radius_m, m.gears[1].base_radius_m);
    let me = i1 * i2 / (i1 * r2 * r2 + i2 * r1 * r1);
    let (k, c, a) = (
        common::wave(mesh).k_single_n_m,
        mesh.common.damping_ns_m,
        mesh.common.te_amplitude_m,
    );
    let w = std::f64::consts::TAU / mesh.common.period_s;
    let num = me * a * w * w * (k * k + (c * w).powi(2)).sqrt();
    let den = ((k - me * w * w).powi(2) + (c * w).powi(2)).sqrt();
    let expected = num / den;
    let force = series(&m, "m1_force");
    let got = harmonic_amplitude(&force, m.settings.steps_per_mesh_period as usize);
    // RK4 at 100 steps per period with w_n / w = 2.2 errs ~1e-4; the lateral DOFs (mass 1e6 kg)
    // couple at ~1e-6. 5e-4 relative.
    assert!(
        (got / expected - 1.0).abs() < 5e-4,
        "amplitude {got} N vs closed form {expected} N"
    );
    // Contact is never lost, so the mean force is the static one, T / rb1.
    let mean = force.iter().sum::<f64>() / force.len() as f64;
    assert!((mean / mesh.common.static_force_n - 1.0).abs() < 1e-6);
}

#[test]
fn constant_gap_makes_static_transmission_error_flat() {
    // MODEL.md section 6: a step gap g0 = F (1/k_s - 1/k_d) over the whole double-contact zone
    // makes the static deflection the same in both zones, so Kv -> 1 at full speed.
    let base = model_from_str(common::trains::SINGLE_PAIR, &[]);
    let (ks, kd) = (4.05e8, 7.09e8);
    let f = base.meshes[0].common.static_force_n;
    let g0_um = f * (1.0 / ks - 1.0 / kd) * 1e6;
    let sets = vec![
        format!("meshes.m1.k_single_N_m={ks:e}"),
        format!("meshes.m1.k_double_N_m={kd:e}"),
        "meshes.m1.te_amplitude_m=0.0".into(),
        format!("meshes.m1.modification.rho_um={g0_um:e}"),
        "meshes.m1.modification.shape=\"step\"".into(),
    ];
    let r = simulate(&model_from_str(common::trains::SINGLE_PAIR, &sets));
    let m = &r.meshes[0];
    // The transient from the mean-stiffness start decays by e^-60 in the 100 discarded cycles;
    // 1e-6 is round-off of the jump cancellation k_d (F/k_s - g0) = F.
    assert!(
        (m.peak_kv - 1.0).abs() < 1e-6 && (m.min_kv - 1.0).abs() < 1e-6,
        "{m:?}"
    );
    // Control: the same pair without the gap is strongly excited.
    let mut plain = sets.clone();
    plain[3] = "meshes.m1.modification.rho_um=0.0".into();
    let r = simulate(&model_from_str(common::trains::SINGLE_PAIR, &plain));
    assert!(r.meshes[0].peak_kv > 1.2, "{:?}", r.meshes[0]);
}

/// Total energy of an undamped train under constant load: kinetic + elastic - work potential.
fn energy(m: &geardyn::model::Model, k: &nalgebra::DMatrix<f64>, q: &[f64], v: &[f64]) -> f64 {
    let n = m.n_dof;
    let qv = nalgebra::DVector::from_column_slice(q);
    let kin: f64 = (0..n).map(|i| 0.5 * m.mass[i] * v[i] * v[i]).sum();
    let pot = 0.5 * qv.dot(&(k * &qv));
    let work: f64 = m.f_ext.iter().zip(q).map(|(f, x)| f * x).sum();
    kin + pot - work
}

fn energy_error(steps: u32) -> (f64, f64) {
    // Undamped, constant stiffness, zero backlash (a linear force law on both flanks), no TE;
    // released from rest under the full torque, so it swings about the static state.
    let base = model("reference", &[]);
    let mut sets = constant_stiffness(&base, |m| m.k_mean_n_m());
    sets.extend(s(&[
        "meshes.*.te_amplitude_m=0.0",
        "meshes.*.damping_Ns_m=0.0",
        "meshes.*.half_backlash_m=0.0",
        "gears.*.support.cx_Ns_m=0.0",
        "gears.*.support.cy_Ns_m=0.0",
        "gears.*.support.cz_Ns_m=0.0",
        "shafts.*.ct_Nms_rad=0.0",
        "shafts.*.cb_Ns_m=0.0",
        "shafts.*.cte_Ns_m=0.0",
        "solver.start=\"rest\"",
        "solver.discard_cycles=0",
        "solver.record_cycles=50",
    ]));
    sets.push(format!("solver.steps_per_mesh_period={steps}"));
    let m = model("reference", &sets);
    let (k, _) = m.dense_linearised(|mesh| common::wave(mesh).k_single_n_m);
    let (mut e0, mut worst, mut scale) = (None, 0.0f64, 0.0f64);
    geardyn::solver::Simulation::new(&m)
        .unwrap()
        .run(&mut |smp: &geardyn::sample::Sample| {
            let e = energy(&m, &k, smp.q, smp.v);
            let kin: f64 = (0..m.n_dof)
                .map(|i| 0.5 * m.mass[i] * smp.v[i] * smp.v[i])
                .sum();
            let e0 = *e0.get_or_insert(e);
            worst = worst.max((e - e0).abs());
            scale = scale.max(kin);
            Ok::<(), std::convert::Infallible>(())
        })
        .unwrap();
    (worst, scale)
}

#[test]
fn energy_is_conserved_without_damping() {
    let (err, scale) = energy_error(100);
    let (err2, _) = energy_error(200);
    // RK4 loses energy as O(h^4) over a fixed time: 1e-4 of the peak kinetic energy at N = 100
    // (the stiffest mode, 7.5 kHz, is resolved by ~33 steps), and halving h cuts it 10x-40x.
    assert!(err / scale < 1e-4, "energy error {err} J of {scale} J");
    let ratio = err / err2;
    assert!(
        (10.0..40.0).contains(&ratio),
        "error ratio under step halving {ratio} (h^4 gives 16, h^5 32)"
    );
}

#[test]
fn an_idler_passes_the_load_through() {
    // Constant stiffness and no excitation: both meshes carry the input force F = T / rb1
    // exactly (the idler's torque balance), so Kv = 1 on both to rounding (1e-9, as for the
    // symmetric Dong variant), and the output torque is T z3 / z1.
    let base = model_from_str(common::trains::IDLER, &[]);
    let mut sets = constant_stiffness(&base, |m| m.k_mean_n_m());
    sets.push("meshes.*.te_amplitude_m=0.0".into());
    let m = model_from_str(common::trains::IDLER, &sets);
    assert!((m.output_torque_nm - 100.0 * 40.0 / 20.0).abs() < 1e-9);
    assert_eq!(
        m.meshes.iter().map(|x| x.common.stage).collect::<Vec<_>>(),
        [1, 2]
    );
    let r = simulate(&m);
    for mesh in &r.meshes {
        assert!(
            (mesh.peak_kv - 1.0).abs() < 1e-9 && (mesh.min_kv - 1.0).abs() < 1e-9,
            "{mesh:?}"
        );
    }
    let f = modes(&m).unwrap();
    assert_eq!(f.len(), 12);
    assert!(f[0].frequency_hz.abs() < 1e-2, "one free rigid rotation");
    // With the rectangular waves the idler train runs and separates nowhere at this load.
    let r = simulate(&base);
    assert!(
        r.meshes
            .iter()
            .all(|x| x.peak_kv > 1.0 && x.separation_fraction == 0.0),
        "{r:?}"
    );
}
