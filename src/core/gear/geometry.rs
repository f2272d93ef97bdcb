//! Involute spur-gear geometry of one pair (CONTACT.md section 1): radii, working pressure angle
//! and centre distance, the path of contact with its points A-E, the contact ratio, the
//! position of every tooth pair on the path over a mesh cycle, and body mass and inertia.
//!
//! Roll distances s are measured along the line of action from T1, the tangency point on the
//! driver's base circle. Index 1 is the driver, 2 the driven gear. SI throughout.

/// One gear's tooth and body data, as the pair geometry needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothGeometry {
    pub teeth: u32,
    pub module_m: f64,
    /// Generating (rack) pressure angle alpha.
    pub pressure_angle_rad: f64,
    /// Profile shift coefficient x.
    pub profile_shift: f64,
    /// Addendum coefficient ha* of the rack.
    pub addendum_coeff: f64,
    /// Dedendum coefficient hf* of the rack.
    pub dedendum_coeff: f64,
    /// Rack tip radius / m, rho_fP*; None = the P9 default (hf* - ha*) / (1 - sin alpha).
    pub rack_tip_radius_coeff: Option<f64>,
    pub face_width_m: f64,
    /// Inner (bore or rim) radius of the body.
    pub bore_radius_m: Option<f64>,
    pub material: Material,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
}

impl Material {
    /// PARAMETERS.md section 2: steel.
    pub const STEEL: Material = Material {
        youngs_modulus_pa: 2.06e11,
        poisson_ratio: 0.3,
        density_kg_m3: 7850.0,
    };
}

impl ToothGeometry {
    /// G1: pitch radius r = m z / 2.
    pub fn pitch_radius_m(&self) -> f64 {
        self.module_m * self.teeth as f64 / 2.0
    }

    /// G1: base radius r_b = r cos(alpha).
    pub fn base_radius_m(&self) -> f64 {
        self.pitch_radius_m() * self.pressure_angle_rad.cos()
    }

    /// G5: root radius r_f = r - m (hf* - x).
    pub fn root_radius_m(&self) -> f64 {
        self.pitch_radius_m() - self.module_m * (self.dedendum_coeff - self.profile_shift)
    }

    /// rho_fP*: given, or the largest rounding that keeps the straight rack flank down to depth
    /// ha* m (P9).
    pub fn rack_tip_radius_coeff(&self) -> f64 {
        self.rack_tip_radius_coeff
            .unwrap_or(self.max_rack_tip_radius_coeff())
    }

    /// P9: the largest rack tip rounding rho_fP* = (hf* - ha*) / (1 - sin alpha) whose arc stays
    /// below depth ha* m: a larger one cuts the root of the gear into its working flank (the
    /// mating tip, which reaches depth ha* m, would meet a fillet, not an involute).
    pub fn max_rack_tip_radius_coeff(&self) -> f64 {
        (self.dedendum_coeff - self.addendum_coeff) / (1.0 - self.pressure_angle_rad.sin())
    }

    /// G14: the smallest profile shift generated without undercut by the rack of this gear (a
    /// tool of addendum hf* m and tip radius rho_fP* m; ISO 21771's x_min):
    /// x_min = hf* - rho_fP* (1 - sin alpha) - z sin^2(alpha) / 2.
    pub fn min_profile_shift(&self) -> f64 {
        let sa = self.pressure_angle_rad.sin();
        self.dedendum_coeff
            - self.rack_tip_radius_coeff() * (1.0 - sa)
            - self.teeth as f64 * sa * sa / 2.0
    }

    /// G15: the transverse tooth thickness on the circle of radius `r_m` >= r_b:
    /// s_y = 2 r_y ((pi/2 + 2 x tan alpha) / z + inv alpha - inv alpha_y), with
    /// cos alpha_y = r_b / r_y. Negative when the flanks have crossed below that radius.
    pub fn tooth_thickness_at_m(&self, r_m: f64) -> f64 {
        let alpha = self.pressure_angle_rad;
        let alpha_y = (self.base_radius_m() / r_m).clamp(-1.0, 1.0).acos();
        let half_angle = (std::f64::consts::FRAC_PI_2 + 2.0 * self.profile_shift * alpha.tan())
            / self.teeth as f64
            + inv(alpha)
            - inv(alpha_y);
        2.0 * r_m * half_angle
    }

