//! Helical and double-helical gears (issue 23): the spur model is beta = 0 bit for bit, the
//! static axial force is F tan(beta_b), double-helical halves cancel and centre a floating
//! pinion, an axial mode is the hand-derived two-DOF one, Kv falls as the overlap ratio rises,
//! every way a pair cannot mesh is refused naming its fields; relief and lead crowning act per
//! slice (a zero relief on slices is the exact model, crowning shifts the STE by its slice
//! mean), and campaign summaries carry the axial forces.

use crate::common::{self, example_model, example_path, geardyn, model_from_str, refused, s};
use geardyn::model::mesh::Flank;
use geardyn::model::{Dof, Model, StaticLoad, dof_index};

/// The single pair as a helical pair on rigid transverse supports: lateral supports at the
/// plausible limit and polar inertias so large that x, y and theta stay out of the axial
/// modes (their coupling shifts them by about 1e-5), masses 2 and 5 kg, axial supports
/// 2e8 N/m, a constant mesh stiffness of 6e8 N/m, beta = 20 deg.
fn axial_pair(trace: &str, pinion_kz: f64) -> String {
    common::trains::SINGLE_PAIR
        .replacen("mass_kg = 1.0e6", "mass_kg = 2.0", 1)
        .replacen("mass_kg = 1.0e6", "mass_kg = 5.0", 1)
        .replace(
            "polar_inertia_kgm2 = 0.0009605523218762342",
            "polar_inertia_kgm2 = 1e6",
        )
        .replace(
            "polar_inertia_kgm2 = 0.01596341055777348",
            "polar_inertia_kgm2 = 1e6",
        )
        .replace("kx_N_m = 5e8, ky_N_m = 5e8", "kx_N_m = 1e13, ky_N_m = 1e13")
        .replacen("kz_N_m = 2e8", &format!("kz_N_m = {pinion_kz:e}"), 1)
        .replace(
            "rotation = \"cw\"",
            &format!("rotation = \"cw\"\nhelix_angle_deg = 20.0\nhand = \"right\"\n{trace}"),
        )
        .replace(
            "rotation = \"ccw\"",
            &format!("rotation = \"ccw\"\nhelix_angle_deg = 20.0\nhand = \"left\"\n{trace}"),
        )
}

/// tan(beta_b) of beta = 20 deg, alpha_n = 20 deg: tan(beta) cos(alpha_t) (H1, H2).
fn tan_base_helix() -> f64 {
    let beta = 20f64.to_radians();
    let alpha_t = (20f64.to_radians().tan() / beta.cos()).atan();
    beta.tan() * alpha_t.cos()
}

fn axial_coefficients(model: &Model) -> [f64; 2] {
    match model.meshes[0].common.flank {
        Flank::Helical(a) | Flank::DoubleHelical(a) => a.coef,
        Flank::Spur => panic!("a spur mesh"),
    }
}

/// The supports' axial forces k_z z of gears 0 and 1 in the static state.
fn static_axial(model: &Model) -> (Vec<f64>, f64) {
    let q = model.static_solution().expect("static solution");
    let force = model.static_mesh_forces_n(StaticLoad::Mean, &q)[0];
    let kz = |g: usize| model.structure.diag_k[dof_index(g, Dof::Z)];
    let axial = (0..2).map(|g| kz(g) * q[dof_index(g, Dof::Z)]).collect();
    (axial, force)
}

#[test]
fn beta_zero_is_the_spur_model_bit_for_bit() {
    // Every channel of the spur example with helix_angle_deg = 0 given is the spur run's.
    let sets = s(&["gears.g1.helix_angle_deg=0", "gears.g2.helix_angle_deg=0"]);
    let spur = example_model("spur_pair", &s(&["solver.discard_cycles=20"]));
    let mut with = sets.clone();
    with.push("solver.discard_cycles=20".into());
    let zero = example_model("spur_pair", &with);
    assert_eq!(spur, zero, "the same compiled model");
    let layout = geardyn::sample::ChannelLayout::of(&spur);
    let names: Vec<&str> = layout.channels().iter().map(|c| c.name.as_str()).collect();
    let (a, b) = (
        common::columns(&spur, &names),
        common::columns(&zero, &names),
    );
    for ((name, x), y) in names.iter().zip(&a).zip(&b) {
        let same = x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
        assert!(same && x.len() == y.len(), "channel {name} differs");
    }
}

