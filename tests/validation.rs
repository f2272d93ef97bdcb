//! Bad input is refused before anything runs, with a message naming the field and its line.

mod common;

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
    assert_error(
        &e,
        "gears.g4",
        Some(table_line),
        "missing field `polar_inertia_kgm2`",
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
            "must be in (1, 2)",
        ),
        (
            "[meshes.m1]",
            "contact_ratio",
            "contact_ratio = 1.0",
            "meshes.m1.contact_ratio",
            "must be in (1, 2)",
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
        l.scenario
            .meshes
            .values()
            .all(|m| m.modification.rho_um == 6.0)
    );
    assert!(
        l.resolved_toml.contains("rho_um = 6"),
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
