//! `geardyn share --plot`: the load-sharing coefficient of every branch mesh against a shaft's
//! clocking error, statically (mean stiffness) and the largest over the quasi-static scan, with
//! the limit, the clocking that equalises the branches and the band that keeps the limit.

use super::{Drawn, Figure, draw_err};
use crate::error::OutputError;
use crate::scale::padded_range;
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct SharePlot {
    pub title: String,
    /// The scanned clocking errors [mrad].
    pub clocking_mrad: Vec<f64>,
    /// Per branch mesh: (its index among the model's meshes, id, stage, static LSC per scan
    /// point).
    pub meshes: Vec<(usize, String, u32, Vec<f64>)>,
    /// The largest quasi-static LSC of any branch mesh, per scan point.
    pub quasi_static_max: Vec<f64>,
    pub limit: f64,
    /// The clocking that equalises the first branch set [mrad], if the scan holds it.
    pub optimum_mrad: Option<f64>,
    /// The clocking band that keeps the quasi-static max under the limit [mrad].
    pub band_mrad: Option<(f64, f64)>,
}

impl SharePlot {
    /// The drawn lines, (label, points): each mesh's static LSC, then the quasi-static max.
    pub fn lines(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        let x = &self.clocking_mrad;
        let mut out: Vec<(String, Vec<(f64, f64)>)> = self
            .meshes
            .iter()
            .map(|(_, id, _, v)| {
                let pts = x.iter().copied().zip(v.iter().copied()).collect();
                (format!("{id} static"), pts)
            })
            .collect();
        let qs = x.iter().copied().zip(self.quasi_static_max.iter().copied());
        out.push(("largest over the mesh cycle".into(), qs.collect()));
        out
    }

    /// The x range [mrad] and y range (every line, and the limit).
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let x = &self.clocking_mrad;
        let xr = (x[0], x[x.len() - 1]);
        let ys = self
            .lines()
            .into_iter()
            .flat_map(|(_, p)| p.into_iter().map(|(_, y)| y));
        (xr, padded_range(ys.chain([self.limit])))
    }
}

/// The shade of the band under the limit.
fn band_colour() -> RGBAColor {
    RGBColor(0, 160, 0).mix(0.12)
}

/// Width of the legend column [px].
const LEGEND_PX: u32 = 300;

impl SharePlot {
    /// Each drawn line's (label, colour, dashed): a mesh in its fixed colour, dashed after the
    /// first stage (a later stage's line often lies on the first's), then the quasi-static
    /// max, the limit and the optimum.
    fn styles(&self) -> Vec<(String, RGBAColor, bool)> {
        let first_stage = self.meshes.first().map_or(0, |m| m.2);
        let mut out: Vec<(String, RGBAColor, bool)> = self
            .meshes
            .iter()
            .enumerate()
            .map(|(i, (m, id, stage, _))| {
                let c = super::colour_of(Some(crate::sample::Owner::Mesh(*m)), i);
                (format!("{id} static"), c, *stage != first_stage)
            })
            .collect();
        out.push(("largest over the mesh cycle".into(), BLACK.to_rgba(), false));
        out.push((
            format!("limit {}", self.limit),
            RGBColor(200, 0, 0).to_rgba(),
            true,
        ));
        if let Some(x) = self.optimum_mrad {
            out.push((
                format!("equal sharing, {x:.4} mrad"),
                RGBColor(90, 90, 90).to_rgba(),
                false,
            ));
        }
        out
    }

    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), OutputError>
    where
        DB::ErrorType: 'static,
    {
        let styles = self.styles();
        for (k, (label, colour, dashed)) in styles.iter().enumerate() {
            let swatch = super::Swatch::Line {
                colour: *colour,
                dashed: *dashed,
                width: 3,
            };
            super::legend_row(area, k, &swatch, label, 48)?;
        }
        if self.band_mrad.is_some() {
            let band = super::Swatch::Band(band_colour());
            super::legend_row(area, styles.len(), &band, "band under the limit", 48)?;
        }
        Ok(())
    }
}

impl Figure for SharePlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let (root, legend) = super::titled_with_legend(root, &self.title, LEGEND_PX)?;
        self.draw_legend(&legend)?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let labels = ("clocking error [mrad]", "load-sharing coefficient [-]");
        let mut chart = super::labelled_chart(&root, ((x0, x1), (y0, y1)), labels, 70)?;
        if let Some((a, b)) = self.band_mrad {
            let band = band_colour().filled();
            chart
                .draw_series([Rectangle::new([(a.max(x0), y0), (b.min(x1), y1)], band)])
                .map_err(draw_err)?;
        }
        let mut lines = self.lines();
        lines.push(("limit".into(), vec![(x0, self.limit), (x1, self.limit)]));
        if let Some(x) = self.optimum_mrad.filter(|x| (x0..=x1).contains(x)) {
            lines.push(("optimum".into(), vec![(x, y0), (x, y1)]));
        }
        for ((_, points), (_, colour, dashed)) in lines.into_iter().zip(self.styles()) {
            let style = colour.stroke_width(2);
            if dashed {
                chart
                    .draw_series(DashedLineSeries::new(points, 10, 6, style))
                    .map_err(draw_err)?;
            } else {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(draw_err)?;
            }
        }
        Ok(Drawn::of(&chart))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_line_lies_inside_the_chart() {
        let x: Vec<f64> = (0..11).map(|i| -0.5 + 0.1 * i as f64).collect();
        let m1: Vec<f64> = x.iter().map(|d| 1.0 + 0.14 * d).collect();
        let m2: Vec<f64> = m1.iter().map(|v| 2.0 - v).collect();
        let qs: Vec<f64> = m1.iter().map(|v| v.max(2.0 - v) + 0.02).collect();
        let plot = SharePlot {
            title: "t".into(),
            clocking_mrad: x.clone(),
            meshes: vec![(0, "m1".into(), 1, m1.clone()), (1, "m2".into(), 1, m2)],
            quasi_static_max: qs,
            limit: 1.2,
            optimum_mrad: Some(0.0),
            band_mrad: Some((-0.3, 0.3)),
        };
        let lines = plot.lines();
        assert_eq!(lines.len(), 3);
        assert_eq!(
            lines[0].1[3],
            (x[3], m1[3]),
            "clocking on x, the coefficient on y"
        );
        let ((x0, x1), (y0, y1)) = plot.ranges();
        assert_eq!((x0, x1), (-0.5, 0.5));
        for (_, pts) in &lines {
            assert!(
                pts.iter()
                    .all(|(x, y)| (x0..=x1).contains(x) && (y0..=y1).contains(y))
            );
        }
        assert!((y0..=y1).contains(&1.2), "the limit is on the chart");
    }
}
