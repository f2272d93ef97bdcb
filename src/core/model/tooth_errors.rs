//! Pitch errors of a gear at its meshes: a part of lambda that steps from tooth to tooth and
//! repeats every revolution (the cumulative deviations are derived per gear in
//! [`crate::scenario::pitch`]).

use super::{GearInfo, PitchSteps};
use crate::scenario::DerivedGear;

/// The pitch steps of mesh (i, j), signed +driver -driven. Tooth 0 of a gear is in contact in
/// cycle 0 of its first mesh (in the order of `meshes`); at another mesh of the gear it is the
/// tooth that stands there at t = 0: the angle between the two partners' directions, in the
/// gear's running sense, in whole pitches.
pub(super) fn mesh_pitch(
    derived: &[DerivedGear],
    gears: &[GearInfo],
    mesh_gears: &[(usize, usize)],
    s: usize,
) -> PitchSteps {
    let (i, j) = mesh_gears[s];
    let cum = |g: usize| &derived[g].cumulative_pitch_m;
    if cum(i).is_empty() && cum(j).is_empty() {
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
    let signed = |g: usize, sign: f64| cum(g).iter().map(|v| sign * v).collect();
    PitchSteps {
        teeth_m: [signed(i, 1.0), signed(j, -1.0)],
        first_tooth: [first(i, j), first(j, i)],
    }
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
