//! Amplitude spectra with the mesh harmonics of every stage marked.

use super::{Figure, axis_label, draw_legend, draw_line};
use crate::analysis::spectrum::Spectrum;
use crate::query::spectrum::Excitation;
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct SpectrumPlot {
    pub title: String,
    pub names: Vec<String>,
    pub units: Vec<String>,
    pub spectra: Vec<Spectrum>,
    pub excitation: Excitation,
    pub max_hz: f64,
}

impl Figure for SpectrumPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        // Bin 0 (the mean) is left out: it would flatten every line of interest.
        let top = self
            .spectra
            .iter()
            .flat_map(|s| {
                s.frequency_hz
                    .iter()
                    .zip(&s.amplitude)
                    .skip(1)
                    .filter(|(f, _)| **f <= self.max_hz)
                    .map(|(_, a)| *a)
            })
            .fold(0.0f64, f64::max)
            .max(1e-12);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..self.max_hz, 0.0..1.08 * top)?;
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
            .draw()?;
        for &(stage, fm) in &self.excitation.mesh_hz {
            let mut h = 1.0;
            while h * fm <= self.max_hz {
                let x = h * fm;
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x, 0.0), (x, 1.08 * top)],
                    BLACK.mix(0.25).stroke_width(1),
                )))?;
                chart.draw_series(std::iter::once(Text::new(
                    format!("s{stage} {h}x"),
                    (x, 1.04 * top),
                    ("sans-serif", 13).into_font(),
                )))?;
                h += 1.0;
            }
        }
        for (i, (name, s)) in self.names.iter().zip(&self.spectra).enumerate() {
            let points = s
                .frequency_hz
                .iter()
                .zip(&s.amplitude)
                .skip(1)
                .filter(|(f, _)| **f <= self.max_hz)
                .map(|(f, a)| (*f, *a));
            draw_line(&mut chart, i, name.clone(), points)?;
        }
        draw_legend(&mut chart)?;
        Ok(())
    }
}
