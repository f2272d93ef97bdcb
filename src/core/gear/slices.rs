//! A pair's contact line as slices across the face width (issue 23): the model that carries
//! profile relief on a helical pair and lead crowning on any pair.
//!
//! Slice i of n spans the face fractions [i/n, (i+1)/n], so on a helical pair the transverse
//! positions [s_lo, s_hi] = [sigma - eps_beta (i+1)/n, sigma - eps_beta i/n] of the spur path
//! [0, eps_alpha) (its part on the path). It is its own spring on the pair's deflection, with
//! its share of the face-width integral of k_h (`helical`) and the separation at its centre s_i
//! (face position w_i):
//!
//! ```text
//!     k_i = (A(s_hi) - A(s_lo)) / eps_beta,     delta_i = sum_r relief_r(s_i) + C_c (2 w_i - 1)^2,
//! ```
//!
//! A the antiderivative of the spur pair stiffness k_p of the whole face width, the reliefs the
//! transverse profile's (C1, on eps_alpha) and C_c the lead crowning's gap at either face end
//! (parabolic, none at mid-face). The shares telescope: the slices' stiffness is the exact k_h
//! at any count, so only the separations are sampled (a midpoint rule, second order where they
//! are smooth). A spur pair (eps_beta = 0) has every slice at sigma with k_p(sigma) / n.
//!
//! The slice count is the smallest power of two from [`MIN_SLICES`] whose static transmission
//! error (peak to peak, under the mesh's nominal force) is within [`SLICE_STE_REL`] plus
//! [`SLICE_STE_ABS_M`] of the count twice as large ([`choose_slice_count`]), at most
//! [`MAX_SLICES`].

use super::contact::{PairMesh, PairStiffness, static_deflection};
use super::geometry::{MAX_PAIRS, pairs_at};

/// How a pair's contact line is taken across the face width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lead {
    /// One spring per pair with the whole face width's stiffness (a helical pair's the exact
    /// face-width integral) and its reliefs at the pair's position: a spur pair without
    /// crowning, a helical pair without relief or crowning.
    Whole,
    /// `count` slices, each its own spring with the reliefs at its transverse position and
    /// the lead crowning at its face position; `crowning_m` is the gap at either face end.
    Slices { count: usize, crowning_m: f64 },
}

/// The most slices a pair takes (the right-hand side costs a spring per slice): the relieved
/// and crowned examples settle at 8 to 32.
pub const MAX_SLICES: usize = 128;
/// The first count the criterion tries.
pub const MIN_SLICES: usize = 8;
/// Relative STE peak-to-peak change between n and 2n slices that counts as converged: 2 %, on
/// an STE of a few um a change under 0.1 um.
pub const SLICE_STE_REL: f64 = 0.02;
/// Absolute part of the criterion [m]: 1 nm, below any transmission error one can measure (a
/// relief that flattens the STE to nothing converges on it).
pub const SLICE_STE_ABS_M: f64 = 1e-9;

/// What [`choose_slice_count`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceChoice {
    pub count: usize,
    /// STE peak to peak at `count` slices [m], and its change to twice as many.
    pub peak_to_peak_m: f64,
    pub change_m: f64,
    /// Whether the change met the criterion (false: [`MAX_SLICES`] without it).
    pub converged: bool,
}

impl PairMesh {
    /// Calls `f(k_i, delta_i)` for every slice of a pair at sigma that is on the path (a
    /// `Lead::Whole` pair: its one spring).
    #[inline]
    pub fn for_each_spring(&self, sigma: f64, mut f: impl FnMut(f64, f64)) {
        let (count, crowning_m) = match self.lead {
            Lead::Whole => return f(self.k_at(sigma), self.delta_at(sigma)),
            Lead::Slices { count, crowning_m } => (count, crowning_m),
        };
        let share = 1.0 / count as f64;
        let delta = |s: f64, eps_alpha: f64, w: f64| {
            let relief: f64 = self.reliefs.iter().map(|r| r.at(s, eps_alpha)).sum();
            let crown = 2.0 * w - 1.0;
            relief + crowning_m * crown * crown
        };
        let h = match &self.stiffness {
            PairStiffness::Sliced(h) => h,
            spur => {
                if (0.0..self.eps).contains(&sigma) {
                    let k = spur.at(sigma, self.eps) * share;
                    for i in 0..count {
                        f(k, delta(sigma, self.eps, (i as f64 + 0.5) * share));
                    }
                }
                return;
            }
        };
        let (eps_alpha, eps_beta) = (h.eps_alpha, h.eps_beta);
        let mut hi = sigma.clamp(0.0, eps_alpha);
        let mut a_hi = h.spur_integral(hi);
        for i in 0..count {
            let lo = (sigma - eps_beta * (i + 1) as f64 * share).clamp(0.0, eps_alpha);
            if hi > lo {
                let a_lo = h.spur_integral(lo);
                let s = 0.5 * (lo + hi);
                f(
                    (a_hi - a_lo) / eps_beta,
                    delta(s, eps_alpha, (sigma - s) / eps_beta),
                );
                a_hi = a_lo;
            }
            hi = lo;
        }
    }

