//! The per-tooth-pair contact model (CONTACT.md section 4): every pair in the zone is its own
//! spring on lambda - b - delta_j and separates on its own; relief on driver and driven tips and
//! roots enters as the unloaded separation delta_j; the breakpoints of a mesh cycle (pair entry
//! and exit, relief starts, table nodes); and the static transmission error (section 5).
//!
//! Positions are normalised, sigma = (s - s_A) / p_b in [0, eps); a pair moves by one per mesh
//! period (nominal kinematics, O10), and the cycle position tt maps to pair positions by G10.

use super::geometry::{MAX_PAIRS, cycle_position_of, pairs_at};
use super::pe::ChebyshevTable;
use super::slices::Lead;

/// The stiffness of one tooth pair along its path.
#[derive(Debug, Clone, PartialEq)]
pub enum PairStiffness {
    /// R1: k_d / 2 on [0, eps - 1) and [1, eps), k_s on [eps - 1, 1): with no relief the
    /// per-pair model is then MODEL.md's rectangular wave exactly (needs 1 < eps < 2).
    Stepped {
        k_single_n_m: f64,
        k_double_n_m: f64,
    },
    /// The same stiffness everywhere.
    Constant(f64),
    /// A smooth table (the potential-energy model).
    Chebyshev(Box<ChebyshevTable>),
    /// Piecewise linear through (sigma, k) nodes covering [0, eps], ascending in sigma.
    Linear { sigma: Vec<f64>, k_n_m: Vec<f64> },
    /// A helical pair: a spur pair stiffness integrated over the face width, on the path
    /// [0, eps_alpha + eps_beta) (`helical`).
    Sliced(Box<super::helical::Sliced>),
}

impl PairStiffness {
    /// k_p at sigma in [0, eps); right-hand limits at the steps of the stepped table.
    pub fn at(&self, sigma: f64, eps: f64) -> f64 {
        match self {
            PairStiffness::Stepped {
                k_single_n_m,
                k_double_n_m,
            } => {
                if sigma >= eps - 1.0 && sigma < 1.0 {
                    *k_single_n_m
                } else {
                    0.5 * k_double_n_m
                }
            }
            PairStiffness::Constant(k) => *k,
            PairStiffness::Chebyshev(t) => t.eval(sigma),
            PairStiffness::Linear { sigma: s, k_n_m: k } => linear_at(s, k, sigma),
            PairStiffness::Sliced(h) => h.at(sigma),
        }
    }

    /// Positions where k_p has a jump or a kink.
    pub(crate) fn kinks(&self, eps: f64) -> Vec<f64> {
        match self {
            PairStiffness::Stepped { .. } => vec![eps - 1.0, 1.0],
            PairStiffness::Linear { sigma, .. } => sigma.clone(),
            PairStiffness::Sliced(h) => h.kinks(),
            PairStiffness::Constant(_) | PairStiffness::Chebyshev(_) => Vec::new(),
        }
    }

    /// Whether k_p is linear in sigma between breakpoints (so a sub-step can hold it as k0 +
    /// slope t); the Chebyshev table and the smooth or quadratic helical ones are evaluated
    /// at every right-hand side instead.
    pub fn is_piecewise_linear(&self) -> bool {
        match self {
            PairStiffness::Chebyshev(_) => false,
            PairStiffness::Sliced(h) => h.is_piecewise_linear(),
            PairStiffness::Stepped { .. }
            | PairStiffness::Constant(_)
            | PairStiffness::Linear { .. } => true,
        }
    }
}

/// The piecewise-linear k through (sigma, k) nodes at x (extended linearly past the ends).
pub(crate) fn linear_at(sigma: &[f64], k: &[f64], x: f64) -> f64 {
    let i = sigma.partition_point(|s| *s <= x).clamp(1, sigma.len() - 1);
    let w = (x - sigma[i - 1]) / (sigma[i] - sigma[i - 1]);
    k[i - 1] + w * (k[i] - k[i - 1])
}

