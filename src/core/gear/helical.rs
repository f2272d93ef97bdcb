//! Helical and double-helical pairs (issue 23): the transverse section that the spur models
//! work on, the base helix angle and overlap ratio, and the stiffness of a tooth pair whose
//! contact line sweeps the face diagonally.
//!
//! A helical pair is thin spur slices across the face width. The slice at axial position y
//! meets the path of contact y tan(beta_b) / p_bt base pitches after the slice at the front
//! face, so a pair at position sigma (of its front-face slice) has slices at sigma - s for s
//! in [0, eps_beta], each with its share of the spur pair stiffness k_p of the whole face width:
//!
//! ```text
//!     k_h(sigma) = (1 / eps_beta) * integral_0^eps_beta k_p(sigma - s) ds,   k_p = 0 off [0, eps_alpha)
//!                = (A(min(sigma, eps_alpha)) - A(max(sigma - eps_beta, 0))) / eps_beta,
//! ```
//!
//! with A the antiderivative of k_p. geardyn evaluates this limit of infinitely many slices
//! exactly (the slice-count criterion is therefore "none needed": [`Sliced::slice_sum`] is the
//! N-slice model, which converges to it at the rate the tests check). The pair then spends
//! eps_gamma = eps_alpha + eps_beta base pitches in the zone, and the per-pair machinery runs
//! on that longer path unchanged. A pair with relief or lead crowning, whose separation varies
//! across the face, is taken as slices instead (`slices`), their stiffness the shares of this
//! integral.

use super::contact::PairStiffness;
use super::geometry::{MAX_PAIRS, ToothGeometry};
use super::pe::{ChebyshevTable, quadrature};

/// Hand of a helix: a right-hand helix advances along +z as it turns counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Hand {
    Left,
    Right,
}

impl Hand {
    /// +1 right, -1 left.
    pub fn sign(self) -> f64 {
        match self {
            Hand::Right => 1.0,
            Hand::Left => -1.0,
        }
    }

    pub fn opposite(self) -> Self {
        match self {
            Hand::Right => Hand::Left,
            Hand::Left => Hand::Right,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Hand::Right => "right",
            Hand::Left => "left",
        }
    }
}

/// A gear's tooth trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trace {
    Spur,
    /// Helix angle beta on the reference cylinder, and its hand.
    Helical {
        beta_rad: f64,
        hand: Hand,
    },
    /// Two halves of opposite hand (`hand` is the first half's), each of half the face width,
    /// `gap_m` apart.
    DoubleHelical {
        beta_rad: f64,
        hand: Hand,
        gap_m: f64,
    },
}

impl Trace {
    /// The helix angle (0 for spur).
    pub fn beta_rad(self) -> f64 {
        match self {
            Trace::Spur => 0.0,
            Trace::Helical { beta_rad, .. } | Trace::DoubleHelical { beta_rad, .. } => beta_rad,
        }
    }

    /// The face width one helix spans: all of it, or one half of a double-helical gear.
    pub fn helix_width_m(self, face_width_m: f64) -> f64 {
        match self {
            Trace::Spur | Trace::Helical { .. } => face_width_m,
            Trace::DoubleHelical { .. } => 0.5 * face_width_m,
        }
    }
}

/// H1: the transverse pressure angle, tan(alpha_t) = tan(alpha_n) / cos(beta).
pub fn transverse_pressure_angle_rad(alpha_n_rad: f64, beta_rad: f64) -> f64 {
    (alpha_n_rad.tan() / beta_rad.cos()).atan()
}

/// H2: the base helix angle, tan(beta_b) = tan(beta) cos(alpha_t).
pub fn base_helix_angle_rad(beta_rad: f64, alpha_t_rad: f64) -> f64 {
    (beta_rad.tan() * alpha_t_rad.cos()).atan()
}

/// H3: the overlap ratio eps_beta = b sin(beta) / (pi m_n) of a helix of width b.
pub fn overlap_ratio(helix_width_m: f64, beta_rad: f64, normal_module_m: f64) -> f64 {
    helix_width_m * beta_rad.sin() / (std::f64::consts::PI * normal_module_m)
}