    /// The springs of every pair in the zone at cycle position tt, each with its pair's index
    /// (0 = the pair furthest along).
    pub fn springs_at(&self, tt: f64) -> Vec<(f64, f64, usize)> {
        let mut sigma = [0.0; MAX_PAIRS];
        let n = pairs_at(tt, self.eps, &mut sigma);
        let per_pair = match self.lead {
            Lead::Whole => 1,
            Lead::Slices { count, .. } => count,
        };
        let mut out = Vec::with_capacity(n * per_pair);
        for (j, &s) in sigma[..n].iter().enumerate() {
            self.for_each_spring(s, |k, d| out.push((k, d, j)));
        }
        out
    }

    /// S1 for a sliced pair set: u(tt) under `force_n`, and how many pairs touch (a pair
    /// touches when one of its slices does).
    pub(super) fn sliced_ste_at(&self, tt: f64, force_n: f64) -> (f64, usize) {
        let springs = self.springs_at(tt);
        let mut kd: Vec<(f64, f64)> = springs.iter().map(|&(k, d, _)| (k, d)).collect();
        let (u, _) = static_deflection(force_n, &mut kd);
        let mut touching = [false; MAX_PAIRS];
        for &(_, d, j) in &springs {
            touching[j] |= super::contact::touches(u, d);
        }
        (u, touching.iter().filter(|t| **t).count())
    }
}