/// A pair stiffness that a sub-step cannot hold as k0 + slope t, evaluated at every
/// right-hand side: the PE table, or a helical pair's smooth or quadratic integral.
// The spur table stays inline, as it was before the helical variant: the PE per-pair loop
// reads it at every right-hand side, and a box would add a pointer chase there.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum SmoothTable {
    Chebyshev(ChebyshevTable),
    Sliced(Box<super::helical::Sliced>),
}

impl SmoothTable {
    /// The table of `stiffness`, if it needs one.
    pub fn of(stiffness: &PairStiffness) -> Option<Self> {
        match stiffness {
            PairStiffness::Chebyshev(t) => Some(SmoothTable::Chebyshev(**t)),
            PairStiffness::Sliced(h) if !h.is_piecewise_linear() => {
                Some(SmoothTable::Sliced(h.clone()))
            }
            PairStiffness::Sliced(_)
            | PairStiffness::Stepped { .. }
            | PairStiffness::Constant(_)
            | PairStiffness::Linear { .. } => None,
        }
    }

    #[inline(always)]
    pub fn eval(&self, sigma: f64) -> f64 {
        match self {
            SmoothTable::Chebyshev(t) => t.eval(sigma),
            SmoothTable::Sliced(h) => h.at_out_of_line(sigma),
        }
    }
}

/// Where a relief acts: near the start of contact (driven tip, driver root) or near its end
/// (driver tip, driven root).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReliefEnd {
    Entry,
    Exit,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReliefShape {
    #[default]
    Linear,
    Parabolic,
}

/// One relief (C1): amount C along the line of action over the length l (in base pitches).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relief {
    pub end: ReliefEnd,
    pub amount_m: f64,
    pub length: f64,
    pub shape: ReliefShape,
}

impl Relief {
    /// The relief's argument u in [0, 1] at sigma (0 where it does not act).
    fn argument(&self, sigma: f64, eps: f64) -> f64 {
        let u = match self.end {
            ReliefEnd::Entry => (self.length - sigma) / self.length,
            ReliefEnd::Exit => (sigma - (eps - self.length)) / self.length,
        };
        u.max(0.0)
    }

    /// delta at sigma [m].
    pub fn at(&self, sigma: f64, eps: f64) -> f64 {
        let u = self.argument(sigma, eps);
        self.amount_m
            * match self.shape {
                ReliefShape::Linear => u,
                ReliefShape::Parabolic => u * u,
            }
    }

    /// Where the relief starts (C4).
    pub fn start(&self, eps: f64) -> f64 {
        match self.end {
            ReliefEnd::Entry => self.length,
            ReliefEnd::Exit => eps - self.length,
        }
    }

    /// delta as a polynomial in tau = t - t0 around sigma0 (sigma = sigma0 + tau / T), valid
    /// between breakpoints: [d0, d1, d2].
    fn polynomial(&self, sigma0: f64, period_s: f64, eps: f64) -> [f64; 3] {
        if self.argument(sigma0, eps) <= 0.0 {
            return [0.0; 3];
        }
        let (u0, u1) = match self.end {
            ReliefEnd::Entry => (
                (self.length - sigma0) / self.length,
                -1.0 / (self.length * period_s),
            ),
            ReliefEnd::Exit => (
                (sigma0 - (eps - self.length)) / self.length,
                1.0 / (self.length * period_s),
            ),
        };
        let c = self.amount_m;
        match self.shape {
            ReliefShape::Linear => [c * u0, c * u1, 0.0],
            ReliefShape::Parabolic => [c * u0 * u0, 2.0 * c * u0 * u1, c * u1 * u1],
        }
    }
}

/// One mesh's per-pair description, fixed at compile time.
#[derive(Debug, Clone, PartialEq)]
pub struct PairMesh {
    pub eps: f64,
    pub stiffness: PairStiffness,
    /// The profile reliefs: at the pair's position for [`Lead::Whole`], at each slice's
    /// transverse position (on eps_alpha) for [`Lead::Slices`].
    pub reliefs: Vec<Relief>,
    pub period_s: f64,
    pub lead: Lead,
}

