//! ISO 6336-1 method B (CONTACT.md section 2): the single stiffness c' and the mesh stiffness
//! c_gamma_alpha of a spur pair, and the rectangular wave with the right mean (I6).
//!
//! Decisions where the contract leaves a choice (reported in `Iso6336::notes`):
//! - Bodies are solid discs (C_R = 1): the scenario has no web or rim data.
//! - K_A = 1; the line load is the mesh's nominal static force as a tangential force at the
//!   pinion's reference circle over the face width.
//! - Below eps = 1.2 the reported c_gamma_alpha is reduced by 10 % (python-gearbox's reading of
//!   "up to 10 % less"), but the wave keeps k_d = 1.75 k_s (I6): the reduced mean would make
//!   double contact softer than single contact below eps = 1.148.

use super::geometry::{PairGeometry, ToothGeometry};

/// I2: C1..C9 [mm um / N].
const C: [f64; 9] = [
    0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182,
];
/// I4: correction from theory to measurement.
const C_M: f64 = 0.8;
/// I4: the reference modulus E_st [N/mm^2].
const E_ST_N_MM2: f64 = 206_000.0;
/// I4: line load below which c' is reduced [N/mm].
const REFERENCE_LINE_LOAD_N_MM: f64 = 100.0;

/// Method B's helix angles [deg] (CONTACT.md section 2; warned above).
pub const HELIX_ANGLE_LIMIT_DEG: f64 = 30.0;

/// Result of method B for one pair, SI stiffnesses per pair and the values in ISO units.
#[derive(Debug, Clone, PartialEq)]
pub struct Iso6336 {
    /// Minimum flexibility of a tooth pair q' [mm um / N].
    pub q_prime: f64,
    /// c'_th = 1/q' [N/(mm um)].
    pub c_prime_th: f64,
    pub c_b: f64,
    pub load_factor: f64,
    /// c' [N/(mm um)].
    pub c_prime: f64,
    /// c_gamma_alpha [N/(mm um)], reduced by 10 % below eps = 1.2.
    pub c_gamma_alpha: f64,
    /// c_gamma_beta = 0.85 c_gamma_alpha [N/(mm um)] (ISO's face-load stiffness; reported).
    pub c_gamma_beta: f64,
    /// I6: the wave. k_s = c' b, k_d = 1.75 k_s, mean = c' b (0.75 eps + 0.25).
    pub k_single_n_m: f64,
    pub k_double_n_m: f64,
    pub k_mean_n_m: f64,
    /// Where the inputs leave the method's validity (warn, do not refuse).
    pub warnings: Vec<String>,
}

/// k [N/m] = c [N/(mm um)] * b [mm] * 1e6.
fn per_pair_n_m(c: f64, face_width_m: f64) -> f64 {
    c * face_width_m * 1e3 * 1e6
}

/// Method B for a spur pair of the given geometry under `line_force_n` along the line of
/// action.
pub fn iso6336(
    pair: &PairGeometry,
    driver: &ToothGeometry,
    driven: &ToothGeometry,
    line_force_n: f64,
) -> Iso6336 {
    iso6336_helical(pair, driver, driven, line_force_n, 0.0)
}