#[test]
fn the_static_axial_force_is_the_transverse_force_times_tan_beta_b() {
    // The example: a right-hand pinion driving a left-hand wheel that turns counter-clockwise:
    // the wheel is pushed along +z, the pinion along -z, each by F tan(beta_b) (1e-9: the
    // static solve is one Cholesky solve of a well-conditioned 8 x 8 system).
    let model = example_model("helical_pair", &[]);
    let beta = 15f64.to_radians();
    let alpha_t = (20f64.to_radians().tan() / beta.cos()).atan();
    let tan_bb = beta.tan() * alpha_t.cos();
    let [ci, cj] = axial_coefficients(&model);
    // d lambda / d z_j = h_j sigma_j tan(beta_b) = -tan(beta_b) (left hand, counter-clockwise).
    assert!((cj + tan_bb).abs() < 1e-15 && ci == -cj, "{ci} {cj}");
    let (axial, force) = static_axial(&model);
    let want = force * tan_bb;
    assert!(force > 5000.0, "the design load: {force}");
    assert!((axial[1] - want).abs() < 1e-9 * want, "{} {want}", axial[1]);
    assert!((axial[0] + want).abs() < 1e-9 * want, "{} {want}", axial[0]);
}

#[test]
fn double_helical_halves_cancel_and_centre_a_floating_pinion() {
    // Herringbone: each half carries half the load and an axial component of opposite sign;
    // in the static state they cancel (no axial support load) although the pinion floats
    // (kz = 100 N/m, the plausible minimum: six orders below the mesh's centring stiffness).
    let text = axial_pair("double_helical = true", 1e2);
    let model = model_from_str(&text, &[]);
    assert!(matches!(
        model.meshes[0].common.flank,
        Flank::DoubleHelical(_)
    ));
    let (axial, force) = static_axial(&model);
    assert!(force > 1000.0, "{force}");
    for a in &axial {
        assert!(a.abs() < 1e-9 * force * tan_base_helix(), "{axial:?}");
    }
    // The same pair single-helical loads its bearings by F tan(beta_b).
    let single = model_from_str(&axial_pair("", 2e8), &[]);
    let (axial, force) = static_axial(&single);
    let want = force * tan_base_helix();
    assert!(
        (axial[1].abs() - want).abs() < 1e-9 * want,
        "{axial:?} {want}"
    );
    // The floating pinion's axial mode: held by the halves' centring k tan^2(beta_b) alone.
    let modes = geardyn::model::modes::modes(&model).expect("modes");
    let expected = two_dof_axial_hz(2.0, 5.0, 1e2, 2e8, 6e8 * tan_base_helix().powi(2));
    assert_axial_modes(&modes, expected);
}

/// The eigenfrequencies [Hz] of two masses on axial springs k1, k2 coupled by kappa:
/// K = [[k1 + kappa, -kappa], [-kappa, k2 + kappa]], M = diag(m1, m2), by the quadratic
/// formula for omega^2.
fn two_dof_axial_hz(m1: f64, m2: f64, k1: f64, k2: f64, kappa: f64) -> [f64; 2] {
    let (a, d) = ((k1 + kappa) / m1, (k2 + kappa) / m2);
    let off = kappa * kappa / (m1 * m2);
    let mean = 0.5 * (a + d);
    let root = (0.25 * (a - d) * (a - d) + off).sqrt();
    [mean - root, mean + root].map(|w2| w2.sqrt() / std::f64::consts::TAU)
}

