//! Spectra of synthetic signals: known sine amplitudes recovered to 0.5 % and frequencies to
//! one bin, for every window, with and without Welch averaging.

use geardyn::analysis::spectrum::{Window, amplitude_spectrum};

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
