//! Amplitude spectra with the mesh harmonics of every stage marked.

use super::{Figure, draw_err, draw_legend, draw_line};
use crate::analysis::spectrum::Spectrum;
use crate::error::OutputError;
use crate::query::spectrum::Excitation;
use crate::scale::axis_label;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Most harmonic marks drawn per stage (beyond that they merge into a grey band).
pub const MAX_MARKS: usize = 40;

pub struct SpectrumPlot {
    pub title: String,
    pub names: Vec<String>,
    pub units: Vec<String>,
    /// The gear or mesh of each signal: its line takes that one's fixed colour.
    pub owners: Vec<Option<crate::sample::Owner>>,
    pub spectra: Vec<Spectrum>,
    pub excitation: Excitation,
    pub max_hz: f64,
}

impl SpectrumPlot {
    /// The drawn lines, (name, (frequency, amplitude) points) up to `max_hz`, without the mean
    /// (bin 0), which would flatten every line of interest.
    pub fn lines(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        self.names
            .iter()
            .zip(&self.spectra)
            .map(|(name, s)| {
                let pts = s
                    .frequency_hz
                    .iter()
                    .zip(&s.amplitude)
                    .skip(1)
                    .filter(|(f, _)| **f <= self.max_hz)
                    .map(|(f, a)| (*f, *a))
                    .collect();
                (name.clone(), pts)
            })
            .collect()
    }

    /// Marked mesh harmonics: (frequency, label).
    pub fn marks(&self) -> Vec<(f64, String)> {
        let mut out = Vec::new();
        for &(stage, fm) in &self.excitation.mesh_hz {
            if !(fm > 0.0 && fm.is_finite()) {
                continue;
            }
            out.extend(
                (1..=MAX_MARKS)
                    .map(|h| (h as f64 * fm, format!("s{stage} {h}x")))
                    .take_while(|(x, _)| *x <= self.max_hz),
            );
        }
        out
    }

    fn top(&self) -> f64 {
        self.lines()
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.1))
            .fold(0.0f64, f64::max)
            .max(1e-12)
    }
}

impl Figure for SpectrumPlot {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<super::Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let top = self.top();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..self.max_hz, 0.0..1.08 * top)
            .map_err(draw_err)?;
        let unit = self.units.first().cloned().unwrap_or_default();
        let y = if self.names.iter().all(|n| n.ends_with("_kv")) {
            "amplitude of Kv [-]".to_string()
        } else {
            axis_label("amplitude", &unit)
        };
        chart
            .configure_mesh()
            .x_desc("frequency [Hz]")
            .y_desc(y)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(draw_err)?;
        for (x, label) in self.marks() {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, 0.0), (x, 1.08 * top)],
                    BLACK.mix(0.25).stroke_width(1),
                )))
                .map_err(draw_err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (x, 1.04 * top),
                    ("sans-serif", 13).into_font(),
                )))
                .map_err(draw_err)?;
        }
        for (i, (name, points)) in self.lines().into_iter().enumerate() {
            let owner = self.owners.get(i).copied().flatten();
            draw_line(&mut chart, super::colour_of(owner, i), name, points)?;
        }
        draw_legend(&mut chart)?;
        Ok(super::Drawn::of(&chart))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::spectrum::{Window, amplitude_spectrum};

    #[test]
    fn a_sine_peaks_at_its_frequency_on_the_axis() {
        // 1000 Hz sampled at 50 kHz for 0.2 s: bins of 5 Hz, the tone on bin 200.
        let (dt, f0) = (2e-5, 1000.0);
        let x: Vec<f64> = (0..10_000)
            .map(|i| 1.0 + 0.3 * (std::f64::consts::TAU * f0 * i as f64 * dt).sin())
            .collect();
        let s = amplitude_spectrum(&x, dt, Window::Hann, 1).unwrap();
        let plot = SpectrumPlot {
            title: "t".into(),
            names: vec!["m1_kv".into()],
            units: vec!["1".into()],
            owners: vec![None],
            spectra: vec![s],
            excitation: Excitation {
                mesh_hz: vec![(1, 1000.0)],
                input_hz: 37.0,
            },
            max_hz: 4000.0,
        };
        let lines = plot.lines();
        let (f_peak, a_peak) = lines[0]
            .1
            .iter()
            .copied()
            .fold((0.0, 0.0), |best, p| if p.1 > best.1 { p } else { best });
        assert!((f_peak - f0).abs() < 1e-9, "peak drawn at {f_peak} Hz");
        assert!((a_peak - 0.3).abs() < 3e-3, "amplitude {a_peak}");
        // No point beyond the band, the mean left out, one mark per harmonic in the band.
        assert!(lines[0].1.iter().all(|p| p.0 > 0.0 && p.0 <= 4000.0));
        let marks: Vec<f64> = plot.marks().iter().map(|m| m.0).collect();
        assert_eq!(marks, vec![1000.0, 2000.0, 3000.0, 4000.0]);
    }

    #[test]
    fn marks_are_bounded() {
        let plot = SpectrumPlot {
            title: String::new(),
            names: vec![],
            units: vec![],
            owners: vec![],
            spectra: vec![],
            excitation: Excitation {
                mesh_hz: vec![(1, 1e-300), (2, f64::NAN)],
                input_hz: 1.0,
            },
            max_hz: 1e300,
        };
        assert!(plot.marks().len() <= MAX_MARKS);
    }
}
