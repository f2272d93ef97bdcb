//! `geardyn plot distribution`: the histogram of a metric over a campaign's random draws, one
//! outline per group of the fixed axes (on one set of bins, as fractions of the group's runs so
//! that groups of different sizes compare), with the limit and the fraction above it.

use super::{Drawn, Figure, draw_err};
use crate::error::OutputError;
use crate::query::quantiles::wilson95;
use crate::scale::padded_range;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Most and fewest bins of a histogram.
pub const MAX_BINS: usize = 80;
pub const MIN_BINS: usize = 5;

pub struct DistributionPlot {
    pub title: String,
    /// The metric's name (the x axis).
    pub metric: String,
    /// Per group: its label and the metric of its runs.
    pub groups: Vec<(String, Vec<f64>)>,
    /// A limit to mark, with the fraction of each group above it.
    pub limit: Option<f64>,
}

/// Shared bins: `edges` has one more entry than each group's fractions.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    pub edges: Vec<f64>,
    /// Per group: the fraction of its runs in each bin.
    pub fractions: Vec<Vec<f64>>,
}

impl DistributionPlot {
    /// The bins over every group's values: Freedman-Diaconis width (2 IQR / n^(1/3) of the
    /// pooled values, robust to the tails), between MIN_BINS and MAX_BINS bins.
    pub fn histogram(&self) -> Histogram {
        let mut all: Vec<f64> = self
            .groups
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|v| v.is_finite())
            .collect();
        all.sort_by(f64::total_cmp);
        let (lo, hi) = match (all.first(), all.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            (Some(&a), _) => (a - 0.5, a + 0.5),
            _ => (0.0, 1.0),
        };
        let q = |p: f64| crate::query::quantiles::nearest_rank(&all, p).unwrap_or(lo);
        let iqr = q(0.75) - q(0.25);
        let n = all.len().max(1) as f64;
        let width = 2.0 * iqr / n.cbrt();
        let bins = if width > 0.0 {
            ((hi - lo) / width).ceil() as usize
        } else {
            MIN_BINS
        }
        .clamp(MIN_BINS, MAX_BINS);
        let step = (hi - lo) / bins as f64;
        let edges: Vec<f64> = (0..=bins).map(|i| lo + step * i as f64).collect();
        let fractions = self
            .groups
            .iter()
            .map(|(_, v)| {
                let mut counts = vec![0usize; bins];
                for x in v.iter().filter(|x| x.is_finite()) {
                    let b = (((x - lo) / step) as usize).min(bins - 1);
                    counts[b] += 1;
                }
                let total = counts.iter().sum::<usize>().max(1) as f64;
                counts.iter().map(|&c| c as f64 / total).collect()
            })
            .collect();
        Histogram { edges, fractions }
    }

    /// The x range (the bins and the limit) and the y range (0 to the tallest bin).
    pub fn ranges(&self, h: &Histogram) -> ((f64, f64), (f64, f64)) {
        let xs = h.edges.iter().copied().chain(self.limit);
        let top = h.fractions.iter().flatten().fold(0.0_f64, |a, &b| a.max(b));
        (padded_range(xs), (0.0, top * 1.08 + 1e-12))
    }

    /// A group's outline: the steps of its histogram, closed to zero at both ends.
    pub fn outline(h: &Histogram, group: usize) -> Vec<(f64, f64)> {
        let f = &h.fractions[group];
        let mut pts = vec![(h.edges[0], 0.0)];
        for (b, &y) in f.iter().enumerate() {
            pts.push((h.edges[b], y));
            pts.push((h.edges[b + 1], y));
        }
        pts.push((h.edges[f.len()], 0.0));
        pts
    }

    /// A group's legend label: its name, runs and (with a limit) the fraction above it.
    fn label(&self, group: usize) -> String {
        let (name, v) = &self.groups[group];
        let Some(limit) = self.limit else {
            return format!("{name} ({} runs)", v.len());
        };
        let above = v.iter().filter(|&&x| x > limit).count();
        if v.is_empty() {
            return format!("{name} (no runs)");
        }
        let (lo, hi) = wilson95(above, v.len());
        let p = above as f64 / v.len() as f64;
        format!(
            "{name}: P(> {limit}) = {p:.3} [{lo:.3}, {hi:.3}] of {}",
            v.len()
        )
    }
}

