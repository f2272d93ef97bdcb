//! Choosing relief with the static transmission error (CONTACT.md section 5): STE over a mesh
//! cycle at the design load, and the relief amount that minimises its peak-to-peak value.
//!
//! The family swept is a set of reliefs whose amounts scale together (by default equal linear
//! long relief on both tips, the classical design-load relief). The minimum is usually where
//! partial contact begins, so p2p is not smooth there: a uniform grid brackets it and golden
//! section refines it (no derivatives needed).

use super::contact::{PairMesh, Relief, ReliefEnd, ReliefShape, Ste};

/// Golden-section iterations: each shrinks the bracket by 0.618, so 80 take a 0.2 um bracket
/// below 1e-22 m, far under double precision of the amount.
const GOLDEN_ITERATIONS: usize = 80;
/// Most grid points of a sweep (a typo in FROM:TO:STEP must not run for ever).
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// Reliefs whose amounts move together: each relief's amount is `amount x scale`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReliefFamily {
    /// Reliefs with amount_m = their share of one unit (1.0 for equal amounts).
    pub unit: Vec<Relief>,
    pub description: String,
}

impl ReliefFamily {
    /// Equal linear long relief on both tips (CONTACT.md section 5's default family).
    pub fn long_tips(eps: f64) -> Self {
        let r = |end| Relief {
            end,
            amount_m: 1.0,
            length: eps - 1.0,
            shape: ReliefShape::Linear,
        };
        Self {
            unit: vec![r(ReliefEnd::Exit), r(ReliefEnd::Entry)],
            description: "equal linear long relief on both tips".into(),
        }
    }

    /// The mesh's own reliefs, scaled together (their ratios kept); None if it has none.
    pub fn of_mesh(mesh: &PairMesh) -> Option<Self> {
        let top = mesh.reliefs.iter().map(|r| r.amount_m).fold(0.0, f64::max);
        (top > 0.0).then(|| Self {
            unit: mesh
                .reliefs
                .iter()
                .map(|r| Relief {
                    amount_m: r.amount_m / top,
                    ..*r
                })
                .collect(),
            description: "the scenario's reliefs, amounts scaled together (the largest is the amount)".into(),
        })
    }

    /// The mesh with this family at `amount_m`.
    pub fn apply(&self, mesh: &PairMesh, amount_m: f64) -> PairMesh {
        PairMesh {
            reliefs: self
                .unit
                .iter()
                .map(|r| Relief {
                    amount_m: r.amount_m * amount_m,
                    ..*r
                })
                .collect(),
            ..mesh.clone()
        }
    }
}

/// p2p STE over a relief amount grid, and the refined optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct ReliefSweep {
    pub amounts_m: Vec<f64>,
    pub peak_to_peak_m: Vec<f64>,
    pub optimum_amount_m: f64,
    pub optimum: Ste,
}

/// Why a sweep cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    #[error(
        "relief sweep {from_m:e}..{to_m:e} m by {step_m:e} m: need 0 <= FROM < TO and STEP > 0"
    )]
    Range { from_m: f64, to_m: f64, step_m: f64 },
    #[error("relief sweep has {0} points; at most {MAX_SWEEP_POINTS} (use a larger STEP)")]
    TooMany(usize),
}

/// Sweep the family's amount over [from, to] by step under `force_n`, then refine the minimum.
/// The number of amounts of a relief sweep FROM:TO:STEP [m], if it is one: 0 <= FROM < TO,
/// STEP > 0, at most `MAX_SWEEP_POINTS` (checked before any STE is computed).
pub fn sweep_points((from_m, to_m, step_m): (f64, f64, f64)) -> Result<usize, SweepError> {
    if !(from_m >= 0.0 && to_m > from_m && step_m > 0.0 && from_m.is_finite() && to_m.is_finite()) {
        return Err(SweepError::Range {
            from_m,
            to_m,
            step_m,
        });
    }
    let n = ((to_m - from_m) / step_m).floor() + 1.0;
    if n.is_nan() || n > MAX_SWEEP_POINTS as f64 {
        return Err(SweepError::TooMany(n as usize));
    }
    Ok(n as usize)
}