fn assert_axial_modes(modes: &[geardyn::model::modes::Mode], expected: [f64; 2]) {
    let axial: Vec<f64> = modes
        .iter()
        .filter(|m| m.axial_fraction > 0.99)
        .map(|m| m.frequency_hz)
        .collect();
    assert_eq!(axial.len(), 2, "two axial modes: {axial:?}");
    for (got, want) in axial.iter().zip(expected) {
        // 1e-4: the lateral supports at 1e13 N/m still give way to the mesh's x-z coupling
        // k tan(beta_b) cos(psi): it softens the axial stiffness by about (1.9e8)^2 / 1e13 =
        // 3.6e3 N/m of 2.7e8, a frequency shift near 7e-6 (the inertias of 1e6 kg m^2 shift it
        // by orders less).
        assert!(
            (got - want).abs() < 1e-4 * want,
            "{got} Hz against {want} Hz"
        );
    }
}

#[test]
fn an_axial_mode_is_the_hand_derived_two_dof_result() {
    let model = model_from_str(&axial_pair("", 2e8), &[]);
    let modes = geardyn::model::modes::modes(&model).expect("modes");
    let kappa = 6e8 * tan_base_helix().powi(2);
    let expected = two_dof_axial_hz(2.0, 5.0, 2e8, 2e8, kappa);
    assert_axial_modes(&modes, expected);
    // Each has mesh participation: the mesh spring is part of its strain energy.
    for m in modes.iter().filter(|m| m.axial_fraction > 0.99) {
        assert!(m.mesh_strain_fraction > 0.01, "{m:?}");
        assert_eq!(m.meshes, vec!["m1".to_string()]);
    }
}

