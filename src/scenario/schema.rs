//! The scenario file format: a transmission described as a topology of gears, supports, shafts
//! and meshes, plus an operating point and solver settings.
//!
//! Field names carry their unit (`_m`, `_N_m`, `_Ns_m`, `_rad`, ...) exactly as the reference
//! parameter files of `shared/reference/` do, so a value can be checked against its source by
//! eye. Everything is SI except the modification amount `rho_um`, which gear engineers quote in
//! micrometres (converted once, in `model::assemble`).
#![allow(non_snake_case)]

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

/// A whole scenario file. Maps keep the file's order: gear order is DOF order.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub meta: Meta,
    pub operating: Operating,
    #[serde(default)]
    pub solver: SolverSettings,
    pub gears: IndexMap<String, Gear>,
    #[serde(default)]
    pub shafts: IndexMap<String, Shaft>,
    pub meshes: IndexMap<String, Mesh>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub source: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operating {
    /// Gear that receives the input torque (in its own rotation sense).
    pub input_gear: String,
    /// Gear that carries the output (load) torque, against its rotation sense.
    pub output_gear: String,
    pub input_torque_Nm: f64,
    pub input_speed_rpm: f64,
    /// Load torque. Omitted = balanced (input torque times the overall ratio), which keeps the
    /// free rigid rotation of the train at rest. A given value must balance to 1e-6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_torque_Nm: Option<f64>,
}

/// Running sense of a gear: `"cw"` or `"ccw"` (the topology's own type).
pub use crate::topology::Sense as RotationSense;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gear {
    pub teeth: u32,
    pub module_m: f64,
    pub face_width_m: f64,
    /// Base radius: the lever arm of the mesh force (MODEL.md section 1).
    pub base_radius_m: f64,
    pub mass_kg: f64,
    pub polar_inertia_kgm2: f64,
    /// Centre in the global x-y frame (layout and 3D view; the meshes carry their own angle).
    pub center_m: [f64; 2],
    pub rotation: RotationSense,
    #[serde(default)]
    pub runout_m: f64,
    #[serde(default)]
    pub runout_phase_rad: f64,
    pub support: Support,
}

/// Bearing of one gear node: translational springs and dampers to ground (no torsional support).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Support {
    pub kx_N_m: f64,
    pub ky_N_m: f64,
    pub kz_N_m: f64,
    pub cx_Ns_m: f64,
    pub cy_Ns_m: f64,
    pub cz_Ns_m: f64,
}

/// A shaft couples two gear nodes: bending (x, y), axial (z) and torsion (theta).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shaft {
    pub gears: [String; 2],
    pub kt_Nm_rad: f64,
    pub kb_N_m: f64,
    pub kte_N_m: f64,
    pub ct_Nms_rad: f64,
    pub cb_Ns_m: f64,
    pub cte_Ns_m: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    pub driver: String,
    pub driven: String,
    /// psi_s: direction of the contact force on the driven gear (MODEL.md section 1).
    pub line_of_action_rad: f64,
    pub contact_ratio: f64,
    pub k_single_N_m: f64,
    pub k_double_N_m: f64,
    /// Meshing phase p_s as a fraction of the mesh period.
    #[serde(default)]
    pub phase: f64,
    pub damping_Ns_m: f64,
    pub half_backlash_m: f64,
    #[serde(default)]
    pub te_amplitude_m: f64,
    #[serde(default)]
    pub te_phase_rad: f64,
    #[serde(default)]
    pub modification: Modification,
}

/// Tooth profile modification entered as a time-varying backlash (eq. 5).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Modification {
    /// TPMQ rho_s, micrometres.
    #[serde(default)]
    pub rho_um: f64,
    /// TPML xi_s as a fraction of the mesh period; omitted = contact_ratio - 1 (the paper's default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xi: Option<f64>,
    #[serde(default)]
    pub shape: ModificationShape,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModificationShape {
    /// Eq. (5): a linear ramp from rho down to 0 over the window.
    #[default]
    Ramp,
    /// A constant gap rho over the window (a test shape: with rho = F (1/k_s - 1/k_d) over the
    /// whole double-contact zone it makes the static transmission error flat).
    Step,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorKind {
    /// Fixed-step RK4 split at every stiffness and modification breakpoint (MODEL.md section 4).
    #[default]
    Rk4,
    /// Adaptive Dormand-Prince 5(4) (the ode45 equivalent), also split at breakpoints.
    Dopri5,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StartState {
    /// Mean-stiffness static solution, zero velocity (MODEL.md section 3).
    #[default]
    Static,
    /// q = v = 0.
    Rest,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Output grid (and RK4 step) per period of the reference mesh (the first mesh driven by the
    /// input gear).
    #[serde(default = "defaults::steps_per_mesh_period")]
    pub steps_per_mesh_period: u64,
    /// Reference-mesh cycles simulated and thrown away before recording (transient).
    #[serde(default = "defaults::discard_cycles")]
    pub discard_cycles: u64,
    /// Reference-mesh cycles recorded (metrics and trajectory).
    #[serde(default = "defaults::record_cycles")]
    pub record_cycles: u64,
    #[serde(default)]
    pub start: StartState,
    /// Dormand-Prince relative tolerance.
    #[serde(default = "defaults::rtol")]
    pub rtol: f64,
    /// Dormand-Prince absolute tolerance on displacements [m or rad]; velocities use atol times
    /// the reference mesh's angular frequency.
    #[serde(default = "defaults::atol")]
    pub atol: f64,
    /// A mesh deflection beyond this is taken as divergence and stops the run.
    #[serde(default = "defaults::max_deflection_m")]
    pub max_deflection_m: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            integrator: IntegratorKind::default(),
            steps_per_mesh_period: defaults::steps_per_mesh_period(),
            discard_cycles: defaults::discard_cycles(),
            record_cycles: defaults::record_cycles(),
            start: StartState::default(),
            rtol: defaults::rtol(),
            atol: defaults::atol(),
            max_deflection_m: defaults::max_deflection_m(),
        }
    }
}

mod defaults {
    pub fn steps_per_mesh_period() -> u64 {
        100
    }
    pub fn discard_cycles() -> u64 {
        400
    }
    pub fn record_cycles() -> u64 {
        108
    }
    pub fn rtol() -> f64 {
        1e-8
    }
    pub fn atol() -> f64 {
        1e-12
    }
    pub fn max_deflection_m() -> f64 {
        1e-3
    }
}