pub fn sweep(
    mesh: &PairMesh,
    family: &ReliefFamily,
    force_n: f64,
    (from_m, to_m, step_m): (f64, f64, f64),
) -> Result<ReliefSweep, SweepError> {
    let n = sweep_points((from_m, to_m, step_m))?;
    let p2p = |a: f64| family.apply(mesh, a).ste(force_n).peak_to_peak_m;
    let amounts_m: Vec<f64> = (0..n).map(|k| from_m + k as f64 * step_m).collect();
    let values: Vec<f64> = amounts_m.iter().map(|a| p2p(*a)).collect();
    let best = values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(k, _)| k);
    let lo = amounts_m[best.saturating_sub(1)];
    let hi = amounts_m[(best + 1).min(amounts_m.len() - 1)];
    let optimum_amount_m = golden_section(p2p, lo, hi);
    Ok(ReliefSweep {
        optimum: family.apply(mesh, optimum_amount_m).ste(force_n),
        amounts_m,
        peak_to_peak_m: values,
        optimum_amount_m,
    })
}

/// The minimum of a unimodal f on [a, b].
fn golden_section(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..GOLDEN_ITERATIONS {
        if b - a <= f64::EPSILON * b.abs() {
            break;
        }
        if fc < fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    // The bracket's ends may beat its middle on a kink: keep the best seen.
    [a, x, b]
        .into_iter()
        .min_by(|p, q| f(*p).total_cmp(&f(*q)))
        .unwrap_or(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gear::contact::PairStiffness;
    use crate::gear::slices::Lead;

    #[test]
    fn golden_section_finds_a_kinked_minimum() {
        let x = golden_section(|x| (x - 0.3).abs() + 0.1 * x, 0.0, 1.0);
        assert!((x - 0.3).abs() < 1e-12, "{x}");
    }

    #[test]
    fn the_stepped_optimum_is_the_flat_relief() {
        // T14: equal long linear relief Delta = 2 F (1/k_s - 1/k_d) makes STE flat; the sweep
        // finds it to golden-section precision and p2p there is ~0.
        let (k_s, k_d, f) = (2.538515e8, 4.442401e8, 5320.888862);
        let eps = 1.635186;
        let mesh = PairMesh {
            eps,
            stiffness: PairStiffness::Stepped {
                k_single_n_m: k_s,
                k_double_n_m: k_d,
            },
            reliefs: Vec::new(),
            period_s: 1e-3,
            lead: Lead::Whole,
        };
        let s = sweep(&mesh, &ReliefFamily::long_tips(eps), f, (0.0, 30e-6, 1e-6)).unwrap();
        let want = 2.0 * f * (1.0 / k_s - 1.0 / k_d);
        assert!(
            (s.optimum_amount_m - want).abs() < 1e-12,
            "{} vs {want}",
            s.optimum_amount_m
        );
        assert!(s.optimum.peak_to_peak_m < 1e-12);
        assert_eq!(s.amounts_m.len(), 31);
        assert!(sweep(&mesh, &ReliefFamily::long_tips(eps), f, (0.0, 1.0, 1e-12)).is_err());
        assert!(sweep(&mesh, &ReliefFamily::long_tips(eps), f, (1.0, 0.0, 1e-6)).is_err());
    }

    #[test]
    fn t14_potential_energy_optimum() {
        use crate::gear::geometry::{CentreDistance, pair, tests::worked_example};
        let (g1, g2) = worked_example();
        let p = pair(&g1, &g2, CentreDistance::FromShifts, true).unwrap();
        let (table, _) = crate::gear::pe::table(&p, &g1, &g2, Default::default());
        let mesh = PairMesh {
            eps: p.contact_ratio,
            stiffness: PairStiffness::Chebyshev(Box::new(table)),
            reliefs: Vec::new(),
            period_s: 1e-3,
            lead: Lead::Whole,
        };
        let f = 200.0 / g1.base_radius_m();
        let s = sweep(
            &mesh,
            &ReliefFamily::long_tips(p.contact_ratio),
            f,
            (0.0, 40e-6, 0.1e-6),
        )
        .unwrap();
        // T14's regression values, to 1e-3 (they pin the convention).
        assert!(
            (s.optimum_amount_m / 20.728e-6 - 1.0).abs() < 1e-3,
            "{}",
            s.optimum_amount_m
        );
        assert!(
            (s.optimum.peak_to_peak_m / 1.1111e-6 - 1.0).abs() < 1e-3,
            "{}",
            s.optimum.peak_to_peak_m
        );
    }
}
