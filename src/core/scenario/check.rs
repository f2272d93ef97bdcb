//! The checker every validation pass reports to, and the plausible ranges it checks against.
//! Each problem is recorded at its field (file:line:col, or the `--set` that gave the value),
//! and checking goes on, so one run of validation reports every problem.

use super::{InputError, InputErrors, SourceMap};

/// Ranges beyond which a value cannot describe a gear train (refused, with the range named).
/// They are wide on purpose: they stop overflow, 0 Hz modes and runs that cannot end, not
/// unusual designs.
#[derive(Debug, Clone, Copy)]
pub struct Plausible {
    pub speed_rpm: (f64, f64),
    pub torque_nm: (f64, f64),
    pub mass_kg: (f64, f64),
    pub inertia_kgm2: (f64, f64),
    /// Translational stiffness of supports, shafts and meshes [N/m].
    pub stiffness_n_m: (f64, f64),
    pub torsional_stiffness_nm_rad: (f64, f64),
    /// Any damping coefficient [N s/m or N m s/rad].
    pub damping: (f64, f64),
    /// Module, face width, radii [m].
    pub size_m: (f64, f64),
    /// Gear centre coordinates [m].
    pub position_m: f64,
    /// Backlash, run-out and transmission-error amplitude [m].
    pub small_length_m: (f64, f64),
    pub teeth: (u32, u32),
    pub modification_um: (f64, f64),
    pub steps_per_mesh_period: (u64, u64),
    /// Discarded plus recorded reference-mesh cycles.
    pub cycles: u64,
    pub rtol: (f64, f64),
    pub atol: (f64, f64),
}

pub const PLAUSIBLE: Plausible = Plausible {
    speed_rpm: (1e-3, 1e6),
    torque_nm: (1e-6, 1e9),
    mass_kg: (1e-6, 1e9),
    inertia_kgm2: (1e-12, 1e9),
    stiffness_n_m: (1e2, 1e13),
    torsional_stiffness_nm_rad: (1e-3, 1e12),
    damping: (0.0, 1e9),
    size_m: (1e-5, 10.0),
    position_m: 100.0,
    small_length_m: (0.0, 1e-2),
    teeth: (3, 10_000),
    modification_um: (0.0, 1e3),
    steps_per_mesh_period: (8, 1_000_000),
    cycles: 1_000_000_000,
    // Below 1e-13 a double cannot tell the difference: the step size would shrink for ever.
    rtol: (1e-13, 0.1),
    atol: (1e-20, 1.0),
};

/// Collects every problem of one scenario.
pub(crate) struct Checker<'a> {
    map: &'a SourceMap,
    touched: &'a [String],
    errors: Vec<InputError>,
}

impl<'a> Checker<'a> {
    pub(crate) fn new(map: &'a SourceMap, touched: &'a [String]) -> Self {
        Self {
            map,
            touched,
            errors: Vec::new(),
        }
    }

    /// No problem found so far.
    pub(crate) fn is_clean(&self) -> bool {
        self.errors.is_empty()
    }

    /// Every problem found.
    pub(crate) fn into_errors(self) -> InputErrors {
        InputErrors(self.errors)
    }

    pub(crate) fn fail(&mut self, path: &str, message: String) {
        let mut e = self.map.error_at(path, message);
        if self.touched.iter().any(|t| t == path) {
            // The bad value came from the command line, not from the file.
            e.origin = format!("--set {path}");
            e.line_col = None;
        }
        self.errors.push(e);
    }

    pub(crate) fn finite(&mut self, path: &str, v: f64) -> bool {
        if !v.is_finite() {
            self.fail(path, format!("must be a finite number, got {v}"));
            return false;
        }
        true
    }

    /// lo <= v <= hi. Zero and negative values get the plain "must be > 0" / ">= 0"; values
    /// beyond the plausible range name the range.
    pub(crate) fn range(&mut self, path: &str, v: f64, (lo, hi): (f64, f64), unit: &str) {
        if !self.finite(path, v) {
            return;
        }
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        let message = if lo > 0.0 && v <= 0.0 {
            format!("must be > 0, got {v}")
        } else if v < 0.0 && lo == 0.0 {
            format!("must be >= 0, got {v}")
        } else if v < lo {
            format!(
                "must be at least {lo:e}{unit} (below that no gear train is plausible), got {v:e}"
            )
        } else if v > hi {
            format!(
                "must be at most {hi:e}{unit} (beyond that no gear train is plausible), got {v:e}"
            )
        } else {
            return;
        };
        self.fail(path, message);
    }

    pub(crate) fn name(&mut self, path: &str, name: &str) {
        if let Err(m) = crate::names::check(name) {
            self.fail(path, format!("invalid id: {m}"));
        }
    }
}