/// Width of the legend column [px].
const LEGEND_PX: u32 = 420;

impl Figure for DistributionPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let (root, legend) = super::titled_with_legend(root, &self.title, LEGEND_PX)?;
        let h = self.histogram();
        let ((x0, x1), (y0, y1)) = self.ranges(&h);
        let labels = (self.metric.as_str(), "fraction of the group's runs per bin");
        let mut chart = super::labelled_chart(&root, ((x0, x1), (y0, y1)), labels, 70)?;
        for g in 0..self.groups.len() {
            let colour = super::line_colour(g);
            let pts = Self::outline(&h, g);
            // Filled lightly when alone; outlines only when groups overlap.
            if self.groups.len() == 1 {
                chart
                    .draw_series([Polygon::new(pts.clone(), colour.mix(0.25).filled())])
                    .map_err(draw_err)?;
            }
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(draw_err)?;
            let swatch = super::Swatch::Line {
                colour,
                dashed: false,
                width: 3,
            };
            super::legend_row(&legend, g, &swatch, &self.label(g), 48)?;
        }
        if let Some(limit) = self.limit {
            let red = RGBColor(200, 0, 0).to_rgba();
            chart
                .draw_series(DashedLineSeries::new(
                    [(limit, y0), (limit, y1)],
                    10,
                    6,
                    red.stroke_width(2),
                ))
                .map_err(draw_err)?;
            let swatch = super::Swatch::Line {
                colour: red,
                dashed: true,
                width: 3,
            };
            let k = self.groups.len();
            super::legend_row(&legend, k, &swatch, &format!("limit {limit}"), 48)?;
        }
        Ok(Drawn::of(&chart))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plot() -> DistributionPlot {
        let a: Vec<f64> = (0..1000)
            .map(|i| 1.0 + 0.0001 * f64::from(i % 97))
            .collect();
        let b: Vec<f64> = (0..300)
            .map(|i| 1.02 + 0.0002 * f64::from(i % 31))
            .collect();
        DistributionPlot {
            title: "t".into(),
            metric: "m".into(),
            groups: vec![("a".into(), a), ("b".into(), b)],
            limit: Some(1.05),
        }
    }

    #[test]
    fn bins_hold_every_run_and_lie_on_the_chart() {
        let p = plot();
        let h = p.histogram();
        assert!((MIN_BINS..=MAX_BINS).contains(&(h.edges.len() - 1)));
        for f in &h.fractions {
            assert!(
                (f.iter().sum::<f64>() - 1.0).abs() < 1e-12,
                "every run in a bin"
            );
        }
        let ((x0, x1), (y0, y1)) = p.ranges(&h);
        assert!((x0..=x1).contains(&1.05), "the limit is on the chart");
        for g in 0..2 {
            let pts = DistributionPlot::outline(&h, g);
            assert!(
                pts.iter()
                    .all(|(x, y)| (x0..=x1).contains(x) && (y0..=y1).contains(y))
            );
        }
        assert!(
            p.label(0)
                .contains("P(> 1.05) = 0.000 [0.000, 0.004] of 1000"),
            "{}",
            p.label(0)
        );
    }

    #[test]
    fn one_value_still_has_bins() {
        let p = DistributionPlot {
            title: "t".into(),
            metric: "m".into(),
            groups: vec![("a".into(), vec![2.0; 10])],
            limit: None,
        };
        let h = p.histogram();
        assert_eq!(h.fractions[0].iter().sum::<f64>(), 1.0);
        assert!(h.edges[0] < 2.0 && *h.edges.last().unwrap() > 2.0);
    }
}
