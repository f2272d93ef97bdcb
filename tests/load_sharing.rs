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

/// The symmetric variant, nearly torsional only: supports and shaft bending at `k` N/m (a
/// scenario takes at most 1e13), so rotations deflect and translations only by k_mesh / k.
fn torsional_symmetric(k: f64, extra: &[&str]) -> geardyn::model::Model {
    let mut sets = vec![
        format!("gears.*.support.kx_N_m={k:e}"),
        format!("gears.*.support.ky_N_m={k:e}"),
        format!("shafts.*.kb_N_m={k:e}"),
    ];
    sets.extend(s(extra));
    model("symmetric", &sets)
}

#[test]
fn a_clocking_error_winds_the_loop_up_as_the_closed_form_says() {
    // Branch A is mesh 1 (k1), the lay shaft s23 in torsion (kt) and mesh 3 (k3) in series;
    // branch B its mirror. Gear 3 clocked by delta on s23 lengthens loop A by r3 delta at
    // mesh 3. Statically (rigid supports, mean stiffness) gear 2 passes F1 r2 through the
    // shaft to gear 3, so F3 = F1 r2 / r3, and branch A's compliance seen at mesh 1 is
    //     C = r3 / (r2 k1) + r2 r3 / kt + r2 / (r3 k3)    [m/N],
    // giving F1 C = Phi + r3 delta and F2 C = Phi (Phi the loop windup, the same for both);
    // with F1 + F2 = T1 / r1 (gear 1's balance),
    //     LSC_1 = 2 F1 r1 / T1 = 1 + r3 delta r1 / (C T1).
    // Supports of 1e13 N/m against meshes of 4e8 leave a compliance that moves LSC - 1 by
    // 2.5e-5 of itself; it goes as 1/k, so the rigid limit is extrapolated from k and k / 2
    // (Richardson: 2 L(k) - L(k/2), left with O(1/k^2)) and meets the closed form to 1e-6.
    let delta = 2e-4;
    let clocked = format!("shafts.s23.clocking_error_rad={delta}");
    let sets = geardyn::load_sharing::branch_sets(&[1, 1, 2, 2]);
    let lsc_at = |k: f64, extra: &[&str]| {
        geardyn::load_sharing::static_lsc(&torsional_symmetric(k, extra), &sets)
    };
    let m = torsional_symmetric(1e13, &[&clocked]);
    let r = |g: usize| m.gears[g].base_radius_m;
    let (k1, k3) = (m.meshes[0].k_mean_n_m(), m.meshes[2].k_mean_n_m());
    let sc = geardyn::scenario::load(&common::scenario_path("symmetric"), &[]).unwrap();
    let kt = sc.scenario().shafts["s23"].kt_Nm_rad;
    let t1 = sc.scenario().operating.input_torque_Nm;
    let c = r(2) / (r(1) * k1) + r(1) * r(2) / kt + r(1) / (r(2) * k3);
    let want = 1.0 + r(2) * delta * r(0) / (c * t1);
    let stat = lsc_at(1e13, &[&clocked]);
    let got = stat[0].unwrap();
    let rigid = 2.0 * got - lsc_at(5e12, &[&clocked])[0].unwrap();
    assert!(
        ((rigid - 1.0) / (want - 1.0) - 1.0).abs() < 1e-6,
        "LSC_1 {got} at 1e13 N/m, {rigid} extrapolated, closed form {want}"
    );
    assert!(
        ((got - 1.0) / (want - 1.0) - 1.0).abs() < 5e-5,
        "and at 1e13 itself"
    );
    // The same share passes to stage 2 (F3 = F1 r2 / r3 on equal lay shafts), and it is
    // linear in small errors: half the error, half the imbalance.
    assert!((stat[2].unwrap() - got).abs() < 1e-9);
    let half = format!("shafts.s23.clocking_error_rad={}", delta / 2.0);
    let got_half = lsc_at(1e13, &[&half])[0].unwrap();
    assert!(
        ((got - 1.0) / (got_half - 1.0) - 2.0).abs() < 1e-9,
        "{got} {got_half}"
    );
    // The teeth of gear 3 arrive delta z3 / 2 pi of a mesh period early.
    let phase = |m: &geardyn::model::Model| m.meshes[2].common.phase;
    let z3 = f64::from(m.gears[2].teeth);
    let p0 = phase(&torsional_symmetric(1e13, &[]));
    assert!((phase(&m) - p0 - delta * z3 / std::f64::consts::TAU).abs() < 1e-15);
}