/// One pair held over a sub-step: position, stiffness and separation as polynomials in
/// tau = t - t0 (Copy, fixed size: the stepping loop allocates nothing).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairSlot {
    pub sigma0: f64,
    pub k0_n_m: f64,
    pub k_slope_n_m_s: f64,
    pub delta: [f64; 3],
}

/// The pairs of a mesh over one sub-step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairSet {
    pub n: usize,
    pub slots: [PairSlot; MAX_PAIRS],
    pub t0_s: f64,
}

impl PairMesh {
    /// Unloaded separation of a pair at sigma: the sum of the reliefs acting there (C1).
    pub fn delta_at(&self, sigma: f64) -> f64 {
        self.reliefs.iter().map(|r| r.at(sigma, self.eps)).sum()
    }

    /// Pair stiffness at sigma.
    pub fn k_at(&self, sigma: f64) -> f64 {
        self.stiffness.at(sigma, self.eps)
    }

    /// The pairs in the zone over the sub-step containing `t` (never a breakpoint), at cycle
    /// position `tt` = tt(t).
    pub fn pairs(&self, tt: f64, t: f64) -> PairSet {
        let mut sigma = [0.0; MAX_PAIRS];
        let n = pairs_at(tt, self.eps, &mut sigma);
        let mut set = PairSet {
            n,
            t0_s: t,
            ..Default::default()
        };
        // Slices carry their own separations (`slices`): the pair's polynomial stays zero.
        let reliefs: &[Relief] = match self.lead {
            Lead::Whole => &self.reliefs,
            Lead::Slices { .. } => &[],
        };
        for (slot, &s) in set.slots.iter_mut().zip(&sigma[..n]) {
            let mut delta = [0.0; 3];
            for r in reliefs {
                let p = r.polynomial(s, self.period_s, self.eps);
                for (d, q) in delta.iter_mut().zip(p) {
                    *d += q;
                }
            }
            let (k0, slope) = if let PairStiffness::Sliced(h) = &self.stiffness
                && h.is_piecewise_linear()
            {
                (h.at(s), h.slope(s) / self.period_s)
            } else if self.stiffness.is_piecewise_linear() {
                // Central difference over a sliver of the (linear) piece.
                let h = 1e-9_f64.min(0.25 * self.eps);
                let (lo, hi) = ((s - h).max(0.0), (s + h).min(self.eps));
                let k0 = self.k_at(s);
                let slope = if hi > lo {
                    (self.k_at(hi) - self.k_at(lo)) / (hi - lo) / self.period_s
                } else {
                    0.0
                };
                (k0, slope)
            } else {
                (self.k_at(s), 0.0)
            };
            *slot = PairSlot {
                sigma0: s,
                k0_n_m: k0,
                k_slope_n_m_s: slope,
                delta,
            };
        }
        set
    }

    /// C4: breakpoints in a cycle as fractions tt in [0, 1), ascending, equal ones merged.
    pub fn breakpoints(&self) -> Vec<f64> {
        let eps = self.eps;
        let mut sigmas = vec![0.0, eps];
        // A sliced pair's relief starts are each slice's, a 1/n share of the pair each: the
        // steps ride over those kinks of the force (continuous, as the reliefs are).
        if self.lead == Lead::Whole {
            sigmas.extend(self.reliefs.iter().map(|r| r.start(eps)));
        }
        sigmas.extend(self.stiffness.kinks(eps));
        let mut tt: Vec<f64> = sigmas
            .into_iter()
            .filter(|s| (0.0..=eps).contains(s))
            .map(|s| cycle_position_of(s, eps))
            .map(|t| if t > 1.0 - 1e-12 { 0.0 } else { t })
            .collect();
        tt.sort_by(f64::total_cmp);
        tt.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        tt
    }

