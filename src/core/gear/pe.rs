//! Potential-energy (PE) stiffness of one tooth pair along the path of contact (CONTACT.md
//! section 3): Hertz contact, and per tooth bending, shear and axial compression of the
//! involute cantilever (the alpha form of Tian 2004, with the straight flank between root and
//! base circle when the root lies below), plus the fillet-foundation deflection of the gear
//! body (Sainsot, Velex & Duverger 2004, in Chaari et al.'s form). All in series (P0).
//!
//! The pair stiffness is tabulated at assembly at 33 Chebyshev nodes of sigma in [0, eps]; the
//! stepping loop evaluates a 128-interval piecewise cubic through that series (1e-9 of it):
//! smooth in time, no table breakpoints.
//!
//! Decisions on the contract's open questions:
//! - O1 (fillet definitions): the defaults are P9's (the rack's root land for theta_f, the arc
//!   S_f = 2 r_f theta_f, u_f from the root circle to where the load line crosses the tooth's
//!   centre line), because they follow the formula's definitions rather than shortcuts. The
//!   variants of the public codes are options (`ThetaF::ToothWithoutFillets`,
//!   `LoadDistance::ContactPoint`), so results can be compared with them.
//! - O2 (polynomial validity): warn outside h_fi in [1.4, 7] and ROSS's output ranges; compute.
//! - O6: Hertz is Yang & Lin's constant, load-independent stiffness.

use super::geometry::{PairGeometry, Radii, ToothGeometry};
use gauss_quad::legendre::GaussLegendre;

/// Gauss-Legendre nodes per integral (the contract: relative error < 1e-9, tested against
/// adaptive quadrature).
pub const QUADRATURE_NODES: usize = 64;
/// Chebyshev nodes of the pair-stiffness table (interpolation error < 1e-6 relative, tested).
pub const TABLE_NODES: usize = 33;

/// How theta_f, the half angle of the tooth at the root circle, is defined (P9 and O1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThetaF {
    /// P9: from the generating rack with its tip rounding (fillets included).
    #[default]
    Rack,
    /// asin(h_b / r_f): the tooth without fillets, as one public code does (-13 % at the pitch
    /// point of the worked example).
    ToothWithoutFillets,
}

/// Where u_f, the lever of the load on the fillet, ends (P9 and O1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadDistance {
    /// P9: where the load line crosses the tooth's centre line, r_b / cos(alpha_1) - r_f.
    #[default]
    LoadLine,
    /// The contact point's projection on the centre line, x_F - r_f (ROSS; -6 %).
    ContactPoint,
}

/// The conventions that change the result (CONTACT.md section 3), with the contract's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PeOptions {
    /// P6: the straight flank between root and base circle (when the root lies below). False:
    /// a cantilever from the base circle only, as several single-pair codes do.
    pub root_segment: bool,
    /// P8: the fillet-foundation (gear body) term.
    pub foundation: bool,
    pub theta_f: ThetaF,
    pub load_distance: LoadDistance,
}

impl Default for PeOptions {
    fn default() -> Self {
        Self {
            root_segment: true,
            foundation: true,
            theta_f: ThetaF::Rack,
            load_distance: LoadDistance::LoadLine,
        }
    }
}

/// Compliances (1/k) of one tooth at one contact point [m/N].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ToothCompliance {
    pub bending: f64,
    pub shear: f64,
    pub axial: f64,
    pub foundation: f64,
}

impl ToothCompliance {
    pub fn total(&self) -> f64 {
        self.bending + self.shear + self.axial + self.foundation
    }
}

/// P1: Hertz compliance of the pair (Yang & Lin), for dissimilar materials in general.
pub fn hertz_compliance(g1: &ToothGeometry, g2: &ToothGeometry, width_m: f64) -> f64 {
    let f =
        |g: &ToothGeometry| (1.0 - g.material.poisson_ratio.powi(2)) / g.material.youngs_modulus_pa;
    2.0 / (std::f64::consts::PI * width_m) * (f(g1) + f(g2))
}

/// P2: half tooth angle at the base circle.
pub fn half_base_angle_rad(g: &ToothGeometry) -> f64 {
    let (z, a) = (g.teeth as f64, g.pressure_angle_rad);
    std::f64::consts::PI / (2.0 * z) + 2.0 * g.profile_shift * a.tan() / z + super::geometry::inv(a)
}

