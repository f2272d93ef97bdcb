//! Maps of a metric over two campaign axes (the paper's Figs. 5 and 6): a colour map of the
//! grid with labelled contour lines (marching squares from the `contour` crate) and a colour bar.
//!
//! Grids are rectilinear, not necessarily uniform. The axes stop at the outer grid values (no
//! cell reaches past the data, into a negative relief), and the fill is the interpolant the
//! contour lines are drawn from: each patch between four grid points is filled in sub-cells
//! coloured by the bilinear value at their centres, which is linear along the grid lines as
//! marching squares is, so the colours and the lines agree on a coarse grid too. Contour
//! vertices, which the crate gives in grid-index space, are mapped through each axis's own
//! values. A log-spaced axis is drawn on a log scale. The smallest value (the optimum of a
//! peak-Kv map) is marked with its value; level labels are placed where they collide with no
//! other label and not with the marker. [`ContourPlot::geometry`] is what the figure draws, in
//! data coordinates, and what the tests check.

use super::Figure;
use crate::error::OutputError;
use crate::scale::{
    COLOUR_BAR_BANDS, ColourScale, MAX_LEVELS, axis_label, finite_range, nice_levels, tick_label,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A contour piece in data coordinates.
pub type Polyline = Vec<(f64, f64)>;

/// Most grid points a map is drawn from.
pub const MAX_CELLS: usize = 1_000_000;
/// Two axis values closer than this (relative) are one grid value.
const SAME_VALUE: f64 = 1e-12;
/// An axis is log-spaced if its successive ratios agree to this (relative) and are not 1, and
/// its differences do not.
const LOG_SPACING: f64 = 1e-6;

/// How an axis maps data to the plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

impl Scale {
    /// Detect from the (sorted, distinct) grid values.
    pub fn of(values: &[f64]) -> Self {
        if values.len() < 3 || values[0] <= 0.0 {
            return Scale::Linear;
        }
        let uniform = |d: Vec<f64>| {
            d.windows(2)
                .all(|w| (w[1] - w[0]).abs() <= LOG_SPACING * w[0].abs())
        };
        let diffs: Vec<f64> = values.windows(2).map(|w| w[1] - w[0]).collect();
        let ratios: Vec<f64> = values.windows(2).map(|w| w[1] / w[0]).collect();
        if !uniform(diffs) && uniform(ratios) {
            Scale::Log
        } else {
            Scale::Linear
        }
    }

    pub fn to_plot(self, v: f64) -> f64 {
        match self {
            Scale::Linear => v,
            Scale::Log => v.log10(),
        }
    }

    pub fn to_data(self, u: f64) -> f64 {
        match self {
            Scale::Linear => u,
            Scale::Log => 10f64.powf(u),
        }
    }
}

/// The fill has about this many sub-cells along each axis (at least one per patch): fine
/// enough that the colour steps are below what the eye resolves against the lines.
pub const FILL_CELLS_PER_AXIS: usize = 200;

/// One sub-cell of the fill, in data coordinates, with the value it is coloured by (None
/// where a corner of its patch has no value: a failed run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FillCell {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub value: Option<f64>,
}

/// The sub-cell edges of the patch between `a` and `b`, `n` of them, evenly in plot
/// coordinates, returned in data coordinates.
fn sub_edges(a: f64, b: f64, n: usize, scale: Scale) -> Vec<f64> {
    let (ua, ub) = (scale.to_plot(a), scale.to_plot(b));
    (0..=n)
        .map(|k| match k {
            0 => a,
            k if k == n => b,
            k => scale.to_data(ua + (ub - ua) * k as f64 / n as f64),
        })
        .collect()
}

/// A fractional grid index mapped through the axis values (linear between neighbours).
pub fn index_to_data(values: &[f64], f: f64) -> f64 {
    let last = values.len() - 1;
    let f = f.clamp(0.0, last as f64);
    let i = (f.floor() as usize).min(last.saturating_sub(1));
    let frac = f - i as f64;
    values[i] + frac * (values[(i + 1).min(last)] - values[i])
}