    /// Mean of K(t) = sum_j k_p(sigma_j) over a cycle: the mean of k_p over [0, eps] times eps
    /// (each position is passed once per cycle), by Gauss-Legendre per piece.
    pub fn k_mean_n_m(&self) -> f64 {
        let gl = super::pe::quadrature();
        let mut cuts = vec![0.0, self.eps];
        cuts.extend(self.stiffness.kinks(self.eps));
        cuts.retain(|s| (0.0..=self.eps).contains(s));
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        cuts.windows(2)
            .map(|w| gl.integrate(w[0], w[1], |s| self.k_at(s)))
            .sum()
    }
}

impl PairSet {
    /// Position of slot `j` at time t [base pitches].
    #[inline(always)]
    pub fn sigma_at(&self, j: usize, t: f64, period_s: f64) -> f64 {
        self.slots[j].sigma0 + (t - self.t0_s) / period_s
    }

    /// Stiffness and separation of slot `j` at time t.
    #[inline(always)]
    pub fn pair_at(
        &self,
        j: usize,
        t: f64,
        table: Option<&SmoothTable>,
        period_s: f64,
    ) -> (f64, f64) {
        let s = &self.slots[j];
        let tau = t - self.t0_s;
        let k = match table {
            Some(tab) => tab.eval(s.sigma0 + tau / period_s),
            None => s.k0_n_m + s.k_slope_n_m_s * tau,
        };
        (k, s.delta[0] + tau * (s.delta[1] + tau * s.delta[2]))
    }
}

/// C3's (.)^+: a pair of separation delta touches, on the drive side, when u = lambda - b
/// exceeds it.
#[inline(always)]
pub fn touches(u: f64, delta: f64) -> bool {
    u > delta
}

/// The drive-side force of the pairs on u = lambda - b (C3, without damping): sum_j k_j (u -
/// delta_j)^+, the number of pairs in contact, and K = sum_j k_j.
#[inline(always)]
pub fn drive_force(u: f64, pairs: &[(f64, f64)]) -> (f64, usize, f64) {
    let (mut f, mut n, mut k_total) = (0.0, 0, 0.0);
    for &(k, d) in pairs {
        k_total += k;
        if touches(u, d) {
            f += k * (u - d);
            n += 1;
        }
    }
    (f, n, k_total)
}

/// S1: the deflection u >= 0 at which the pairs (k_j, delta_j) carry F > 0, and how many
/// touch. Exact: the force is piecewise linear and increasing in u.
pub fn static_deflection(force_n: f64, pairs: &mut [(f64, f64)]) -> (f64, usize) {
    pairs.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (mut k_sum, mut kd_sum) = (0.0, 0.0);
    for n in 0..pairs.len() {
        k_sum += pairs[n].0;
        kd_sum += pairs[n].0 * pairs[n].1;
        let u = (force_n + kd_sum) / k_sum;
        if n + 1 == pairs.len() || u <= pairs[n + 1].1 {
            return (u, n + 1);
        }
    }
    (f64::NAN, 0)
}

/// The static transmission error of a mesh over one cycle (S2).
#[derive(Debug, Clone, PartialEq)]
pub struct Ste {
    /// Cycle positions, ascending, and the deflection u(tt) [m] there.
    pub tt: Vec<f64>,
    pub u_m: Vec<f64>,
    pub peak_to_peak_m: f64,
    /// Amplitudes of the first mesh harmonics [m], from a uniform grid.
    pub harmonics_m: Vec<f64>,
}

/// Uniform points per cycle for STE (the contract: >= 256).
pub const STE_GRID: usize = 1024;
/// Mesh harmonics reported.
pub const STE_HARMONICS: usize = 5;
/// Bisection steps locating a change of the contact count between grid points: 60 halvings
/// of 1/1024 of a cycle are far below double precision.
const KINK_BISECTIONS: usize = 60;

