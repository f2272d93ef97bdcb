//! A bifurcation diagram (`geardyn plot bifurcation`): every section point of a campaign over
//! one axis. A periodic run gives one point per mesh at its axis value, a period-n one n, a
//! non-periodic one a vertical cloud. Up and down branches of a sweep in two colours, the down
//! branch as rings so that where the two agree both stay visible.

use super::{Figure, draw_err, line_colour};
use crate::archive::manifest::Direction;
use crate::error::OutputError;
use crate::query::sweep::Series;
use crate::scale::padded_range;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Radius of a section point [px].
const POINT_PX: i32 = 2;
/// Width of the legend column [px].
const LEGEND_PX: u32 = 220;

pub struct BifurcationPlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

impl BifurcationPlot {
    /// The x and y ranges: the data's, padded (a point on the edge would be cut in half).
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let x = padded_range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let y = padded_range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        );
        (x, y)
    }

    /// What each series is drawn as: its label, its colour index and whether it is a ring.
    pub fn styles(&self) -> Vec<(String, usize, bool)> {
        let mut groups: Vec<&str> = Vec::new();
        self.series
            .iter()
            .map(|s| {
                if !groups.contains(&s.group.as_str()) {
                    groups.push(&s.group);
                }
                let g = groups.iter().position(|g| *g == s.group).unwrap_or(0);
                let down = s.direction == Some(Direction::Down);
                let label = crate::query::sweep::series_label("", s).trim().to_string();
                let label = if label.is_empty() {
                    "section points".into()
                } else {
                    label
                };
                // Per group two colours: up, down.
                (label, 2 * g + usize::from(down), down)
            })
            .collect()
    }

    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), OutputError>
    where
        DB::ErrorType: 'static,
    {
        for (k, (label, colour, ring)) in self.styles().into_iter().enumerate() {
            let colour = line_colour(colour);
            super::legend_row(area, k, &super::Swatch::Dot { colour, ring }, &label, 36)?;
        }
        Ok(())
    }
}

impl Figure for BifurcationPlot {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<super::Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let (root, legend) = super::titled_with_legend(root, &self.title, LEGEND_PX)?;
        self.draw_legend(&legend)?;
        // Tick labels as they come (a deflection's are small numbers with decimals).
        let mut chart =
            super::labelled_chart(&root, self.ranges(), (&self.x_label, &self.y_label), 80)?;
        for (s, (_, colour, ring)) in self.series.iter().zip(self.styles()) {
            let c = line_colour(colour);
            let style = if ring {
                c.stroke_width(1)
            } else {
                c.mix(0.8).filled()
            };
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&p| Circle::new(p, POINT_PX + i32::from(ring), style)),
                )
                .map_err(draw_err)?;
        }
        Ok(super::Drawn::of(&chart))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(direction: Option<Direction>, points: Vec<(f64, f64)>) -> Series {
        Series {
            group: String::new(),
            direction,
            points,
        }
    }

    #[test]
    fn every_point_lies_inside_the_plot_and_branches_differ() {
        let plot = BifurcationPlot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                series(
                    Some(Direction::Up),
                    vec![(1000.0, 1.0), (1000.0, 2.0), (2000.0, -3.0)],
                ),
                series(Some(Direction::Down), vec![(1000.0, 1.5), (2000.0, 4.0)]),
            ],
        };
        let ((x0, x1), (y0, y1)) = plot.ranges();
        for s in &plot.series {
            for &(x, y) in &s.points {
                assert!(x > x0 && x < x1 && y > y0 && y < y1, "({x}, {y}) outside");
            }
        }
        let styles = plot.styles();
        assert_eq!(styles[0], ("up".to_string(), 0, false));
        assert_eq!(styles[1], ("down".to_string(), 1, true));
    }
}