    /// G12: mass and polar inertia of the body, a disc of outer radius r_o (the pitch radius,
    /// PARAMETERS.md section 3) with a bore.
    pub fn body(&self) -> Option<Body> {
        let r_o = self.pitch_radius_m();
        let r_i = self.bore_radius_m?;
        let mass_kg = self.material.density_kg_m3
            * std::f64::consts::PI
            * (r_o * r_o - r_i * r_i)
            * self.face_width_m;
        Some(Body {
            mass_kg,
            polar_inertia_kgm2: mass_kg * (r_o * r_o + r_i * r_i) / 2.0,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub mass_kg: f64,
    pub polar_inertia_kgm2: f64,
}

/// G13: torsional equivalent mass of a pair, J1 J2 / (J1 r_b2^2 + J2 r_b1^2).
pub fn equivalent_mass_kg(j1: f64, rb1: f64, j2: f64, rb2: f64) -> f64 {
    j1 * j2 / (j1 * rb2 * rb2 + j2 * rb1 * rb1)
}

/// G2: the involute function inv(phi) = tan(phi) - phi.
pub fn inv(phi: f64) -> f64 {
    phi.tan() - phi
}

/// Newton's method stops when a step is below this (radians): the contract's 1e-15.
const INV_NEWTON_STEP: f64 = 1e-15;
/// inv is monotone and convex on (0, pi/2): Newton from alpha converges in a handful of steps;
/// this many means the input was not a pressure angle.
const INV_NEWTON_MAX_STEPS: usize = 100;

/// The angle whose involute is `y`, by Newton from `phi0` (G2).
pub fn inv_inverse(y: f64, phi0: f64) -> Option<f64> {
    let mut phi = phi0;
    for _ in 0..INV_NEWTON_MAX_STEPS {
        let t = phi.tan();
        let step = (t - phi - y) / (t * t);
        phi -= step;
        if !(phi > 0.0 && phi < std::f64::consts::FRAC_PI_2) {
            return None;
        }
        if step.abs() < INV_NEWTON_STEP {
            return Some(phi);
        }
    }
    None
}

/// How the working centre distance is fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CentreDistance {
    /// From the profile shifts (G2, G3): zero backlash.
    FromShifts,
    /// Given a_w (G3): alpha_w = acos(a cos(alpha) / a_w).
    Given(f64),
}

/// Which gear of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Driver,
    Driven,
}

/// Why a pair has no valid geometry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error(
        "rack tip radius / module {given} exceeds (hf* - ha*) / (1 - sin alpha) = {max:.6}: a larger rounding cuts the root into the working flank"
    )]
    RackTipRadius { side: Side, given: f64, max: f64 },
    #[error(
        "profile shift {x} is below x_min = hf* - rho_fP* (1 - sin alpha) - z sin^2(alpha) / 2 = {x_min:.6}: the rack undercuts the tooth; give profile_shift >= {x_min:.6}"
    )]
    Undercut { side: Side, x: f64, x_min: f64 },
    #[error(
        "the tooth is pointed: its thickness at the tip circle (r_a = {tip_m:.6e} m) is {s_a_m:.4e} m < 0; reduce profile_shift or addendum_coeff"
    )]
    PointedTooth { side: Side, tip_m: f64, s_a_m: f64 },
    #[error(
        "tip clearance {clearance_m:.4e} m < 0: the tip (r_a = {tip_m:.6e} m) reaches into the mating root (r_f = {root_m:.6e} m) at centre distance {centre_m:.6e} m; increase the mating gear's dedendum_coeff or the centre distance"
    )]
    TipClearance {
        /// The gear whose tip hits the other's root.
        side: Side,
        clearance_m: f64,
        tip_m: f64,
        root_m: f64,
        centre_m: f64,
    },
    #[error(
        "at centre distance {centre_m:.6e} m the tip circles meet no common line of action (s_A = {s_a_m:.4e} m is not before s_E = {s_e_m:.4e} m): the teeth do not mesh; reduce the centre distance"
    )]
    NoOverlap {
        centre_m: f64,
        s_a_m: f64,
        s_e_m: f64,
    },
    #[error("the gears of a pair need the same module and pressure angle (got {0})")]
    Mismatch(String),
    #[error("no working pressure angle for profile shifts x1 + x2 = {0}")]
    NoWorkingAngle(f64),
    #[error(
        "centre distance {given_m:.6e} m is impossible: it must exceed a cos(alpha) = {min_m:.6e} m"
    )]
    CentreDistance { given_m: f64, min_m: f64 },
    #[error(
        "interference: contact would start inside a base circle (s_A = {s_a_m:.4e} m, s_E = {s_e_m:.4e} m, T1T2 = {t1t2_m:.4e} m); increase the profile shift of the smaller gear"
    )]
    Interference { s_a_m: f64, s_e_m: f64, t1t2_m: f64 },
    #[error("contact ratio {0:.6} <= 1: the pair loses contact between teeth")]
    ContactRatio(f64),
    #[error("root radius {root_m:.4e} m is not above the bore radius {bore_m:.4e} m")]
    Bore { root_m: f64, bore_m: f64 },
}