/// What the map draws, in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// The axes' extent: the outer grid values.
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// The fill, sub-cell by sub-cell.
    pub fill: Vec<FillCell>,
    /// Per level, its contour pieces.
    pub lines: Vec<(f64, Vec<Polyline>)>,
    /// The smallest value and where it is: (x, y, z).
    pub optimum: Option<(f64, f64, f64)>,
}

pub struct ContourPlot {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    pub z_name: String,
    /// Grid coordinates, ascending.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub x_scale: Scale,
    pub y_scale: Scale,
    /// z[j * nx + i] at (x[i], y[j]); NaN where a run failed.
    pub z: Vec<f64>,
    pub levels: Vec<f64>,
}

fn input_error(message: String) -> OutputError {
    OutputError::Plot(message)
}

impl ContourPlot {
    /// Build the grid from scattered (x, y, z) rows of a campaign summary.
    pub fn from_points(
        title: String,
        names: [String; 3],
        pts: &[(f64, f64, f64)],
        n_levels: usize,
    ) -> Result<Self, OutputError> {
        if n_levels == 0 || n_levels > MAX_LEVELS {
            return Err(input_error(format!(
                "--levels must be in 1..={MAX_LEVELS}, got {n_levels}"
            )));
        }
        let uniq = |k: usize| {
            let mut v: Vec<f64> = pts
                .iter()
                .map(|p| if k == 0 { p.0 } else { p.1 })
                .filter(|v| v.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() <= SAME_VALUE * a.abs().max(1.0));
            v
        };
        let (x, y) = (uniq(0), uniq(1));
        if x.len() < 2 || y.len() < 2 {
            return Err(input_error(format!(
                "a contour map needs at least 2 distinct values on each axis ({} x {} given)",
                x.len(),
                y.len()
            )));
        }
        if x.len().saturating_mul(y.len()) > MAX_CELLS {
            return Err(input_error(format!(
                "a {} x {} grid exceeds the {MAX_CELLS} cells a map is drawn from",
                x.len(),
                y.len()
            )));
        }
        let find = |v: &[f64], a: f64| {
            v.iter()
                .position(|b| (a - b).abs() <= SAME_VALUE * a.abs().max(1.0))
        };
        let mut z = vec![f64::NAN; x.len() * y.len()];
        for &(a, b, c) in pts {
            if let (Some(i), Some(j)) = (find(&x, a), find(&y, b)) {
                z[j * x.len() + i] = c;
            }
        }
        let (lo, hi) = finite_range(z.iter().copied())
            .ok_or_else(|| input_error(format!("no finite values of {} to map", names[2])))?;
        let levels = nice_levels(lo, hi, n_levels);
        let [x_name, y_name, z_name] = names;
        Ok(Self {
            title,
            x_name,
            y_name,
            z_name,
            x_scale: Scale::of(&x),
            y_scale: Scale::of(&y),
            x,
            y,
            z,
            levels,
        })
    }

    fn range(&self) -> (f64, f64) {
        finite_range(self.z.iter().copied()).unwrap_or((0.0, 1.0))
    }

    /// What the figure draws: the extent, the fill, the contour lines and the optimum, in
    /// data coordinates.
    pub fn geometry(&self) -> Result<Geometry, OutputError> {
        let (nx, ny) = (self.x.len(), self.y.len());
        Ok(Geometry {
            x_range: (self.x[0], self.x[nx - 1]),
            y_range: (self.y[0], self.y[ny - 1]),
            fill: self.fill(),
            lines: self.lines()?,
            optimum: self.optimum(),
        })
    }

