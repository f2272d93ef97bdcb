//! A small catalogue of test trains: a single pair, an idler train, one with ids that contain
//! `_`; the power split is the shipped Dong reference (`runs/dong2016/reference.toml`).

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

/// Three gears in a row: g1 (20 teeth) drives the idler g2 (30), which drives g3 (40). Two
/// meshes in two stages on one power path; 3 mm module, 20 deg.
pub const IDLER: &str = r#"
[meta]
name = "idler"

[operating]
input_gear = "g1"
output_gear = "g3"
input_torque_Nm = 100.0
input_speed_rpm = 3000.0

[solver]
steps_per_mesh_period = 64
discard_cycles = 60
record_cycles = 12

[gears.g1]
teeth = 20
module_m = 0.003
face_width_m = 0.02
base_radius_m = 0.028190778623577251
mass_kg = 0.5
polar_inertia_kgm2 = 2.5e-4
center_m = [0.0, 0.0]
rotation = "cw"
support = { kx_N_m = 5e8, ky_N_m = 5e8, kz_N_m = 2e8, cx_Ns_m = 500.0, cy_Ns_m = 500.0, cz_Ns_m = 300.0 }

[gears.g2]
teeth = 30
module_m = 0.003
face_width_m = 0.02
base_radius_m = 0.042286167935365876
mass_kg = 1.1
polar_inertia_kgm2 = 1.2e-3
center_m = [0.075, 0.0]
rotation = "ccw"
support = { kx_N_m = 5e8, ky_N_m = 5e8, kz_N_m = 2e8, cx_Ns_m = 500.0, cy_Ns_m = 500.0, cz_Ns_m = 300.0 }

[gears.g3]
teeth = 40
module_m = 0.003
face_width_m = 0.02
base_radius_m = 0.056381557247154502
mass_kg = 2.0
polar_inertia_kgm2 = 4.0e-3
center_m = [0.18, 0.0]
rotation = "cw"
support = { kx_N_m = 5e8, ky_N_m = 5e8, kz_N_m = 2e8, cx_Ns_m = 500.0, cy_Ns_m = 500.0, cz_Ns_m = 300.0 }

[meshes.m1]
driver = "g1"
driven = "g2"
line_of_action_rad = -1.2217304763960306
contact_ratio = 1.6
k_single_N_m = 3.0e8
k_double_N_m = 5.2e8
damping_Ns_m = 900.0
half_backlash_m = 5.0e-5

[meshes.m2]
driver = "g2"
driven = "g3"
line_of_action_rad = 1.2217304763960306
contact_ratio = 1.65
k_single_N_m = 3.2e8
k_double_N_m = 5.6e8
damping_Ns_m = 900.0
half_backlash_m = 5.0e-5
"#;

/// The single pair with ids that contain `_` (and a gear id that starts like a mesh id), so
/// nothing may split a channel name at its first `_`.
pub fn underscore_ids() -> String {
    SINGLE_PAIR
        .replace("\"g1\"", "\"sun_gear\"")
        .replace("\"g2\"", "\"m1_ring\"")
        .replace("[gears.g1]", "[gears.sun_gear]")
        .replace("[gears.g2]", "[gears.m1_ring]")
        .replace("[meshes.m1]", "[meshes.mesh_a]")
}
