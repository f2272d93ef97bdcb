//! Static transmission error: STE over one mesh cycle for several reliefs (left), and its
//! peak-to-peak value over the relief amount with the optimum marked (right).

use super::{Figure, draw_err, draw_legend_at, draw_line};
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
        let (w, _) = root.dim_in_pixel();
        let split = if self.sweep.is_some() {
            w * 55 / 100
        } else {
            w
        };
        let (left, right) = root.split_horizontally(split);
        let mut drawn = self.draw_curves(&left)?;
        if let Some(sweep) = self.draw_sweep(&right)? {
            drawn.plot_areas.extend(sweep.plot_areas);
        }
        Ok(drawn)
    }
}

impl StePlot {
    /// The left panel: STE over the cycle, one curve per relief.
    fn draw_curves<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<super::Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let lines = self.curve_lines();
        let y = padded_range(lines.iter().flat_map(|l| l.1.iter().map(|p| p.1)));
        let axes = (
            "position in the mesh cycle t / T_m [-]",
            "static transmission error [um]",
        );
        let mut chart = super::labelled_chart(area, ((0.0, 1.0), y), axes, 70)?;
        // Relieved curves lie high, the unrelieved one dips low in double contact: the band
        // between them is free on the right, as a rule; where it is not (a helical pair's
        // curves), the legend goes where it hides the least.
        let spot = {
            let points: Vec<&[(f64, f64)]> = lines.iter().map(|l| &l.1[..]).collect();
            let size = legend_size(lines.iter().map(|l| l.0.as_str()));
            let mut spots = vec![SeriesLabelPosition::MiddleRight];
            spots.extend(super::LEGEND_SPOTS);
            super::legend_spot(&chart, size, &points, &spots)
        };
        for (i, (label, points)) in lines.into_iter().enumerate() {
            draw_line(&mut chart, super::line_colour(i), label, points)?;
        }
        draw_legend_at(&mut chart, spot)?;
        Ok(super::Drawn::of(&chart))
    }

    /// The right panel, when there is a sweep: p2p STE over the swept quantity, the optimum
    /// marked.
    fn draw_sweep<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<Option<super::Drawn>, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let (Some((points, marker)), Some(panel)) = (self.sweep_line(), &self.sweep) else {
            return Ok(None);
        };
        let x = padded_range(points.iter().map(|p| p.0));
        let y = padded_range(points.iter().map(|p| p.1).chain([0.0]));
        let axes = (panel.x_desc.as_str(), "peak-to-peak STE [um]");
        let mut chart = super::labelled_chart(area, (x, y), axes, 70)?;
        let labels = ["p2p STE"]
            .into_iter()
            .chain(marker.as_ref().map(|m| m.1.as_str()));
        let spot = super::legend_spot(
            &chart,
            legend_size(labels),
            &[&points],
            &super::LEGEND_SPOTS,
        );
        draw_line(&mut chart, super::line_colour(0), "p2p STE".into(), points)?;
        if let Some(((mx, my), label)) = marker {
            chart
                .draw_series([Circle::new((mx, my), 7, RED.filled())])
                .map_err(draw_err)?
                .label(label)
                .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
        }
        draw_legend_at(&mut chart, spot)?;
        Ok(Some(super::Drawn::of(&chart)))
    }
}

/// (rows, longest label's characters) of a legend with these labels.
fn legend_size<'a>(labels: impl Iterator<Item = &'a str>) -> (usize, usize) {
    labels.fold((0, 0), |(n, w), l| (n + 1, w.max(l.chars().count())))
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

    #[test]
    fn the_legend_goes_where_it_hides_no_line() {
        // Lines along the middle (where the STE legend goes first) and along the top: the spot
        // chosen is a lower one, and its box covers no point of either.
        let mut buf = vec![0u8; 800 * 500 * 3];
        let root = BitMapBackend::with_buffer(&mut buf, (800, 500)).into_drawing_area();
        let chart = ChartBuilder::on(&root)
            .margin(16)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .unwrap();
        let at = |y: f64| -> Vec<(f64, f64)> { (0..=100).map(|k| (k as f64 / 100.0, y)).collect() };
        let (middle, top) = (at(0.5), at(0.95));
        let size = legend_size(["no relief", "optimum, 12.7821 um"].into_iter());
        let mut spots = vec![SeriesLabelPosition::MiddleRight];
        spots.extend(crate::plot::LEGEND_SPOTS);
        let spot = crate::plot::legend_spot(&chart, size, &[&middle, &top], &spots);
        assert!(matches!(spot, SeriesLabelPosition::LowerRight), "{spot:?}");
        let b = crate::plot::legend_box(&chart, size, &spot);
        for p in middle.iter().chain(&top) {
            let (x, y) = chart.backend_coord(p);
            assert!(
                !((b.x.0..=b.x.1).contains(&x) && (b.y.0..=b.y.1).contains(&y)),
                "{p:?} under the legend at {b:?}"
            );
        }
        // A free middle right stays the STE legend's place.
        let low: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64 / 100.0, 0.05)).collect();
        let spot = crate::plot::legend_spot(&chart, size, &[&low], &spots);
        assert!(matches!(spot, SeriesLabelPosition::MiddleRight));
    }
}