#[test]
fn an_integer_overlap_ratio_makes_the_simulated_stiffness_constant() {
    // The single pair (two-level wave, k_s 6e8, k_d 6e8 replaced by 4e8 / 7e8) made helical
    // with a face width for eps_beta = 1 exactly: m1_k is constant along the run (1e-9 of
    // the mean: round-off of the pair sum); with eps_beta = 0.5 it swings as the window
    // formula predicts (the unit tests of gear::helical).
    let beta = 20f64.to_radians();
    let width = |eps_beta: f64| eps_beta * std::f64::consts::PI * 0.003 / beta.sin();
    let text = axial_pair("", 2e8)
        .replace("k_single_N_m = 6.0e8", "k_single_N_m = 4.0e8")
        .replace("k_double_N_m = 6.0e8", "k_double_N_m = 7.0e8");
    let k = |eps_beta: f64| {
        let b = width(eps_beta);
        let sets = s(&[
            &format!("gears.g1.face_width_m={b}"),
            &format!("gears.g2.face_width_m={b}"),
            "solver.discard_cycles=2",
            "solver.record_cycles=4",
        ]);
        common::series(&model_from_str(&text, &sets), "m1_k")
    };
    let swing = |x: &[f64]| {
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - x.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let one = k(1.0);
    let mean = one.iter().sum::<f64>() / one.len() as f64;
    assert!(swing(&one) < 1e-9 * mean, "swing {}", swing(&one));
    let half = k(0.5);
    assert!(swing(&half) > 0.1 * mean, "swing {}", swing(&half));
}

#[test]
fn kv_falls_as_the_overlap_ratio_rises() {
    // The Dong train at 5500 rpm with its first stage made helical (runs/examples/
    // helical_split.toml): the stage's peak Kv falls from the spur value as eps_beta rises to
    // 1, where its stiffness no longer varies. Stage 1's transmission-error input is taken
    // away: it is an excitation of its own, which no overlap removes (README "Helical gears").
    let quiet = ["meshes.m1.te_amplitude_m=0", "meshes.m2.te_amplitude_m=0"];
    let spur = common::simulate(&common::model("reference", &s(&quiet)));
    let mut peaks = vec![spur.meshes[0].peak_kv];
    let beta = 15f64.to_radians();
    for eps_beta in [0.25, 0.5, 0.75, 1.0] {
        let b = eps_beta * std::f64::consts::PI * 0.003 * beta.cos() / beta.sin();
        let mut sets = s(&quiet);
        for g in ["g1", "g2", "g4"] {
            sets.push(format!("gears.{g}.face_width_m={b}"));
        }
        let run = common::simulate(&example_model("helical_split", &sets));
        peaks.push(run.meshes[0].peak_kv);
    }
    assert!(
        peaks.windows(2).all(|w| w[1] < w[0]),
        "peak Kv of m1 against eps_beta 0, 0.25, 0.5, 0.75, 1: {peaks:?}"
    );
    assert!(peaks[0] > 2.0 * peaks[4], "{peaks:?}");
}

#[test]
fn pairs_that_cannot_mesh_are_refused_naming_their_fields() {
    let example = example_path("helical_pair");
    let run = |sets: &[&str]| {
        let mut args = vec!["run".to_string(), example.display().to_string()];
        args.extend(["--formats".into(), "none".into(), "--out".into()]);
        args.push(
            std::env::temp_dir()
                .join("geardyn-helical-refused")
                .display()
                .to_string(),
        );
        for x in sets {
            args.extend(["--set".to_string(), x.to_string()]);
        }
        geardyn(&args)
    };
    let cases: [(&[&str], &str); 10] = [
        (&["gears.g2.helix_angle_deg=14"], "gears.g2.helix_angle_deg"),
        (&["gears.g2.hand=\"right\""], "gears.g2.hand"),
        (&["gears.g2.double_helical=true"], "need the same trace"),
        (&["gears.g1.helix_angle_deg=50"], "gears.g1.helix_angle_deg"),
        (&["gears.g1.gap_m=0.01"], "gears.g1.gap_m"),
        (&["meshes.m1.contact.slices=8"], "meshes.m1.contact.slices"),
        (
            &[
                "meshes.m1.relief.driver_tip={amount_um=10.0}",
                "meshes.m1.contact.slices=0",
            ],
            "must be 1 to 128, got 0",
        ),
        (
            &["meshes.m1.lead_crowning={amount_um=-1.0}"],
            "meshes.m1.lead_crowning.amount_um",
        ),
        (
            &[
                "meshes.m1.contact.model=\"whole_mesh\"",
                "meshes.m1.lead_crowning={amount_um=5.0}",
            ],
            "lead crowning needs contact.model = \"per_pair\"",
        ),
        (
            &["gears.g1.face_width_m=0.2", "gears.g2.face_width_m=0.2"],
            "total contact ratio",
        ),
    ];
    for (sets, what) in cases {
        refused(&run(sets), what);
    }
    // A helix without a hand, and a hand without a helix.
    let single = common::trains::SINGLE_PAIR.replace(
        "rotation = \"cw\"",
        "rotation = \"cw\"\nhelix_angle_deg = 10.0",
    );
    let dir = common::TempDir::new("helical-hand");
    let path = dir.join("no_hand.toml");
    std::fs::write(&path, single).unwrap();
    let args = ["run", path.to_str().unwrap(), "--formats", "none"];
    refused(&geardyn(&args), "gears.g1.hand");
}

#[test]
fn ste_of_a_helical_mesh_and_against_the_overlap_ratio() {
    // The CLI: a helical mesh's STE (constant at eps_beta = 1), the overlap sweep's zeros at
    // the integers, and a relief sweep on the pair's slices.
    let example = example_path("helical_split");
    let path = example.to_str().unwrap();
    let out = common::ok(&geardyn(&["ste", path]));
    assert!(
        out.contains("eps_beta 1.000000") && out.contains("p2p 0.0000 um"),
        "{out}"
    );
    let out = common::ok(&geardyn(&["ste", path, "--overlap-sweep", "0:2:0.5"]));
    let rows: Vec<Vec<f64>> = out
        .lines()
        .filter_map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            (v.len() == 5).then_some(v)
        })
        .collect();
    assert_eq!(rows.len(), 5, "{out}");
    // Columns eps_beta, beta_deg, eps_gamma, p2p_um, harm1_um; beta = 15 deg at eps_beta = 1.
    assert!((rows[2][1] - 15.0).abs() < 1e-3, "{:?}", rows[2]);
    for (k, r) in rows.iter().enumerate() {
        let integer = k % 2 == 0 && k > 0;
        assert_eq!(r[3] == 0.0, integer, "{r:?}");
    }
    // At eps_beta = 1 the slices' stiffness is the exact constant one at any count, so the
    // sweep's STE at amount 0 is flat too, and long tip relief can only add a ripple.
    let out = common::ok(&geardyn(&["ste", path, "--relief-sweep", "0:10:1"]));
    assert!(out.contains("the relief sweep takes the pair as"), "{out}");
    assert!(out.contains("optimum: amount 0.0000 um"), "{out}");
    refused(
        &geardyn(&["ste", path, "--overlap-sweep", "0:3:0.5"]),
        "more than the model holds",
    );
}