/// The radii of one gear in a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radii {
    pub pitch_m: f64,
    pub base_m: f64,
    pub tip_m: f64,
    pub root_m: f64,
}

/// A pair's geometry: everything the stiffness models and the contact model need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairGeometry {
    pub driver: Radii,
    pub driven: Radii,
    pub module_m: f64,
    pub pressure_angle_rad: f64,
    pub standard_centre_distance_m: f64,
    pub centre_distance_m: f64,
    pub working_pressure_angle_rad: f64,
    /// G4: tip-shortening coefficient k_t (0 when off).
    pub tip_shortening_coeff: f64,
    pub base_pitch_m: f64,
    /// G7: length of the line of action between the base circles.
    pub t1t2_m: f64,
    pub s_a_m: f64,
    pub s_b_m: f64,
    pub s_c_m: f64,
    pub s_d_m: f64,
    pub s_e_m: f64,
    /// Transverse contact ratio eps_alpha.
    pub contact_ratio: f64,
    /// Effective face width of the pair, the smaller of both.
    pub face_width_m: f64,
}

/// G1-G8 for a driver and a driven gear.
pub fn pair(
    g1: &ToothGeometry,
    g2: &ToothGeometry,
    centre: CentreDistance,
    tip_shortening: bool,
) -> Result<PairGeometry, GeometryError> {
    // Same module and rack to round-off of the input (1e-12 relative).
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    if !close(g1.module_m, g2.module_m) || !close(g1.pressure_angle_rad, g2.pressure_angle_rad) {
        return Err(GeometryError::Mismatch(format!(
            "m = {} and {} m, alpha = {} and {} rad",
            g1.module_m, g2.module_m, g1.pressure_angle_rad, g2.pressure_angle_rad
        )));
    }
    let (m, alpha) = (g1.module_m, g1.pressure_angle_rad);
    let (x1, x2) = (g1.profile_shift, g2.profile_shift);
    let a = m * (g1.teeth as f64 + g2.teeth as f64) / 2.0;
    let (alpha_w, a_w) = working_centre(g1, g2, centre)?;
    // G4: a negative k_t (centre distance beyond what the shifts need) lengthens no tip.
    let k_t = if tip_shortening {
        (x1 + x2 - (a_w - a) / m).max(0.0)
    } else {
        0.0
    };
    let radii = |g: &ToothGeometry| Radii {
        pitch_m: g.pitch_radius_m(),
        base_m: g.base_radius_m(),
        tip_m: g.pitch_radius_m() + m * (g.addendum_coeff + g.profile_shift - k_t),
        root_m: g.root_radius_m(),
    };
    let (r1, r2) = (radii(g1), radii(g2));
    check_bore(g1, &r1)?;
    check_bore(g2, &r2)?;
    // A root too shallow for the mating tip first: it also makes any rack rounding too large.
    check_clearance(a_w, (&r1, &r2))?;
    check_teeth(g1, &r1, Side::Driver)?;
    check_teeth(g2, &r2, Side::Driven)?;
    let p_b = std::f64::consts::PI * m * alpha.cos();
    let t1t2 = a_w * alpha_w.sin();
    let s_e = (r1.tip_m * r1.tip_m - r1.base_m * r1.base_m).sqrt();
    let s_a = t1t2 - (r2.tip_m * r2.tip_m - r2.base_m * r2.base_m).sqrt();
    if s_e.is_nan() || s_a.is_nan() || s_e <= s_a {
        return Err(GeometryError::NoOverlap {
            centre_m: a_w,
            s_a_m: s_a,
            s_e_m: s_e,
        });
    }
    if !(s_a > 0.0 && s_e < t1t2) {
        return Err(GeometryError::Interference {
            s_a_m: s_a,
            s_e_m: s_e,
            t1t2_m: t1t2,
        });
    }
    let eps = (s_e - s_a) / p_b;
    if eps.is_nan() || eps <= 1.0 {
        return Err(GeometryError::ContactRatio(eps));
    }
    Ok(PairGeometry {
        driver: r1,
        driven: r2,
        module_m: m,
        pressure_angle_rad: alpha,
        standard_centre_distance_m: a,
        centre_distance_m: a_w,
        working_pressure_angle_rad: alpha_w,
        tip_shortening_coeff: k_t,
        base_pitch_m: p_b,
        t1t2_m: t1t2,
        s_a_m: s_a,
        s_b_m: s_e - p_b,
        s_c_m: r1.base_m * alpha_w.tan(),
        s_d_m: s_a + p_b,
        s_e_m: s_e,
        contact_ratio: eps,
        face_width_m: g1.face_width_m.min(g2.face_width_m),
    })
}