/// Method B for a helical pair of helix angle `beta_rad` (0: spur, the same numbers bit for
/// bit): `pair` is the transverse geometry, `driver` and `driven` the gears in the normal
/// section (normal module, pressure angle and profile shift), `line_force_n` the transverse
/// force along the line of action. ISO 6336-1's helical terms: the virtual numbers of teeth
/// z_n = z / cos^3(beta) in q' (I1, I2), the factor cos(beta) in c' (I4), the transverse
/// contact ratio in c_gamma_alpha (I5), and c_gamma_beta = 0.85 c_gamma_alpha (reported).
pub fn iso6336_helical(
    pair: &PairGeometry,
    driver: &ToothGeometry,
    driven: &ToothGeometry,
    line_force_n: f64,
    beta_rad: f64,
) -> Iso6336 {
    // ISO's index 1 is the pinion: the gear with fewer teeth.
    let (p, w) = if driver.teeth <= driven.teeth {
        (driver, driven)
    } else {
        (driven, driver)
    };
    let cos_beta = beta_rad.cos();
    let virtual_teeth = |g: &ToothGeometry| g.teeth as f64 / (cos_beta * cos_beta * cos_beta);
    let (z1, z2) = (virtual_teeth(p), virtual_teeth(w));
    let (x1, x2) = (p.profile_shift, w.profile_shift);
    let q_prime = C[0]
        + C[1] / z1
        + C[2] / z2
        + C[3] * x1
        + C[4] * x1 / z1
        + C[5] * x2
        + C[6] * x2 / z2
        + C[7] * x1 * x1
        + C[8] * x2 * x2;
    let c_prime_th = 1.0 / q_prime;
    let c_bk = |g: &ToothGeometry| {
        (1.0 + 0.5 * (1.2 - g.dedendum_coeff))
            * (1.0 - 0.02 * (20.0 - g.pressure_angle_rad.to_degrees()))
    };
    let c_b = 0.5 * (c_bk(p) + c_bk(w));
    let (e1, e2) = (p.material.youngs_modulus_pa, w.material.youngs_modulus_pa);
    let e_eq_n_mm2 = 2.0 * e1 * e2 / (e1 + e2) * 1e-6;
    let b_mm = pair.face_width_m * 1e3;
    let f_t = line_force_n * pair.pressure_angle_rad.cos();
    let line_load = f_t / b_mm;
    let load_factor = (line_load / REFERENCE_LINE_LOAD_N_MM).min(1.0).powf(0.25);
    let c_prime = c_prime_th * C_M * c_b * cos_beta * (e_eq_n_mm2 / E_ST_N_MM2) * load_factor;
    let eps = pair.contact_ratio;
    let mut c_gamma_alpha = c_prime * (0.75 * eps + 0.25);
    let mut warnings = validity_warnings((x1, x2), line_load, load_factor, beta_rad);
    if eps < 1.2 {
        c_gamma_alpha *= 0.9;
        warnings.insert(
            0,
            format!(
                "contact ratio {eps:.4} < 1.2: ISO 6336 reduces c_gamma_alpha by up to 10 % (applied to the reported value, not to the wave)"
            ),
        );
    }
    let k_single = per_pair_n_m(c_prime, pair.face_width_m);
    Iso6336 {
        q_prime,
        c_prime_th,
        c_b,
        load_factor,
        c_prime,
        c_gamma_alpha,
        c_gamma_beta: 0.85 * c_gamma_alpha,
        k_single_n_m: k_single,
        // I6: (0.75 eps + 0.25 - (2 - eps)) / (eps - 1) = 1.75 for every eps.
        k_double_n_m: 1.75 * k_single,
        k_mean_n_m: per_pair_n_m(c_prime * (0.75 * eps + 0.25), pair.face_width_m),
        warnings,
    }
}

