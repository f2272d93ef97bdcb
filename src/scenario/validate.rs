//! Physical plausibility of a scenario, checked field by field before anything runs.

use super::{InputError, InputErrors, Scenario, SourceMap};
use crate::model::topology;

/// Collects every problem of one scenario.
struct Checker<'a> {
    map: &'a SourceMap,
    touched: &'a [String],
    errors: Vec<InputError>,
}

impl Checker<'_> {
    fn fail(&mut self, path: &str, message: String) {
        let mut e = self.map.error_at(path, message);
        if self.touched.iter().any(|t| t == path) {
            // The bad value came from the command line, not from the file.
            e.origin = format!("--set {path}");
            e.line_col = None;
        }
        self.errors.push(e);
    }

    fn finite(&mut self, path: &str, v: f64) -> bool {
        if !v.is_finite() {
            self.fail(path, format!("must be a finite number, got {v}"));
            return false;
        }
        true
    }

    fn positive(&mut self, path: &str, v: f64) {
        if self.finite(path, v) && v <= 0.0 {
            self.fail(path, format!("must be > 0, got {v}"));
        }
    }

    fn non_negative(&mut self, path: &str, v: f64) {
        if self.finite(path, v) && v < 0.0 {
            self.fail(path, format!("must be >= 0, got {v}"));
        }
    }

    fn within(&mut self, path: &str, v: f64, lo: f64, hi: f64, what: &str) {
        if self.finite(path, v) && !(v > lo && v < hi) {
            self.fail(path, format!("{what}, got {v}"));
        }
    }
}

pub fn validate(sc: &Scenario, map: &SourceMap, touched: &[String]) -> Result<(), InputErrors> {
    let mut c = Checker {
        map,
        touched,
        errors: Vec::new(),
    };
    let op = &sc.operating;
    c.non_negative("operating.input_torque_Nm", op.input_torque_Nm);
    c.positive("operating.input_speed_rpm", op.input_speed_rpm);
    if let Some(t) = op.output_torque_Nm {
        c.finite("operating.output_torque_Nm", t);
    }

    for (id, g) in &sc.gears {
        let p = |f: &str| format!("gears.{id}.{f}");
        if g.teeth == 0 {
            c.fail(&p("teeth"), "must be >= 1".into());
        }
        c.positive(&p("module_m"), g.module_m);
        c.positive(&p("face_width_m"), g.face_width_m);
        c.positive(&p("base_radius_m"), g.base_radius_m);
        c.positive(&p("mass_kg"), g.mass_kg);
        c.positive(&p("polar_inertia_kgm2"), g.polar_inertia_kgm2);
        c.finite(&p("center_m"), g.center_m[0] + g.center_m[1]);
        c.non_negative(&p("runout_m"), g.runout_m);
        c.finite(&p("runout_phase_rad"), g.runout_phase_rad);
        let s = &g.support;
        for (f, v) in [
            ("kx_N_m", s.kx_N_m),
            ("ky_N_m", s.ky_N_m),
            ("kz_N_m", s.kz_N_m),
        ] {
            c.positive(&p(&format!("support.{f}")), v);
        }
        for (f, v) in [
            ("cx_Ns_m", s.cx_Ns_m),
            ("cy_Ns_m", s.cy_Ns_m),
            ("cz_Ns_m", s.cz_Ns_m),
        ] {
            c.non_negative(&p(&format!("support.{f}")), v);
        }
    }

    for (id, s) in &sc.shafts {
        let p = |f: &str| format!("shafts.{id}.{f}");
        for (f, v) in [
            ("kt_Nm_rad", s.kt_Nm_rad),
            ("kb_N_m", s.kb_N_m),
            ("kte_N_m", s.kte_N_m),
        ] {
            c.positive(&p(f), v);
        }
        for (f, v) in [
            ("ct_Nms_rad", s.ct_Nms_rad),
            ("cb_Ns_m", s.cb_Ns_m),
            ("cte_Ns_m", s.cte_Ns_m),
        ] {
            c.non_negative(&p(f), v);
        }
    }

    for (id, m) in &sc.meshes {
        let p = |f: &str| format!("meshes.{id}.{f}");
        c.finite(&p("line_of_action_rad"), m.line_of_action_rad);
        c.within(
            &p("contact_ratio"),
            m.contact_ratio,
            1.0,
            2.0,
            "contact ratio must be in (1, 2) for the two-zone stiffness wave",
        );
        c.positive(&p("k_single_N_m"), m.k_single_N_m);
        c.positive(&p("k_double_N_m"), m.k_double_N_m);
        if c.finite(&p("phase"), m.phase) && !(0.0..1.0).contains(&m.phase) {
            c.fail(
                &p("phase"),
                format!(
                    "meshing phase is a fraction of the period in [0, 1), got {}",
                    m.phase
                ),
            );
        }
        c.non_negative(&p("damping_Ns_m"), m.damping_Ns_m);
        c.non_negative(&p("half_backlash_m"), m.half_backlash_m);
        c.non_negative(&p("te_amplitude_m"), m.te_amplitude_m);
        c.finite(&p("te_phase_rad"), m.te_phase_rad);
        c.non_negative(&p("modification.rho_um"), m.modification.rho_um);
        if let Some(xi) = m.modification.xi
            && c.finite(&p("modification.xi"), xi)
            && !(xi > 0.0 && xi <= 1.0)
        {
            c.fail(
                &p("modification.xi"),
                format!("relative modification length must be in (0, 1], got {xi}"),
            );
        }
    }

    let s = &sc.solver;
    if s.steps_per_mesh_period < 8 {
        c.fail(
            "solver.steps_per_mesh_period",
            format!("must be >= 8, got {}", s.steps_per_mesh_period),
        );
    }
    if s.record_cycles == 0 {
        c.fail("solver.record_cycles", "must be >= 1".into());
    }
    c.positive("solver.rtol", s.rtol);
    c.positive("solver.atol", s.atol);
    c.positive("solver.max_deflection_m", s.max_deflection_m);

    // Topology last: it divides by the values checked above.
    if c.errors.is_empty()
        && let Err(e) = topology::analyze(sc)
    {
        c.fail(&e.path, e.message);
    }
    if c.errors.is_empty() {
        Ok(())
    } else {
        Err(InputErrors(c.errors))
    }
}
