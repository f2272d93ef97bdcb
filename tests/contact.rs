//! The per-pair contact model and the geometry-derived stiffness in full runs (CONTACT.md
//! section 7, tests T11, T15, T16 and the reductions R1 and I6): each reduces to a model that
//! is already verified, or to a closed form.

use crate::common;

use common::{TempDir, example_model, geardyn, model, model_from_str, ok, refused, s, series};
use common::{columns, compiled_at, simulate, trains};
use geardyn::metrics::RunMetrics;

/// R1 is exact (CONTACT.md section 4): the stepped per-pair mesh and the wave give the same
/// force for every state, so two full runs differ only by the order of floating-point sums.
/// 1e-10 relative in Kv is the contract's bound for a full reference run.
const R1_KV_REL: f64 = 1e-10;

fn assert_same_kv(a: &RunMetrics, b: &RunMetrics, rel: f64, what: &str) {
    for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
        for (x, y, q) in [
            (ma.peak_kv, mb.peak_kv, "peak"),
            (ma.min_kv, mb.min_kv, "min"),
            (ma.mean_kv, mb.mean_kv, "mean"),
        ] {
            assert!(
                (x - y).abs() <= rel * y.abs().max(1.0),
                "{what} {} {q} Kv: {x} vs {y}",
                ma.id
            );
        }
    }
}

#[test]
fn stepped_per_pair_mesh_reproduces_the_rectangular_wave() {
    // From rest, so both runs start from the same state (the static start of a per-pair mesh
    // solves its own force law, which for R1 is the wave's, but by another iteration).
    let cases: [&[&str]; 2] = [
        // Reference at rho = 0: separation and impacts.
        &["solver.start=\"rest\""],
        // Light load and small backlash: impacts on both flanks (5 % back side). The motion is
        // chaotic there, so round-off differences of the two force sums grow to O(1) over
        // hundreds of cycles: compared over the first 30 cycles from rest.
        &[
            "solver.start=\"rest\"",
            "operating.input_torque_Nm=20",
            "meshes.*.half_backlash_m=3e-6",
            "solver.discard_cycles=0",
            "solver.record_cycles=30",
        ],
    ];
    for sets in cases {
        let wave = s(sets);
        let mut pairs = wave.clone();
        pairs.push("meshes.*.contact.model=\"per_pair\"".into());
        let a = simulate(&model("reference", &wave));
        let b = simulate(&model("reference", &pairs));
        assert_same_kv(&b, &a, R1_KV_REL, &format!("{sets:?}"));
        let back: f64 = a.meshes.iter().map(|m| m.back_contact_fraction).sum();
        if sets.len() > 1 {
            assert!(back > 0.01, "the light-load case reaches the back side");
        }
        // The tooth-pair count is the zone's, step by step.
        let count = |sets: &[String]| series(&model("reference", sets), "m1_pairs");
        assert_eq!(count(&wave), count(&pairs), "{sets:?}");
    }
}

#[test]
fn iso6336_on_the_reference_geometry_gives_its_stiffness() {
    // The reference set's k_single and k_double are ISO 6336-1 values for its geometry
    // (PARAMETERS.md): deriving them from the gears must give the same wave. The reference
    // rounds them to 4 significant digits, so 5e-4 relative.
    const ROUNDING_REL: f64 = 5e-4;
    let given = model("reference", &[]);
    let derived = model(
        "reference",
        &s(&[
            "meshes.*.stiffness.model=\"iso6336\"",
            "gears.*.pressure_angle_deg=20",
        ]),
    );
    assert!(
        derived
            .warnings
            .iter()
            .any(|w| w.contains("k_single_N_m") && w.contains("iso6336")),
        "the ignored given stiffness is named: {:?}",
        derived.warnings
    );
    for (g, d) in given.meshes.iter().zip(&derived.meshes) {
        for (a, b, q) in [
            (
                common::wave(g).k_single_n_m,
                common::wave(d).k_single_n_m,
                "k_single",
            ),
            (
                common::wave(g).k_double_n_m,
                common::wave(d).k_double_n_m,
                "k_double",
            ),
        ] {
            let rel = (a - b).abs() / a;
            assert!(
                rel < ROUNDING_REL,
                "{} {q}: given {a:e}, ISO {b:e}",
                g.common.id
            );
        }
    }
}

