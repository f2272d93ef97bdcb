//! Scenarios: the shipped files equal the parameter sets of shared/reference/ (the source of
//! truth) to 1e-12 relative (the TOML files are generated with shortest round-trip floats, so any
//! larger difference is a transcription error; the tests read the copy in tests/data and check it
//! against shared/ when that stands beside the clone), and bad input is refused before anything
//! runs, with the field and its line.

use crate::common;

use serde_json::Value;

const REL: f64 = 1e-12;

/// `ours` may be an optional scenario field (derived from geometry when absent): the reference
/// sets give every one of them, so absence is a failure here.
fn close(what: &str, ours: impl Into<Option<f64>>, theirs: &Value) {
    let ours = ours
        .into()
        .unwrap_or_else(|| panic!("{what}: not given in the scenario"));
    let theirs = theirs
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: JSON value {theirs} is not a number"));
    let scale = ours.abs().max(theirs.abs());
    assert!(
        (ours - theirs).abs() <= REL * scale || (ours == 0.0 && theirs == 0.0),
        "{what}: scenario {ours:e} != JSON {theirs:e}"
    );
}

const SETS: [(&str, &str); 3] = [
    ("reference", "dong2016_reference.json"),
    ("calibrated", "dong2016_calibrated.json"),
    ("symmetric", "dong2016_symmetric_variant.json"),
];

#[test]
fn vendored_reference_data_equals_shared() {
    let Some(shared) = common::shared() else {
        eprintln!("no ../shared beside the checkout: the vendored copy is checked in CI only");
        return;
    };
    for (_, json) in SETS {
        let ours = std::fs::read(common::data().join("reference").join(json)).unwrap();
        let theirs = std::fs::read(shared.join("reference").join(json)).unwrap();
        assert!(
            ours == theirs,
            "tests/data/reference/{json} differs from shared/reference/{json}: copy it again"
        );
    }
}