/// H4: the transverse section of a gear given in the normal section: module m_t = m_n / cos
/// beta, pressure angle alpha_t (H1), and the rack coefficients and profile shift referred to
/// m_t (x_t m_t = x_n m_n, and so for ha*, hf*, rho_fP*). A spur gear is returned as it is.
pub fn transverse_section(normal: &ToothGeometry, beta_rad: f64) -> ToothGeometry {
    if beta_rad == 0.0 {
        return *normal;
    }
    let cos = beta_rad.cos();
    ToothGeometry {
        module_m: normal.module_m / cos,
        pressure_angle_rad: transverse_pressure_angle_rad(normal.pressure_angle_rad, beta_rad),
        profile_shift: normal.profile_shift * cos,
        addendum_coeff: normal.addendum_coeff * cos,
        dedendum_coeff: normal.dedendum_coeff * cos,
        rack_tip_radius_coeff: normal.rack_tip_radius_coeff.map(|r| r * cos),
        ..*normal
    }
}

/// The helical quantities of one mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HelicalMesh {
    pub beta_rad: f64,
    pub base_helix_rad: f64,
    pub transverse_ratio: f64,
    pub overlap_ratio: f64,
    /// Hand of the driven gear (of its first half for a double-helical pair).
    pub driven_hand: Hand,
    pub double: bool,
}

impl HelicalMesh {
    /// eps_gamma = eps_alpha + eps_beta: the base pitches a pair spends in the zone.
    pub fn total_ratio(&self) -> f64 {
        self.transverse_ratio + self.overlap_ratio
    }
}

/// The stiffness of a helical tooth pair along its path [0, eps_alpha + eps_beta): the spur
/// pair stiffness integrated over the face width (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Sliced {
    /// The spur pair stiffness of the whole face width on [0, eps_alpha).
    pub spur: PairStiffness,
    pub eps_alpha: f64,
    pub eps_beta: f64,
    /// A of a smooth (Chebyshev) spur table, fitted once: A is as smooth as k_p.
    integral: Option<ChebyshevTable>,
}

impl Sliced {
    /// The helical pair of spur pair stiffness `spur` on [0, eps_alpha) and overlap eps_beta > 0.
    pub fn new(spur: PairStiffness, eps_alpha: f64, eps_beta: f64) -> Self {
        let integral = match &spur {
            PairStiffness::Chebyshev(t) => {
                // The series is a polynomial of degree 32: 64 Gauss points integrate it exactly.
                let gl = quadrature();
                Some(ChebyshevTable::fit(eps_alpha, |s| {
                    gl.integrate(0.0, s, |x| t.eval_series(x))
                }))
            }
            PairStiffness::Stepped { .. }
            | PairStiffness::Constant(_)
            | PairStiffness::Linear { .. }
            | PairStiffness::Sliced(_) => None,
        };
        Self {
            spur,
            eps_alpha,
            eps_beta,
            integral,
        }
    }

    /// eps_gamma: where the pair leaves the zone.
    pub fn path(&self) -> f64 {
        self.eps_alpha + self.eps_beta
    }

    /// k_h at sigma in [0, eps_gamma).
    #[inline]
    pub fn at(&self, sigma: f64) -> f64 {
        let hi = sigma.clamp(0.0, self.eps_alpha);
        let lo = (sigma - self.eps_beta).clamp(0.0, self.eps_alpha);
        (self.spur_integral(hi) - self.spur_integral(lo)) / self.eps_beta
    }

    /// [`Self::at`] as a call: inlined into the right-hand side, its body changed how the spur
    /// laws beside it compiled.
    #[inline(never)]
    pub fn at_out_of_line(&self, sigma: f64) -> f64 {
        self.at(sigma)
    }

    /// dk_h / dsigma at sigma (right-hand, between kinks): the front slice's k_p entering the
    /// window minus the back slice's leaving it, over eps_beta. Exact, where a difference
    /// quotient of k_h would carry the round-off of A over its step.
    pub fn slope(&self, sigma: f64) -> f64 {
        (self.spur_at(sigma) - self.spur_at(sigma - self.eps_beta)) / self.eps_beta
    }

    /// k_p of one spur slice at s: the spur stiffness on [0, eps_alpha), 0 off the path.
    fn spur_at(&self, s: f64) -> f64 {
        if (0.0..self.eps_alpha).contains(&s) {
            self.spur.at(s, self.eps_alpha)
        } else {
            0.0
        }
    }

    /// A(s) = integral_0^s k_p, s in [0, eps_alpha].
    #[inline]
    pub(crate) fn spur_integral(&self, s: f64) -> f64 {
        if let Some(t) = &self.integral {
            return t.eval(s);
        }
        let ea = self.eps_alpha;
        match &self.spur {
            PairStiffness::Stepped {
                k_single_n_m,
                k_double_n_m,
            } => {
                // k_d / 2 on [0, ea - 1), k_s on [ea - 1, 1), k_d / 2 on [1, ea).
                let half = 0.5 * k_double_n_m;
                let (a, b) = (ea - 1.0, 1.0);
                half * s.min(a) + k_single_n_m * (s.clamp(a, b) - a) + half * (s.max(b) - b)
            }
            PairStiffness::Constant(k) => k * s,
            PairStiffness::Linear { sigma, k_n_m } => linear_integral(sigma, k_n_m, s),
            // A slice of a slice is not built (validation makes one level).
            PairStiffness::Chebyshev(_) | PairStiffness::Sliced(_) => f64::NAN,
        }
    }