/// Where the inputs leave method B's stated range (warned, not refused).
fn validity_warnings(
    (x1, x2): (f64, f64),
    line_load: f64,
    load_factor: f64,
    beta_rad: f64,
) -> Vec<String> {
    let mut warnings = Vec::new();
    if beta_rad.to_degrees() > HELIX_ANGLE_LIMIT_DEG {
        warnings.push(format!(
            "helix angle {:.2} deg > {HELIX_ANGLE_LIMIT_DEG} deg: outside the range CONTACT.md section 2 gives method B (unverified there)",
            beta_rad.to_degrees()
        ));
    }
    if x1 < x2 {
        warnings.push(format!(
            "profile shifts x_pinion = {x1} < x_wheel = {x2}: outside ISO 6336 method B's range (x1 >= x2); consider stiffness.model = \"potential_energy\""
        ));
    }
    if !(-0.5..=2.0).contains(&(x1 + x2)) {
        warnings.push(format!(
            "x1 + x2 = {} outside ISO 6336 method B's range [-0.5, 2.0]; consider stiffness.model = \"potential_energy\"",
            x1 + x2
        ));
    }
    if line_load < REFERENCE_LINE_LOAD_N_MM {
        warnings.push(format!(
            "line load {line_load:.1} N/mm < 100 N/mm: c' reduced by the load factor {load_factor:.4}"
        ));
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gear::geometry::{CentreDistance, pair, tests::worked_example};

    /// The contract's numbers carry 7 significant digits.
    const SPEC_DIGITS: f64 = 1e-6;

    fn close(got: f64, want: f64, what: &str) {
        assert!(
            (got - want).abs() <= SPEC_DIGITS * want.abs(),
            "{what}: got {got:.9e}, want {want:.9e}"
        );
    }

    /// T5's load: 200 N m on the pinion, as a force along the line of action.
    fn design_force(g1: &ToothGeometry) -> f64 {
        200.0 / g1.base_radius_m()
    }

    #[test]
    fn helical_worked_example() {
        // The worked example's gears with beta = 15 deg (x = 0, hf* = 1.25, 20 deg normal,
        // b = 20 mm), by hand from I1-I5: z_n = 20 / cos^3 15 = 22.192113 and 44.384227;
        // q' = 0.04723 + 0.15551 / 22.192113 + 0.25791 / 44.384227 = 0.06004829 mm um/N;
        // c'_th = 16.653263; c' = c'_th x 0.8 x 0.975 x cos 15 = 12.546937 N/(mm um) (load
        // factor 1: 10 kN along the line of action is 468 N/mm); eps_alpha of the transverse
        // section (m_t = 4.141105 mm, alpha_t = 20.646896 deg, r_a = r + m_n) = 1.5609328;
        // c_gamma_alpha = c' (0.75 eps + 0.25) = 17.825428, c_gamma_beta = 15.151614.
        let beta = 15f64.to_radians();
        let (n1, n2) = worked_example();
        let (t1, t2) = (
            crate::gear::helical::transverse_section(&n1, beta),
            crate::gear::helical::transverse_section(&n2, beta),
        );
        let p = pair(&t1, &t2, CentreDistance::FromShifts, true).unwrap();
        close(p.contact_ratio, 1.5609327896, "eps_alpha");
        let iso = iso6336_helical(&p, &n1, &n2, 10_000.0, beta);
        close(iso.q_prime, 0.060048292513, "q'");
        close(iso.c_prime, 12.546937023, "c'");
        close(iso.c_gamma_alpha, 17.825428312, "c_gamma_alpha");
        close(iso.c_gamma_beta, 15.151614065, "c_gamma_beta");
        close(iso.k_single_n_m, 250_938_740.46, "k_s = c' b");
        // beta = 0 is the spur method, bit for bit.
        let spur = pair(&n1, &n2, CentreDistance::FromShifts, true).unwrap();
        assert_eq!(
            iso6336_helical(&spur, &n1, &n2, 10_000.0, 0.0),
            iso6336(&spur, &n1, &n2, 10_000.0)
        );
    }

    #[test]
    fn t5_worked_example() {
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let iso = iso6336(&p, &g1, &g2, design_force(&g1));
        close(iso.q_prime, 0.06145325, "q'");
        close(iso.c_prime_th, 16.272532, "c'_th");
        close(iso.c_b, 0.975, "C_B");
        assert_eq!(iso.load_factor, 1.0, "250 N/mm: no load factor");
        close(iso.c_prime, 12.692575, "c'");
        close(iso.c_gamma_alpha, 18.739184, "c_gamma_alpha");
        close(iso.k_single_n_m, 2.538515e8, "k_s");
        close(iso.k_mean_n_m, 3.747837e8, "k_mean");
        close(iso.k_double_n_m, 4.442401e8, "k_d");
        assert!(iso.warnings.is_empty(), "{:?}", iso.warnings);
        // The wave's mean is the ISO mean.
        let eps = p.contact_ratio;
        let mean = iso.k_single_n_m * (2.0 - eps) + iso.k_double_n_m * (eps - 1.0);
        close(mean, iso.k_mean_n_m, "wave mean");
    }

    #[test]
    fn t5_shifted_and_the_ratio_for_every_contact_ratio() {
        let (mut g1, mut g2) = worked_example();
        (g1.profile_shift, g2.profile_shift) = (0.25, 0.25);
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let iso = iso6336(&p, &g1, &g2, design_force(&g1));
        close(iso.q_prime, 0.05685913, "q'");
        close(iso.c_prime, 13.718115, "c'");
        let (g1, g2) = worked_example();
        let mut p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        for k in 0..80 {
            p.contact_ratio = 1.2 + 0.01 * k as f64;
            let iso = iso6336(&p, &g1, &g2, design_force(&g1));
            // I6 by construction: k_d / k_s = 1.75 to round-off.
            assert!((iso.k_double_n_m / iso.k_single_n_m - 1.75).abs() < 1e-14);
            let mean = iso.k_single_n_m * (2.0 - p.contact_ratio)
                + iso.k_double_n_m * (p.contact_ratio - 1.0);
            assert!((mean / iso.k_mean_n_m - 1.0).abs() < 1e-13);
        }
    }

    #[test]
    fn validity_warnings() {
        let (mut g1, mut g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        // 10 N m: 12.5 N/mm line load, below 100 N/mm.
        let light = iso6336(&p, &g1, &g2, 10.0 / g1.base_radius_m());
        close(
            light.load_factor,
            (12.5f64 / 100.0).powf(0.25),
            "load factor",
        );
        assert!(
            light.warnings.iter().any(|w| w.contains("line load")),
            "{:?}",
            light.warnings
        );
        (g1.profile_shift, g2.profile_shift) = (-0.1, 0.3);
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let iso = iso6336(&p, &g1, &g2, design_force(&g1));
        assert!(
            iso.warnings.iter().any(|w| w.contains("x1 >= x2")),
            "{:?}",
            iso.warnings
        );
        let mut p2 = p;
        p2.contact_ratio = 1.15;
        let iso = iso6336(&p2, &g1, &g2, design_force(&g1));
        assert!(iso.warnings.iter().any(|w| w.contains("< 1.2")));
        assert!((iso.k_double_n_m / iso.k_single_n_m - 1.75).abs() < 1e-14);
    }
}