/// Sainsot's coefficients A_i..F_i for L*, M*, P*, Q* (P8; all 24 checked in five
/// transcriptions, CONTACT.md section 3).
const SAINSOT: [[f64; 6]; 4] = [
    [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
    [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
    [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
    [
        -6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904,
    ],
];

/// (L*, M*, P*, Q*) at theta_f and h_fi = r_f / r_int.
pub fn sainsot(theta_f: f64, h_fi: f64) -> [f64; 4] {
    SAINSOT.map(|[a, b, c, d, e, f]| {
        a / (theta_f * theta_f) + b * h_fi * h_fi + c * h_fi / theta_f + d / theta_f + e * h_fi + f
    })
}

/// h_fi range of the polynomials in one public code (UNVERIFIED against the paper, O2).
pub const SAINSOT_H_FI: (f64, f64) = (1.4, 7.0);

/// The h_fi at which the polynomials are evaluated: a body whose bore is smaller than the fitted
/// range's (h_fi above 7) is taken at 7. The polynomials are quadratic in h_fi and, beyond
/// their range, fall without bound (a 0.01 mm bore gave a mesh stiffness of 19.5 N/m); a
/// smaller bore only stiffens the body, which at h_fi = 7 is already all but solid. Below the
/// range (a thin rim) the formula does not hold at all: validation refuses it.
pub fn fitted_h_fi(h_fi: f64) -> f64 {
    h_fi.min(SAINSOT_H_FI.1)
}

/// One tooth of a pair, with everything its compliance needs fixed.
#[derive(Debug, Clone, Copy)]
pub struct Tooth {
    base_m: f64,
    root_m: f64,
    alpha_2: f64,
    theta_f: f64,
    h_fi: f64,
    e_pa: f64,
    nu: f64,
    width_m: f64,
    opts: PeOptions,
}

impl Tooth {
    pub fn new(g: &ToothGeometry, r: &Radii, width_m: f64, opts: PeOptions) -> Self {
        let alpha_2 = half_base_angle_rad(g);
        let theta_f = match opts.theta_f {
            ThetaF::Rack => {
                let (hf, rho, a) = (
                    g.dedendum_coeff,
                    g.rack_tip_radius_coeff(),
                    g.pressure_angle_rad,
                );
                (std::f64::consts::FRAC_PI_2 + 2.0 * (hf - rho) * a.tan() + 2.0 * rho / a.cos())
                    / g.teeth as f64
            }
            ThetaF::ToothWithoutFillets => (r.base_m * alpha_2.sin() / r.root_m).asin(),
        };
        Self {
            base_m: r.base_m,
            root_m: r.root_m,
            alpha_2,
            theta_f,
            // Without a bore the foundation term is undefined; callers require one when it is on.
            h_fi: g.bore_radius_m.map_or(f64::NAN, |b| r.root_m / b),
            e_pa: g.material.youngs_modulus_pa,
            nu: g.material.poisson_ratio,
            width_m,
            opts,
        }
    }

    pub fn alpha_2(&self) -> f64 {
        self.alpha_2
    }

    pub fn theta_f(&self) -> f64 {
        self.theta_f
    }

    pub fn h_fi(&self) -> f64 {
        self.h_fi
    }

    /// Upper limit of the involute integrals: the base circle, or where the involute meets a
    /// root circle above it (P7).
    fn alpha_up(&self) -> f64 {
        if self.root_m < self.base_m {
            self.alpha_2
        } else {
            self.alpha_2 - ((self.root_m / self.base_m).powi(2) - 1.0).sqrt()
        }
    }

    /// Compliance at the contact point of roll distance `s_m` on this gear's own base circle.
    pub fn compliance(&self, s_m: f64, gl: &GaussLegendre) -> ToothCompliance {
        let a1 = s_m / self.base_m - self.alpha_2;
        let a2 = self.alpha_2;
        let (c1, s1) = (a1.cos(), a1.sin());
        let el = self.e_pa * self.width_m;
        let (lo, hi) = (-a1, self.alpha_up());
        // P3-P5, the alpha form.
        let bending = gl.integrate(lo, hi, |a| {
            let (sa, ca) = a.sin_cos();
            let w = a2 - a;
            let num = 1.0 + c1 * (w * sa - ca);
            3.0 * num * num * w * ca / (2.0 * el * (sa + w * ca).powi(3))
        });
        let thin = gl.integrate(lo, hi, |a| {
            let (sa, ca) = a.sin_cos();
            let w = a2 - a;
            w * ca / (sa + w * ca)
        });
        let mut c = ToothCompliance {
            bending,
            shear: 1.2 * (1.0 + self.nu) * c1 * c1 * thin / el,
            axial: s1 * s1 * thin / (2.0 * el),
            foundation: 0.0,
        };
        if self.opts.root_segment && self.root_m < self.base_m {
            let seg = self.root_segment(a1);
            c.bending += seg.bending;
            c.shear += seg.shear;
            c.axial += seg.axial;
        }
        if self.opts.foundation {
            c.foundation = self.foundation(a1);
        }
        c
    }

    /// Load point on the centre line and its half thickness (P2).
    fn load_point(&self, a1: f64) -> (f64, f64) {
        let (rb, a2) = (self.base_m, self.alpha_2);
        (
            rb * (a1.cos() + (a1 + a2) * a1.sin()),
            rb * ((a1 + a2) * a1.cos() - a1.sin()),
        )
    }

    /// P6: the straight flank of half thickness h_b from the base circle down to the root.
    fn root_segment(&self, a1: f64) -> ToothCompliance {
        let (rb, a2) = (self.base_m, self.alpha_2);
        let h_b = rb * a2.sin();
        let x_b = rb * a2.cos();
        let x_r = (self.root_m * self.root_m - h_b * h_b).sqrt();
        let (x_f, h_f) = self.load_point(a1);
        straight_segment(
            x_b - x_r,
            x_f - x_b,
            h_b,
            h_f,
            a1,
            self.e_pa * self.width_m,
            self.nu,
        )
    }

    /// P8 with the P9 definitions (or the chosen variants).
    fn foundation(&self, a1: f64) -> f64 {
        let [l, m, p, q] = sainsot(self.theta_f, fitted_h_fi(self.h_fi));
        let s_f = 2.0 * self.root_m * self.theta_f;
        let u_f = match self.opts.load_distance {
            LoadDistance::LoadLine => self.base_m / a1.cos() - self.root_m,
            LoadDistance::ContactPoint => self.load_point(a1).0 - self.root_m,
        };
        let r = u_f / s_f;
        a1.cos().powi(2) / (self.e_pa * self.width_m)
            * (l * r * r + m * r + p * (1.0 + q * a1.tan().powi(2)))
    }
}

/// P6: compliances of a straight segment of length `x_1` and half thickness `h_b` whose top
/// lies `d_1` below the load point (x_F, h_F), the load at angle `a1` to the normal of the
/// centre line: the exact integral of the general beam form over the segment.
pub fn straight_segment(
    x_1: f64,
    d_1: f64,
    h_b: f64,
    h_f: f64,
    a1: f64,
    e_l: f64,
    nu: f64,
) -> ToothCompliance {
    let (c, s1) = (a1.cos(), a1.sin());
    ToothCompliance {
        bending: ((c * (d_1 + x_1) - h_f * s1).powi(3) - (c * d_1 - h_f * s1).powi(3))
            / (2.0 * e_l * h_b.powi(3) * c),
        shear: 1.2 * (1.0 + nu) * c * c * x_1 / (e_l * h_b),
        axial: s1 * s1 * x_1 / (2.0 * e_l * h_b),
        foundation: 0.0,
    }
}

/// The two teeth and the Hertz term of one pair on its path.
#[derive(Debug, Clone, Copy)]
pub struct PairTeeth {
    pub driver: Tooth,
    pub driven: Tooth,
    hertz: f64,
    t1t2_m: f64,
    s_a_m: f64,
    base_pitch_m: f64,
    eps: f64,
}

/// Compliances of a pair at one point, by term (for reports and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCompliance {
    pub hertz: f64,
    pub driver: ToothCompliance,
    pub driven: ToothCompliance,
}

impl PairCompliance {
    /// P0: the pair stiffness [N/m].
    pub fn stiffness_n_m(&self) -> f64 {
        1.0 / (self.hertz + self.driver.total() + self.driven.total())
    }
}

impl PairTeeth {
    pub fn new(
        pair: &PairGeometry,
        g1: &ToothGeometry,
        g2: &ToothGeometry,
        opts: PeOptions,
    ) -> Self {
        let w = pair.face_width_m;
        Self {
            driver: Tooth::new(g1, &pair.driver, w, opts),
            driven: Tooth::new(g2, &pair.driven, w, opts),
            hertz: hertz_compliance(g1, g2, w),
            t1t2_m: pair.t1t2_m,
            s_a_m: pair.s_a_m,
            base_pitch_m: pair.base_pitch_m,
            eps: pair.contact_ratio,
        }
    }

    /// At roll distance s from T1 (G9: each gear's own s_1 = s, s_2 = T1T2 - s).
    pub fn at_roll_distance(&self, s_m: f64, gl: &GaussLegendre) -> PairCompliance {
        PairCompliance {
            hertz: self.hertz,
            driver: self.driver.compliance(s_m, gl),
            driven: self.driven.compliance(self.t1t2_m - s_m, gl),
        }
    }

    /// Pair stiffness at normalised position sigma in [0, eps].
    pub fn stiffness_at(&self, sigma: f64, gl: &GaussLegendre) -> f64 {
        self.at_roll_distance(self.s_a_m + sigma * self.base_pitch_m, gl)
            .stiffness_n_m()
    }

    /// Warnings where the fillet polynomials leave their (unverified) validity ranges (O2).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.driver.opts.foundation) {
            return out;
        }
        for (name, t) in [("driver", &self.driver), ("driven", &self.driven)] {
            let (lo, hi) = SAINSOT_H_FI;
            if !(lo..=hi).contains(&t.h_fi) {
                out.push(format!(
                    "{name}: root / bore radius {:.3} outside [{lo}, {hi}], where the fillet-foundation polynomials (Sainsot 2004) were fitted: the foundation term is taken at {:.3}",
                    t.h_fi,
                    fitted_h_fi(t.h_fi)
                ));
            }
            let [l, m, p, q] = sainsot(t.theta_f, fitted_h_fi(t.h_fi));
            let ranges = [
                ("L*", l, 6.82, 6.94),
                ("M*", m, 1.08, 3.29),
                ("P*", p, 2.56, 13.47),
                ("Q*", q, 0.141, 0.62),
            ];
            for (what, v, lo, hi) in ranges {
                if !(lo..=hi).contains(&v) {
                    out.push(format!(
                        "{name}: fillet coefficient {what} = {v:.4} outside [{lo}, {hi}] (ROSS's check)"
                    ));
                }
            }
        }
        out
    }

    pub fn contact_ratio(&self) -> f64 {
        self.eps
    }
}