    /// Where k_h has a kink or a jump: where the front-face or the back-face slice passes a
    /// kink of k_p (its ends included).
    pub fn kinks(&self) -> Vec<f64> {
        let mut spur = vec![0.0, self.eps_alpha];
        spur.extend(self.spur.kinks(self.eps_alpha));
        let mut out: Vec<f64> = spur
            .iter()
            .flat_map(|s| [*s, s + self.eps_beta])
            .filter(|s| (0.0..=self.path()).contains(s))
            .collect();
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        out
    }

    /// Whether k_h is linear between its kinks: for a spur stiffness constant between its own.
    pub fn is_piecewise_linear(&self) -> bool {
        matches!(
            self.spur,
            PairStiffness::Stepped { .. } | PairStiffness::Constant(_)
        )
    }

    /// The N-slice model: N spur slices at the midpoints s_i = (i + 1/2) eps_beta / N, each
    /// 1/N of the stiffness. [`Self::at`] is its limit; the tests check the convergence.
    pub fn slice_sum(&self, sigma: f64, slices: usize) -> f64 {
        let n = slices.max(1);
        (0..n)
            .map(|i| self.spur_at(sigma - (i as f64 + 0.5) * self.eps_beta / n as f64))
            .sum::<f64>()
            / n as f64
    }
}

/// integral_0^s of the piecewise-linear k through (sigma, k): the trapezoid rule between
/// its nodes, exact for a piecewise-linear function.
fn linear_integral(sigma: &[f64], k: &[f64], s: f64) -> f64 {
    let value = |x: f64| super::contact::linear_at(sigma, k, x);
    let mut sum = 0.0;
    let mut x0 = 0.0;
    for &node in sigma.iter().filter(|v| **v > 0.0 && **v < s) {
        sum += 0.5 * (value(x0) + value(node)) * (node - x0);
        x0 = node;
    }
    sum + 0.5 * (value(x0) + value(s)) * (s - x0)
}

/// Most points of an overlap sweep (each an STE over a cycle).
pub const MAX_OVERLAP_POINTS: usize = 10_000;

/// Why an overlap sweep cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverlapSweepError {
    #[error("overlap sweep {from}..{to} by {step}: need 0 <= FROM <= TO and STEP > 0")]
    Range { from: f64, to: f64, step: f64 },
    #[error("overlap sweep has {0} points; at most {MAX_OVERLAP_POINTS} (use a larger STEP)")]
    TooMany(usize),
    #[error(
        "overlap ratio {eps_beta} with eps_alpha {eps_alpha:.4}: eps_gamma >= {MAX_PAIRS} pairs, more than the model holds at once"
    )]
    TooManyPairs { eps_beta: f64, eps_alpha: f64 },
}

