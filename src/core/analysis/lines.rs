//! Amplitudes of known spectral lines by least squares: x(t) ~ c + sum_k (a_k cos w_k t +
//! b_k sin w_k t), fitted to the samples at once. Exact for a signal made of those lines at any
//! frequency, on or off the FFT's bins and whatever the window's length (an FFT bin reads a
//! line between bins low, and at the neighbouring frequency). Lines closer than about one
//! over the window cannot be told apart: they are reported as such instead of fitted.

use nalgebra::{DMatrix, DVector};

/// Lines closer than this many window-frequencies (1 / T) are not resolved from each other:
/// the normal equations become ill-conditioned below about one.
pub const RESOLVABLE_SEPARATION: f64 = 1.0;
/// At most this many lines are fitted at once (the normal matrix is (2K + 1)^2).
pub const MAX_LINES: usize = 256;

/// The fit of a set of lines.
#[derive(Debug, Clone, PartialEq)]
pub enum LineFit {
    /// Amplitude of each line, in the signal's units, in the order given.
    Amplitudes(Vec<f64>),
    /// Lines `i` and `j` are closer than `RESOLVABLE_SEPARATION / T`.
    Unresolved { i: usize, j: usize },
    /// Too few samples, too many lines, a line at 0 Hz or beyond Nyquist.
    Invalid(&'static str),
}

/// Fit `freqs_hz` to `x`, sampled every `dt_s`.
pub fn fit_lines(x: &[f64], dt_s: f64, freqs_hz: &[f64]) -> LineFit {
    let k = freqs_hz.len();
    let n = x.len();
    if k == 0 || k > MAX_LINES || n < 2 * k + 2 || !(dt_s > 0.0 && dt_s.is_finite()) {
        return LineFit::Invalid("too few samples for the lines, or too many lines");
    }
    let nyquist = 0.5 / dt_s;
    if freqs_hz.iter().any(|f| !(*f > 0.0 && *f < nyquist)) {
        return LineFit::Invalid("a line at 0 Hz or at or beyond the Nyquist frequency");
    }
    let window_hz = 1.0 / (n as f64 * dt_s);
    for i in 0..k {
        for j in i + 1..k {
            if (freqs_hz[i] - freqs_hz[j]).abs() < RESOLVABLE_SEPARATION * window_hz {
                return LineFit::Unresolved { i, j };
            }
        }
    }
    // Normal equations of the 2K + 1 basis functions, accumulated sample by sample.
    let m = 2 * k + 1;
    let mut ata = DMatrix::<f64>::zeros(m, m);
    let mut atx = DVector::<f64>::zeros(m);
    let mut row = vec![0.0; m];
    for (i, &xi) in x.iter().enumerate() {
        let t = i as f64 * dt_s;
        row[0] = 1.0;
        for (l, f) in freqs_hz.iter().enumerate() {
            let (s, c) = (std::f64::consts::TAU * f * t).sin_cos();
            row[1 + 2 * l] = c;
            row[2 + 2 * l] = s;
        }
        for a in 0..m {
            atx[a] += row[a] * xi;
            for b in a..m {
                ata[(a, b)] += row[a] * row[b];
            }
        }
    }
    for a in 0..m {
        for b in 0..a {
            ata[(a, b)] = ata[(b, a)];
        }
    }
    let Some(chol) = ata.cholesky() else {
        return LineFit::Invalid("the lines are not independent over this window");
    };
    let c = chol.solve(&atx);
    LineFit::Amplitudes((0..k).map(|l| c[1 + 2 * l].hypot(c[2 + 2 * l])).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines off every FFT bin (the window is 12.5 periods of the first) are read exactly:
    /// amplitude to 1e-9 of the largest (the fit's round-off), where an FFT bin reads them
    /// 13 % low and a bin away.
    #[test]
    fn off_bin_lines_are_read_exactly() {
        let dt = 4.04e-6;
        let n = 2674;
        let lines = [
            (1145.833, 0.012),
            (2291.667, 0.004),
            (2475.0, 0.03),
            (4950.0, 0.002),
        ];
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                1.0 + lines
                    .iter()
                    .enumerate()
                    .map(|(k, (f, a))| a * (std::f64::consts::TAU * f * t + k as f64).sin())
                    .sum::<f64>()
            })
            .collect();
        let freqs: Vec<f64> = lines.iter().map(|l| l.0).collect();
        let LineFit::Amplitudes(a) = fit_lines(&x, dt, &freqs) else {
            panic!("not fitted");
        };
        for ((_, want), got) in lines.iter().zip(&a) {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        // Two lines 0.5 / T apart are not resolved: said, not fitted.
        let close = [1145.833, 1145.833 + 0.5 / (n as f64 * dt)];
        assert_eq!(
            fit_lines(&x, dt, &close),
            LineFit::Unresolved { i: 0, j: 1 }
        );
        assert!(matches!(fit_lines(&x, dt, &[1e9]), LineFit::Invalid(_)));
    }
}