/// The slice count for `mesh` (its reliefs, crowning `crowning_m`) under `force_n`: the
/// criterion of the module docs. Each try is one STE (S2) at n and one at 2n.
pub fn choose_slice_count(mesh: &PairMesh, crowning_m: f64, force_n: f64) -> SliceChoice {
    let p2p = |count: usize| {
        let sliced = PairMesh {
            lead: Lead::Slices { count, crowning_m },
            ..mesh.clone()
        };
        sliced.ste(force_n).peak_to_peak_m
    };
    let mut count = MIN_SLICES;
    let mut coarse = p2p(count);
    loop {
        let fine = p2p(2 * count);
        let change_m = (fine - coarse).abs();
        let converged = change_m <= SLICE_STE_REL * fine.abs() + SLICE_STE_ABS_M;
        if converged || 2 * count > MAX_SLICES {
            return SliceChoice {
                count: if converged { count } else { MAX_SLICES },
                peak_to_peak_m: if converged { coarse } else { fine },
                change_m,
                converged,
            };
        }
        (count, coarse) = (2 * count, fine);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gear::contact::{Relief, ReliefEnd, ReliefShape};
    use crate::gear::helical::Sliced;

    const EPS_ALPHA: f64 = 1.6;
    const K_S: f64 = 3e8;
    const K_D: f64 = 5e8;

    fn stepped() -> PairStiffness {
        PairStiffness::Stepped {
            k_single_n_m: K_S,
            k_double_n_m: K_D,
        }
    }

    fn helical(eps_beta: f64, lead: Lead, reliefs: Vec<Relief>) -> PairMesh {
        PairMesh {
            eps: EPS_ALPHA + eps_beta,
            stiffness: PairStiffness::Sliced(Box::new(Sliced::new(stepped(), EPS_ALPHA, eps_beta))),
            reliefs,
            period_s: 1e-3,
            lead,
        }
    }

    fn tip_relief(amount_m: f64) -> Relief {
        Relief {
            end: ReliefEnd::Exit,
            amount_m,
            length: 0.5,
            shape: ReliefShape::Linear,
        }
    }

    fn springs(m: &PairMesh, sigma: f64) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        m.for_each_spring(sigma, |k, d| out.push((k, d)));
        out
    }

    #[test]
    fn bare_slices_sum_to_the_exact_helical_stiffness() {
        // No relief, no crowning: the slices' shares telescope to the exact face-width integral
        // at any count (to round-off of the differences), their separations zero; and each
        // share is a slice's width of k_p, so the slices nearest the path's ends are partial.
        const ROUND_OFF: f64 = 1e-12;
        let whole = helical(0.7, Lead::Whole, vec![]);
        for count in [1, 8, 32] {
            let m = helical(
                0.7,
                Lead::Slices {
                    count,
                    crowning_m: 0.0,
                },
                vec![],
            );
            for sigma in [0.05, 0.4, 1.1, 1.9, 2.25] {
                let s = springs(&m, sigma);
                let k: f64 = s.iter().map(|x| x.0).sum();
                let expected = whole.k_at(sigma);
                assert!(
                    (k - expected).abs() <= ROUND_OFF * K_D,
                    "{sigma}: {k} {expected}"
                );
                assert!(s.iter().all(|x| x.1 == 0.0));
                // A slice's share is at most its width of the largest k_p (K_S > K_D / 2).
                assert!(
                    s.iter()
                        .all(|x| x.0 <= K_S / count as f64 * (1.0 + ROUND_OFF))
                );
            }
        }
        // Before the pair enters and after it leaves: no spring.
        let m = helical(
            0.7,
            Lead::Slices {
                count: 8,
                crowning_m: 0.0,
            },
            vec![],
        );
        assert!(springs(&m, EPS_ALPHA + 0.7 + 1e-9).is_empty());
    }

    #[test]
    fn spur_slices_without_crowning_are_the_one_spring() {
        // eps_beta = 0: every slice at sigma, each 1/n of k_p with the pair's relief; their
        // STE is the whole pair's to round-off.
        const ROUND_OFF_M: f64 = 1e-15;
        let whole = PairMesh {
            eps: EPS_ALPHA,
            stiffness: stepped(),
            reliefs: vec![tip_relief(8e-6)],
            period_s: 1e-3,
            lead: Lead::Whole,
        };
        let sliced = PairMesh {
            lead: Lead::Slices {
                count: 16,
                crowning_m: 0.0,
            },
            ..whole.clone()
        };
        for sigma in [0.1, 0.8, 1.3] {
            let s = springs(&sliced, sigma);
            let k: f64 = s.iter().map(|x| x.0).sum();
            assert!((k - whole.k_at(sigma)).abs() < 1e-6);
            assert!(s.iter().all(|x| x.1 == whole.delta_at(sigma)));
        }
        let (a, b) = (whole.ste(4000.0), sliced.ste(4000.0));
        assert!((a.peak_to_peak_m - b.peak_to_peak_m).abs() < ROUND_OFF_M);
    }

    #[test]
    fn crowning_meets_the_closed_form_force_deflection() {
        // A constant-stiffness pair (k over the face) crowned by C: F(u) = (2/3) k u sqrt(u/C)
        // for u <= C, k (u - C/3) beyond (the face in contact where C (2w - 1)^2 < u). The
        // midpoint rule on the kinked integrand errs O(1/n^2): under 2e-4 at 128 slices.
        const MIDPOINT_REL: f64 = 2e-4;
        let (k, c) = (4e8, 10e-6);
        let mesh = |count| PairMesh {
            eps: EPS_ALPHA,
            stiffness: PairStiffness::Constant(k),
            reliefs: vec![],
            period_s: 1e-3,
            lead: Lead::Slices {
                count,
                crowning_m: c,
            },
        };
        let exact = |u: f64| {
            if u <= c {
                2.0 / 3.0 * k * u * (u / c).sqrt()
            } else {
                k * (u - c / 3.0)
            }
        };
        let force = |m: &PairMesh, u: f64| {
            let (f, _, _) = crate::gear::contact::drive_force(u, &springs(m, 0.5));
            f
        };
        let mut last = f64::INFINITY;
        for count in [32, 64, 128] {
            let m = mesh(count);
            let worst = [2e-6, 5e-6, 9e-6, 15e-6]
                .iter()
                .map(|&u| ((force(&m, u) - exact(u)) / exact(u)).abs())
                .fold(0.0, f64::max);
            assert!(worst < last, "{count}: {worst} after {last}");
            last = worst;
        }
        assert!(last < MIDPOINT_REL, "{last}");
    }

    #[test]
    fn the_slice_count_is_the_first_that_agrees_with_its_double() {
        // A relieved helical pair: the chosen count meets the criterion against twice as many,
        // and half of it (when tried) did not.
        let mesh = helical(0.6, Lead::Whole, vec![tip_relief(12e-6)]);
        let f = 4000.0;
        let choice = choose_slice_count(&mesh, 0.0, f);
        assert!(choice.converged, "{choice:?}");
        let p2p = |count| {
            PairMesh {
                lead: Lead::Slices {
                    count,
                    crowning_m: 0.0,
                },
                ..mesh.clone()
            }
            .ste(f)
            .peak_to_peak_m
        };
        let meets = |n: usize| {
            let (a, b) = (p2p(n), p2p(2 * n));
            (a - b).abs() <= SLICE_STE_REL * b + SLICE_STE_ABS_M
        };
        assert!(meets(choice.count));
        if choice.count > MIN_SLICES {
            assert!(!meets(choice.count / 2), "{choice:?}");
        }
        assert_eq!(choice.peak_to_peak_m, p2p(choice.count));
    }
}
