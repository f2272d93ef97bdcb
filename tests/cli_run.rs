//! `geardyn run` end to end: files, columns, units, row count, summary.

mod common;

use parquet::file::reader::{FileReader, SerializedFileReader};
use std::process::Command;

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("geardyn-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn run_writes_trajectory_and_summary() {
    let out = tmp("run");
    let st = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(["run", common::scenario_path("reference").to_str().unwrap()])
        .args([
            "--set",
            "meshes.*.modification.rho_um=9",
            "--every",
            "2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );

    let file = std::fs::File::open(out.join("trajectory.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata().file_metadata();
    assert_eq!(
        meta.num_rows(),
        108 * 100 / 2,
        "108 cycles x 100 steps, every 2nd"
    );
    let kv = meta.key_value_metadata().unwrap();
    let toml = kv
        .iter()
        .find(|k| k.key == "geardyn.scenario_toml")
        .and_then(|k| k.value.clone())
        .unwrap();
    assert!(toml.contains("rho_um = 9"), "resolved scenario stored");

    let schema =
        parquet::arrow::parquet_to_arrow_schema(meta.schema_descr(), meta.key_value_metadata())
            .unwrap();
    assert_eq!(schema.fields().len(), 1 + 6 * 8 + 4 * 6);
    let unit = |name: &str| {
        schema
            .field_with_name(name)
            .unwrap()
            .metadata()
            .get("unit")
            .cloned()
            .unwrap()
    };
    assert_eq!(unit("t"), "s");
    assert_eq!(unit("g3_theta"), "rad");
    assert_eq!(unit("g6_vy"), "m/s");
    assert_eq!(unit("m4_force"), "N");
    assert_eq!(unit("m1_k"), "N/m");
    assert_eq!(
        schema.field_with_name("m2_contact").unwrap().data_type(),
        &arrow::datatypes::DataType::Int8
    );

    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["rows_written"], 5400);
    assert_eq!(
        summary["scenario"]["meshes"]["m3"]["modification"]["rho_um"],
        9.0
    );
    let model = common::model("reference", &common::s(&["meshes.*.modification.rho_um=9"]));
    let metrics = common::simulate(&model);
    for (i, m) in metrics.meshes.iter().enumerate() {
        assert_eq!(
            summary["metrics"]["meshes"][i]["peak_kv"].as_f64().unwrap(),
            m.peak_kv,
            "deterministic"
        );
    }
    // No temporary files remain.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left {name}");
    }
}

#[test]
fn divergence_is_reported_with_time_and_place() {
    // At 500 rpm, 8 steps per mesh period are 0.55 ms: omega h = 26 at the 7.5 kHz mode, far
    // beyond RK4's stability limit of 2.8, so the run blows up within a few cycles.
    let out = tmp("diverge");
    let st = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(["run", common::scenario_path("reference").to_str().unwrap()])
        .args([
            "--set",
            "solver.steps_per_mesh_period=8",
            "--set",
            "operating.input_speed_rpm=500",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!st.status.success());
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("diverged at t =") && err.contains("exceeds solver.max_deflection_m"),
        "{err}"
    );
    assert!(!out.exists(), "a failed run leaves no folder behind");
}

#[test]
fn modes_json_lists_every_dof() {
    let st = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args([
            "modes",
            common::scenario_path("reference").to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(st.status.success());
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 24);
    assert!((v[1]["frequency_hz"].as_f64().unwrap() - 491.32).abs() < 0.01);
}
