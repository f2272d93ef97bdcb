//! Tooth errors of a gear at its meshes: pitch deviations, a part of lambda that steps from
//! tooth to tooth and repeats every revolution, and thickness errors, which close (or open) the
//! backlash on both flanks.

use super::{GearInfo, PitchSteps};
use crate::scenario::Scenario;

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