/// Intervals of the piecewise-cubic copy of the series that the stepping loop evaluates.
pub const CUBIC_INTERVALS: usize = 128;

/// A pair stiffness k_p(sigma) on [0, eps] as a Chebyshev series (33 nodes, Clenshaw), and a
/// piecewise cubic through it for the stepping loop: 33-term Clenshaw recurrences per pair and
/// evaluation made a per-pair run 3.6x the rectangular one, a cubic is four multiply-adds. The
/// cubic interpolates the series at 4 equispaced points per interval: on a smooth k_p with
/// sigma steps of eps / 128 its error is below 1e-10 relative (tested to 1e-9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChebyshevTable {
    pub eps: f64,
    pub coeffs: [f64; TABLE_NODES],
    cubic: [[f64; 4]; CUBIC_INTERVALS],
}

impl ChebyshevTable {
    /// Interpolate `f` on [0, eps] at the Chebyshev points of the first kind.
    pub fn fit(eps: f64, mut f: impl FnMut(f64) -> f64) -> Self {
        let n = TABLE_NODES;
        let theta = |k: usize| std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
        let values: Vec<f64> = (0..n)
            .map(|k| f(0.5 * eps * (1.0 + theta(k).cos())))
            .collect();
        let mut coeffs = [0.0; TABLE_NODES];
        for (j, c) in coeffs.iter_mut().enumerate() {
            let sum: f64 = values
                .iter()
                .enumerate()
                .map(|(k, v)| v * (j as f64 * theta(k)).cos())
                .sum();
            *c = 2.0 * sum / n as f64;
        }
        coeffs[0] *= 0.5;
        let mut t = Self {
            eps,
            coeffs,
            cubic: [[0.0; 4]; CUBIC_INTERVALS],
        };
        let h = eps / CUBIC_INTERVALS as f64;
        for i in 0..CUBIC_INTERVALS {
            // Values at x = 0, 1/3, 2/3, 1 of the interval, then the cubic in x by Newton's
            // divided differences, expanded to powers of x.
            let a = i as f64 * h;
            let f: [f64; 4] = std::array::from_fn(|k| t.eval_series(a + h * k as f64 / 3.0));
            let d1 = [
                (f[1] - f[0]) * 3.0,
                (f[2] - f[1]) * 3.0,
                (f[3] - f[2]) * 3.0,
            ];
            let d2 = [(d1[1] - d1[0]) * 1.5, (d1[2] - d1[1]) * 1.5];
            let d3 = d2[1] - d2[0];
            // p(x) = f0 + d1 x + d2 x (x - 1/3) + d3 x (x - 1/3) (x - 2/3)
            let c0 = f[0];
            let c1 = d1[0] - d2[0] / 3.0 + d3 * 2.0 / 9.0;
            let c2 = d2[0] - d3;
            let c3 = d3;
            t.cubic[i] = [c0, c1, c2, c3];
        }
        t
    }