    /// The bilinear value at (x, y) inside the grid (None outside it, or where a corner of its
    /// patch has no value). Along a grid line it is linear between the two grid values, as
    /// the contour vertices are.
    pub fn value_at(&self, x: f64, y: f64) -> Option<f64> {
        let patch = |v: &[f64], a: f64| -> Option<(usize, f64)> {
            if !(a >= v[0] && a <= v[v.len() - 1]) {
                return None;
            }
            let i = v.partition_point(|b| *b <= a).clamp(1, v.len() - 1) - 1;
            Some((i, (a - v[i]) / (v[i + 1] - v[i])))
        };
        let ((i, s), (j, t)) = (patch(&self.x, x)?, patch(&self.y, y)?);
        let nx = self.x.len();
        let z = |i: usize, j: usize| Some(self.z[j * nx + i]).filter(|v| v.is_finite());
        let (z00, z10, z01, z11) = (z(i, j)?, z(i + 1, j)?, z(i, j + 1)?, z(i + 1, j + 1)?);
        Some((1.0 - t) * ((1.0 - s) * z00 + s * z10) + t * ((1.0 - s) * z01 + s * z11))
    }

    /// The fill: every patch in sub-cells, [`FILL_CELLS_PER_AXIS`] in all along an axis.
    fn fill(&self) -> Vec<FillCell> {
        let per_patch = |n: usize| FILL_CELLS_PER_AXIS.div_ceil(n - 1).max(1);
        let edges = |v: &[f64], s: Scale| -> Vec<f64> {
            let k = per_patch(v.len());
            let mut e = vec![v[0]];
            for w in v.windows(2) {
                e.extend(sub_edges(w[0], w[1], k, s).into_iter().skip(1));
            }
            e
        };
        let (xe, ye) = (edges(&self.x, self.x_scale), edges(&self.y, self.y_scale));
        let mid = |s: Scale, a: f64, b: f64| s.to_data(0.5 * (s.to_plot(a) + s.to_plot(b)));
        let mut cells = Vec::with_capacity((xe.len() - 1) * (ye.len() - 1));
        for y in ye.windows(2) {
            for x in xe.windows(2) {
                let value =
                    self.value_at(mid(self.x_scale, x[0], x[1]), mid(self.y_scale, y[0], y[1]));
                cells.push(FillCell {
                    x: (x[0], x[1]),
                    y: (y[0], y[1]),
                    value,
                });
            }
        }
        cells
    }

    /// The smallest finite value and its grid point (the first, in grid order, of equals).
    pub fn optimum(&self) -> Option<(f64, f64, f64)> {
        let nx = self.x.len();
        self.z
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, v)| (self.x[k % nx], self.y[k / nx], *v))
    }

    /// Contour lines in data coordinates, per level.
    fn lines(&self) -> Result<Vec<(f64, Vec<Polyline>)>, OutputError> {
        let (nx, ny) = (self.x.len(), self.y.len());
        let (lo, _) = self.range();
        // Failed runs sit below every level, so lines close around them.
        let values: Vec<f64> = self
            .z
            .iter()
            .map(|v| if v.is_finite() { *v } else { lo - 1.0 })
            .collect();
        let builder = contour::ContourBuilder::new(nx, ny, true);
        let lines = builder
            .lines(&values, &self.levels)
            .map_err(|e| input_error(format!("contouring failed: {e:?}")))?;
        // The crate puts value (i, j) at point (i + 0.5, j + 0.5) and closes every ring along
        // the grid border; map through the axis values and drop the border runs, which are
        // not contours. A border run lies along one side; a contour piece that cuts a corner
        // cell joins two different sides and stays.
        let (x_hi, y_hi) = (nx as f64 - 0.5, ny as f64 - 0.5);
        let along_border = |a: &geo_types::Coord<f64>, b: &geo_types::Coord<f64>| {
            (a.x <= 0.5 && b.x <= 0.5)
                || (a.x >= x_hi && b.x >= x_hi)
                || (a.y <= 0.5 && b.y <= 0.5)
                || (a.y >= y_hi && b.y >= y_hi)
        };
        let to_data = |c: &geo_types::Coord<f64>| {
            (
                index_to_data(&self.x, c.x - 0.5),
                index_to_data(&self.y, c.y - 0.5),
            )
        };
        Ok(lines
            .into_iter()
            .map(|l| {
                let mut parts: Vec<Polyline> = Vec::new();
                for ring in &l.geometry().0 {
                    let mut current: Polyline = Vec::new();
                    for w in ring.0.windows(2) {
                        if along_border(&w[0], &w[1]) {
                            if current.len() > 1 {
                                parts.push(std::mem::take(&mut current));
                            }
                            current.clear();
                            continue;
                        }
                        if current.is_empty() {
                            current.push(to_data(&w[0]));
                        }
                        current.push(to_data(&w[1]));
                    }
                    if current.len() > 1 {
                        parts.push(current);
                    }
                }
                (l.threshold(), parts)
            })
            .collect())
    }
}

