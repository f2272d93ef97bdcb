//! One-sided amplitude spectra with a well-kept FFT (realfft), Welch-averaged over segments.
//!
//! Amplitudes are in the units of the signal: a sine of amplitude A shows as A at its bin
//! (window coherent gain corrected). Each segment's mean is removed before windowing (else a
//! Hann window leaks it into the first bin) and reported as the 0 Hz value. Averaging is over
//! power, so a stationary sine keeps its amplitude.

use realfft::RealFftPlanner;
use std::sync::Arc;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    #[default]
    Hann,
    Hamming,
    Rect,
}

impl Window {
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        let w = |i: usize| {
            let x = std::f64::consts::TAU * i as f64 / n as f64;
            match self {
                // Periodic windows: the right choice for spectra of periodic signals.
                Window::Hann => 0.5 - 0.5 * x.cos(),
                Window::Hamming => 0.54 - 0.46 * x.cos(),
                Window::Rect => 1.0,
            }
        };
        (0..n).map(w).collect()
    }
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Spectrum {
    pub frequency_hz: Vec<f64>,
    pub amplitude: Vec<f64>,
    pub segments: usize,
    pub resolution_hz: f64,
}

impl Spectrum {
    /// Bins 1.. up to `max_hz` (the mean at 0 Hz left out).
    pub fn band(&self, max_hz: f64) -> Spectrum {
        let keep: Vec<usize> = (1..self.frequency_hz.len())
            .filter(|&k| self.frequency_hz[k] <= max_hz)
            .collect();
        Spectrum {
            frequency_hz: keep.iter().map(|&k| self.frequency_hz[k]).collect(),
            amplitude: keep.iter().map(|&k| self.amplitude[k]).collect(),
            segments: self.segments,
            resolution_hz: self.resolution_hz,
        }
    }
}

/// Welch accumulator for a stream of samples: bounded memory (one segment) whatever the length.
pub struct Welch {
    window: Vec<f64>,
    gain: f64,
    fft: Arc<dyn realfft::RealToComplex<f64>>,
    input: Vec<f64>,
    scratch_out: Vec<realfft::num_complex::Complex<f64>>,
    power: Vec<f64>,
    mean_sum: f64,
    segments: usize,
    dt_s: f64,
}

impl Welch {
    pub fn new(segment_len: usize, dt_s: f64, window: Window) -> Self {
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(segment_len);
        let window = window.coefficients(segment_len);
        let gain = window.iter().sum::<f64>();
        Self {
            scratch_out: fft.make_output_vec(),
            power: vec![0.0; segment_len / 2 + 1],
            mean_sum: 0.0,
            input: Vec::with_capacity(segment_len),
            window,
            gain,
            fft,
            segments: 0,
            dt_s,
        }
    }

    pub fn segment_len(&self) -> usize {
        self.window.len()
    }

    pub fn push(&mut self, x: f64) {
        self.input.push(x);
        if self.input.len() == self.window.len() {
            self.transform();
        }
    }

    fn transform(&mut self) {
        let mean = self.input.iter().sum::<f64>() / self.input.len() as f64;
        self.mean_sum += mean;
        for (x, w) in self.input.iter_mut().zip(&self.window) {
            *x = (*x - mean) * w;
        }
        self.fft
            .process(&mut self.input, &mut self.scratch_out)
            .expect("buffer sizes from the plan");
        for (p, c) in self.power.iter_mut().zip(&self.scratch_out) {
            *p += c.norm_sqr();
        }
        self.segments += 1;
        self.input.clear();
    }

    /// The averaged one-sided amplitude spectrum of the complete segments pushed so far.
    pub fn finish(&self) -> Spectrum {
        let n = self.window.len();
        let segs = self.segments.max(1) as f64;
        let mut amplitude: Vec<f64> = self
            .power
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let a = (p / segs).sqrt() / self.gain;
                // Bins other than DC and Nyquist hold half of the two-sided amplitude.
                if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                    a
                } else {
                    2.0 * a
                }
            })
            .collect();
        amplitude[0] = self.mean_sum / segs;
        let df = 1.0 / (n as f64 * self.dt_s);
        Spectrum {
            frequency_hz: (0..self.power.len()).map(|k| k as f64 * df).collect(),
            amplitude,
            segments: self.segments,
            resolution_hz: df,
        }
    }
}

/// Spectrum of a whole signal split into `segments` equal, non-overlapping segments.
pub fn amplitude_spectrum(
    x: &[f64],
    dt_s: f64,
    window: Window,
    segments: usize,
) -> Option<Spectrum> {
    let segments = segments.max(1);
    let len = x.len() / segments;
    if len < 2 {
        return None;
    }
    let mut w = Welch::new(len, dt_s, window);
    for &v in &x[..len * segments] {
        w.push(v);
    }
    Some(w.finish())
}

/// Spectra of synthetic signals: known sine amplitudes recovered to 0.5 % and frequencies to
/// one bin, for every window, with and without Welch averaging.
#[cfg(test)]
mod tests {
    use super::*;

    /// mean + sum of A sin(2 pi f t + phase), sampled at `dt` for `n` samples.
    fn signal(n: usize, dt: f64, mean: f64, tones: &[(f64, f64, f64)]) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                mean + tones
                    .iter()
                    .map(|(a, f, p)| a * (std::f64::consts::TAU * f * t + p).sin())
                    .sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn sine_amplitudes_and_frequencies_are_recovered() {
        // 10800 samples at dt = 4.04 us, as a standard run; the tones sit on bins of both the whole
        // record and of 4 segments (multiples of 4 / T), at least 2 bins apart.
        let (n, dt) = (10_800, 4.0404e-6);
        let df_seg = 4.0 / (n as f64 * dt);
        let tones = [
            (0.8, 108.0 * df_seg, 0.3),
            (0.25, 200.0 * df_seg, 1.1),
            (0.05, 420.0 * df_seg, -0.4),
        ];
        let x = signal(n, dt, 1.02, &tones);
        for window in [Window::Hann, Window::Hamming, Window::Rect] {
            for segments in [1, 4] {
                let s = amplitude_spectrum(&x, dt, window, segments).unwrap();
                assert!(
                    (s.amplitude[0] - 1.02).abs() < 1e-9,
                    "{window:?}: mean {}",
                    s.amplitude[0]
                );
                for (a, f, _) in tones {
                    let k = (f / s.resolution_hz).round() as usize;
                    let rel = (s.amplitude[k] - a).abs() / a;
                    assert!(
                        rel < 5e-3,
                        "{window:?} x{segments}: {a} at {f} Hz read as {}",
                        s.amplitude[k]
                    );
                    // The local maximum sits on the tone's bin.
                    let peak = (k - 2..=k + 2)
                        .max_by(|&i, &j| s.amplitude[i].total_cmp(&s.amplitude[j]))
                        .unwrap();
                    assert!(
                        peak.abs_diff(k) <= 1,
                        "{window:?}: peak at bin {peak}, tone at {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn too_short_a_signal_has_no_spectrum() {
        assert!(amplitude_spectrum(&[1.0], 1e-3, Window::Hann, 1).is_none());
    }
}
