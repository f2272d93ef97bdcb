//! The values of a random campaign axis: `samples` draws from its distribution, the same on
//! every machine and at every resume ([`geardyn_core::random`]: ChaCha8 seeded with the axis's
//! `seed`, on a stream chosen by the axis name, so two axes given one seed draw independently).
//! The drawn values are stored in the manifest and fingerprinted: a later build that drew
//! otherwise would refuse to resume the archive rather than mix runs.

use crate::archive::{Distribution, RandomAxis};
pub use geardyn_core::random::DrawError;

/// The axis's values, in draw order (the stream is the axis name's).
pub fn draw(axis_name: &str, spec: &RandomAxis) -> Result<Vec<f64>, DrawError> {
    let n = spec.samples as usize;
    match spec.distribution {
        Distribution::Normal { mean, std } => {
            geardyn_core::random::normal(axis_name, spec.seed, mean, std, n)
        }
        Distribution::Uniform { from, to } => {
            geardyn_core::random::uniform(axis_name, spec.seed, from, to, n)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn normal(samples: u32, seed: u64) -> RandomAxis {
        RandomAxis {
            distribution: Distribution::Normal {
                mean: 1.0,
                std: 0.5,
            },
            samples,
            seed,
        }
    }

    #[test]
    fn reproducible_and_independent_per_axis() {
        let a = draw("a", &normal(100, 7)).unwrap();
        assert_eq!(
            a,
            draw("a", &normal(100, 7)).unwrap(),
            "same seed, same values"
        );
        assert_ne!(
            a,
            draw("b", &normal(100, 7)).unwrap(),
            "another axis, another stream"
        );
        assert_ne!(a, draw("a", &normal(100, 8)).unwrap(), "another seed");
        // A longer draw begins with the shorter one: samples only extend the sequence.
        assert_eq!(&draw("a", &normal(200, 7)).unwrap()[..100], &a[..]);
    }

    #[test]
    fn moments_within_their_sampling_error() {
        // 20,000 draws: the mean's standard error is std/sqrt(n) = 0.0035, the std's about
        // std/sqrt(2n) = 0.0025; 5 standard errors fail one seed in 10^6.
        let v = draw("m", &normal(20_000, 1)).unwrap();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!((mean - 1.0).abs() < 5.0 * 0.5 / n.sqrt(), "{mean}");
        assert!((std - 0.5).abs() < 5.0 * 0.5 / (2.0 * n).sqrt(), "{std}");
        let u = RandomAxis {
            distribution: Distribution::Uniform {
                from: -2.0,
                to: 3.0,
            },
            samples: 20_000,
            seed: 1,
        };
        let v = draw("u", &u).unwrap();
        assert!(v.iter().all(|x| (-2.0..3.0).contains(x)));
        let mean = v.iter().sum::<f64>() / n;
        // Uniform std = 5/sqrt(12) = 1.44; standard error of the mean 0.0102.
        assert!((mean - 0.5).abs() < 5.0 * 1.44 / n.sqrt(), "{mean}");
    }

    #[test]
    fn bad_parameters_are_refused() {
        let bad = |d| {
            draw(
                "x",
                &RandomAxis {
                    distribution: d,
                    samples: 3,
                    seed: 0,
                },
            )
            .is_err()
        };
        assert!(bad(Distribution::Normal {
            mean: 0.0,
            std: 0.0
        }));
        assert!(bad(Distribution::Normal {
            mean: f64::NAN,
            std: 1.0
        }));
        assert!(bad(Distribution::Uniform { from: 1.0, to: 1.0 }));
        assert!(bad(Distribution::Uniform {
            from: 0.0,
            to: f64::INFINITY
        }));
    }
}
