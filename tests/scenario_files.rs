//! The shipped scenarios equal the parameter sets of shared/reference/ (the source of truth)
//! to 1e-12 relative: the TOML files are generated with shortest round-trip floats, so any
//! larger difference is a transcription error.

mod common;

use geardyn::scenario::RotationSense;
use serde_json::Value;

const REL: f64 = 1e-12;

fn close(what: &str, ours: f64, theirs: &Value) {
    let theirs = theirs
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: JSON value {theirs} is not a number"));
    let scale = ours.abs().max(theirs.abs());
    assert!(
        (ours - theirs).abs() <= REL * scale || (ours == 0.0 && theirs == 0.0),
        "{what}: scenario {ours:e} != JSON {theirs:e}"
    );
}

fn check(name: &str, json_file: &str) {
    let path = common::shared().join("reference").join(json_file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (CI has shared/ beside the checkout)",
            path.display()
        )
    });
    let p: Value = serde_json::from_str(&text).unwrap();
    let model = common::model(name, &[]);
    let sc = &model.scenario;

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
        let sense = if ours.rotation == RotationSense::Cw {
            "cw"
        } else {
            "ccw"
        };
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
            compiled.stage as u64,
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
            compiled.period_s,
            &s["mesh_period_nominal_s"],
        );
        close(
            &format!("{id}.static_force"),
            compiled.static_force_n,
            &s["static_force_N"],
        );
    }
}

#[test]
fn reference_toml_equals_json() {
    check("reference", "dong2016_reference.json");
}

#[test]
fn calibrated_toml_equals_json() {
    check("calibrated", "dong2016_calibrated.json");
}

#[test]
fn symmetric_toml_equals_json() {
    check("symmetric", "dong2016_symmetric_variant.json");
}
