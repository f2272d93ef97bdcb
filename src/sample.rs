//! What the solver hands to sinks: one sample per recorded step, and the channel layout that
//! names, types and units every value. The solver knows no file format; sinks know no physics.

use crate::model::{DOF_NAMES, Model};
use serde::Serialize;

/// One mesh at one recorded instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct MeshSample {
    pub lambda_m: f64,
    pub k_n_m: f64,
    pub g_m: f64,
    pub force_n: f64,
    pub kv: f64,
    pub contact: i8,
}

/// One recorded step.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    pub t_s: f64,
    /// Displacements, DOF order of the model (per gear x, y, z, theta).
    pub q: &'a [f64],
    pub v: &'a [f64],
    pub meshes: &'a [MeshSample],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ChannelType {
    Float64,
    Int8,
}

/// One column of the trajectory.
#[derive(Debug, Clone, Serialize)]
pub struct Channel {
    pub name: String,
    #[serde(rename = "type")]
    pub ty: ChannelType,
    pub unit: &'static str,
    pub meaning: String,
}

/// Quantities of a gear, in column order, with unit and meaning.
pub const GEAR_QUANTITIES: [(&str, &str, &str); 8] = [
    ("x", "m", "displacement of the centre along global x"),
    ("y", "m", "displacement of the centre along global y"),
    ("z", "m", "axial displacement"),
    (
        "theta",
        "rad",
        "vibratory rotation in the gear's own running sense",
    ),
    ("vx", "m/s", "velocity along x"),
    ("vy", "m/s", "velocity along y"),
    ("vz", "m/s", "axial velocity"),
    (
        "omega",
        "rad/s",
        "vibratory angular velocity (nominal speed excluded)",
    ),
];

/// Quantities of a mesh, in column order.
pub const MESH_QUANTITIES: [(&str, &str, &str); 6] = [
    (
        "lambda",
        "m",
        "mesh deflection along the line of action, eq. (2)",
    ),
    ("k", "N/m", "mesh stiffness (rectangular wave)"),
    ("g", "m", "profile-modification gap, eq. (5)"),
    (
        "force",
        "N",
        "dynamic mesh force, damping included, eqs. (1) and (6)",
    ),
    (
        "kv",
        "1",
        "dynamic load factor: force / nominal static force",
    ),
    ("contact", "1", "1 drive side, 0 separated, -1 back side"),
];

/// The full channel layout of a model: `t`, then per gear, then per mesh.
pub fn channels(model: &Model) -> Vec<Channel> {
    let mut out = vec![Channel {
        name: "t".into(),
        ty: ChannelType::Float64,
        unit: "s",
        meaning: "simulation time".into(),
    }];
    for g in &model.gears {
        for (q, unit, meaning) in GEAR_QUANTITIES {
            out.push(Channel {
                name: format!("{}_{q}", g.id),
                ty: ChannelType::Float64,
                unit,
                meaning: format!("gear {}: {meaning}", g.id),
            });
        }
    }
    for m in &model.meshes {
        for (q, unit, meaning) in MESH_QUANTITIES {
            out.push(Channel {
                name: format!("{}_{q}", m.id),
                ty: if q == "contact" {
                    ChannelType::Int8
                } else {
                    ChannelType::Float64
                },
                unit,
                meaning: format!("mesh {}: {meaning}", m.id),
            });
        }
    }
    debug_assert_eq!(DOF_NAMES.len() * 2, GEAR_QUANTITIES.len());
    out
}

impl Sample<'_> {
    /// The value of channel `i` of [`channels`], as f64 (contact as -1, 0, 1).
    #[inline]
    pub fn value(&self, i: usize) -> f64 {
        if i == 0 {
            return self.t_s;
        }
        let n_gears = self.q.len() / 4;
        let i = i - 1;
        if i < n_gears * 8 {
            let (g, k) = (i / 8, i % 8);
            return if k < 4 {
                self.q[g * 4 + k]
            } else {
                self.v[g * 4 + k - 4]
            };
        }
        let i = i - n_gears * 8;
        let m = &self.meshes[i / 6];
        match i % 6 {
            0 => m.lambda_m,
            1 => m.k_n_m,
            2 => m.g_m,
            3 => m.force_n,
            4 => m.kv,
            _ => m.contact as f64,
        }
    }
}