/// G2, G3: the working pressure angle and centre distance, from the profile shifts or from a
/// given centre distance.
fn working_centre(
    g1: &ToothGeometry,
    g2: &ToothGeometry,
    centre: CentreDistance,
) -> Result<(f64, f64), GeometryError> {
    let (m, alpha) = (g1.module_m, g1.pressure_angle_rad);
    let (z1, z2) = (g1.teeth as f64, g2.teeth as f64);
    let (x1, x2) = (g1.profile_shift, g2.profile_shift);
    let a = m * (z1 + z2) / 2.0;
    match centre {
        CentreDistance::FromShifts => {
            let target = inv(alpha) + 2.0 * alpha.tan() * (x1 + x2) / (z1 + z2);
            let alpha_w = if x1 + x2 == 0.0 {
                alpha
            } else {
                inv_inverse(target, alpha).ok_or(GeometryError::NoWorkingAngle(x1 + x2))?
            };
            Ok((alpha_w, a * alpha.cos() / alpha_w.cos()))
        }
        CentreDistance::Given(a_w) => {
            let c = a * alpha.cos() / a_w;
            if !(c > 0.0 && c < 1.0) {
                return Err(GeometryError::CentreDistance {
                    given_m: a_w,
                    min_m: a * alpha.cos(),
                });
            }
            Ok((c.acos(), a_w))
        }
    }
}

/// A bore must stay inside the root circle.
fn check_bore(g: &ToothGeometry, r: &Radii) -> Result<(), GeometryError> {
    match g.bore_radius_m {
        Some(bore_m) if bore_m >= r.root_m => Err(GeometryError::Bore {
            root_m: r.root_m,
            bore_m,
        }),
        _ => Ok(()),
    }
}