    /// The stiffness at sigma (clamped to the table's interval), from the piecewise cubic.
    #[inline]
    pub fn eval(&self, sigma: f64) -> f64 {
        let u = (sigma / self.eps * CUBIC_INTERVALS as f64).clamp(0.0, CUBIC_INTERVALS as f64);
        // u <= CUBIC_INTERVALS, so the cast is in range; the last node belongs to the last cell.
        let i = (u as usize).min(CUBIC_INTERVALS - 1);
        let x = u - i as f64;
        let [c0, c1, c2, c3] = self.cubic[i];
        ((c3 * x + c2) * x + c1) * x + c0
    }

    /// Clenshaw's recurrence at sigma (clamped to the table's interval): the series itself.
    #[inline]
    pub fn eval_series(&self, sigma: f64) -> f64 {
        let x = (2.0 * sigma / self.eps - 1.0).clamp(-1.0, 1.0);
        let (mut b1, mut b2) = (0.0, 0.0);
        for &c in self.coeffs[1..].iter().rev() {
            let b0 = 2.0 * x * b1 - b2 + c;
            b2 = b1;
            b1 = b0;
        }
        x * b1 - b2 + self.coeffs[0]
    }
}

/// Tables this process keeps: the last fitted, by their exact inputs.
const TABLE_CACHE_SIZE: usize = 16;