impl Figure for ContourPlot {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<super::Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let e = super::draw_err;
        let (w, _) = root.dim_in_pixel();
        let (main, bar) = root.split_horizontally(w.saturating_sub(130));
        let (xs, ys) = (self.x_scale, self.y_scale);
        let g = self.geometry()?;
        let (lo, hi) = self.range();
        let tick = |s: Scale| move |u: &f64| tick_label(s.to_data(*u));
        let (x0, x1) = (xs.to_plot(g.x_range.0), xs.to_plot(g.x_range.1));
        let (y0, y1) = (ys.to_plot(g.y_range.0), ys.to_plot(g.y_range.1));
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(axis_label(&self.x_name, "") + if xs == Scale::Log { " (log)" } else { "" })
            .y_desc(axis_label(&self.y_name, "") + if ys == Scale::Log { " (log)" } else { "" })
            .x_label_formatter(&tick(xs))
            .y_label_formatter(&tick(ys))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(e)?;
        let scale = ColourScale { lo, hi };
        let to_plot = |(x, y): (f64, f64)| (xs.to_plot(x), ys.to_plot(y));
        chart
            .draw_series(g.fill.iter().map(|c| {
                let [r, gr, b] = scale.rgb_or_missing(c.value);
                let corners = [to_plot((c.x.0, c.y.0)), to_plot((c.x.1, c.y.1))];
                Rectangle::new(corners, RGBColor(r, gr, b).filled())
            }))
            .map_err(e)?;
        for (_, parts) in &g.lines {
            for p in parts {
                let pts: Vec<(f64, f64)> = p.iter().copied().map(to_plot).collect();
                let pts = super::pixel_distinct(pts, |q| chart.backend_coord(q));
                chart
                    .draw_series(super::segments(&pts, WHITE.stroke_width(2)))
                    .map_err(e)?;
            }
        }
        let mut taken = Vec::new();
        if let Some(opt) = g.optimum {
            taken.push(self.draw_optimum(&mut chart, &main, opt)?);
        }
        self.draw_level_labels(&mut chart, &main, &g.lines, &mut taken)?;
        colour_bar(&bar, &self.z_name, scale)?;
        Ok(super::Drawn::of(&chart))
    }
}

/// A box in pixels: (left, top, right, bottom).
pub type PixelRect = (i32, i32, i32, i32);

/// Whether two pixel boxes overlap.
fn overlaps(a: PixelRect, b: PixelRect) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Room kept between a label and what is around it [px].
const LABEL_GAP_PX: i32 = 3;
/// Where along a contour piece (as a share of its points) a label is tried, in order.
const LABEL_AT: [f64; 5] = [0.5, 0.3, 0.7, 0.15, 0.85];
/// The optimum marker's radius [px].
const OPTIMUM_PX: i32 = 6;

/// One label per level, at the first of its candidate points (pixels, in order of
/// preference) where its box (`size` of the level, centred there, grown by
/// [`LABEL_GAP_PX`]) lies inside `area` and overlaps no box in `taken`; its box then joins
/// `taken`. A level with no free place gets no label.
pub fn place_labels(
    candidates: &[(usize, Vec<(i32, i32)>)],
    size: impl Fn(usize) -> (i32, i32),
    taken: &mut Vec<PixelRect>,
    area: PixelRect,
) -> Vec<(usize, (i32, i32))> {
    let mut placed = Vec::new();
    for (level, points) in candidates {
        let (w, h) = size(*level);
        let boxed = |(x, y): (i32, i32)| {
            let g = LABEL_GAP_PX;
            (x - w / 2 - g, y - h / 2 - g, x + w / 2 + g, y + h / 2 + g)
        };
        let free = points.iter().copied().find(|&p| {
            let b = boxed(p);
            b.0 >= area.0
                && b.1 >= area.1
                && b.2 <= area.2
                && b.3 <= area.3
                && !taken.iter().any(|t| overlaps(*t, b))
        });
        if let Some(p) = free {
            taken.push(boxed(p));
            placed.push((*level, p));
        }
    }
    placed
}