/// Every value of every column of a table, as bits.
fn bits(t: &geardyn::archive::Table) -> Vec<Vec<Option<u64>>> {
    (0..t.columns.len())
        .map(|c| {
            (0..t.rows())
                .map(|i| t.columns[c].f64(i).map(f64::to_bits))
                .collect()
        })
        .collect()
}

#[test]
fn no_clocking_error_leaves_the_run_bit_identical_and_half_a_pitch_is_refused() {
    let tmp = TempDir::new("clocking");
    let sc = common::scenario_path("calibrated");
    let run = |dir: &str, extra: &[&str]| {
        let out = tmp.join(dir);
        let mut args = vec!["run".to_string(), sc.display().to_string(), "--out".into()];
        args.push(out.display().to_string());
        args.extend(["--formats", "parquet", "--set", "solver.record_cycles=10"].map(String::from));
        for e in extra {
            args.extend(["--set".to_string(), e.to_string()]);
        }
        common::ok(&geardyn(&args));
        geardyn::archive::read_table(&out.join("trajectory.parquet")).unwrap()
    };
    // Every column of every row, to the bit (the files differ only in the scenario text their
    // metadata keeps, which names the --set). Without the field, the file is byte for byte
    // what geardyn wrote before clocking errors existed (checked against that build).
    let plain = run("plain", &[]);
    let zero = run("zero", &["shafts.s23.clocking_error_rad=0.0"]);
    assert!(
        bits(&plain) == bits(&zero),
        "an explicit zero changes nothing"
    );
    let off = run("off", &["shafts.s23.clocking_error_rad=1e-4"]);
    assert!(bits(&plain) != bits(&off));
    // Gear 3 has 25 teeth: half a pitch is pi / 25 = 0.125664 rad.
    let out = geardyn(&[
        "run",
        sc.to_str().unwrap(),
        "--set",
        "shafts.s23.clocking_error_rad=0.13",
    ]);
    let err = common::refused(&out, "clocking");
    assert!(
        err.contains("shafts.s23.clocking_error_rad") && err.contains("tooth off"),
        "{err}"
    );
}