/// The single pair of the catalogue with k_s != k_d, no transmission error, and equal linear
/// long relief on both tips of `relief_um`.
fn single_pair_with_relief(relief_um: f64) -> String {
    let text = trains::SINGLE_PAIR
        .replace("k_single_N_m = 6.0e8", "k_single_N_m = 4.0e8")
        .replace("k_double_N_m = 6.0e8", "k_double_N_m = 7.0e8")
        .replace("te_amplitude_m = 3.0e-6", "te_amplitude_m = 0.0");
    format!(
        "{text}contact = {{ model = \"per_pair\" }}\n\n[meshes.m1.relief]\n\
         driver_tip = {{ amount_um = {relief_um:?}, length_fraction = 1.0, shape = \"linear\" }}\n\
         driven_tip = {{ amount_um = {relief_um:?}, length_fraction = 1.0, shape = \"linear\" }}\n"
    )
}

#[test]
fn flat_static_transmission_error_gives_a_dynamic_factor_of_one() {
    // T15: a stepped table (k_s, k_d) with Delta = 2 F (1/k_s - 1/k_d) on both tips has a flat
    // STE (T14), and lambda = b + STE at rest is then an exact solution: from the static start
    // Kv = 1 at every recorded step. RK4 meets a constant solution exactly up to round-off in
    // the sums over pairs: 1e-9.
    const FLAT_KV: f64 = 1e-9;
    let (k_s, k_d) = (4.0e8, 7.0e8);
    let force_n = 600.0 / 0.038_057_551_141_829_29;
    let flat_um = 2.0 * force_n * (1.0 / k_s - 1.0 / k_d) * 1e6;
    let sets = s(&["solver.discard_cycles=0"]);
    let kv = series(
        &model_from_str(&single_pair_with_relief(flat_um), &sets),
        "m1_kv",
    );
    let worst = kv.iter().map(|k| (k - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < FLAT_KV, "flat STE: max |Kv - 1| = {worst:e}");
    // Both zones are visited, so the relief, not a single-contact run, made it flat.
    let pairs = series(
        &model_from_str(&single_pair_with_relief(flat_um), &sets),
        "m1_pairs",
    );
    assert!(pairs.contains(&1.0) && pairs.contains(&2.0));
    // Any other relief is not flat: Kv swings by tens of percent.
    let off = simulate(&model_from_str(&single_pair_with_relief(20.0), &[]));
    assert!(off.meshes[0].peak_kv > 1.2, "{}", off.meshes[0].peak_kv);
}

#[test]
fn geometry_derived_pair_converges_and_integrators_agree() {
    // T16 on the worked example (PE table, per-pair, long tip relief): peak Kv between N and
    // 2N steps per mesh period within MODEL.md's 0.1 %, and RK4 against Dormand-Prince within
    // MODEL.md's 1e-3 on every sample away from a contact change.
    const STEP_HALVING_REL: f64 = 1e-3;
    const INTEGRATORS_KV: f64 = 1e-3;
    let short = ["solver.discard_cycles=150", "solver.record_cycles=20"];
    let a = simulate(&example_model("spur_pair", &s(&short)));
    let mut fine = s(&short);
    fine.push("solver.steps_per_mesh_period=200".into());
    let b = simulate(&example_model("spur_pair", &fine));
    let rel = (a.meshes[0].peak_kv - b.meshes[0].peak_kv).abs() / b.meshes[0].peak_kv;
    assert!(rel < STEP_HALVING_REL, "N vs 2N: {rel:e}");
    let d = common::max_kv_difference(&|sets| example_model("spur_pair", sets), &short, "m1");
    assert!(d < INTEGRATORS_KV, "max |Kv_rk4 - Kv_dp5| = {d}");
}

#[test]
fn potential_energy_mean_stiffness_of_the_worked_example() {
    // CONTACT.md section 7: the PE table's mean over a mesh cycle for z 20/40, m 4, b 20 mm
    // with the default conventions is 3.4734e8 N/m. Regression value, 1e-4 (the contract's
    // quadrature agrees to that).
    const PE_MEAN_REL: f64 = 1e-4;
    let m = example_model("spur_pair", &[]);
    let k = m.meshes[0].k_mean_n_m();
    assert!(
        (k - 3.473403e8).abs() / 3.473403e8 < PE_MEAN_REL,
        "k_mean {k:e}"
    );
    // The derived contact ratio is the involute's: (sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2)
    // - a sin(alpha)) / (pi m cos(alpha)) with standard addenda, to round-off.
    let (alpha, module) = (20f64.to_radians(), 0.004);
    let (r1, r2) = (0.04, 0.08);
    let path = |r: f64| ((r + module).powi(2) - (r * alpha.cos()).powi(2)).sqrt();
    let expected = (path(r1) + path(r2) - (r1 + r2) * alpha.sin())
        / (std::f64::consts::PI * module * alpha.cos());
    let eps = m.meshes[0].common.contact_ratio;
    assert!(
        (eps - expected).abs() < 1e-12,
        "contact ratio {eps} vs {expected}"
    );
}

#[test]
fn contact_and_geometry_inputs_are_refused_with_their_field() {
    let reference = common::scenario_path("reference");
    let r = reference.to_str().unwrap();
    let cases: [(&[&str], &str, &str); 6] = [
        (
            &["meshes.m1.contact.pair_forces=true"],
            "meshes.m1.contact.pair_forces",
            "per_pair",
        ),
        (
            &[
                "meshes.m1.contact.model=\"per_pair\"",
                "meshes.m1.modification.rho_um=9",
            ],
            "meshes.m1.modification.rho_um",
            "relief",
        ),
        (
            &[
                "meshes.*.modification.rho_um=0",
                "meshes.m1.relief.driver_tip.amount_um=10",
                "meshes.m1.relief.driver_tip.length_fraction=1.0",
            ],
            "meshes.m1.relief",
            "per_pair",
        ),
        (
            &[
                "meshes.*.modification.rho_um=0",
                "meshes.m1.stiffness.model=\"potential_energy\"",
                "gears.g1.bore_radius_m=0.5",
            ],
            "meshes.m1",
            "bore radius",
        ),
        (
            &["gears.g1.base_radius_m=0.03"],
            "base_radius_m",
            "differs from the teeth ratio",
        ),
        (
            &[
                "meshes.m1.stiffness.model=\"iso6336\"",
                "gears.*.pressure_angle_deg=20",
                "meshes.m1.contact_ratio=1.3",
            ],
            "meshes.m1.contact_ratio",
            "the geometry of g1 and g2 gives",
        ),
    ];
    for (sets, field, what) in cases {
        let mut args = vec!["modes", r];
        for x in sets {
            args.extend(["--set", x]);
        }
        let out = geardyn(&args);
        let err = refused(&out, field);
        assert!(err.contains(what), "{sets:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn ste_command_finds_the_relief_optimum_and_draws_it() {
    let t = TempDir::new("ste");
    let png = t.join("ste.png");
    let example = common::example_path("spur_pair");
    let out = geardyn(&[
        "ste",
        example.to_str().unwrap(),
        "--relief-sweep",
        "0:40:0.5",
        "--plot",
        png.to_str().unwrap(),
    ]);
    let text = ok(&out);
    // T14's PE regression values: no relief p2p 10.3673 um, optimum 20.728 um at 1.1111 um.
    assert!(text.contains("10.367"), "{text}");
    assert!(text.contains("20.72") || text.contains("20.73"), "{text}");
    assert!(text.contains("1.111"), "{text}");
    assert!(png.is_file());
}

/// The single pair of the catalogue as a per-pair mesh whose stiffness is `stiffness` (a TOML
/// inline table), written to `dir` as `pair.toml`.
fn table_pair(dir: &std::path::Path, stiffness: &str) -> std::path::PathBuf {
    let text = format!(
        "{}contact = {{ model = \"per_pair\" }}\nstiffness = {stiffness}\n",
        trains::SINGLE_PAIR
    );
    let path = dir.join("pair.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The single pair's contact ratio (tests/data/trains/single_pair.toml).
const SINGLE_PAIR_EPS: &str = "1.6987041567932457";

/// Simulate a scenario file (the files it names beside it) with `--set` overrides.
fn run(path: &std::path::Path, sets: &[String]) -> RunMetrics {
    simulate(&compiled_at(path, sets).model)
}

#[test]
fn constant_pair_table_reproduces_the_rectangular_wave() {
    // R1 with a table: k_p = k0 at every position is the stepped table with k_s = k0 and
    // k_d = 2 k0, so the per-pair table and the wave give the same force for every state and
    // two runs from rest differ by the order of sums only (R1's 1e-10). Two nodes, at the ends
    // of the path: an inner node is a breakpoint the wave does not have, and splitting a step
    // there moves the RK4 solution by its truncation error (1e-8 here), not by round-off.
    let t = TempDir::new("table-r1");
    let path = table_pair(
        t.path(),
        &format!("{{ model = \"table\", sigma = [0.0, {SINGLE_PAIR_EPS}], k_N_m = [4e8, 4e8] }}"),
    );
    let start = s(&["solver.start=\"rest\""]);
    let table = run(&path, &start);
    let wave = simulate(&model_from_str(
        trains::SINGLE_PAIR,
        &s(&[
            "solver.start=\"rest\"",
            "meshes.m1.k_single_N_m=4e8",
            "meshes.m1.k_double_N_m=8e8",
        ]),
    ));
    assert_same_kv(&table, &wave, R1_KV_REL, "constant table");
    assert!(wave.meshes[0].peak_kv > 1.05, "the run is dynamic");
}

#[test]
fn csv_table_runs_as_its_inline_copy_and_travels_inline() {
    let t = TempDir::new("table-csv");
    let csv = format!(
        "# a made-up pair stiffness\nsigma, k_N_m\n0, 3.0e8\n0.4, 4.2e8\n0.85, 4.6e8\n1.3, 4.1e8\n{SINGLE_PAIR_EPS}, 2.9e8\n"
    );
    std::fs::write(t.join("k.csv"), &csv).unwrap();
    let inline = format!(
        "{{ model = \"table\", sigma = [0.0, 0.4, 0.85, 1.3, {SINGLE_PAIR_EPS}], k_N_m = [3.0e8, 4.2e8, 4.6e8, 4.1e8, 2.9e8] }}"
    );
    let from_file = compiled_at(
        &table_pair(t.path(), "{ model = \"table\", file = \"k.csv\" }"),
        &[],
    );
    let resolved = from_file.provenance.resolved_toml.clone();
    let a = simulate(&from_file.model);
    let b = run(&table_pair(t.path(), &inline), &[]);
    // The same numbers in the same model: bit-identical.
    assert_same_kv(&a, &b, 0.0, "CSV against inline");
    // The resolved scenario holds the table, not the file name, and reproduces the run
    // without the CSV.
    assert!(
        resolved.contains("sigma = [") && !resolved.contains("k.csv\""),
        "{resolved}"
    );
    std::fs::remove_file(t.join("k.csv")).unwrap();
    let archived = common::model_from_str(&resolved, &[]);
    assert_same_kv(&simulate(&archived), &a, 0.0, "resolved scenario");
}

#[test]
fn table_positions_in_mm_are_sigma_times_the_base_pitch() {
    // spur_pair_table.toml reads the PE table in sigma; the same nodes in mm along the line of
    // action (p_b = pi m cos(alpha) = 11.8085 mm) must give the same run to the round-off of the
    // conversion (1e-9 in Kv: a relative 1e-16 per node, not chaotic at design load).
    const MM_KV_REL: f64 = 1e-9;
    let example = common::example_path("spur_pair_table");
    let table = geardyn::scenario::pair_table::read(
        &example.parent().unwrap().join("spur_pair_stiffness.csv"),
    )
    .unwrap();
    let p_b_mm = std::f64::consts::PI * 4.0 * 20f64.to_radians().cos();
    let in_mm = geardyn::scenario::pair_table::PairTable {
        unit: geardyn::scenario::pair_table::PositionUnit::Millimetre,
        position: table.position.iter().map(|x| x * p_b_mm).collect(),
        k_n_m: table.k_n_m.clone(),
    };
    let t = TempDir::new("table-mm");
    std::fs::write(
        t.join("spur_pair_stiffness.csv"),
        geardyn::scenario::pair_table::to_csv(&in_mm, &[]),
    )
    .unwrap();
    let text = std::fs::read_to_string(&example).unwrap();
    std::fs::write(t.join("s.toml"), text).unwrap();
    let short = s(&["solver.discard_cycles=100", "solver.record_cycles=20"]);
    let a = run(&t.join("s.toml"), &short);
    let b = run(&example, &short);
    assert_same_kv(&a, &b, MM_KV_REL, "s_mm against sigma");
}

#[test]
fn shipped_pair_table_is_the_potential_energy_stiffness() {
    // runs/examples/spur_pair_stiffness.csv is what `geardyn ste --pair-table` writes for
    // spur_pair.toml today (its numbers, not its comment lines), and the table run follows the
    // PE run: 64 linear intervals of a smooth k_p(sigma) are within h^2/8 max|k''| of it
    // (2e-4 of the mean here), and Kv at design load within 1e-3.
    const TABLE_MEAN_REL: f64 = 2e-4;
    const TABLE_KV_REL: f64 = 1e-3;
    let t = TempDir::new("table-ste");
    let out = t.join("k.csv");
    let example = common::example_path("spur_pair");
    ok(&geardyn(&[
        "ste",
        example.to_str().unwrap(),
        "--pair-table",
        out.to_str().unwrap(),
    ]));
    let data = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(String::from)
            .collect()
    };
    let shipped = example.parent().unwrap().join("spur_pair_stiffness.csv");
    assert_eq!(data(&out), data(&shipped), "regenerate the shipped table");
    let short = s(&["solver.discard_cycles=100", "solver.record_cycles=20"]);
    let pe = example_model("spur_pair", &short);
    let table = example_model("spur_pair_table", &short);
    let (k_pe, k_table) = (pe.meshes[0].k_mean_n_m(), table.meshes[0].k_mean_n_m());
    assert!(
        (k_table - k_pe).abs() / k_pe < TABLE_MEAN_REL,
        "{k_table:e} vs {k_pe:e}"
    );
    assert_same_kv(
        &simulate(&table),
        &simulate(&pe),
        TABLE_KV_REL,
        "table vs PE",
    );
}

#[test]
fn pair_table_inputs_are_refused_where_they_are_wrong() {
    let t = TempDir::new("table-bad");
    let file = "{ model = \"table\", file = \"k.csv\" }";
    let modes = |path: &std::path::Path, sets: &[&str]| {
        let mut args = vec!["modes".to_string(), path.display().to_string()];
        for x in sets {
            args.extend(["--set".to_string(), x.to_string()]);
        }
        geardyn(&args)
    };
    // A bad number: at its line and column in the CSV, naming the field that read it.
    std::fs::write(t.join("k.csv"), "sigma,k_N_m\n0,3e8\n0.9,3e8x\n1.7,3e8\n").unwrap();
    let err = refused(&modes(&table_pair(t.path(), file), &[]), "k.csv:3:5");
    assert!(
        err.contains("meshes.m1.stiffness.file") && err.contains("not a number"),
        "{err}"
    );
    // No such file: at the `file` field of the scenario.
    std::fs::remove_file(t.join("k.csv")).unwrap();
    let err = refused(&modes(&table_pair(t.path(), file), &[]), "pair.toml:");
    assert!(
        err.contains("k.csv") && err.contains("cannot read"),
        "{err}"
    );
    // A table short of the path, in its own unit.
    std::fs::write(t.join("k.csv"), "sigma,k_N_m\n0,3e8\n1.5,3e8\n").unwrap();
    refused(
        &modes(&table_pair(t.path(), file), &[]),
        "must cover the path",
    );
    // Only a plain file inside the scenario's folder is read, and nothing of another file's
    // text is echoed (issue 19, class 2: /etc/shadow, /proc/self/environ).
    for (named, why) in [
        ("/etc/passwd", "no absolute path"),
        ("../k.csv", "no `..`"),
        ("link.csv", "symbolic link"),
    ] {
        std::os::unix::fs::symlink("/etc/passwd", t.join("link.csv")).ok();
        let stiffness = format!("{{ model = \"table\", file = \"{named}\" }}");
        let err = refused(&modes(&table_pair(t.path(), &stiffness), &[]), why);
        assert!(!err.contains("root:"), "{err}");
    }
    std::fs::write(
        t.join("k.csv"),
        "root:x:0:0:root:/root:/bin/bash,k_N_m\n0,1\n",
    )
    .unwrap();
    let err = refused(&modes(&table_pair(t.path(), file), &[]), "no column name");
    assert!(!err.contains("root:"), "{err}");
    std::fs::write(t.join("k.csv"), "sigma,k_N_m\n0,3e8\n1.5,3e8\n").unwrap();
    // A file and inline numbers at once.
    let both = "{ model = \"table\", file = \"k.csv\", k_N_m = [1e8, 1e8] }";
    refused(&modes(&table_pair(t.path(), both), &[]), "not both");
    // A file cannot come from --set (it would not be inlined into the resolved scenario).
    let inline =
        format!("{{ model = \"table\", sigma = [0.0, {SINGLE_PAIR_EPS}], k_N_m = [4e8, 4e8] }}");
    refused(
        &modes(
            &table_pair(t.path(), &inline),
            &["meshes.m1.stiffness.file=\"k.csv\""],
        ),
        "cannot be set by --set",
    );
    // Positions in mm short of the path: told in mm (the path is eps p_b = 16.0 mm here).
    let mm = "{ model = \"table\", s_mm = [0.0, 10.0], k_N_m = [4e8, 4e8] }";
    let err = refused(
        &modes(&table_pair(t.path(), mm), &[]),
        "meshes.m1.stiffness.s_mm",
    );
    assert!(
        err.contains("mm") && err.contains("covers 0 to 10"),
        "{err}"
    );
}

/// Per-pair force columns (`contact.pair_forces`), on the example pair with its tip relief,
/// without relief and crowned (sliced): at every recorded step they sum to the mesh force and as many are non-zero
/// as the pairs column counts; each column carries one pair for its whole passage through the
/// zone (eps mesh periods), then the S-th next one. Off by default.
#[test]
fn pair_force_columns_sum_to_the_mesh_force_and_follow_one_pair_each() {
    // Two or three terms summed in another order, and the damping split k_j / K: round-off.
    const SUM_REL: f64 = 1e-12;
    let plain = example_model("spur_pair", &[]);
    assert!(
        geardyn::sample::ChannelLayout::of(&plain)
            .by_name("m1_pair0_force")
            .is_none(),
        "off by default"
    );
    let relief_off =
        ["driver_tip", "driven_tip"].map(|r| format!("meshes.m1.relief.{r}.amount_um=0"));
    // Crowned, the pairs are slices (ForceLaw::PerSlice): a column is its pair's slices.
    let crowned = s(&["meshes.m1.lead_crowning={amount_um=2.0}"]);
    for extra in [&[][..], &relief_off[..], &crowned[..]] {
        let mut sets = s(&[
            "meshes.m1.contact.pair_forces=true",
            "solver.record_cycles=20",
        ]);
        sets.extend(extra.iter().cloned());
        let m = example_model("spur_pair", &sets);
        let eps = m.meshes[0].common.contact_ratio;
        let slots = m.meshes[0].pair_force_columns();
        assert_eq!(slots, 2, "eps = {eps} needs two columns");
        let cols = columns(
            &m,
            &["m1_force", "m1_pairs", "m1_pair0_force", "m1_pair1_force"],
        );
        let (force, pairs, pair) = (&cols[0], &cols[1], &cols[2..]);
        let scale = force.iter().fold(0.0f64, |a, f| a.max(f.abs()));
        for i in 0..force.len() {
            let sum: f64 = pair.iter().map(|c| c[i]).sum();
            assert!(
                (sum - force[i]).abs() <= SUM_REL * scale,
                "{extra:?} row {i}: {sum} vs {}",
                force[i]
            );
            let touching = pair.iter().filter(|c| c[i] != 0.0).count();
            assert_eq!(touching as f64, pairs[i], "{extra:?} row {i}");
        }
        // Runs of non-zero rows of a column: eps periods of N steps each, to one step (the
        // pair's entry and exit fall between grid times); the first and last are cut by the
        // record's ends.
        let n = m.settings.steps_per_mesh_period as f64;
        for (j, c) in pair.iter().enumerate() {
            let mut runs = Vec::new();
            let mut len = 0usize;
            for x in c {
                if *x != 0.0 {
                    len += 1;
                } else if len > 0 {
                    runs.push(len);
                    len = 0;
                }
            }
            let inner = &runs[1..];
            assert!(inner.len() >= 8, "{extra:?} column {j}: {runs:?}");
            for r in inner {
                assert!(
                    (*r as f64 - eps * n).abs() <= 1.0,
                    "{extra:?} column {j}: run {r} vs eps N = {}",
                    eps * n
                );
            }
        }
    }
}