impl ContourPlot {
    /// Mark the optimum with its value beside it (on the side with room); returns the box the
    /// marker and its text take.
    fn draw_optimum<DB: DrawingBackend>(
        &self,
        chart: &mut super::Chart<'_, DB>,
        area: &DrawingArea<DB, Shift>,
        (x, y, z): (f64, f64, f64),
    ) -> Result<PixelRect, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let e = super::draw_err;
        let at = (self.x_scale.to_plot(x), self.y_scale.to_plot(y));
        let text = format!(
            "min {} at {}, {}",
            crate::scale::significant(z, 4),
            tick_label(x),
            tick_label(y)
        );
        let font: TextStyle = ("sans-serif", 15).into_font().color(&BLACK);
        let (w, h) = area.estimate_text_size(&text, &font).unwrap_or((120, 15));
        let (w, h) = (w as i32, h as i32);
        let (px, py) = chart.backend_coord(&at);
        let (ax0, _) = chart.plotting_area().get_pixel_range();
        let right = px + OPTIMUM_PX + 4 + w + 6 <= ax0.end;
        let tx = if right {
            px + OPTIMUM_PX + 4
        } else {
            px - OPTIMUM_PX - 4 - w
        };
        let ty = (py - h / 2).max(chart.plotting_area().get_pixel_range().1.start + 2);
        let marker = EmptyElement::at(at)
            + Circle::new((0, 0), OPTIMUM_PX, BLACK.filled())
            + Circle::new((0, 0), OPTIMUM_PX, WHITE.stroke_width(2));
        chart.draw_series(std::iter::once(marker)).map_err(e)?;
        let back = Rectangle::new([(tx - 3, ty - 2), (tx + w + 3, ty + h + 2)], WHITE.filled());
        // Pixel coordinates: `area` is the chart's canvas, whose origin is the backend's.
        area.draw(&back).map_err(e)?;
        area.draw(&Text::new(text, (tx, ty), font)).map_err(e)?;
        let g = LABEL_GAP_PX;
        Ok((
            tx.min(px - OPTIMUM_PX) - g,
            ty.min(py - OPTIMUM_PX) - g,
            (tx + w).max(px + OPTIMUM_PX) + g,
            (ty + h).max(py + OPTIMUM_PX) + g,
        ))
    }

    /// Each level's label on its line where it collides with no other ([`place_labels`]).
    fn draw_level_labels<DB: DrawingBackend>(
        &self,
        chart: &mut super::Chart<'_, DB>,
        area: &DrawingArea<DB, Shift>,
        lines: &[(f64, Vec<Polyline>)],
        taken: &mut Vec<PixelRect>,
    ) -> Result<(), OutputError>
    where
        DB::ErrorType: 'static,
    {
        let to_px = |&(x, y): &(f64, f64)| {
            chart.backend_coord(&(self.x_scale.to_plot(x), self.y_scale.to_plot(y)))
        };
        let candidates: Vec<(usize, Vec<(i32, i32)>)> = lines
            .iter()
            .enumerate()
            .map(|(k, (_, parts))| {
                let mut by_length: Vec<&Polyline> = parts.iter().filter(|p| p.len() > 2).collect();
                by_length.sort_by_key(|p| std::cmp::Reverse(p.len()));
                let points = by_length
                    .iter()
                    .flat_map(|p| {
                        LABEL_AT
                            .iter()
                            .map(|f| to_px(&p[((p.len() - 1) as f64 * f).round() as usize]))
                    })
                    .collect();
                (k, points)
            })
            .collect();
        // Dark text on a pale box: readable on every colour of the map and over its line.
        let font: TextStyle = ("sans-serif", 15).into_font().color(&BLACK);
        let texts: Vec<String> = lines.iter().map(|(l, _)| level_label(*l)).collect();
        let size = |k: usize| {
            let (w, h) = area
                .estimate_text_size(&texts[k], &font)
                .unwrap_or((30, 15));
            (w as i32, h as i32)
        };
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let plot_box = (xr.start, yr.start, xr.end, yr.end);
        let centred = font.pos(Pos::new(HPos::Center, VPos::Center));
        for (k, at) in place_labels(&candidates, size, taken, plot_box) {
            let (w, h) = size(k);
            let back = Rectangle::new(
                [
                    (at.0 - w / 2 - 2, at.1 - h / 2 - 1),
                    (at.0 + w / 2 + 2, at.1 + h / 2 + 1),
                ],
                WHITE.filled(),
            );
            area.draw(&back).map_err(super::draw_err)?;
            area.draw(&Text::new(texts[k].clone(), at, centred.clone()))
                .map_err(super::draw_err)?;
        }
        Ok(())
    }
}