/// `geardyn share`: the number after `prefix` in its report.
fn reported(out: &str, prefix: &str) -> f64 {
    let line = out
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("{out}"));
    line[prefix.len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn share_finds_the_clocking_that_equalises_the_branches() {
    let tmp = TempDir::new("share");
    let share = |name: &str, scan: &str, plot: Option<&std::path::Path>| {
        let mut args = vec![
            "share".to_string(),
            common::scenario_path(name).display().to_string(),
            "--clocking".into(),
            scan.into(),
        ];
        if let Some(p) = plot {
            args.extend(["--plot".to_string(), p.display().to_string()]);
        }
        common::ok(&geardyn(&args))
    };
    // The symmetric variant shares equally unclocked.
    let out = share("symmetric", "s23=-2e-4:2e-4:1e-4", None);
    let at = reported(&out, "equal static sharing of stage 1 at");
    assert!(at.abs() < 1e-6, "{out}");
    // The calibrated set needs gear 3 turned back: the static coefficient there is 1 (it is
    // linear in the error, so the interpolation between scan points is exact).
    let png = tmp.join("share.png");
    let out = share("calibrated", "s23=-1e-3:1e-3:1e-4", Some(&png));
    let at_mrad = reported(&out, "equal static sharing of stage 1 at");
    assert!((-0.8..-0.7).contains(&at_mrad), "{out}");
    let m = model(
        "calibrated",
        &[format!(
            "shafts.s23.clocking_error_rad={:e}",
            at_mrad * 1e-3
        )],
    );
    let l =
        geardyn::load_sharing::static_lsc(&m, &geardyn::load_sharing::branch_sets(&[1, 1, 2, 2]));
    // The report prints 4 decimals of mrad: 5e-8 rad of clocking, 4e-6 of the coefficient.
    assert!((l[0].unwrap() - 1.0).abs() < 1e-5, "{l:?}");
    assert!(
        out.contains("every coefficient stays at most 1.05"),
        "{out}"
    );
    assert!(common::png_size(&png).0 > 0);
    // Refusals, before anything is computed.
    for (args, what) in [
        (vec!["--clocking", "nope=0:1e-4:1e-4"], "nope"),
        (vec!["--clocking", "s23=0:1e-4"], "--clocking"),
        (vec!["--plot", "x.png"], "--clocking"),
        (vec!["--limit", "0.9"], "--limit"),
    ] {
        let mut a = vec!["share", "runs/dong2016/calibrated.toml"];
        a.extend(args);
        let o = common::output_within(
            {
                let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_geardyn"));
                c.args(&a).current_dir(common::repo());
                c
            },
            std::time::Duration::from_secs(60),
        );
        let err = common::refused(&o, what);
        assert!(err.contains(what), "{a:?}: {err}");
    }
    let pair = common::example_path("spur_pair");
    let o = geardyn(&["share", pair.to_str().unwrap()]);
    assert!(common::refused(&o, "branches").contains("no stage has parallel branches"));
}

#[test]
fn a_centre_error_moves_each_mesh_by_its_projection_on_the_line_of_action() {
    // Gear 1's seat off by (3, -4) um: meshes 1 and 2, which it drives, move by d . n_s
    // (G_s's x and y coefficients of the driver are cos psi and sin psi); the others not.
    let d = "gears.g1.center_error_um=[3.0, -4.0]";
    let m = model("calibrated", &s(&[d]));
    for mesh in &m.meshes {
        let c = &mesh.common;
        let want = if c.driver == 0 {
            1e-6 * (3.0 * c.coef[0] - 4.0 * c.coef[1])
        } else {
            0.0
        };
        assert!((c.assembly_offset_m - want).abs() < 1e-20, "{}", c.id);
    }
    // It shifts the static sharing linearly: twice the error, twice the change.
    let sets = geardyn::load_sharing::branch_sets(&[1, 1, 2, 2]);
    let lsc = |sets_given: &[&str]| {
        geardyn::load_sharing::static_lsc(&model("calibrated", &s(sets_given)), &sets)[0].unwrap()
    };
    let (l0, l1) = (lsc(&[]), lsc(&[d]));
    let l2 = lsc(&["gears.g1.center_error_um=[6.0, -8.0]"]);
    assert!(
        l1 != l0 && ((l2 - l0) / (l1 - l0) - 2.0).abs() < 1e-9,
        "{l0} {l1} {l2}"
    );
    // The seats of one shaft move together: g3 alone is refused, naming both fields.
    let out = geardyn(&[
        "run",
        common::scenario_path("calibrated").to_str().unwrap(),
        "--set",
        "gears.g3.center_error_um=[2.0, 0.0]",
    ]);
    let err = common::refused(&out, "seats move together");
    assert!(
        err.contains("gears.g3.center_error_um") && err.contains("gears.g2.center_error_um"),
        "{err}"
    );
    let both = [
        "gears.g2.center_error_um=[2.0, 0.0]",
        "gears.g3.center_error_um=[2.0, 0.0]",
    ];
    assert!(lsc(&both) != l0);
}

#[test]
fn query_load_sharing_of_a_run_and_of_a_train_without_branches() {
    let tmp = TempDir::new("ls-query");
    let out = tmp.join("run");
    let calibrated = common::dong_dir().join("calibrated.toml");
    common::ok(&geardyn(&[
        "run",
        calibrated.to_str().unwrap(),
        "--set",
        "solver.discard_cycles=20",
        "--set",
        "solver.record_cycles=20",
        "--formats",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]));
    let csv = common::ok(&geardyn(&[
        "query",
        "load-sharing",
        out.to_str().unwrap(),
        "--format",
        "csv",
    ]));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2, "{csv}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let table = &summary["metrics"]["load_sharing"];
    let at = |name: &str| {
        let k = lines[0].split(',').position(|h| h == name).unwrap();
        lines[1].split(',').nth(k).unwrap().parse::<f64>().unwrap()
    };
    let static_col = table["columns"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c == "static")
        .unwrap();
    assert_eq!(
        at("m1_lsc_static"),
        table["rows"][0][static_col].as_f64().unwrap()
    );
    assert_eq!(at("stage2_lsc_max"), at("m3_lsc_max").max(at("m4_lsc_max")));
    let spur = tmp.join("spur");
    common::ok(&geardyn(&[
        "run",
        common::example_path("spur_pair").to_str().unwrap(),
        "--formats",
        "none",
        "--out",
        spur.to_str().unwrap(),
    ]));
    common::refused(
        &geardyn(&["query", "load-sharing", spur.to_str().unwrap()]),
        "no parallel branches",
    );
}

#[test]
fn the_trajectory_holds_each_windows_coefficient() {
    // <mesh>_lsc is the last closed window's coefficient, held: over the record its extremes
    // are the summary's max and min to the bit, and it is NaN only before the first window.
    let m = model("calibrated", &s(&["solver.record_cycles=30"]));
    let r = simulate(&m);
    let cols = common::columns(&m, &["m1_lsc", "m3_lsc"]);
    for (col, l) in cols.iter().zip([&r.load_sharing[0], &r.load_sharing[2]]) {
        let first = col.iter().position(|v| !v.is_nan()).unwrap();
        assert!(col[first..].iter().all(|v| !v.is_nan()), "{}", l.id);
        let max = col[first..]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let min = col[first..].iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(Some(max), l.max_lsc, "{}", l.id);
        assert_eq!(Some(min), l.min_lsc, "{}", l.id);
        // The first window is one period of the stage's first mesh: 100 steps at stage 1.
        assert!(first >= 99, "{}: {first}", l.id);
    }
    // A train without branches has no such column.
    let spur = common::example_model("spur_pair", &[]);
    assert!(
        geardyn::sample::ChannelLayout::of(&spur)
            .by_name("m1_lsc")
            .is_none()
    );
}

#[test]
fn a_clocking_error_in_pitches_is_that_angle() {
    // g3 (the second gear of s23) has z teeth: 0.01 pitch is 0.01 * 2 pi / z rad, the same
    // model to the bit; half a pitch, or both fields at once, are refused naming the field.
    let z = model("calibrated", &[]).gears[2].teeth;
    let rad = 0.01 * std::f64::consts::TAU / f64::from(z);
    let by_pitch = model("calibrated", &s(&["shafts.s23.clocking_error_pitch=0.01"]));
    let by_rad = model(
        "calibrated",
        &[format!("shafts.s23.clocking_error_rad={rad:e}")],
    );
    assert_eq!(by_pitch.meshes, by_rad.meshes);
    assert_ne!(by_pitch.meshes, model("calibrated", &[]).meshes);
    let text = std::fs::read_to_string(common::dong_dir().join("calibrated.toml")).unwrap();
    let base = geardyn::scenario::Base::parse_in(&text, "calibrated.toml", None).unwrap();
    for (sets, want) in [
        (&["shafts.s23.clocking_error_pitch=0.5"][..], "half a pitch"),
        (
            &[
                "shafts.s23.clocking_error_pitch=0.1",
                "shafts.s23.clocking_error_rad=1e-4",
            ][..],
            "give the clocking error one way",
        ),
    ] {
        let e = base
            .with_overrides(&common::overrides(&s(sets)))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(want) && e.contains("shafts.s23.clocking_error_pitch"),
            "{e}"
        );
    }
}
