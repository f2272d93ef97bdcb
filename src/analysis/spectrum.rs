//! One-sided amplitude spectra with a well-kept FFT (realfft), Welch-averaged over segments.
//!
//! Amplitudes are in the units of the signal: a sine of amplitude A shows as A at its bin
//! (window coherent gain corrected). Each segment's mean is removed before windowing (else a
//! Hann window leaks it into the first bin) and reported as the 0 Hz value. Averaging is over
//! power, so a stationary sine keeps its amplitude.

use realfft::RealFftPlanner;
use std::sync::Arc;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, clap::ValueEnum)]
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
