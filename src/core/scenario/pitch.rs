//! A gear's tooth errors as the spec gives them: pitch errors made cumulative along the line
//! of action (derived once per gear, [`super::DerivedGear::cumulative_pitch_m`]: what
//! validation checks and the model's meshes add to lambda), and how thickness errors close a
//! mesh's backlash (what validation bounds and the model subtracts).

use super::{Gear, PitchErrors};

/// Gear `id`'s cumulative pitch deviations along the line of action [m], tooth 0 first
/// (empty without pitch errors): the single deviations with their mean removed (the teeth
/// close the circle), summed tooth by tooth, and referenced to their mean (the gear's angular
/// datum is its mean tooth, so pitch errors leave the mean static solution as it was and a
/// clocking error stays what it says).
pub fn cumulative_pitch_m(id: &str, g: &Gear) -> Vec<f64> {
    let single_um: Vec<f64> = match &g.pitch_errors {
        None => return Vec::new(),
        Some(PitchErrors::Values { um }) => um.clone(),
        // Validation checks std_um; a draw that fails leaves the gear without errors.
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
}

/// How far the tooth thickness errors of a mesh's two gears close its half backlash [m]
/// (half of their sum; exactly 0 without errors).
pub fn backlash_closing_m(a: &Gear, b: &Gear) -> f64 {
    let (ta, tb) = (a.tooth_thickness_error_um, b.tooth_thickness_error_um);
    if ta == 0.0 && tb == 0.0 {
        return 0.0;
    }
    0.5e-6 * (ta + tb)
}

/// The largest step between the cumulative deviations of neighbouring teeth [m] (0 without).
pub fn largest_step_m(cum: &[f64]) -> f64 {
    let n = cum.len();
    (0..n)
        .map(|k| (cum[k] - cum[(k + n - 1) % n]).abs())
        .fold(0.0, f64::max)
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
}
