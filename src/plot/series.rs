//! Time histories of trajectory columns (the paper's Fig. 4: Kv of every mesh).

use super::{Drawn, Figure, draw_err, draw_legend, draw_line};
use crate::archive::Signals;
use crate::error::OutputError;
use crate::scale::{axis_label, padded_range};
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct SeriesPlot {
    pub title: String,
    pub signals: Signals,
}

impl SeriesPlot {
    /// The drawn lines, (label, points) with time in ms: what the figure draws.
    pub fn lines(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        let s = &self.signals;
        s.names
            .iter()
            .zip(&s.values)
            .zip(&s.units)
            .map(|((name, v), unit)| {
                let pts = s.t.iter().map(|t| t * 1e3).zip(v.iter().copied()).collect();
                (format!("{name} [{unit}]"), pts)
            })
            .collect()
    }

    /// The x range [ms] and y range of the chart.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let s = &self.signals;
        let x = (s.t[0] * 1e3, s.t[s.t.len() - 1] * 1e3);
        (x, padded_range(s.values.iter().flatten().copied()))
    }

    fn y_label(&self) -> String {
        let s = &self.signals;
        if s.units.iter().all(|u| u == &s.units[0]) {
            if s.names.iter().all(|n| n.ends_with("_kv")) {
                "Kv [-]".to_string()
            } else {
                axis_label("value", &s.units[0])
            }
        } else {
            "value [mixed units, see legend]".to_string()
        }
    }
}

impl Figure for SeriesPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("t [ms]")
            .y_desc(self.y_label())
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(draw_err)?;
        for (i, (label, points)) in self.lines().into_iter().enumerate() {
            let owner = self.signals.owners.get(i).copied().flatten();
            draw_line(&mut chart, super::colour_of(owner, i), label, points)?;
        }
        draw_legend(&mut chart)?;
        Ok(Drawn::of(&chart))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_drawn_where_they_are() {
        let t: Vec<f64> = (0..100).map(|i| 0.05 + i as f64 * 1e-5).collect();
        let v: Vec<f64> = t.iter().map(|t| (t * 1e4).sin()).collect();
        let plot = SeriesPlot {
            title: "t".into(),
            signals: Signals {
                t: t.clone(),
                names: vec!["m1_kv".into()],
                values: vec![v.clone()],
                units: vec!["1".into()],
                owners: vec![None],
                scenario_toml: None,
                facts: None,
            },
        };
        let lines = plot.lines();
        assert_eq!(lines[0].0, "m1_kv [1]");
        for ((x, y), (t, v)) in lines[0].1.iter().zip(t.iter().zip(&v)) {
            assert_eq!((*x, *y), (t * 1e3, *v), "time in ms on x, the value on y");
        }
        let ((x0, x1), (y0, y1)) = plot.ranges();
        assert_eq!((x0, x1), (50.0, 50.0 + 99.0 * 1e-2));
        assert!(y0 < -0.99 && y1 > 0.99, "every value inside the y range");
    }
}