fn check(name: &str, json_file: &str) {
    let path = common::data().join("reference").join(json_file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let p: Value = serde_json::from_str(&text).unwrap();
    let valid = geardyn::scenario::load(&common::scenario_path(name), &[]).unwrap();
    let model = geardyn::model::compile(valid.clone()).model;
    let sc = valid.scenario();

    close("T1", sc.operating.input_torque_Nm, &p["operating"]["T1_Nm"]);
    close(
        "n1",
        sc.operating.input_speed_rpm,
        &p["operating"]["n1_rpm"],
    );
    close(
        "T6 (balanced)",
        model.output_torque_nm,
        &p["operating"]["T6_Nm"],
    );

    let gears = p["gears"].as_array().unwrap();
    assert_eq!(gears.len(), sc.gears.len());
    for (g, (id, ours)) in gears.iter().zip(&sc.gears) {
        let gid = format!("g{}", g["id"]);
        assert_eq!(id, &gid);
        assert_eq!(ours.teeth as u64, g["z"].as_u64().unwrap(), "{id} teeth");
        close(&format!("{id}.module"), ours.module_m, &g["module_m"]);
        close(
            &format!("{id}.face_width"),
            ours.face_width_m,
            &g["face_width_m"],
        );
        close(
            &format!("{id}.base_radius"),
            ours.base_radius_m,
            &g["base_radius_m"],
        );
        close(&format!("{id}.mass"), ours.mass_kg, &g["mass_kg"]);
        close(
            &format!("{id}.inertia"),
            ours.polar_inertia_kgm2,
            &g["polar_inertia_kgm2"],
        );
        close(
            &format!("{id}.center.x"),
            ours.center_m[0],
            &g["center_xy_m"][0],
        );
        close(
            &format!("{id}.center.y"),
            ours.center_m[1],
            &g["center_xy_m"][1],
        );
        close(&format!("{id}.runout"), ours.runout_m, &g["runout_m"]);
        close(
            &format!("{id}.runout_phase"),
            ours.runout_phase_rad,
            &g["runout_phase_rad"],
        );
        let sense = ours.rotation.name();
        assert_eq!(
            sense,
            g["rotation_sense"].as_str().unwrap(),
            "{id} rotation"
        );
        let b = &g["bearing"];
        let s = &ours.support;
        for (k, v) in [
            ("kx_N_m", s.kx_N_m),
            ("ky_N_m", s.ky_N_m),
            ("kz_N_m", s.kz_N_m),
            ("cx_Ns_m", s.cx_Ns_m),
            ("cy_Ns_m", s.cy_Ns_m),
            ("cz_Ns_m", s.cz_Ns_m),
        ] {
            close(&format!("{id}.support.{k}"), v, &b[k]);
        }
        let speed = &p["operating"]["speeds_rad_s"][g["id"].to_string()];
        close(
            &format!("{id} speed"),
            model.gears[sc.gears.get_index_of(id).unwrap()].speed_rad_s,
            speed,
        );
    }

    let shafts = p["shafts"].as_array().unwrap();
    assert_eq!(shafts.len(), sc.shafts.len());
    for (s, ours) in shafts.iter().zip(sc.shafts.values()) {
        let gs: Vec<String> = s["gears"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| format!("g{g}"))
            .collect();
        assert_eq!(ours.gears.to_vec(), gs);
        for (k, v) in [
            ("kt_Nm_rad", ours.kt_Nm_rad),
            ("kb_N_m", ours.kb_N_m),
            ("kte_N_m", ours.kte_N_m),
            ("ct_Nms_rad", ours.ct_Nms_rad),
            ("cb_Ns_m", ours.cb_Ns_m),
            ("cte_Ns_m", ours.cte_Ns_m),
        ] {
            close(&format!("shaft {}.{k}", s["id"]), v, &s[k]);
        }
    }

    let meshes = p["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), sc.meshes.len());
    for (s, ((id, ours), compiled)) in meshes.iter().zip(sc.meshes.iter().zip(&model.meshes)) {
        assert_eq!(id, &format!("m{}", s["s"]));
        assert_eq!(ours.driver, format!("g{}", s["driver"]));
        assert_eq!(ours.driven, format!("g{}", s["driven"]));
        assert_eq!(
            compiled.common.stage as u64,
            s["stage"].as_u64().unwrap(),
            "{id} stage"
        );
        close(&format!("{id}.psi"), ours.line_of_action_rad, &s["psi_rad"]);
        close(
            &format!("{id}.contact_ratio"),
            ours.contact_ratio,
            &s["contact_ratio"],
        );
        close(
            &format!("{id}.k_single"),
            ours.k_single_N_m,
            &s["k_single_N_m"],
        );
        close(
            &format!("{id}.k_double"),
            ours.k_double_N_m,
            &s["k_double_N_m"],
        );
        close(
            &format!("{id}.k_mean"),
            compiled.k_mean_n_m(),
            &s["k_mean_N_m"],
        );
        close(&format!("{id}.phase"), ours.phase, &s["phase"]);
        close(&format!("{id}.damping"), ours.damping_Ns_m, &s["c_m_Ns_m"]);
        close(
            &format!("{id}.half_backlash"),
            ours.half_backlash_m,
            &s["half_backlash_m"],
        );
        close(
            &format!("{id}.te_amplitude"),
            ours.te_amplitude_m,
            &s["te_amplitude_m"],
        );
        close(
            &format!("{id}.te_phase"),
            ours.te_phase_rad,
            &s["te_phase_rad"],
        );
        close(
            &format!("{id}.rho"),
            ours.modification.rho_um * 1e-6,
            &s["rho_m"],
        );
        close(&format!("{id}.xi"), ours.modification.xi.unwrap(), &s["xi"]);
        close(
            &format!("{id}.period"),
            compiled.common.period_s,
            &s["mesh_period_nominal_s"],
        );
        close(
            &format!("{id}.static_force"),
            compiled.common.static_force_n,
            &s["static_force_N"],
        );
    }
}

#[test]
fn shipped_scenarios_equal_the_reference_json() {
    for (name, json) in SETS {
        check(name, json);
    }
}

// Bad input is refused before anything runs, with a message naming the field and its line.

use geardyn::scenario::{self, InputErrors};

fn reference_text() -> String {
    std::fs::read_to_string(common::scenario_path("reference")).unwrap()
}

/// Line (1-based) of the first line of `text` that starts with `prefix` after `after`.
fn line_of(text: &str, after: &str, prefix: &str) -> usize {
    let start = text
        .lines()
        .position(|l| l.trim() == after)
        .unwrap_or_else(|| panic!("no {after}"));
    start
        + 1
        + text
            .lines()
            .skip(start)
            .position(|l| l.trim_start().starts_with(prefix))
            .unwrap()
}

fn errors(text: &str, sets: &[&str]) -> InputErrors {
    let o = common::overrides(&common::s(sets));
    match scenario::from_str(text, "reference.toml", &o) {
        Ok(_) => panic!("accepted bad input"),
        Err(e) => e,
    }
}

/// The message names `field`, carries `line` (if given) and says `what`.
fn assert_error(e: &InputErrors, field: &str, line: Option<usize>, what: &str) {
    let shown = e.to_string();
    let hit =
        e.0.iter()
            .find(|x| x.field.as_deref() == Some(field))
            .unwrap_or_else(|| panic!("no error for {field}: {shown}"));
    if let Some(line) = line {
        assert_eq!(hit.line_col.map(|l| l.0), Some(line), "{shown}");
        assert!(
            shown.contains(&format!("reference.toml:{line}:")),
            "{shown}"
        );
    }
    assert!(shown.contains(what), "`{what}` not in: {shown}");
}

fn replace_in(text: &str, table: &str, key: &str, new_line: &str) -> (String, usize) {
    let line = line_of(text, table, key);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[line - 1] = new_line.to_string();
    (lines.join("\n") + "\n", line)
}

#[test]
fn unknown_key() {
    let text = reference_text();
    let (bad, line) = replace_in(&text, "[gears.g3]", "mass_kg", "mas_kg = 2.56");
    let e = errors(&bad, &[]);
    assert_error(&e, "gears.g3.mas_kg", Some(line), "unknown field `mas_kg`");
}

#[test]
fn wrong_type() {
    let text = reference_text();
    let (bad, line) = replace_in(
        &text,
        "[meshes.m2]",
        "contact_ratio",
        "contact_ratio = \"high\"",
    );
    let e = errors(&bad, &[]);
    assert_error(&e, "meshes.m2.contact_ratio", Some(line), "invalid type");
}

#[test]
fn missing_field() {
    let text = reference_text();
    let (bad, _) = replace_in(&text, "[gears.g4]", "polar_inertia_kgm2", "");
    let e = errors(&bad, &[]);
    let table_line = line_of(&text, "[gears.g4]", "teeth") - 1;
    // Optional in the file (derivable from geometry), so the derivation names what to give.
    assert_error(
        &e,
        "gears.g4.polar_inertia_kgm2",
        Some(table_line),
        "give polar_inertia_kgm2, or bore_radius_m",
    );
}

#[test]
fn non_physical_values_in_the_file() {
    let text = reference_text();
    let cases = [
        (
            "[gears.g2]",
            "mass_kg",
            "mass_kg = -5.0",
            "gears.g2.mass_kg",
            "must be > 0",
        ),
        (
            "[gears.g5.support]",
            "ky_N_m",
            "ky_N_m = 0.0",
            "gears.g5.support.ky_N_m",
            "must be > 0",
        ),
        (
            "[meshes.m3]",
            "k_double_N_m",
            "k_double_N_m = 0.0",
            "meshes.m3.k_double_N_m",
            "must be > 0",
        ),
        (
            "[meshes.m1]",
            "contact_ratio",
            "contact_ratio = 2.3",
            "meshes.m1.contact_ratio",
            "outside (1, 2)",
        ),
        (
            "[meshes.m1]",
            "contact_ratio",
            "contact_ratio = 1.0",
            "meshes.m1.contact_ratio",
            "must be in (1, 4)",
        ),
        (
            "[meshes.m4.modification]",
            "xi",
            "xi = 0.0",
            "meshes.m4.modification.xi",
            "must be in (0, 1]",
        ),
        (
            "[meshes.m4.modification]",
            "xi",
            "xi = -0.2",
            "meshes.m4.modification.xi",
            "must be in (0, 1]",
        ),
        (
            "[shafts.s23]",
            "kt_Nm_rad",
            "kt_Nm_rad = -1.0",
            "shafts.s23.kt_Nm_rad",
            "must be > 0",
        ),
    ];
    for (table, key, new, field, what) in cases {
        let (bad, line) = replace_in(&text, table, key, new);
        assert_error(&errors(&bad, &[]), field, Some(line), what);
    }
}

#[test]
fn mesh_naming_an_unknown_gear() {
    let text = reference_text();
    let (bad, line) = replace_in(&text, "[meshes.m3]", "driver", "driver = \"g9\"");
    assert_error(
        &errors(&bad, &[]),
        "meshes.m3.driver",
        Some(line),
        "unknown gear `g9`",
    );
}

#[test]
fn disconnected_train() {
    let text = reference_text();
    let g1 = text.split("[gears.g2]").next().unwrap();
    let g7 = g1[g1.find("[gears.g1]").unwrap()..].replace("[gears.g1", "[gears.g7");
    let bad = format!("{text}\n{g7}");
    let line = bad.lines().position(|l| l == "[gears.g7]").unwrap() + 1;
    assert_error(
        &errors(&bad, &[]),
        "gears.g7",
        Some(line),
        "disconnected train",
    );
}

#[test]
fn unbalanced_output_torque() {
    let text = reference_text().replace(
        "input_speed_rpm = 5500.0",
        "input_speed_rpm = 5500.0\noutput_torque_Nm = 3000.0",
    );
    let line = line_of(&text, "[operating]", "output_torque_Nm");
    assert_error(
        &errors(&text, &[]),
        "operating.output_torque_Nm",
        Some(line),
        "unbalanced output torque",
    );
    // The balanced value itself is accepted.
    let ok = reference_text().replace(
        "input_speed_rpm = 5500.0",
        "input_speed_rpm = 5500.0\noutput_torque_Nm = 3600.0",
    );
    scenario::from_str(&ok, "reference.toml", &[]).expect("balanced torque accepted");
}

#[test]
fn bad_overrides_name_the_set() {
    let text = reference_text();
    let e = errors(&text, &["meshes.m1.modification.rho_um=-3"]);
    assert_error(
        &e,
        "meshes.m1.modification.rho_um",
        None,
        "--set meshes.m1.modification.rho_um",
    );
    let e = errors(&text, &["meshes.m9.phase=0.1"]);
    assert_error(&e, "meshes.m9.phase", None, "no mesh `m9`");
    let e = errors(&text, &["meshes.*.modification.rhoo_um=6"]);
    assert!(e.to_string().contains("unknown field `rhoo_um`"), "{e}");
    let e = errors(&text, &["gears.*.mass_kg=heavy"]);
    assert!(e.to_string().contains("invalid type"), "{e}");
}

#[test]
fn wildcard_override_reaches_every_mesh() {
    let o = common::overrides(&common::s(&["meshes.*.modification.rho_um=6"]));
    let l = scenario::from_str(&reference_text(), "reference.toml", &o).unwrap();
    assert!(
        l.scenario()
            .meshes
            .values()
            .all(|m| m.modification.rho_um == 6.0)
    );
    assert!(
        l.provenance().resolved_toml.contains("rho_um = 6"),
        "resolved text keeps the override"
    );
}

#[test]
fn cli_refuses_bad_input_and_writes_nothing() {
    let out = std::env::temp_dir().join(format!("geardyn-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args([
            "run",
            common::scenario_path("reference").to_str().unwrap(),
            "--set",
            "meshes.m2.contact_ratio=2.5",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!status.status.success());
    let err = String::from_utf8_lossy(&status.stderr);
    assert!(
        err.contains("meshes.m2.contact_ratio") && err.contains("(1, 2)"),
        "{err}"
    );
    assert!(!out.exists(), "nothing may be written for invalid input");
}