impl PairMesh {
    /// u(tt) and the number of touching pairs at cycle position tt under `force_n`.
    pub fn ste_at(&self, tt: f64, force_n: f64) -> (f64, usize) {
        if let Lead::Slices { .. } = self.lead {
            return self.sliced_ste_at(tt, force_n);
        }
        let mut sigma = [0.0; MAX_PAIRS];
        let n = pairs_at(tt, self.eps, &mut sigma);
        let mut pairs = [(0.0, 0.0); MAX_PAIRS];
        for (p, s) in pairs.iter_mut().zip(&sigma[..n]) {
            *p = (self.k_at(*s), self.delta_at(*s));
        }
        static_deflection(force_n, &mut pairs[..n])
    }

    /// S2: STE over one cycle on a uniform grid plus every breakpoint (both one-sided limits)
    /// and every change of the contact count (located by bisection).
    pub fn ste(&self, force_n: f64) -> Ste {
        let mut tt: Vec<f64> = (0..STE_GRID).map(|k| k as f64 / STE_GRID as f64).collect();
        // Left limits at breakpoints: just before each.
        for b in self.breakpoints() {
            let before = if b > 0.0 { b - 1e-12 } else { 1.0 - 1e-12 };
            tt.push(b);
            tt.push(before);
        }
        tt.sort_by(f64::total_cmp);
        tt.dedup();
        let mut extra = Vec::new();
        for w in tt.windows(2) {
            let (n0, n1) = (self.ste_at(w[0], force_n).1, self.ste_at(w[1], force_n).1);
            if n0 != n1 {
                let (mut a, mut b) = (w[0], w[1]);
                for _ in 0..KINK_BISECTIONS {
                    let m = 0.5 * (a + b);
                    if self.ste_at(m, force_n).1 == n0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                extra.extend([a, b]);
            }
        }
        tt.extend(extra);
        tt.sort_by(f64::total_cmp);
        tt.dedup();
        let u_m: Vec<f64> = tt.iter().map(|t| self.ste_at(*t, force_n).0).collect();
        let max = u_m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = u_m.iter().copied().fold(f64::INFINITY, f64::min);
        let uniform: Vec<f64> = (0..STE_GRID)
            .map(|k| self.ste_at(k as f64 / STE_GRID as f64, force_n).0)
            .collect();
        Ste {
            tt,
            u_m,
            peak_to_peak_m: max - min,
            harmonics_m: harmonics(&uniform, STE_HARMONICS),
        }
    }
}

/// Amplitudes of harmonics 1..=n of a periodic signal sampled uniformly over one period.
fn harmonics(x: &[f64], n: usize) -> Vec<f64> {
    let len = x.len() as f64;
    (1..=n)
        .map(|h| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, v) in x.iter().enumerate() {
                let (s, c) = (std::f64::consts::TAU * (h * k) as f64 / len).sin_cos();
                re += v * c;
                im -= v * s;
            }
            2.0 * (re * re + im * im).sqrt() / len
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1.635186;

    fn stepped(k_s: f64, k_d: f64) -> PairMesh {
        PairMesh {
            eps: EPS,
            stiffness: PairStiffness::Stepped {
                k_single_n_m: k_s,
                k_double_n_m: k_d,
            },
            reliefs: Vec::new(),
            period_s: 1e-3,
            lead: Lead::Whole,
        }
    }

    fn long_relief(delta: f64, eps: f64) -> Vec<Relief> {
        [ReliefEnd::Exit, ReliefEnd::Entry]
            .map(|end| Relief {
                end,
                amount_m: delta,
                length: eps - 1.0,
                shape: ReliefShape::Linear,
            })
            .into()
    }

    /// The rectangular wave of MODEL.md at tt (single-contact zone first).
    fn wave(tt: f64, k_s: f64, k_d: f64) -> f64 {
        if tt < 2.0 - EPS { k_s } else { k_d }
    }

    /// (k_j, delta_j) of every pair in the zone at cycle position tt (a stepped table).
    fn pairs_at(m: &PairMesh, tt: f64) -> Vec<(f64, f64)> {
        let set = m.pairs(tt, 0.0);
        (0..set.n)
            .map(|j| set.pair_at(j, 0.0, None, m.period_s))
            .collect()
    }

    fn random() -> impl FnMut() -> f64 {
        let mut seed = 0x9E3779B97F4A7C15u64;
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn t11_stepped_table_is_the_rectangular_wave() {
        let (k_s, k_d) = (4.05e8, 7.09e8);
        let m = stepped(k_s, k_d);
        let mut rnd = random();
        for _ in 0..10_000 {
            let tt = rnd();
            let pairs = pairs_at(&m, tt);
            let b = 7e-5;
            let lambda = b + (rnd() - 0.5) * 4e-5;
            let (f, _, k) = drive_force(lambda - b, &pairs);
            let want = if lambda > b {
                wave(tt, k_s, k_d) * (lambda - b)
            } else {
                0.0
            };
            assert!(
                (f - want).abs() <= 1e-12 * want.abs(),
                "tt = {tt}: {f} vs {want}"
            );
            assert!((k - wave(tt, k_s, k_d)).abs() <= 1e-12 * k);
        }
    }

    #[test]
    fn t12_constant_pair_stiffness_is_the_wave_only_if_k_d_is_twice_k_s() {
        let m = PairMesh {
            stiffness: PairStiffness::Constant(2e8),
            ..stepped(0.0, 0.0)
        };
        for (k_s, k_d, equal) in [(2e8, 4e8, true), (2e8, 3.5e8, false)] {
            let same = (0..1000).all(|i| {
                let tt = (i as f64 + 0.5) / 1000.0;
                let set = m.pairs(tt, 0.0);
                let k: f64 = (0..set.n).map(|j| set.pair_at(j, 0.0, None, 1.0).0).sum();
                (k - wave(tt, k_s, k_d)).abs() < 1e-6 * k
            });
            assert_eq!(same, equal, "k_s = {k_s}, k_d = {k_d}");
        }
    }

    #[test]
    fn t13_pair_force_bounds_the_gap_force() {
        // R2: F_pair >= K (u - g)^+ with g = sum k_j delta_j / K; equality iff all or none touch.
        let mut rnd = random();
        for _ in 0..20_000 {
            let n = 1 + (rnd() * 3.0) as usize;
            let pairs: Vec<(f64, f64)> = (0..n)
                .map(|_| (1e8 * (1.0 + rnd()), 2e-5 * rnd()))
                .collect();
            let u = 3e-5 * rnd();
            let (f, touching, k) = drive_force(u, &pairs);
            let g = pairs.iter().map(|(k, d)| k * d).sum::<f64>() / k;
            let f_gap = k * (u - g).max(0.0);
            assert!(f >= f_gap - 1e-9 * f.abs().max(1.0), "{f} < {f_gap}");
            let all_or_none = touching == 0 || touching == n;
            assert_eq!(
                (f - f_gap).abs() <= 1e-9 * f.abs().max(1e-9),
                all_or_none,
                "{pairs:?} u = {u}"
            );
        }
    }

    #[test]
    fn t13_r2a_driven_tip_relief_is_the_eq5_ramp() {
        let (k_s, k_d) = (4.05e8, 7.09e8);
        let (c, l) = (10e-6, 0.4);
        let mut m = stepped(k_s, k_d);
        m.reliefs = vec![Relief {
            end: ReliefEnd::Entry,
            amount_m: c,
            length: l,
            shape: ReliefShape::Linear,
        }];
        let mut rnd = random();
        for _ in 0..5000 {
            let tt = rnd();
            let pairs = pairs_at(&m, tt);
            let delta_new = pairs.iter().map(|p| p.1).fold(0.0, f64::max);
            // Inside R2a's range: the relieved pair touches.
            let u = delta_new + 2e-5 * rnd();
            let (f, _, _) = drive_force(u, &pairs);
            // Eq. (5) with rho = C/2, xi = l.
            let start = 2.0 - EPS;
            let g = if tt >= start && tt <= start + l {
                0.5 * c * (1.0 - (tt - start) / l)
            } else {
                0.0
            };
            let want = wave(tt, k_s, k_d) * (u - g);
            assert!((f - want).abs() <= 1e-9 * want, "tt = {tt}: {f} vs {want}");
        }
    }

    #[test]
    fn t13_r2b_equal_long_relief_is_the_step_shape() {
        let (k_s, k_d, delta) = (4.05e8, 7.09e8, 12e-6);
        let mut m = stepped(k_s, k_d);
        m.reliefs = long_relief(delta, EPS);
        let mut rnd = random();
        for _ in 0..5000 {
            let tt = rnd();
            let pairs = pairs_at(&m, tt);
            let u = delta + 2e-5 * rnd(); // both pairs touch
            let (f, _, _) = drive_force(u, &pairs);
            let g = if tt >= 2.0 - EPS { 0.5 * delta } else { 0.0 };
            let want = wave(tt, k_s, k_d) * (u - g);
            assert!((f - want).abs() <= 1e-9 * want, "tt = {tt}: {f} vs {want}");
        }
    }

    #[test]
    fn sub_step_polynomials_follow_the_pairs() {
        // Between breakpoints, the slot polynomials equal direct evaluation at the moved position.
        let mut m = stepped(4e8, 7e8);
        m.stiffness = PairStiffness::Linear {
            sigma: vec![0.0, 0.8, EPS],
            k_n_m: vec![1.5e8, 2.4e8, 1.6e8],
        };
        m.reliefs = vec![
            Relief {
                end: ReliefEnd::Entry,
                amount_m: 8e-6,
                length: 0.3,
                shape: ReliefShape::Parabolic,
            },
            Relief {
                end: ReliefEnd::Exit,
                amount_m: 5e-6,
                length: 0.5,
                shape: ReliefShape::Linear,
            },
        ];
        let bps = m.breakpoints();
        for w in bps.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mid = 0.5 * (a + b);
            let set = m.pairs(mid, mid * m.period_s);
            for frac in [0.1, 0.5, 0.9] {
                let tt = a + frac * (b - a);
                let t = tt * m.period_s;
                for j in 0..set.n {
                    let (k, d) = set.pair_at(j, t, None, m.period_s);
                    let sigma = set.slots[j].sigma0 + (tt - mid);
                    assert!((k - m.k_at(sigma)).abs() < 1e-6 * k, "k at {tt}");
                    assert!(
                        (d - m.delta_at(sigma)).abs() < 1e-15,
                        "delta at {tt}: {d} vs {}",
                        m.delta_at(sigma)
                    );
                }
            }
        }
    }

    #[test]
    fn t14_ste_closed_forms() {
        // The worked example under F = T1 / r_b1, ISO's stepped table (T5's k_s, k_d).
        let f = 200.0 / 0.037587705;
        let (k_s, k_d) = (2.538515e8, 4.442401e8);
        let m = stepped(k_s, k_d);
        let ste = m.ste(f);
        // T14 quotes 7 digits.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs();
        let max = ste.u_m.iter().copied().fold(0.0, f64::max);
        let min = ste.u_m.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            close(max, 20.96064e-6) && close(min, 11.97751e-6),
            "{max} {min}"
        );
        assert!(close(ste.peak_to_peak_m, 8.983129e-6));
        // Equal long linear relief Delta = 2 F (1/k_s - 1/k_d): flat.
        let mut flat = stepped(k_s, k_d);
        flat.reliefs = long_relief(2.0 * f * (1.0 / k_s - 1.0 / k_d), EPS);
        let ste = flat.ste(f);
        assert!(ste.peak_to_peak_m < 1e-15, "{}", ste.peak_to_peak_m);
        assert!(close(ste.u_m[0], 20.96064e-6));
        // Constant k_p with Delta = F / k_p: flat at F / k_p.
        let mut c = stepped(0.0, 0.0);
        c.stiffness = PairStiffness::Constant(2.0e8);
        c.reliefs = long_relief(f / 2.0e8, EPS);
        let ste = c.ste(f);
        assert!(ste.peak_to_peak_m < 1e-15 && close(ste.u_m[0], 26.60444e-6));
        // In the flat stepped case the entering pair starts with load F (1 - k_d / (2 k_s)).
        let entry = 2.0 - EPS + 1e-9;
        let (u, n) = flat.ste_at(entry, f);
        assert_eq!(n, 2);
        let entering = 0.5 * k_d * (u - flat.delta_at(1e-9));
        assert!(
            (entering - f * (1.0 - k_d / (2.0 * k_s))).abs() < 1e-6 * f,
            "{entering}"
        );
    }