/// The static transmission error under `force_n` of the pair stiffness `spur` (on [0,
/// eps_alpha), no relief) made helical with each overlap ratio FROM:TO:STEP (0: the spur pair
/// itself): the STE against the overlap ratio, at one transverse section.
pub fn overlap_sweep(
    spur: &PairStiffness,
    eps_alpha: f64,
    period_s: f64,
    force_n: f64,
    (from, to, step): (f64, f64, f64),
) -> Result<Vec<(f64, super::contact::Ste)>, OverlapSweepError> {
    use super::contact::PairMesh;
    if !(from >= 0.0 && to >= from && step > 0.0 && to.is_finite()) {
        return Err(OverlapSweepError::Range { from, to, step });
    }
    let n = ((to - from) / step + 1e-9).floor() + 1.0;
    if n > MAX_OVERLAP_POINTS as f64 {
        return Err(OverlapSweepError::TooMany(n as usize));
    }
    if eps_alpha + to >= MAX_PAIRS as f64 {
        return Err(OverlapSweepError::TooManyPairs {
            eps_beta: to,
            eps_alpha,
        });
    }
    Ok((0..n as usize)
        .map(|i| {
            let eps_beta = from + step * i as f64;
            let (eps, stiffness) = if eps_beta == 0.0 {
                (eps_alpha, spur.clone())
            } else {
                let h = Sliced::new(spur.clone(), eps_alpha, eps_beta);
                (h.path(), PairStiffness::Sliced(Box::new(h)))
            };
            let mesh = PairMesh {
                eps,
                stiffness,
                reliefs: Vec::new(),
                period_s,
                lead: super::slices::Lead::Whole,
            };
            (eps_beta, mesh.ste(force_n))
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gear::geometry::pairs_at;

    /// The reference train's first-stage levels (PARAMETERS.md) and transverse contact ratio.
    const K_S: f64 = 4.05e8;
    const K_D: f64 = 7.09e8;
    const EPS_ALPHA: f64 = 1.6987;

    fn stepped(eps_beta: f64) -> Sliced {
        Sliced::new(
            PairStiffness::Stepped {
                k_single_n_m: K_S,
                k_double_n_m: K_D,
            },
            EPS_ALPHA,
            eps_beta,
        )
    }

    /// K(tt) = sum over the pairs in the zone of k_h, on `n` cycle positions.
    fn mesh_stiffness(h: &Sliced, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let mut sigma = [0.0; MAX_PAIRS];
                let pairs = pairs_at(i as f64 / n as f64, h.path(), &mut sigma);
                sigma[..pairs].iter().map(|s| h.at(*s)).sum()
            })
            .collect()
    }

    fn peak_to_peak(x: &[f64]) -> f64 {
        let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = x.iter().copied().fold(f64::INFINITY, f64::min);
        max - min
    }

    #[test]
    fn an_integer_overlap_ratio_makes_the_mesh_stiffness_constant() {
        // The classic result: with eps_beta = 1 or 2 every instant sees the same total length
        // of contact line. The exact face integral keeps it to round-off (1e-9 relative is a
        // million times the rounding of a sum of four terms).
        let mean = K_S * (2.0 - EPS_ALPHA) + K_D * (EPS_ALPHA - 1.0);
        for eps_beta in [1.0, 2.0] {
            let k = mesh_stiffness(&stepped(eps_beta), 4096);
            assert!(
                peak_to_peak(&k) < 1e-9 * mean,
                "eps_beta {eps_beta}: {}",
                peak_to_peak(&k)
            );
            assert!((k[0] - mean).abs() < 1e-9 * mean, "{} {mean}", k[0]);
        }
    }

    #[test]
    fn a_fractional_overlap_ratio_leaves_the_fluctuation_the_formula_predicts() {
        // K is the spur wave averaged over a window of w = eps_beta cycles: its swing is
        // (k_d - k_s) (min(w, D) - max(0, w - S)) / w, D = eps_alpha - 1 and S = 2 - eps_alpha
        // the double- and single-contact lengths (w < 1). The grid of 2^14 points resolves
        // the extremes, which are plateaus or kinks, to 1e-9 of the swing.
        let (d, s) = (EPS_ALPHA - 1.0, 2.0 - EPS_ALPHA);
        for w in [0.1_f64, 0.25, 0.5, 0.618, 0.9] {
            let predicted = (K_D - K_S) * (w.min(d) - (w - s).max(0.0)) / w;
            let got = peak_to_peak(&mesh_stiffness(&stepped(w), 1 << 14));
            assert!(
                (got - predicted).abs() < 1e-3 * predicted,
                "eps_beta {w}: {got} against {predicted}"
            );
        }
    }

    #[test]
    fn the_slice_model_converges_to_the_face_integral() {
        // N slices at their midpoints differ from the integral by a sliver of one slice at
        // each step of k_p: the error halves with every doubling of N (first order), which is
        // why geardyn takes the limit instead of a slice count.
        let h = stepped(0.618);
        let grid: Vec<f64> = (0..2000).map(|i| i as f64 * h.path() / 2000.0).collect();
        let error = |n: usize| {
            grid.iter()
                .map(|s| (h.slice_sum(*s, n) - h.at(*s)).abs())
                .fold(0.0, f64::max)
        };
        let errors: Vec<f64> = [8, 16, 32, 64, 128].map(error).to_vec();
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!((1.6..2.4).contains(&ratio), "{errors:?}");
        }
        // Half a slice's share of the largest step (k_d/2 from 0, at entry) bounds the error.
        assert!(errors[4] <= 0.5 * K_D / 128.0 * 1.01, "{errors:?}");
    }

    #[test]
    fn a_smooth_table_is_integrated_to_its_limit() {
        // A smooth spur table: the fitted antiderivative reproduces a narrow helix (which is
        // the spur table shifted by half its width) and keeps the pair's mean.
        let f = |s: f64| 3e8 * (1.0 + 0.3 * (2.0 * s).sin());
        let table = ChebyshevTable::fit(EPS_ALPHA, f);
        let narrow = Sliced::new(PairStiffness::Chebyshev(Box::new(table)), EPS_ALPHA, 1e-4);
        for s in [0.2, 0.7, 1.3, 1.6] {
            let want = f(s - 0.5e-4);
            assert!(
                (narrow.at(s) - want).abs() < 1e-5 * want,
                "{s}: {} {want}",
                narrow.at(s)
            );
        }
        // The face integral of k_h over the path is eps_alpha times the spur mean.
        let wide = Sliced::new(PairStiffness::Chebyshev(Box::new(table)), EPS_ALPHA, 0.8);
        let gl = quadrature();
        let kinks = wide.kinks();
        let helical: f64 = kinks
            .windows(2)
            .map(|w| gl.integrate(w[0], w[1], |s| wide.at(s)))
            .sum();
        let spur = gl.integrate(0.0, EPS_ALPHA, f);
        assert!((helical - spur).abs() < 1e-9 * spur, "{helical} {spur}");
    }

    #[test]
    fn integer_overlap_ratios_leave_no_static_transmission_error() {
        // Without relief the STE follows K(t); at eps_beta = 1 and 2 K is constant for any
        // pair stiffness, so the p2p vanishes (to 1e-9 of the deflection: the STE grid's
        // round-off), and between the integers it does not.
        let f = |s: f64| 3e8 * (1.0 + 0.4 * (2.5 * s).sin());
        let table = ChebyshevTable::fit(EPS_ALPHA, f);
        let spur = PairStiffness::Chebyshev(Box::new(table));
        let sweep = overlap_sweep(&spur, EPS_ALPHA, 1e-3, 5000.0, (0.0, 2.0, 0.5)).unwrap();
        let p2p: Vec<f64> = sweep.iter().map(|(_, s)| s.peak_to_peak_m).collect();
        let mean_u = 5000.0 / 5e8;
        assert!(p2p[2] < 1e-9 * mean_u && p2p[4] < 1e-9 * mean_u, "{p2p:?}");
        assert!(p2p[0] > 0.05 * mean_u && p2p[1] > 0.01 * mean_u, "{p2p:?}");
        assert!(matches!(
            overlap_sweep(&spur, EPS_ALPHA, 1e-3, 5000.0, (0.0, 2.5, 0.5)),
            Err(OverlapSweepError::TooManyPairs { .. })
        ));
        assert!(overlap_sweep(&spur, EPS_ALPHA, 1e-3, 5000.0, (0.0, 1.0, 0.0)).is_err());
    }

    #[test]
    fn transverse_section_and_ratios() {
        // H1-H3 for beta = 15 deg, alpha_n = 20 deg (tan alpha_t = tan 20 / cos 15, by hand:
        // 0.363970 / 0.965926 = 0.376809, alpha_t = 20.6469 deg; tan beta_b = tan 15 cos
        // alpha_t = 0.267949 x 0.935771 = 0.250739, beta_b = 14.0761 deg).
        let beta = 15f64.to_radians();
        let at = transverse_pressure_angle_rad(20f64.to_radians(), beta);
        assert!(
            (at.to_degrees() - 20.646896).abs() < 1e-6,
            "{}",
            at.to_degrees()
        );
        let bb = base_helix_angle_rad(beta, at);
        assert!((bb.tan() - 0.250739).abs() < 1e-6, "{}", bb.tan());
        // eps_beta = 30 mm x sin 15 / (pi x 4 mm) = 0.617885.
        assert!((overlap_ratio(0.03, beta, 0.004) - 0.617885).abs() < 1e-6);
        let normal = crate::gear::geometry::tests::worked_example().0;
        assert_eq!(transverse_section(&normal, 0.0), normal, "spur: as given");
        let t = transverse_section(&normal, beta);
        // r_b = m_n / cos(beta) z / 2 cos(alpha_t) = 41.411 mm x 0.935771 = 38.751 mm.
        assert!(
            (t.base_radius_m() - 0.038751).abs() < 1e-6,
            "{}",
            t.base_radius_m()
        );
        assert_eq!(Hand::Right.opposite(), Hand::Left);
        assert_eq!(Trace::Spur.beta_rad(), 0.0);
        let double = Trace::DoubleHelical {
            beta_rad: beta,
            hand: Hand::Left,
            gap_m: 0.01,
        };
        assert_eq!(double.helix_width_m(0.06), 0.03, "a half each");
    }
}
