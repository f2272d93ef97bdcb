//! Reproducible draws: ChaCha8 (its output is specified, so rand_chacha promises the same
//! stream on every platform and version) seeded with a seed and put on a stream chosen by a
//! name, so that two users of one seed (two campaign axes, two gears) draw independently.
//! Random campaign axes and drawn pitch errors both come from here.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution as _;
use sha2::{Digest, Sha256};

/// Why a distribution cannot be drawn from.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DrawError {
    #[error("normal: mean and std must be finite and std > 0 (got mean {mean}, std {std})")]
    Normal { mean: f64, std: f64 },
    #[error("uniform: from and to must be finite with from < to (got {from} and {to})")]
    Uniform { from: f64, to: f64 },
}

/// The generator of stream `name` and `seed`.
fn generator(name: &str, seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let h = Sha256::digest(name.as_bytes());
    rng.set_stream(u64::from_le_bytes(h[..8].try_into().unwrap_or([0; 8])));
    rng
}

/// `n` normal draws of stream `name`.
pub fn normal(name: &str, seed: u64, mean: f64, std: f64, n: usize) -> Result<Vec<f64>, DrawError> {
    if !(mean.is_finite() && std.is_finite() && std > 0.0) {
        return Err(DrawError::Normal { mean, std });
    }
    let d = rand_distr::Normal::new(mean, std).map_err(|_| DrawError::Normal { mean, std })?;
    let mut rng = generator(name, seed);
    Ok((0..n).map(|_| d.sample(&mut rng)).collect())
}

/// `n` uniform draws on [from, to) of stream `name`.
pub fn uniform(name: &str, seed: u64, from: f64, to: f64, n: usize) -> Result<Vec<f64>, DrawError> {
    if !(from.is_finite() && to.is_finite() && from < to) {
        return Err(DrawError::Uniform { from, to });
    }
    let d = rand_distr::Uniform::new(from, to).map_err(|_| DrawError::Uniform { from, to })?;
    let mut rng = generator(name, seed);
    Ok((0..n).map(|_| d.sample(&mut rng)).collect())
}
