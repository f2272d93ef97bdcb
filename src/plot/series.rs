//! Time histories of trajectory columns (the paper's Fig. 4: Kv of every mesh).

use super::{Figure, axis_label, draw_legend, draw_line};
use crate::archive::Signals;
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct SeriesPlot {
    pub title: String,
    pub signals: Signals,
}

impl Figure for SeriesPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let s = &self.signals;
        let t_ms: Vec<f64> = s.t.iter().map(|t| t * 1e3).collect();
        let (lo, hi) = s
            .values
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let pad = 0.05 * (hi - lo).max(1e-12);
        let y_label = if s.units.iter().all(|u| u == &s.units[0]) {
            if s.names.iter().all(|n| n.ends_with("_kv")) {
                "Kv [-]".to_string()
            } else {
                axis_label("value", &s.units[0])
            }
        } else {
            "value [mixed units, see legend]".to_string()
        };
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(t_ms[0]..t_ms[t_ms.len() - 1], (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("t [ms]")
            .y_desc(y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()?;
        for (i, (name, v)) in s.names.iter().zip(&s.values).enumerate() {
            let points = t_ms.iter().copied().zip(v.iter().copied());
            draw_line(&mut chart, i, format!("{name} [{}]", s.units[i]), points)?;
        }
        draw_legend(&mut chart)?;
        Ok(())
    }
}