/// A fitted table and its warnings.
type Fitted = (ChebyshevTable, Vec<String>);

/// The PE pair stiffness of a pair over its path, tabulated. A table is fitted once per set
/// of inputs in a process: a campaign over the load or the speed keeps its geometry, and the
/// fit (256 stiffness integrals) was an eighth of each short run's instructions. The inputs
/// are matched exactly (by their shortest round-trip text, which tells -0.0 from 0.0), so a
/// cached table is the table the fit gives, bit for bit.
pub fn table(
    pair: &PairGeometry,
    g1: &ToothGeometry,
    g2: &ToothGeometry,
    opts: PeOptions,
) -> Fitted {
    static FITTED: std::sync::Mutex<Vec<(String, Fitted)>> = std::sync::Mutex::new(Vec::new());
    let key = format!("{pair:?} {g1:?} {g2:?} {opts:?}");
    let lookup =
        |list: &Vec<(String, Fitted)>| list.iter().find(|(k, _)| *k == key).map(|(_, f)| f.clone());
    if let Some(hit) = FITTED.lock().ok().and_then(|l| lookup(&l)) {
        return hit;
    }
    let fitted = fit_table(pair, g1, g2, opts);
    if let Ok(mut list) = FITTED.lock() {
        list.insert(0, (key, fitted.clone()));
        list.truncate(TABLE_CACHE_SIZE);
    }
    fitted
}

/// [`table`]'s fit itself.
fn fit_table(
    pair: &PairGeometry,
    g1: &ToothGeometry,
    g2: &ToothGeometry,
    opts: PeOptions,
) -> Fitted {
    let teeth = PairTeeth::new(pair, g1, g2, opts);
    let gl = quadrature();
    (
        ChebyshevTable::fit(pair.contact_ratio, |sigma| teeth.stiffness_at(sigma, &gl)),
        teeth.warnings(),
    )
}