/// A relieved or crowned mesh's STE line "STE without relief:" / "with the scenario's:" as
/// (min, max, p2p) in um.
fn ste_line(out: &str, label: &str) -> (f64, f64, f64) {
    let line = out
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no {label} in {out}"));
    let v: Vec<f64> = line
        .split_whitespace()
        .filter_map(|x| x.trim_end_matches([',', ';']).parse().ok())
        .collect();
    (v[0], v[1], v[2])
}

#[test]
fn relief_of_no_amount_on_slices_runs_the_exact_helical_model() {
    // Two representations of the unmodified helical pair: one spring per pair with the exact
    // face-width integral, and 16 slices carrying a relief of amount 0. The slices' shares
    // telescope to the same stiffness and every separation is 0, so the runs agree to the
    // round-off of the shares' differences (1e-9 of Kv; the sums differ in their last bits).
    const SHARES_ROUND_OFF: f64 = 1e-9;
    let exact = example_model("helical_pair", &[]);
    let sliced = example_model(
        "helical_pair",
        &s(&[
            "meshes.m1.relief.driver_tip={amount_um=0.0}",
            "meshes.m1.contact.slices=16",
        ]),
    );
    assert!(matches!(
        sliced.meshes[0].law,
        geardyn::model::law::ForceLaw::PerSlice(_)
    ));
    let (a, b) = (common::simulate(&exact), common::simulate(&sliced));
    for (x, y) in [
        (a.meshes[0].peak_kv, b.meshes[0].peak_kv),
        (a.meshes[0].min_kv, b.meshes[0].min_kv),
        (a.meshes[0].mean_kv, b.meshes[0].mean_kv),
    ] {
        assert!((x - y).abs() < SHARES_ROUND_OFF * x.abs(), "{x} vs {y}");
    }
    // With 10 um of tip relief the slices change the response (they are not inert).
    let relieved = example_model(
        "helical_pair",
        &s(&["meshes.m1.relief.driver_tip={amount_um=10.0}"]),
    );
    let c = common::simulate(&relieved);
    assert!(
        (c.meshes[0].peak_kv - a.meshes[0].peak_kv).abs() > 1e-4,
        "{c:?}"
    );
}

