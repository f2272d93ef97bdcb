//! Maps of a metric over two campaign axes (the paper's Figs. 5 and 6): a colour map of the
//! grid with labelled contour lines (marching squares from the `contour` crate) and a colour bar.
//!
//! Grids are rectilinear, not necessarily uniform: each cell spans the midpoints to its
//! neighbours, and contour vertices, which the crate gives in grid-index space, are mapped
//! through each axis's own values (linearly between neighbouring values). A log-spaced axis is
//! drawn on a log scale (cell edges at geometric midpoints). [`ContourPlot::geometry`] is what
//! the figure draws, in data coordinates, and what the tests check.

use super::Figure;
use crate::error::OutputError;
use crate::scale::{
    COLOUR_BAR_BANDS, ColourScale, MAX_LEVELS, axis_label, finite_range, nice_levels, tick_label,
};
use plotters::coord::Shift;
use plotters::prelude::*;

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

/// Cell edges in plot coordinates: midpoints between neighbours, half a step beyond the ends.
pub fn cell_edges(values: &[f64], scale: Scale) -> Vec<f64> {
    let u: Vec<f64> = values.iter().map(|&v| scale.to_plot(v)).collect();
    let n = u.len();
    let mut e = Vec::with_capacity(n + 1);
    e.push(u[0] - 0.5 * (u[1] - u[0]));
    e.extend(u.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(u[n - 1] + 0.5 * (u[n - 1] - u[n - 2]));
    e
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
    /// Cell edges of each axis, in data coordinates.
    pub x_edges: Vec<f64>,
    pub y_edges: Vec<f64>,
    /// Per level, its contour pieces.
    pub lines: Vec<(f64, Vec<Polyline>)>,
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

    /// What the figure draws: cell edges and contour lines, in data coordinates.
    pub fn geometry(&self) -> Result<Geometry, OutputError> {
        let edges =
            |v: &[f64], s: Scale| cell_edges(v, s).into_iter().map(|u| s.to_data(u)).collect();
        Ok(Geometry {
            x_edges: edges(&self.x, self.x_scale),
            y_edges: edges(&self.y, self.y_scale),
            lines: self.lines()?,
        })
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
        let (nx, ny) = (self.x.len(), self.y.len());
        let (xs, ys) = (self.x_scale, self.y_scale);
        let (xe, ye) = (cell_edges(&self.x, xs), cell_edges(&self.y, ys));
        let (lo, hi) = self.range();
        let tick = |s: Scale| move |u: &f64| tick_label(s.to_data(*u));
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(xe[0]..xe[nx], ye[0]..ye[ny])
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
        chart
            .draw_series(
                (0..ny)
                    .flat_map(|j| (0..nx).map(move |i| (i, j)))
                    .map(|(i, j)| {
                        let v = self.z[j * nx + i];
                        let [r, g, b] = scale.rgb_or_missing(Some(v));
                        let fill = RGBColor(r, g, b).filled();
                        Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], fill)
                    }),
            )
            .map_err(e)?;
        let to_plot = |(x, y): (f64, f64)| (xs.to_plot(x), ys.to_plot(y));
        for (level, parts) in self.lines()? {
            for p in &parts {
                let pts: Vec<(f64, f64)> = p.iter().copied().map(to_plot).collect();
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        pts,
                        WHITE.stroke_width(2),
                    )))
                    .map_err(e)?;
            }
            // Label each level once, at the middle of its longest piece.
            if let Some(p) = parts.iter().max_by_key(|p| p.len()).filter(|p| p.len() > 2) {
                chart
                    .draw_series(std::iter::once(Text::new(
                        level_label(level),
                        to_plot(p[p.len() / 2]),
                        ("sans-serif", 15).into_font().color(&WHITE),
                    )))
                    .map_err(e)?;
            }
        }
        colour_bar(&bar, &self.z_name, scale)?;
        Ok(super::Drawn::of(&chart))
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
    fn edges_of_non_uniform_and_log_axes() {
        assert_eq!(
            cell_edges(&[0.0, 6.0, 9.0], Scale::Linear),
            vec![-3.0, 3.0, 7.5, 10.5]
        );
        let log = [1.0, 10.0, 100.0];
        assert_eq!(Scale::of(&log), Scale::Log);
        assert_eq!(Scale::of(&[0.0, 6.0, 9.0]), Scale::Linear);
        let e = cell_edges(&log, Scale::Log);
        assert!(
            (e[1] - 0.5).abs() < 1e-12,
            "geometric midpoint of 1 and 10 at 10^0.5: {e:?}"
        );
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
        assert_eq!(g.x_edges, vec![-3.0, 3.0, 7.5, 9.5, 12.0, 16.0]);
    }
}
