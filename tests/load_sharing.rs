//! Load sharing between parallel branches (`geardyn::load_sharing`): the static coefficient
//! against the reference set's published static forces, exact sharing of the symmetric
//! variant, the coefficients' invariants, trains without branches, and the summary columns.

use crate::common;

use common::{TempDir, constant_stiffness, geardyn, model, s, simulate};
use geardyn::load_sharing::MeshLoadSharing;

/// Constant stiffness k_mean, no transmission error, no modification (and `extra`).
fn unexcited(name: &str, extra: &[&str]) -> geardyn::model::Model {
    let base = model(name, &[]);
    let mut sets = constant_stiffness(&base, |m| m.k_mean_n_m());
    sets.extend(s(&[
        "meshes.*.te_amplitude_m=0.0",
        "meshes.*.modification.rho_um=0.0",
    ]));
    sets.extend(s(extra));
    model(name, &sets)
}

fn lsc(r: &geardyn::metrics::RunMetrics) -> Vec<MeshLoadSharing> {
    assert_eq!(r.load_sharing.len(), 4, "two stages of two branches");
    r.load_sharing.clone()
}

#[test]
fn static_sharing_is_the_reference_sets_static_forces() {
    // PARAMETERS.md section 4: F1..F4 = 8039.5, 7726.1, 13024.0, 12516.3 N (to 0.1 N, so the
    // coefficients to about 1e-5).
    let f = [8039.5, 7726.1, 13024.0, 12516.3];
    let want = [
        2.0 * f[0] / (f[0] + f[1]),
        2.0 * f[1] / (f[0] + f[1]),
        2.0 * f[2] / (f[2] + f[3]),
        2.0 * f[3] / (f[2] + f[3]),
    ];
    // Unexcited, the static start is the equilibrium: the dynamic coefficients stay at the
    // static ones, to the round-off of 10^5 steps (1e-9, as Kv in tests/physics.rs).
    let r = simulate(&unexcited("reference", &[]));
    for (l, w) in lsc(&r).iter().zip(want) {
        let st = l.static_lsc.unwrap();
        assert!(
            (st - w).abs() < 2e-5,
            "{}: static {st}, published {w}",
            l.id
        );
        for v in [l.mean_lsc, l.max_lsc, l.min_lsc] {
            assert!((v.unwrap() - st).abs() < 1e-9, "{l:?}");
        }
        // 108 reference cycles: 107 whole windows of stage 1, 49 of stage 2 (25 per 54).
        assert!(l.windows >= 49 && l.windows_unloaded == 0, "{l:?}");
    }
}

#[test]
fn the_symmetric_variant_shares_exactly() {
    // Its branches mirror each other (psi_2 = psi_1 + pi, psi_4 = psi_3 + pi): statically 1 to
    // round-off, and dynamically too when the branches also mesh in phase (the shipped
    // variant offsets m2 by half a tooth), excited by the stiffness wave and the tip relief.
    let phases = [
        "meshes.m2.phase=0.0",
        "meshes.m4.phase=0.0",
        "meshes.m3.phase=0.0",
    ];
    let sym = model("symmetric", &s(&phases));
    let r = simulate(&sym);
    for l in lsc(&r) {
        assert!((l.static_lsc.unwrap() - 1.0).abs() < 1e-12, "{l:?}");
        for v in [l.mean_lsc, l.max_lsc, l.min_lsc] {
            assert!((v.unwrap() - 1.0).abs() < 1e-9, "{l:?}");
        }
    }
}