/// The quadrature rule of every PE integral.
pub fn quadrature() -> GaussLegendre {
    GaussLegendre::new(std::num::NonZeroUsize::new(QUADRATURE_NODES).expect("64 > 0"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gear::geometry::{CentreDistance, pair, tests::worked_example};

    #[test]
    fn a_kept_table_is_the_fitted_one_and_other_inputs_get_their_own() {
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let fresh = fit_table(&p, &g1, &g2, PeOptions::default());
        let (first, second) = (
            table(&p, &g1, &g2, PeOptions::default()),
            table(&p, &g1, &g2, PeOptions::default()),
        );
        assert_eq!(first, fresh);
        assert_eq!(second, fresh);
        let mut wider = p;
        wider.face_width_m *= 1.5;
        let other = table(&wider, &g1, &g2, PeOptions::default());
        assert!(
            other.0.coeffs[0] > 1.4 * fresh.0.coeffs[0],
            "a wider face is stiffer"
        );
    }

    fn example(opts: PeOptions) -> (PairGeometry, PairTeeth) {
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        (p, PairTeeth::new(&p, &g1, &g2, opts))
    }

    fn rel(got: f64, want: f64) -> f64 {
        (got - want).abs() / want.abs()
    }

    /// T10's numbers are the contract's own, quoted to 5-6 digits: they pin the convention.
    const T10_DIGITS: f64 = 1e-4;

    #[test]
    fn t6_hertz() {
        let (g1, g2) = worked_example();
        let k_h = 1.0 / hertz_compliance(&g1, &g2, 0.02);
        assert!(rel(k_h, 3.555869e9) < 1e-6, "{k_h}");
    }

    #[test]
    fn t7_sainsot_polynomials() {
        let want = [6.9030361, 1.3592620, 3.9438094, 0.3904037];
        for (g, w) in sainsot(0.1, 3.0).iter().zip(want) {
            assert!(rel(*g, w) < 1e-7, "{g} vs {w}");
        }
        let (_, t) = example(PeOptions::default());
        assert!(rel(t.driver.theta_f(), 0.15064054) < 1e-7);
        assert!(rel(t.driven.theta_f(), 0.07532027) < 1e-7);
        assert!(rel(t.driver.h_fi(), 2.8) < 1e-12 && rel(t.driven.h_fi(), 3.75) < 1e-12);
        for (got, want) in sainsot(t.driver.theta_f(), t.driver.h_fi())
            .iter()
            .zip([6.889643, 1.389148, 3.519989, 0.391125])
        {
            assert!(rel(*got, want) < 1e-6, "pinion {got} vs {want}");
        }
        for (got, want) in sainsot(t.driven.theta_f(), t.driven.h_fi())
            .iter()
            .zip([6.920068, 1.471554, 5.235919, 0.338834])
        {
            assert!(rel(*got, want) < 1e-6, "gear {got} vs {want}");
        }
    }

    /// A simple adaptive Simpson rule, the independent reference for the quadrature tests.
    fn adaptive(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
        #[allow(clippy::too_many_arguments)]
        fn simpson(
            f: &dyn Fn(f64) -> f64,
            a: f64,
            b: f64,
            fa: f64,
            fm: f64,
            fb: f64,
            whole: f64,
            tol: f64,
            depth: u32,
        ) -> f64 {
            let m = 0.5 * (a + b);
            let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
            let (flm, frm) = (f(lm), f(rm));
            let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
            let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
            if depth == 0 || (left + right - whole).abs() <= 15.0 * tol {
                return left + right + (left + right - whole) / 15.0;
            }
            simpson(f, a, m, fa, flm, fm, left, tol / 2.0, depth - 1)
                + simpson(f, m, b, fm, frm, fb, right, tol / 2.0, depth - 1)
        }
        let (fa, fb, fm) = (f(a), f(b), f(0.5 * (a + b)));
        let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
        simpson(f, a, b, fa, fm, fb, whole, tol, 40)
    }

    #[test]
    fn t8_straight_segment_limits_and_quadrature() {
        let (e, nu, l) = (2.06e11, 0.3, 0.02);
        let el = e * l;
        let g = e / (2.0 * (1.0 + nu));
        // alpha_1 = 0, d_1 = 0: the uniform cantilever.
        let (x1, h) = (0.003, 0.004);
        let c = straight_segment(x1, 0.0, h, h, 0.0, el, nu);
        let i = 2.0 / 3.0 * h.powi(3) * l;
        assert!(rel(c.bending, x1.powi(3) / (3.0 * e * i)) < 1e-14);
        assert!(rel(c.shear, 1.2 * x1 / (g * 2.0 * h * l)) < 1e-14);
        assert_eq!(c.axial, 0.0);
        // General case against quadrature of the general beam form over the segment.
        let (d1, hf, a1) = (0.006, 0.0025, 0.3);
        let c = straight_segment(x1, d1, h, hf, a1, el, nu);
        let (ca, sa) = (a1.cos(), a1.sin());
        let gen_b = adaptive(
            &|u: f64| (ca * u - hf * sa).powi(2) / (e * i),
            d1,
            d1 + x1,
            1e-22,
        );
        let gen_s = adaptive(&|_| 1.2 * ca * ca / (g * 2.0 * h * l), d1, d1 + x1, 1e-22);
        let gen_a = adaptive(&|_| sa * sa / (e * 2.0 * h * l), d1, d1 + x1, 1e-22);
        assert!(rel(c.bending, gen_b) < 1e-12, "{} {}", c.bending, gen_b);
        assert!(rel(c.shear, gen_s) < 1e-12 && rel(c.axial, gen_a) < 1e-12);
    }

    #[test]
    fn t8_alpha_form_equals_the_general_form_and_adaptive_quadrature() {
        let opts = PeOptions {
            root_segment: false,
            foundation: false,
            ..Default::default()
        };
        let (p, t) = example(opts);
        let gl = quadrature();
        let tooth = t.driver;
        let (e, nu, l) = (2.06e11, 0.3, p.face_width_m);
        let g = e / (2.0 * (1.0 + nu));
        for s in [p.s_a_m + 1e-4, p.s_c_m, p.s_e_m - 1e-4] {
            let c = tooth.compliance(s, &gl);
            let a1 = s / tooth.base_m - tooth.alpha_2;
            let a2 = tooth.alpha_2;
            let rb = tooth.base_m;
            let (x_f, h_f) = tooth.load_point(a1);
            let (ca, sa) = (a1.cos(), a1.sin());
            // General beam form on x(alpha), h(alpha), dx = r_b (a2 - alpha) cos(alpha) d alpha.
            let x = |a: f64| rb * (a.cos() - (a2 - a) * a.sin());
            let h = |a: f64| rb * (a.sin() + (a2 - a) * a.cos());
            let dx = |a: f64| rb * (a2 - a) * a.cos();
            let b_gen = |a: f64| {
                ((x_f - x(a)) * ca - h_f * sa).powi(2) / (e * 2.0 / 3.0 * h(a).powi(3) * l) * dx(a)
            };
            let s_gen = |a: f64| 1.2 * ca * ca / (g * 2.0 * h(a) * l) * dx(a);
            let a_gen = |a: f64| sa * sa / (e * 2.0 * h(a) * l) * dx(a);
            let up = tooth.alpha_up();
            // The alpha form against the general form, both by Gauss-Legendre (3e-15 in the
            // contract; 1e-10 allows the rounding of the two forms' different arithmetic).
            assert!(rel(c.bending, gl.integrate(-a1, up, b_gen)) < 1e-10);
            assert!(rel(c.shear, gl.integrate(-a1, up, s_gen)) < 1e-10);
            if sa.abs() > 1e-3 {
                assert!(rel(c.axial, gl.integrate(-a1, up, a_gen)) < 1e-10);
            }
            // 64-node Gauss-Legendre against adaptive quadrature: the contract's 1e-9.
            assert!(rel(c.bending, adaptive(&b_gen, -a1, up, c.bending * 1e-13)) < 1e-9);
            assert!(rel(c.shear, adaptive(&s_gen, -a1, up, c.shear * 1e-13)) < 1e-9);
        }
    }

    #[test]
    fn t9_symmetry() {
        let (mut g1, mut g2) = worked_example();
        g2.teeth = 20;
        g2.bore_radius_m = g1.bore_radius_m;
        (g1.profile_shift, g2.profile_shift) = (0.2, 0.2);
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let t = PairTeeth::new(&p, &g1, &g2, PeOptions::default());
        let gl = quadrature();
        let k = |s: f64| t.at_roll_distance(s, &gl).stiffness_n_m();
        let s_mid = 0.5 * (p.s_a_m + p.s_e_m);
        for d in [0.0005, 0.002, 0.005] {
            assert!(rel(k(s_mid + d), k(s_mid - d)) < 1e-12, "d = {d}");
        }
        // Swapping driver and driven mirrors the table: k'(s) = k(T1T2 - s).
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let q = pair(&g2, &g1, CentreDistance::FromShifts, true).unwrap();
        let t = PairTeeth::new(&p, &g1, &g2, PeOptions::default());
        let u = PairTeeth::new(&q, &g2, &g1, PeOptions::default());
        for s in [p.s_a_m + 1e-3, p.s_c_m, p.s_e_m - 1e-3] {
            let a = t.at_roll_distance(s, &gl).stiffness_n_m();
            let b = u.at_roll_distance(q.t1t2_m - s, &gl).stiffness_n_m();
            assert!(rel(a, b) < 1e-12);
        }
    }

    #[test]
    fn t10_regression_of_the_convention() {
        let (p, t) = example(PeOptions::default());
        assert!(
            rel(t.driver.alpha_2(), 0.0934442) < 1e-6 && rel(t.driven.alpha_2(), 0.0541743) < 1e-5
        );
        let gl = quadrature();
        let want = [
            1.69142, 1.95334, 2.15877, 2.29509, 2.35085, 2.31804, 2.19381, 1.98165, 1.68916,
        ];
        for (n, w) in want.iter().enumerate() {
            let k = t.stiffness_at(n as f64 * p.contact_ratio / 8.0, &gl);
            assert!(rel(k, w * 1e8) < T10_DIGITS, "n = {n}: {k:.6e}");
        }
        let c = t.at_roll_distance(p.s_c_m, &gl);
        assert!(rel(c.stiffness_n_m(), 2.35159e8) < T10_DIGITS);
        let inv = |x: f64| 1.0 / x;
        for (got, want) in [
            (c.driver.bending, 5.1682e9),
            (c.driver.shear, 1.938691e9),
            (c.driver.axial, 7.8648e10),
            (c.driver.foundation, 8.6183e8),
            (c.driven.bending, 8.5469e9),
            (c.driven.shear, 2.14406e9),
            (c.driven.axial, 6.5285e10),
            (c.driven.foundation, 6.7107e8),
        ] {
            assert!(
                rel(inv(got), want) < T10_DIGITS,
                "{:.6e} vs {want:.6e}",
                inv(got)
            );
        }
    }

    #[test]
    fn fillet_variants_match_the_public_codes() {
        // CONTACT.md section 3, the worked example at the pitch point, quoted to 4 digits.
        const QUOTED: f64 = 1e-3;
        let cases = [
            (PeOptions::default(), 2.352e8),
            (
                PeOptions {
                    load_distance: LoadDistance::ContactPoint,
                    ..Default::default()
                },
                2.212e8,
            ),
            (
                PeOptions {
                    theta_f: ThetaF::ToothWithoutFillets,
                    ..Default::default()
                },
                2.054e8,
            ),
            (
                PeOptions {
                    theta_f: ThetaF::ToothWithoutFillets,
                    load_distance: LoadDistance::ContactPoint,
                    ..Default::default()
                },
                1.855e8,
            ),
            (
                PeOptions {
                    foundation: false,
                    ..Default::default()
                },
                6.24e8,
            ),
        ];
        let gl = quadrature();
        for (opts, want) in cases {
            let (p, t) = example(opts);
            let k = t.at_roll_distance(p.s_c_m, &gl).stiffness_n_m();
            assert!(rel(k, want) < QUOTED, "{opts:?}: {k:.4e}");
        }
        // Without the root segment the pair is 13 % stiffer at the pitch point.
        let (p, t) = example(PeOptions {
            root_segment: false,
            ..Default::default()
        });
        let k = t.at_roll_distance(p.s_c_m, &gl).stiffness_n_m();
        assert!((k / 2.35159e8 - 1.13).abs() < 0.01, "{k:.4e}");
    }

    /// Issue 19, class 7: below the fitted range's smallest bore (h_fi above 7) the foundation
    /// is the one at h_fi = 7, whatever the bore: a 0.01 mm bore gave 19.5 N/m before, 2 mm
    /// 8.2e7 against 3.5e8. Across the fitted range the stiffness moves by a bounded amount
    /// (pair stiffness at the pitch point of the worked example: 2.32e8 N/m at h_fi = 3, 1.56e8
    /// at 7), and continuously into the clamp.
    #[test]
    fn a_small_bore_takes_the_foundation_at_the_fitted_limit() {
        let (mut g1, g2) = worked_example();
        let root_m = g1.root_radius_m();
        let gl = quadrature();
        let mut k_at = |h_fi: f64| {
            g1.bore_radius_m = Some(root_m / h_fi);
            let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
            let t = PairTeeth::new(&p, &g1, &g2, PeOptions::default());
            t.at_roll_distance(p.s_c_m, &gl).stiffness_n_m()
        };
        let at_limit = k_at(SAINSOT_H_FI.1);
        for h_fi in [7.5, 17.5, 3500.0] {
            assert_eq!(k_at(h_fi), at_limit, "h_fi = {h_fi}");
        }
        // Continuous at the limit: 1e-6 of a change in h_fi moves k by about that much.
        assert!((k_at(SAINSOT_H_FI.1 * (1.0 - 1e-6)) / at_limit - 1.0).abs() < 1e-5);
        let thick_rim = k_at(1.5);
        assert!(
            (0.5..2.0).contains(&(at_limit / thick_rim)),
            "{at_limit:.4e} vs {thick_rim:.4e}"
        );
    }

    #[test]
    fn chebyshev_table_interpolates_to_1e6() {
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let (tab, warnings) = table(&p, &g1, &g2, PeOptions::default());
        assert!(warnings.is_empty(), "{warnings:?}");
        let t = PairTeeth::new(&p, &g1, &g2, PeOptions::default());
        let gl = quadrature();
        for k in 0..=200 {
            let sigma = p.contact_ratio * k as f64 / 200.0;
            let direct = t.stiffness_at(sigma, &gl);
            assert!(rel(tab.eval(sigma), direct) < 1e-6, "sigma = {sigma}");
        }
        // The piecewise cubic the stepping loop uses stays on the series: 1e-9 relative at
        // points between its nodes (its interpolation error, h^4 scale at h = eps / 128).
        const CUBIC_REL: f64 = 1e-9;
        for k in 0..=6400 {
            let sigma = p.contact_ratio * (k as f64 + 0.37) / 6401.0;
            let (a, b) = (tab.eval(sigma), tab.eval_series(sigma));
            assert!(rel(a, b) < CUBIC_REL, "sigma = {sigma}: {a} vs {b}");
        }
    }
}