/// The standard limits of one gear's teeth: a rack rounding that leaves the working flank
/// alone, no undercut, and a tooth that is not pointed at its (possibly shortened) tip.
fn check_teeth(g: &ToothGeometry, r: &Radii, side: Side) -> Result<(), GeometryError> {
    // Rounding of the input: limits hold to this much (a coefficient of order 1).
    const ROUND_OFF: f64 = 1e-12;
    let max = g.max_rack_tip_radius_coeff();
    if let Some(given) = g.rack_tip_radius_coeff
        && given > max + ROUND_OFF
    {
        return Err(GeometryError::RackTipRadius { side, given, max });
    }
    let x_min = g.min_profile_shift();
    if g.profile_shift < x_min - ROUND_OFF {
        return Err(GeometryError::Undercut {
            side,
            x: g.profile_shift,
            x_min,
        });
    }
    let s_a = g.tooth_thickness_at_m(r.tip_m);
    if s_a.is_nan() || s_a <= 0.0 {
        return Err(GeometryError::PointedTooth {
            side,
            tip_m: r.tip_m,
            s_a_m: s_a,
        });
    }
    Ok(())
}

/// Each tip must clear the mating root circle: c = a_w - r_a - r_f >= 0.
fn check_clearance(centre_m: f64, (r1, r2): (&Radii, &Radii)) -> Result<(), GeometryError> {
    for (side, tip, root) in [(Side::Driver, r1, r2), (Side::Driven, r2, r1)] {
        let clearance_m = centre_m - tip.tip_m - root.root_m;
        if clearance_m.is_nan() || clearance_m < 0.0 {
            return Err(GeometryError::TipClearance {
                side,
                clearance_m,
                tip_m: tip.tip_m,
                root_m: root.root_m,
                centre_m,
            });
        }
    }
    Ok(())
}

/// Most tooth pairs in contact at once: eps < MAX_PAIRS (the solver keeps fixed slots).
pub const MAX_PAIRS: usize = 4;

/// G10: normalised positions of the pairs in the zone at cycle position tt, ascending; a pair
/// at sigma = eps has left, one at sigma = 0 has entered (right-hand limits). Returns how many.
pub fn pairs_at(tt: f64, eps: f64, out: &mut [f64; MAX_PAIRS]) -> usize {
    let x = tt + eps;
    let mut sigma = x - x.floor();
    let mut n = 0;
    while sigma < eps && n < MAX_PAIRS {
        out[n] = sigma;
        n += 1;
        sigma += 1.0;
    }
    n
}