    #[test]
    fn t14_ste_of_the_potential_energy_table() {
        use crate::gear::geometry::{CentreDistance, pair, tests::worked_example};
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let (table, _) = crate::gear::pe::table(&p, &g1, &g2, Default::default());
        let f = 200.0 / g1.base_radius_m();
        let mut m = PairMesh {
            eps: p.contact_ratio,
            stiffness: PairStiffness::Chebyshev(Box::new(table)),
            reliefs: Vec::new(),
            period_s: 1e-3,
            lead: Lead::Whole,
        };
        // T14's regression values, quoted to 1e-3 (they pin the convention).
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * b.abs();
        let ste = m.ste(f);
        let max = ste.u_m.iter().copied().fold(0.0, f64::max);
        let min = ste.u_m.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            close(min, 12.7155e-6) && close(max, 23.0828e-6),
            "{min} {max}"
        );
        assert!(
            close(ste.peak_to_peak_m, 10.3673e-6),
            "{}",
            ste.peak_to_peak_m
        );
        m.reliefs = long_relief(20.74e-6, p.contact_ratio);
        let ste = m.ste(f);
        assert!(
            close(ste.peak_to_peak_m, 1.1121e-6),
            "{}",
            ste.peak_to_peak_m
        );
    }

    #[test]
    fn static_deflection_is_exact() {
        let mut rnd = random();
        for _ in 0..2000 {
            let n = 1 + (rnd() * 3.0) as usize;
            let mut pairs: Vec<(f64, f64)> = (0..n)
                .map(|_| (1e8 * (1.0 + rnd()), 2e-5 * rnd()))
                .collect();
            let f = 1e3 + 1e4 * rnd();
            let (u, _) = static_deflection(f, &mut pairs);
            let (got, _, _) = drive_force(u, &pairs);
            assert!((got - f).abs() < 1e-9 * f, "{got} vs {f}");
        }
    }

    #[test]
    fn t16_breakpoints() {
        let m = stepped(2e8, 3.5e8);
        // Entry and exit: MODEL.md's tt = 0 and 2 - eps.
        let base = m.breakpoints();
        assert_eq!(base.len(), 2);
        assert!(base[0] == 0.0 && (base[1] - (2.0 - EPS)).abs() < 1e-12);
        let mut long = m.clone();
        long.reliefs = long_relief(1e-5, EPS);
        assert_eq!(long.breakpoints(), base, "long relief adds no breakpoint");
        // Short symmetric relief f = 0.5 on both tips: both kinks at one tt.
        let mut short = m.clone();
        let l = 0.5 * (EPS - 1.0);
        short.reliefs = long_relief(1e-5, EPS)
            .into_iter()
            .map(|r| Relief { length: l, ..r })
            .collect();
        assert!((l - 0.317593).abs() < 1e-6);
        let bps = short.breakpoints();
        assert_eq!(bps.len(), 3, "{bps:?}");
        assert!((bps[2] - 0.682407).abs() < 1e-6, "{bps:?}");
    }
}