#[test]
fn the_branches_of_a_stage_average_to_one() {
    // The calibrated set, excited and not periodic: each stage's static and mean coefficients
    // average to 1, and so do every window's, so with two branches the largest of one and the
    // smallest of the other sum to 2 (to round-off).
    let r = simulate(&model("calibrated", &s(&["solver.record_cycles=54"])));
    let l = lsc(&r);
    for stage in [&l[0..2], &l[2..4]] {
        let (a, b) = (&stage[0], &stage[1]);
        let sum = |f: fn(&MeshLoadSharing) -> Option<f64>| f(a).unwrap() + f(b).unwrap();
        assert!((sum(|l| l.static_lsc) - 2.0).abs() < 1e-12, "{stage:?}");
        assert!((sum(|l| l.mean_lsc) - 2.0).abs() < 1e-12, "{stage:?}");
        assert!((a.max_lsc.unwrap() + b.min_lsc.unwrap() - 2.0).abs() < 1e-12);
        assert!((a.min_lsc.unwrap() + b.max_lsc.unwrap() - 2.0).abs() < 1e-12);
        assert!(a.max_lsc > a.mean_lsc && a.min_lsc < a.mean_lsc, "{a:?}");
    }
    // The lay shaft of branch A carries more: 52.8 / 47.2 statically (the layout is not
    // mirror-symmetric, MODEL.md section 5).
    assert!(
        (l[0].static_lsc.unwrap() - 1.0561).abs() < 1e-4,
        "{:?}",
        l[0]
    );
}

#[test]
fn a_train_without_branches_shares_nothing() {
    for text in [common::trains::SINGLE_PAIR, common::trains::IDLER] {
        let r = simulate(&common::model_from_str(text, &[]));
        assert!(r.load_sharing.is_empty(), "{:?}", r.load_sharing);
    }
}

#[test]
fn summary_tables_carry_the_coefficients_of_branch_meshes_only() {
    let tmp = TempDir::new("lsc-summary");
    let text = "[campaign]\nname = \"lsc\"\nbase = \"calibrated.toml\"\n\
                [set]\n\"solver.discard_cycles\" = 20\n\"solver.record_cycles\" = 10\n\
                [output]\nformats = []\n\
                [[axis]]\nname = \"rho\"\nkeys = [\"meshes.m1.modification.rho_um\"]\nvalues = [0.0, 8.0]\n";
    let file = common::write_campaign(tmp.path(), "c", text);
    let out = tmp.join("out");
    common::ok(&geardyn(
        &["campaign", "run"]
            .into_iter()
            .map(String::from)
            .chain([
                file.display().to_string(),
                "--out".into(),
                out.display().to_string(),
                "--quiet".into(),
            ])
            .collect::<Vec<_>>(),
    ));
    let t = common::summary_rows(&out);
    for stat in ["static", "mean", "max", "min"] {
        let a = t.column(&format!("m1_lsc_{stat}")).unwrap();
        let b = t.column(&format!("m2_lsc_{stat}")).unwrap();
        for i in 0..2 {
            let (x, y) = (a.f64(i).unwrap(), b.f64(i).unwrap());
            let paired = if matches!(stat, "max" | "min") {
                2.0
            } else {
                x + y
            };
            assert!(
                x > 0.5 && y > 0.5 && (paired - 2.0).abs() < 1e-12,
                "{stat}: {x} {y}"
            );
        }
    }
    // The single pair has no branches: no coefficient columns.
    let base = common::example_path("spur_pair");
    let text = format!(
        "[campaign]\nname = \"pair\"\nbase = {:?}\n[set]\n\"solver.discard_cycles\" = 5\n\"solver.record_cycles\" = 5\n\
         [output]\nformats = []\n[[axis]]\nname = \"torque\"\nkeys = [\"operating.input_torque_Nm\"]\nvalues = [100.0, 200.0]\n",
        base.display().to_string()
    );
    let file = tmp.join("pair.toml");
    std::fs::write(&file, text).unwrap();
    let out = tmp.join("pair");
    common::ok(&geardyn(&[
        "campaign".to_string(),
        "run".into(),
        file.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--quiet".into(),
    ]));
    let t = common::summary_rows(&out);
    assert!(
        !t.names.iter().any(|n| n.contains("_lsc_")),
        "{:?}",
        t.names
    );
}