/// G11: the cycle position at which a pair passes the fixed position sigma*.
pub fn cycle_position_of(sigma: f64, eps: f64) -> f64 {
    let x = sigma - eps;
    x - x.floor()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// CONTACT.md section 7's worked example: z = 20 / 40, m = 4 mm, 20 deg, x = 0, ha* = 1,
    /// hf* = 1.25, b = 20 mm, steel, bores 12.5 and 20 mm.
    pub fn worked_example() -> (ToothGeometry, ToothGeometry) {
        let g = |teeth, bore| ToothGeometry {
            teeth,
            module_m: 0.004,
            pressure_angle_rad: 20f64.to_radians(),
            profile_shift: 0.0,
            addendum_coeff: 1.0,
            dedendum_coeff: 1.25,
            rack_tip_radius_coeff: None,
            face_width_m: 0.02,
            bore_radius_m: Some(bore),
            material: Material::STEEL,
        };
        (g(20, 0.0125), g(40, 0.020))
    }

    /// The contract's numbers are given to 7 significant digits: 1e-6 relative.
    const SPEC_DIGITS: f64 = 1e-6;

    fn close(got: f64, want: f64, what: &str) {
        assert!(
            (got - want).abs() <= SPEC_DIGITS * want.abs(),
            "{what}: got {got:.9e}, want {want:.9e}"
        );
    }

    #[test]
    fn t1_worked_example_geometry() {
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let mm = |x: f64| x * 1e3;
        close(mm(p.driver.base_m), 37.587705, "r_b1");
        close(mm(p.driven.base_m), 75.175410, "r_b2");
        close(mm(p.driver.tip_m), 44.0, "r_a1");
        close(mm(p.driven.tip_m), 84.0, "r_a2");
        close(mm(p.driver.root_m), 35.0, "r_f1");
        close(mm(p.driven.root_m), 75.0, "r_f2");
        close(mm(p.centre_distance_m), 120.0, "a_w");
        close(mm(p.base_pitch_m), 11.808526, "p_b");
        close(mm(p.t1t2_m), 41.042417, "T1T2");
        close(mm(p.s_a_m), 3.563653, "s_A");
        close(mm(p.s_b_m), 11.064263, "s_B");
        close(mm(p.s_c_m), 13.680806, "s_C");
        close(mm(p.s_d_m), 15.372179, "s_D");
        close(mm(p.s_e_m), 22.872788, "s_E");
        close(mm(p.s_e_m - p.s_a_m), 19.309136, "g_alpha");
        close(p.contact_ratio, 1.635186, "eps");
        close(mm(p.s_b_m - p.s_a_m), 7.500610, "AB");
        close(mm(p.s_d_m - p.s_b_m), 4.307916, "BD");
    }

    #[test]
    fn t2_shifted_pairs() {
        let (mut g1, mut g2) = worked_example();
        (g1.profile_shift, g2.profile_shift) = (0.25, 0.25);
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        close(
            p.working_pressure_angle_rad.to_degrees(),
            22.316707,
            "alpha_w",
        );
        close(p.centre_distance_m * 1e3, 121.893019, "a_w");
        close(p.tip_shortening_coeff, 0.02674513, "k_t");
        close(p.contact_ratio, 1.498960, "eps");
        (g1.profile_shift, g2.profile_shift) = (0.3, -0.1);
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        close(
            p.working_pressure_angle_rad.to_degrees(),
            20.994539,
            "alpha_w",
        );
        close(p.centre_distance_m * 1e3, 120.781227, "a_w");
        (g1.profile_shift, g2.profile_shift) = (0.4, -0.4);
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        assert_eq!(p.working_pressure_angle_rad, g1.pressure_angle_rad);
        assert_eq!(p.centre_distance_m, p.standard_centre_distance_m);
        assert_eq!(p.tip_shortening_coeff, 0.0);
        // A given centre distance reproduces the angle the shifts imply.
        (g1.profile_shift, g2.profile_shift) = (0.25, 0.25);
        let q = pair(&g1, &g2, CentreDistance::Given(0.121893019), true).unwrap();
        close(
            q.working_pressure_angle_rad.to_degrees(),
            22.316707,
            "alpha_w from a_w",
        );
    }

    #[test]
    fn bad_pairs_are_refused() {
        let (mut g1, g2) = worked_example();
        assert!(matches!(
            pair(&g1, &g2, CentreDistance::Given(0.1), true),
            Err(GeometryError::CentreDistance { .. })
        ));
        // 6 teeth at x = 0 are undercut by the rack (x_min = 1 - 6 sin^2(20 deg) / 2 = 0.649067).
        g1.teeth = 6;
        g1.bore_radius_m = Some(0.001);
        match pair(&g1, &g2, CentreDistance::FromShifts, true) {
            Err(GeometryError::Undercut { side, x_min, .. }) => {
                assert_eq!(side, Side::Driver);
                close(x_min, 0.649_067, "x_min of 6 teeth");
            }
            other => panic!("{other:?}"),
        }
        // 10 teeth at x = 0.42 (just above x_min 0.415) against 100 at x = -1: no undercut, but
        // the driven tip reaches past T1 (s_A < 0), the interference of G7.
        let (mut g1, mut g2) = worked_example();
        (g1.teeth, g1.profile_shift, g1.bore_radius_m) = (10, 0.42, Some(0.001));
        (g2.teeth, g2.profile_shift) = (100, -1.0);
        assert!(matches!(
            pair(&g1, &g2, CentreDistance::FromShifts, true),
            Err(GeometryError::Interference { .. })
        ));
        // 8 teeth at x = 0.6: the flanks cross below the tip circle (s_a = -0.029 m_n).
        (g1.teeth, g1.profile_shift) = (8, 0.6);
        (g2.teeth, g2.profile_shift) = (60, -0.8);
        match pair(&g1, &g2, CentreDistance::FromShifts, true) {
            Err(GeometryError::PointedTooth { side, s_a_m, .. }) => {
                assert_eq!(side, Side::Driver);
                close(
                    s_a_m / g1.module_m,
                    -0.029_460_6,
                    "pointed tip thickness / m",
                );
            }
            other => panic!("{other:?}"),
        }
        // A root so shallow (hf* = 0.5 < ha* = 1) that the mating tip digs into it.
        let (mut g1, g2) = worked_example();
        (g1.dedendum_coeff, g1.rack_tip_radius_coeff) = (0.5, Some(0.0));
        match pair(&g1, &g2, CentreDistance::FromShifts, true) {
            Err(GeometryError::TipClearance {
                side, clearance_m, ..
            }) => {
                assert_eq!(side, Side::Driven, "the driven tip hits the driver's root");
                close(clearance_m, -0.5 * g1.module_m, "c = (hf* - ha*) m");
            }
            other => panic!("{other:?}"),
        }
        // The P9 rounding is the largest: (1.25 - 1) / (1 - sin 20 deg) = 0.379951.
        let (mut g1, g2) = worked_example();
        g1.rack_tip_radius_coeff = Some(0.99);
        match pair(&g1, &g2, CentreDistance::FromShifts, true) {
            Err(GeometryError::RackTipRadius { max, .. }) => close(max, 0.379_951, "rho_fP* max"),
            other => panic!("{other:?}"),
        }
        // Centres so far apart that the tip circles share no stretch of the line of action.
        let (g1, g2) = worked_example();
        assert!(matches!(
            pair(&g1, &g2, CentreDistance::Given(0.2), true),
            Err(GeometryError::NoOverlap { .. })
        ));
        let (mut g1, g2) = worked_example();
        g1.bore_radius_m = Some(0.036);
        assert!(matches!(
            pair(&g1, &g2, CentreDistance::FromShifts, true),
            Err(GeometryError::Bore { .. })
        ));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 2000, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"))), ..Default::default() })]

        /// Any pair is refused or has the standard limits: teeth not pointed and not undercut,
        /// tips clear of the mating roots, a path of contact between the base circles and a
        /// contact ratio above 1.
        #[test]
        fn every_accepted_pair_is_a_possible_gear_pair(
            z1 in 4u32..150, z2 in 4u32..300,
            x1 in -1.5f64..1.5, x2 in -1.5f64..1.5,
            ha in 0.3f64..1.6, hf in 0.3f64..2.0, rho in proptest::option::of(0.0f64..1.0),
            alpha_deg in 10.0f64..35.0, stretch in proptest::option::of(0.9f64..1.2),
        ) {
            let (mut g1, mut g2) = worked_example();
            for (g, z, x) in [(&mut g1, z1, x1), (&mut g2, z2, x2)] {
                (g.teeth, g.profile_shift, g.addendum_coeff, g.dedendum_coeff) = (z, x, ha, hf);
                g.rack_tip_radius_coeff = rho;
                g.pressure_angle_rad = alpha_deg.to_radians();
                g.bore_radius_m = None;
            }
            let a = g1.module_m * (z1 + z2) as f64 / 2.0;
            let centre = stretch.map_or(CentreDistance::FromShifts, |k| CentreDistance::Given(k * a));
            if let Ok(p) = pair(&g1, &g2, centre, true) {
                for (g, r, other) in [(&g1, &p.driver, &p.driven), (&g2, &p.driven, &p.driver)] {
                    proptest::prop_assert!(g.tooth_thickness_at_m(r.tip_m) > 0.0);
                    proptest::prop_assert!(g.profile_shift >= g.min_profile_shift() - 1e-12);
                    proptest::prop_assert!(p.centre_distance_m - r.tip_m - other.root_m >= 0.0);
                }
                proptest::prop_assert!(0.0 < p.s_a_m && p.s_a_m < p.s_e_m && p.s_e_m < p.t1t2_m);
                proptest::prop_assert!(p.contact_ratio > 1.0 && p.contact_ratio.is_finite());
            }
        }
    }

    #[test]
    fn tooth_limits_match_the_standard_formulas() {
        let (mut g, _) = worked_example();
        // x_min = 1 - z sin^2(alpha) / 2 with the P9 rounding: 17.1 teeth at x = 0 (the
        // textbook limit of 17 for 20 deg).
        g.teeth = 17;
        let s20 = 20f64.to_radians().sin();
        close(
            g.min_profile_shift(),
            1.0 - 17.0 * s20 * s20 / 2.0,
            "x_min(17)",
        );
        assert!(g.min_profile_shift() > 0.0 && g.min_profile_shift() < 0.01);
        // Tooth thickness at the pitch circle is half the pitch at x = 0 (G15 at r = m z / 2).
        let r = g.pitch_radius_m();
        close(
            g.tooth_thickness_at_m(r),
            std::f64::consts::PI * g.module_m / 2.0,
            "s at r",
        );
        // At the base circle it is 2 r_b (s / d + inv alpha) (alpha_y = 0).
        let want = 2.0
            * g.base_radius_m()
            * (std::f64::consts::FRAC_PI_2 / g.teeth as f64 + inv(g.pressure_angle_rad));
        close(g.tooth_thickness_at_m(g.base_radius_m()), want, "s at r_b");
    }

    #[test]
    fn t3_pairs_over_the_cycle_match_the_rectangular_wave() {
        let eps = 1.635186;
        let mut s = [0.0; MAX_PAIRS];
        for k in 0..1000 {
            let tt = k as f64 / 1000.0;
            let n = pairs_at(tt, eps, &mut s);
            assert_eq!(n, if tt < 2.0 - eps { 1 } else { 2 }, "tt = {tt}");
        }
        close(cycle_position_of(0.0, eps), 2.0 - eps, "entry");
        close(cycle_position_of(1.0, eps), 2.0 - eps, "HPSTC");
        assert!(
            cycle_position_of(eps, eps) == 0.0 && cycle_position_of(eps - 1.0, eps).abs() < 1e-15
        );
        // Property: over random eps in (1, 3), the pair count is floor or ceil of eps, its mean
        // over the cycle is eps, and every pair passes sigma* at tt*.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let eps = 1.0 + 2.0 * rnd();
            let n_grid = 4000;
            let mut total = 0usize;
            for k in 0..n_grid {
                let n = pairs_at((k as f64 + 0.5) / n_grid as f64, eps, &mut s);
                assert!(n == eps.floor() as usize || n == eps.ceil() as usize);
                total += n;
            }
            // The mean pair count is eps to the grid's resolution.
            assert!((total as f64 / n_grid as f64 - eps).abs() < 2.0 / n_grid as f64);
            let sigma = eps * rnd();
            let tt = cycle_position_of(sigma, eps);
            let n = pairs_at(tt, eps, &mut s);
            assert!(
                s[..n].iter().any(|x| (x - sigma).abs() < 1e-12),
                "{sigma} at {tt}: {s:?}"
            );
        }
    }

    #[test]
    fn t4_bodies() {
        let (g1, g2) = worked_example();
        let (b1, b2) = (g1.body().unwrap(), g2.body().unwrap());
        close(b1.mass_kg, 0.712101, "m1");
        close(b2.mass_kg, 2.959380, "m2");
        close(b1.polar_inertia_kgm2, 6.253136e-4, "J1");
        close(b2.polar_inertia_kgm2, 1.006189e-2, "J2");
        let me = equivalent_mass_kg(
            b1.polar_inertia_kgm2,
            g1.base_radius_m(),
            b2.polar_inertia_kgm2,
            g2.base_radius_m(),
        );
        close(me, 0.35447653, "m_e");
    }
}
