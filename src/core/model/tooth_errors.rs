//! Tooth errors of a gear at its meshes: pitch deviations, a part of lambda that steps from
//! tooth to tooth and repeats every revolution, and thickness errors, which close (or open) the
//! backlash on both flanks.

use super::{GearInfo, PitchSteps};
use crate::scenario::{PitchErrors, Scenario};

/// Each gear's cumulative pitch deviations along the line of action [m], tooth 0 first
/// (empty without pitch errors): the single deviations with their mean removed (the teeth
/// close the circle), summed tooth by tooth, and referenced to their mean (the gear's angular
/// datum is its mean tooth, so pitch errors leave the mean static solution as it was and a
/// clocking error stays what it says).
pub(super) fn cumulative_pitch_m(sc: &Scenario) -> Vec<Vec<f64>> {
    sc.gears
        .iter()
        .map(|(id, g)| {
            let single_um: Vec<f64> = match &g.pitch_errors {
                None => return Vec::new(),
                Some(PitchErrors::Values { um }) => um.clone(),
                // Validation checked std_um; a draw that fails leaves the gear without errors.
                Some(PitchErrors::Normal { std_um, seed }) => {
                    let stream = format!("pitch_errors:{id}");
                    crate::random::normal(&stream, *seed, 0.0, *std_um, g.teeth as usize)
                        .unwrap_or_default()
                }
            };
            cumulative(&single_um)
                .into_iter()
                .map(|v| 1e-6 * v)
                .collect()
        })
        .collect()
}

/// Cumulative deviations of single ones: mean removed, summed, referenced to their mean.
fn cumulative(single: &[f64]) -> Vec<f64> {
    let n = single.len().max(1) as f64;
    let mean = single.iter().sum::<f64>() / n;
    let mut sum = 0.0;
    let cum: Vec<f64> = single
        .iter()
        .map(|f| {
            sum += f - mean;
            sum
        })
        .collect();
    let datum = cum.iter().sum::<f64>() / n;
    cum.iter().map(|c| c - datum).collect()
}

/// The pitch steps of mesh (i, j), signed +driver -driven. Tooth 0 of a gear is in contact in
/// cycle 0 of its first mesh (in the order of `meshes`); at another mesh of the gear it is the
/// tooth that stands there at t = 0: the angle between the two partners' directions, in the
/// gear's running sense, in whole pitches.
pub(super) fn mesh_pitch(
    cum: &[Vec<f64>],
    gears: &[GearInfo],
    mesh_gears: &[(usize, usize)],
    s: usize,
) -> PitchSteps {
    let (i, j) = mesh_gears[s];
    if cum[i].is_empty() && cum[j].is_empty() {
        return PitchSteps::default();
    }
    let first = |g: usize, partner: usize| {
        let Some(&(a, b)) = mesh_gears.iter().find(|(a, b)| *a == g || *b == g) else {
            return 0;
        };
        let first_partner = if a == g { b } else { a };
        let angle = |p: usize| {
            let (c, d) = (gears[g].center_m, gears[p].center_m);
            (d[1] - c[1]).atan2(d[0] - c[0])
        };
        let z = f64::from(gears[g].teeth);
        let turns =
            gears[g].sense * (angle(first_partner) - angle(partner)) / std::f64::consts::TAU;
        ((turns * z).round() as i64).rem_euclid(gears[g].teeth.max(1) as i64) as usize
    };
    let signed = |g: usize, sign: f64| cum[g].iter().map(|v| sign * v).collect();
    PitchSteps {
        teeth_m: [signed(i, 1.0), signed(j, -1.0)],
        first_tooth: [first(i, j), first(j, i)],
    }
}

/// How far the tooth thickness errors of mesh (i, j)'s gears close its half backlash [m]
/// (half of their sum; exactly 0 without errors).
pub(super) fn backlash_closing_m(sc: &Scenario, (i, j): (usize, usize)) -> f64 {
    let t = |g: usize| sc.gears[g].tooth_thickness_error_um;
    if t(i) == 0.0 && t(j) == 0.0 {
        return 0.0;
    }
    0.5e-6 * (t(i) + t(j))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cumulative_deviations_close_the_circle_about_their_mean() {
        let c = cumulative(&[1.0, -1.0, 2.0, 0.0]);
        // Mean 0.5 removed: 0.5, -1.5, 1.5, -0.5; summed: 0.5, -1, 0.5, 0; mean 0 already.
        assert_eq!(c, vec![0.5, -1.0, 0.5, 0.0]);
        assert!(c.iter().sum::<f64>().abs() < 1e-15);
        // One tooth off by 2 um: a step up at that tooth and down at the next.
        let d = cumulative(&[0.0, 2.0, 0.0, 0.0]);
        assert_eq!(d[1] - d[0], 2.0 - 0.5);
        assert_eq!(d[2] - d[1], -0.5);
    }

    #[test]
    fn a_mesh_sees_the_tooth_in_contact() {
        let p = PitchSteps {
            teeth_m: [vec![1.0, 2.0, 3.0], vec![-10.0, -20.0]],
            first_tooth: [1, 0],
        };
        assert_eq!(p.at_cycle(0), 2.0 - 10.0);
        assert_eq!(p.at_cycle(1), 3.0 - 20.0);
        assert_eq!(p.at_cycle(2), 1.0 - 10.0);
        assert_eq!(p.at_cycle(-1), 1.0 - 20.0, "before t = 0 too");
        assert_eq!(
            p.at_cycle(6),
            p.at_cycle(0),
            "the common period: 3 x 2 cycles"
        );
    }
}