#[test]
fn lead_crowning_shifts_the_spur_ste_by_its_slice_mean() {
    // A spur pair (rectangular levels per pair, no relief) crowned by C on n slices: every
    // pair's slices carry k_p / n on u - C (2 w_i - 1)^2, so once the whole face touches
    // (u > C) the force is K (u - C m_n) with m_n = 1/3 - 1/(3 n^2) the midpoint mean of
    // (2w - 1)^2. The STE shifts by exactly C m_n in both zones and its p2p does not change.
    // Tolerance: the CLI's four decimals of um.
    const PRINTED_UM: f64 = 1.5e-4;
    let dir = common::TempDir::new("helical-crowning");
    let path = dir.join("single.toml");
    std::fs::write(&path, common::trains::SINGLE_PAIR).unwrap();
    let ste = |sets: &[&str]| {
        let mut args = vec!["ste".to_string(), path.display().to_string()];
        args.extend(["--relief-sweep".into(), "0:1:1".into()]);
        for x in ["meshes.m1.contact.model=\"per_pair\""].iter().chain(sets) {
            args.extend(["--set".to_string(), x.to_string()]);
        }
        common::ok(&geardyn(&args))
    };
    let plain = ste_line(&ste(&[]), "STE without relief:");
    let (c_um, n) = (3.0, 16.0);
    let out = ste(&[
        "meshes.m1.lead_crowning={amount_um=3.0}",
        "meshes.m1.contact.slices=16",
    ]);
    assert!(out.contains("contact line: 16 slices"), "{out}");
    let crowned = ste_line(&out, "STE without relief:");
    let shift = c_um * (1.0 / 3.0 - 1.0 / (3.0 * n * n));
    assert!(plain.0 > c_um, "the whole face touches: {plain:?}");
    assert!(
        (crowned.0 - plain.0 - shift).abs() < PRINTED_UM,
        "{crowned:?} {plain:?}"
    );
    assert!(
        (crowned.1 - plain.1 - shift).abs() < PRINTED_UM,
        "{crowned:?} {plain:?}"
    );
    assert!(
        (crowned.2 - plain.2).abs() < PRINTED_UM,
        "{crowned:?} {plain:?}"
    );
    // The criterion picks a count by itself, and the run takes the crowned pair.
    let out = ste(&["meshes.m1.lead_crowning={amount_um=3.0}"]);
    assert!(out.contains(" slices across the face"), "{out}");
    let model = common::model_from_str(
        common::trains::SINGLE_PAIR,
        &s(&[
            "meshes.m1.contact.model=\"per_pair\"",
            "meshes.m1.lead_crowning={amount_um=3.0}",
        ]),
    );
    let m = common::simulate(&model);
    assert!(
        m.meshes[0].mean_kv > 0.99 && m.meshes[0].mean_kv < 1.01,
        "{m:?}"
    );
}

#[test]
fn a_campaign_summary_carries_the_axial_forces() {
    // Two torques on the helical pair: summary.parquet has the axial columns of its gears and
    // mesh, each the same run's value to the bit, and twice the torque gives twice
    // the static axial force (the mean of a periodic response about the static state, to 1e-3).
    const LINEAR_REL: f64 = 1e-3;
    let tmp = common::TempDir::new("helical-campaign");
    let text = format!(
        "[campaign]\nname = \"hc\"\nbase = {:?}\n[set]\n\"solver.discard_cycles\" = 5\n\"solver.record_cycles\" = 5\n\
         [output]\nformats = []\n[[axis]]\nname = \"torque\"\nkeys = [\"operating.input_torque_Nm\"]\nvalues = [100.0, 200.0]\n",
        example_path("helical_pair").display().to_string()
    );
    let file = tmp.join("hc.toml");
    std::fs::write(&file, text).unwrap();
    let out = tmp.join("hc");
    let args = ["campaign", "run", file.to_str().unwrap(), "--out"];
    let mut args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    args.extend([out.display().to_string(), "--quiet".into()]);
    common::ok(&geardyn(&args));
    let t = common::summary_rows(&out);
    let direct: Vec<_> = ["100.0", "200.0"]
        .iter()
        .map(|torque| {
            let sets = [
                "solver.discard_cycles=5".to_string(),
                "solver.record_cycles=5".to_string(),
                format!("operating.input_torque_Nm={torque}"),
            ];
            common::simulate(&example_model("helical_pair", &sets)).axial_forces
        })
        .collect();
    for owner in ["g1", "g2", "m1"] {
        let mean = t.column(&format!("{owner}_axial_force_mean")).unwrap();
        for (i, run) in direct.iter().enumerate() {
            let a = run.iter().find(|a| a.id == owner).unwrap();
            assert_eq!(mean.f64(i), Some(a.mean_n), "{owner} run {i}");
        }
        let (a, b) = (mean.f64(0).unwrap(), mean.f64(1).unwrap());
        assert!(
            (b - 2.0 * a).abs() < LINEAR_REL * b.abs(),
            "{owner}: {a} {b}"
        );
        for stat in ["min", "max"] {
            assert!(t.column(&format!("{owner}_axial_force_{stat}")).is_some());
        }
    }
}