fn colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    name: &str,
    scale: ColourScale,
) -> Result<(), OutputError>
where
    DB::ErrorType: 'static,
{
    let e = super::draw_err;
    let mut cb = ChartBuilder::on(bar)
        .margin_top(60)
        .margin_bottom(66)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi.max(scale.lo + 1e-12))
        .map_err(e)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(axis_label(name, ""))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    let bands = scale.bands(COLOUR_BAR_BANDS);
    cb.draw_series(bands.into_iter().map(|(a, b, [r, g, bl])| {
        Rectangle::new([(0.0, a), (1.0, b)], RGBColor(r, g, bl).filled())
    }))
    .map_err(e)?;
    Ok(())
}

/// A level as short text: 1.8, not 1.800.
fn level_label(level: f64) -> String {
    let s = format!("{level:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_cells_of_linear_and_log_patches() {
        assert_eq!(
            sub_edges(6.0, 9.0, 3, Scale::Linear),
            vec![6.0, 7.0, 8.0, 9.0]
        );
        let log = [1.0, 10.0, 100.0];
        assert_eq!(Scale::of(&log), Scale::Log);
        assert_eq!(Scale::of(&[0.0, 6.0, 9.0]), Scale::Linear);
        let e = sub_edges(1.0, 10.0, 2, Scale::Log);
        assert_eq!((e[0], e[2]), (1.0, 10.0), "the patch's own ends, exactly");
        assert!(
            (e[1] - 10f64.sqrt()).abs() < 1e-12,
            "geometric midpoint of 1 and 10 at 10^0.5: {e:?}"
        );
    }

    #[test]
    fn labels_take_the_first_free_place_and_never_collide() {
        let area = (0, 0, 400, 300);
        // The first level's preferred place is taken by the optimum marker.
        let mut taken = vec![(90, 90, 110, 110)];
        let candidates = vec![
            (0, vec![(100, 100), (200, 100)]),
            (1, vec![(200, 104), (300, 200)]),
            (2, vec![(395, 150)]), // would stick out of the plot
        ];
        let placed = place_labels(&candidates, |_| (30, 14), &mut taken, area);
        assert_eq!(placed, vec![(0, (200, 100)), (1, (300, 200))]);
        for (i, a) in taken.iter().enumerate() {
            for b in &taken[i + 1..] {
                assert!(!overlaps(*a, *b), "{a:?} and {b:?}");
            }
        }
    }

    #[test]
    fn the_fill_is_the_lines_interpolant_and_stops_at_the_data() {
        // A coarse 3 x 3 grid with a saddle: nearest-value cells would disagree with the lines
        // by half a cell; the bilinear fill equals each line's level on it.
        let (xs, ys) = ([0.0, 6.0, 9.0], [0.0, 5.0, 10.0]);
        let z = |x: f64, y: f64| (x - 4.0) * (y - 6.0) + 0.1 * x;
        let plot = map(&xs, &ys, z, 6);
        let g = plot.geometry().unwrap();
        assert_eq!((g.x_range, g.y_range), ((0.0, 9.0), (0.0, 10.0)));
        assert!(
            g.fill
                .iter()
                .all(|c| c.x.0 >= 0.0 && c.x.1 <= 9.0 && c.y.0 >= 0.0)
        );
        for (level, parts) in &g.lines {
            for &(x, y) in parts.iter().flatten() {
                let v = plot.value_at(x, y).unwrap();
                assert!((v - level).abs() < ON_LEVEL, "fill {v} on the {level} line");
            }
        }
        // Every sub-cell is coloured by the interpolant at its centre.
        let c = g.fill[g.fill.len() / 2];
        let centre = (0.5 * (c.x.0 + c.x.1), 0.5 * (c.y.0 + c.y.1));
        assert_eq!(c.value, plot.value_at(centre.0, centre.1));
        let (ox, oy, oz) = g.optimum.unwrap();
        let min = plot.z.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(oz, min);
        assert_eq!(z(ox, oy), min);
    }

    #[test]
    fn index_mapping_goes_through_the_values() {
        let v = [0.0, 6.0, 9.0];
        assert_eq!(index_to_data(&v, 0.5), 3.0);
        assert_eq!(index_to_data(&v, 1.5), 7.5);
        assert_eq!(index_to_data(&v, 2.0), 9.0);
    }

    /// The map of `z(x, y)` over the grid `xs` x `ys`, with about `n` levels.
    fn map(xs: &[f64], ys: &[f64], z: impl Fn(f64, f64) -> f64, n: usize) -> ContourPlot {
        let pts: Vec<(f64, f64, f64)> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
            .map(|(x, y)| (x, y, z(x, y)))
            .collect();
        ContourPlot::from_points("t".into(), ["x".into(), "y".into(), "z".into()], &pts, n).unwrap()
    }

    /// Every vertex of every contour line satisfies z(x, y) = level to `tol` (relative to the
    /// level); and every level that the data spans has a line.
    fn assert_on_level(plot: &ContourPlot, z: impl Fn(f64, f64) -> f64, tol: f64) {
        let g = plot.geometry().unwrap();
        assert_eq!(g.lines.len(), plot.levels.len());
        for (level, parts) in &g.lines {
            assert!(!parts.is_empty(), "level {level} has no line");
            for &(x, y) in parts.iter().flatten() {
                let err = (z(x, y) - level).abs() / level.abs().max(1.0);
                assert!(
                    err < tol,
                    "level {level}: vertex ({x}, {y}) has z = {}",
                    z(x, y)
                );
            }
        }
    }

    // Marching squares interpolates linearly along cell edges; z = x and z = x y are linear
    // along every grid line, so every vertex lies exactly on its level (1e-9: round-off).
    const ON_LEVEL: f64 = 1e-9;

    #[test]
    fn lines_lie_on_their_level_for_uniform_non_uniform_and_log_axes() {
        let uniform = [0.0, 1.0, 2.0, 3.0, 4.0];
        let non_uniform = [0.0, 6.0, 9.0, 10.0, 14.0];
        let log = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
        let ys = [1.0, 3.0, 4.0, 7.0];
        for xs in [&uniform[..], &non_uniform, &log] {
            let zx = |x: f64, _: f64| x;
            assert_on_level(&map(xs, &ys, zx, 6), zx, ON_LEVEL);
            let zxy = |x: f64, y: f64| x * y;
            assert_on_level(&map(xs, &ys, zxy, 6), zxy, ON_LEVEL);
        }
        assert_eq!(map(&log, &ys, |x, _| x, 5).x_scale, Scale::Log);
        // z = x: a level's line is the vertical x = level, in data coordinates.
        let g = map(&non_uniform, &ys, |x, _| x, 6).geometry().unwrap();
        let (level, parts) = &g.lines[0];
        assert!(
            parts
                .iter()
                .flatten()
                .all(|p| (p.0 - level).abs() < ON_LEVEL)
        );
        assert_eq!(g.x_range, (0.0, 14.0));
    }
}
