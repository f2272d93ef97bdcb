//! Helpers shared by the integration tests.
#![allow(dead_code)]

use geardyn::metrics::RunMetrics;
use geardyn::model::Model;
use geardyn::scenario::{self, Override};
use std::path::PathBuf;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `shared/` beside the checkout, as in CI.
pub fn shared() -> PathBuf {
    repo().join("..").join("shared")
}

pub fn scenario_path(name: &str) -> PathBuf {
    repo().join("runs/dong2016").join(format!("{name}.toml"))
}

pub fn overrides(sets: &[String]) -> Vec<Override> {
    sets.iter()
        .map(|s| s.parse().expect("valid --set"))
        .collect()
}

/// Compile a shipped scenario with `--set` overrides.
pub fn model(name: &str, sets: &[String]) -> Model {
    let loaded =
        scenario::load(&scenario_path(name), &overrides(sets)).unwrap_or_else(|e| panic!("{e}"));
    geardyn::model::compile(&loaded).expect("compiles")
}

/// Compile scenario text.
pub fn model_from_str(text: &str, sets: &[String]) -> Model {
    let loaded =
        scenario::from_str(text, "test.toml", &overrides(sets)).unwrap_or_else(|e| panic!("{e}"));
    geardyn::model::compile(&loaded).expect("compiles")
}

pub fn simulate(model: &Model) -> RunMetrics {
    geardyn::run::simulate(model).expect("run succeeds")
}

/// Simulate and keep one channel (by name) of every recorded step.
pub fn series(model: &Model, channel: &str) -> Vec<f64> {
    let idx = geardyn::sample::channels(model)
        .iter()
        .position(|c| c.name == channel)
        .expect("channel exists");
    let mut out = Vec::new();
    geardyn::solver::Simulation::new(model)
        .run(&mut |s| {
            out.push(s.value(idx));
            Ok(())
        })
        .expect("run succeeds");
    out
}

/// Overrides that make every mesh stiffness constant at `k(mesh)`.
pub fn constant_stiffness(
    model: &Model,
    k: impl Fn(&geardyn::model::MeshModel) -> f64,
) -> Vec<String> {
    let mut sets = Vec::new();
    for m in &model.meshes {
        let k = k(m);
        sets.push(format!("meshes.{}.k_single_N_m={k:e}", m.id));
        sets.push(format!("meshes.{}.k_double_N_m={k:e}", m.id));
    }
    sets
}

pub fn s(items: &[&str]) -> Vec<String> {
    items.iter().map(|x| x.to_string()).collect()
}

/// A single spur pair: g1 (27 teeth, cw) drives g2 (54 teeth, ccw). Lateral masses are huge so
/// the pair is torsional to ~1e-6 and the closed-form single-DOF results apply.
pub const SINGLE_PAIR: &str = r#"
[meta]
name = "single_pair"

[operating]
input_gear = "g1"
output_gear = "g2"
input_torque_Nm = 600.0
input_speed_rpm = 5500.0

[solver]
steps_per_mesh_period = 100
discard_cycles = 100
record_cycles = 20

[gears.g1]
teeth = 27
module_m = 0.003
face_width_m = 0.03
base_radius_m = 0.03805755114182929
mass_kg = 1.0e6
polar_inertia_kgm2 = 0.0009605523218762342
center_m = [0.0, 0.0]
rotation = "cw"
support = { kx_N_m = 5e8, ky_N_m = 5e8, kz_N_m = 2e8, cx_Ns_m = 1e5, cy_Ns_m = 1e5, cz_Ns_m = 1e5 }

[gears.g2]
teeth = 54
module_m = 0.003
face_width_m = 0.03
base_radius_m = 0.07611510228365859
mass_kg = 1.0e6
polar_inertia_kgm2 = 0.01596341055777348
center_m = [0.0, 0.1215]
rotation = "ccw"
support = { kx_N_m = 5e8, ky_N_m = 5e8, kz_N_m = 2e8, cx_Ns_m = 1e5, cy_Ns_m = 1e5, cz_Ns_m = 1e5 }

[meshes.m1]
driver = "g1"
driven = "g2"
line_of_action_rad = 0.34906585039886595
contact_ratio = 1.6987041567932457
k_single_N_m = 6.0e8
k_double_N_m = 6.0e8
damping_Ns_m = 1790.0
half_backlash_m = 7.025e-05
te_amplitude_m = 3.0e-6
"#;
