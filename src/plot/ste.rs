//! Static transmission error: STE over one mesh cycle for several reliefs (left), and its
//! peak-to-peak value over the relief amount with the optimum marked (right).

use super::{Figure, draw_err, draw_legend, draw_legend_at, draw_line};
use crate::error::OutputError;
use crate::scale::padded_range;
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct StePlot {
    pub title: String,
    /// (label, tt in [0, 1), STE [m]) per curve.
    pub curves: Vec<(String, Vec<f64>, Vec<f64>)>,
    pub sweep: Option<SweepPanel>,
}

/// A sweep as plotted on the right: p2p STE [m] over a swept quantity (a relief amount [m],
/// shown in um, or an overlap ratio), and a marked point with its label.
pub struct SweepPanel {
    pub x_desc: String,
    /// The swept values, and the factor to their display unit (1e6: m to um).
    pub x: Vec<f64>,
    pub x_scale: f64,
    pub peak_to_peak_m: Vec<f64>,
    /// (x, p2p [m]) and its legend.
    pub marker: Option<((f64, f64), String)>,
}

/// Points of a line in display units (p2p in micrometres), and the marked point.
type LineUm = (Vec<(f64, f64)>, Option<((f64, f64), String)>);

impl StePlot {
    /// The STE curves as drawn: (label, (tt, STE in um)).
    pub fn curve_lines(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        self.curves
            .iter()
            .map(|(l, tt, u)| {
                (
                    l.clone(),
                    tt.iter().zip(u).map(|(t, u)| (*t, u * 1e6)).collect(),
                )
            })
            .collect()
    }

    /// The sweep as drawn: (x in its display unit, p2p um), and the marker.
    pub fn sweep_line(&self) -> Option<LineUm> {
        self.sweep.as_ref().map(|s| {
            (
                s.x.iter()
                    .zip(&s.peak_to_peak_m)
                    .map(|(a, p)| (a * s.x_scale, p * 1e6))
                    .collect(),
                s.marker
                    .as_ref()
                    .map(|((x, p), l)| ((x * s.x_scale, p * 1e6), l.clone())),
            )
        })
    }
}

impl Figure for StePlot {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<super::Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let root = root
            .titled(&self.title, ("sans-serif", 26))
            .map_err(draw_err)?;
        let (left, right) = if self.sweep.is_some() {
            let (w, _) = root.dim_in_pixel();
            root.split_horizontally(w * 55 / 100)
        } else {
            let (w, _) = root.dim_in_pixel();
            root.split_horizontally(w)
        };
        let lines = self.curve_lines();
        let y = padded_range(lines.iter().flat_map(|l| l.1.iter().map(|p| p.1)));
        let mut chart = ChartBuilder::on(&left)
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, y.0..y.1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("position in the mesh cycle t / T_m [-]")
            .y_desc("static transmission error [um]")
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(draw_err)?;
        for (i, (label, points)) in lines.into_iter().enumerate() {
            draw_line(&mut chart, super::line_colour(i), label, points)?;
        }
        // Relieved curves lie high, the unrelieved one dips low in double contact: the band
        // between them is free.
        draw_legend_at(&mut chart, SeriesLabelPosition::MiddleRight)?;
        let mut drawn = super::Drawn::of(&chart);
        if let (Some((points, marker)), Some(panel)) = (self.sweep_line(), &self.sweep) {
            let x = padded_range(points.iter().map(|p| p.0));
            let y = padded_range(points.iter().map(|p| p.1).chain([0.0]));
            let mut chart = ChartBuilder::on(&right)
                .margin(16)
                .x_label_area_size(50)
                .y_label_area_size(70)
                .build_cartesian_2d(x.0..x.1, y.0..y.1)
                .map_err(draw_err)?;
            chart
                .configure_mesh()
                .x_desc(panel.x_desc.as_str())
                .y_desc("peak-to-peak STE [um]")
                .label_style(("sans-serif", 16))
                .axis_desc_style(("sans-serif", 18))
                .draw()
                .map_err(draw_err)?;
            draw_line(&mut chart, super::line_colour(0), "p2p STE".into(), points)?;
            if let Some(((mx, my), label)) = marker {
                chart
                    .draw_series([Circle::new((mx, my), 7, RED.filled())])
                    .map_err(draw_err)?
                    .label(label)
                    .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
            }
            draw_legend(&mut chart)?;
            drawn = drawn.and(&chart);
        }
        Ok(drawn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_and_sweep_are_drawn_in_micrometres() {
        let plot = StePlot {
            title: "t".into(),
            curves: vec![("none".into(), vec![0.0, 0.5], vec![2e-5, 1e-5])],
            sweep: Some(SweepPanel {
                x_desc: "relief amount [um]".into(),
                x: vec![0.0, 1e-5, 2e-5],
                x_scale: 1e6,
                peak_to_peak_m: vec![9e-6, 4e-6, 1e-6],
                marker: Some(((2e-5, 1e-6), "optimum".into())),
            }),
        };
        let near =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9;
        let c = plot.curve_lines();
        assert!(
            near(c[0].1[0], (0.0, 20.0)) && near(c[0].1[1], (0.5, 10.0)),
            "{c:?}"
        );
        let (s, opt) = plot.sweep_line().unwrap();
        assert!(near(s[1], (10.0, 4.0)) && near(opt.unwrap().0, (20.0, 1.0)));
    }
}
