//! Maps of a metric over two campaign axes (the paper's Figs. 5 and 6): a colour map of the
//! grid with labelled contour lines (marching squares from the `contour` crate) and a colour bar.

use super::{Figure, axis_label};
use anyhow::bail;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// A contour piece in data coordinates.
type Polyline = Vec<(f64, f64)>;

pub struct ContourPlot {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    pub z_name: String,
    /// Grid coordinates, ascending and uniformly spaced.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// z[j * nx + i] at (x[i], y[j]); NaN where a run failed.
    pub z: Vec<f64>,
    pub levels: Vec<f64>,
}

impl ContourPlot {
    /// Build the grid from scattered (x, y, z) rows of a campaign summary.
    pub fn from_points(
        title: String,
        names: [String; 3],
        pts: &[(f64, f64, f64)],
        n_levels: usize,
    ) -> anyhow::Result<Self> {
        let uniq = |k: usize| {
            let mut v: Vec<f64> = pts.iter().map(|p| if k == 0 { p.0 } else { p.1 }).collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(1.0));
            v
        };
        let (x, y) = (uniq(0), uniq(1));
        if x.len() < 2 || y.len() < 2 {
            bail!(
                "a contour map needs at least 2 distinct values on each axis ({} x {} given)",
                x.len(),
                y.len()
            );
        }
        let find = |v: &[f64], a: f64| {
            v.iter()
                .position(|b| (a - b).abs() <= 1e-12 * a.abs().max(1.0))
                .expect("value from the same set")
        };
        let mut z = vec![f64::NAN; x.len() * y.len()];
        for &(a, b, c) in pts {
            z[find(&y, b) * x.len() + find(&x, a)] = c;
        }
        let finite: Vec<f64> = z.iter().copied().filter(|v| v.is_finite()).collect();
        if finite.is_empty() {
            bail!("no finite values of {} to map", names[2]);
        }
        let (lo, hi) = finite
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let levels = nice_levels(lo, hi, n_levels);
        let [x_name, y_name, z_name] = names;
        Ok(Self {
            title,
            x_name,
            y_name,
            z_name,
            x,
            y,
            z,
            levels,
        })
    }

    fn range(&self) -> (f64, f64) {
        self.z
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    }

    /// Contour lines in data coordinates, per level.
    fn lines(&self) -> anyhow::Result<Vec<(f64, Vec<Polyline>)>> {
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
            .map_err(|e| anyhow::anyhow!("contouring failed: {e:?}"))?;
        // The crate puts value (i, j) at point (i + 0.5, j + 0.5) and closes every ring along
        // the grid border; map to data and drop the border runs, which are not contours.
        let (dx, dy) = (
            (self.x[nx - 1] - self.x[0]) / (nx - 1) as f64,
            (self.y[ny - 1] - self.y[0]) / (ny - 1) as f64,
        );
        let on_border = |c: &geo_types::Coord<f64>| {
            c.x <= 0.5 || c.x >= nx as f64 - 0.5 || c.y <= 0.5 || c.y >= ny as f64 - 0.5
        };
        let to_data = |c: &geo_types::Coord<f64>| {
            (self.x[0] + (c.x - 0.5) * dx, self.y[0] + (c.y - 0.5) * dy)
        };
        Ok(lines
            .into_iter()
            .map(|l| {
                let level = l.threshold();
                let mut parts: Vec<Vec<(f64, f64)>> = Vec::new();
                for ring in &l.geometry().0 {
                    let mut current: Vec<(f64, f64)> = Vec::new();
                    for w in ring.0.windows(2) {
                        if on_border(&w[0]) && on_border(&w[1]) {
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
                (level, parts)
            })
            .collect())
    }
}

/// About `n` round levels between lo and hi (steps of 1, 2 or 5 times a power of ten).
pub fn nice_levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = Vec::new();
    let mut l = (lo / step).ceil() * step;
    while l < hi {
        if l > lo {
            v.push((l / step).round() * step);
        }
        l += step;
    }
    v
}

impl Figure for ContourPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (w, _) = root.dim_in_pixel();
        let (main, bar) = root.split_horizontally(w.saturating_sub(130));
        let (nx, ny) = (self.x.len(), self.y.len());
        let (hx, hy) = ((self.x[1] - self.x[0]) / 2.0, (self.y[1] - self.y[0]) / 2.0);
        let (lo, hi) = self.range();
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (self.x[0] - hx)..(self.x[nx - 1] + hx),
                (self.y[0] - hy)..(self.y[ny - 1] + hy),
            )?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(axis_label(&self.x_name, ""))
            .y_desc(axis_label(&self.y_name, ""))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()?;
        let color = |v: f64| ViridisRGB::get_color_normalized(v, lo, hi.max(lo + 1e-12));
        chart.draw_series(
            (0..ny)
                .flat_map(|j| (0..nx).map(move |i| (i, j)))
                .map(|(i, j)| {
                    let v = self.z[j * nx + i];
                    let fill = if v.is_finite() {
                        color(v).filled()
                    } else {
                        RGBColor(200, 200, 200).filled()
                    };
                    Rectangle::new(
                        [
                            (self.x[i] - hx, self.y[j] - hy),
                            (self.x[i] + hx, self.y[j] + hy),
                        ],
                        fill,
                    )
                }),
        )?;
        for (level, parts) in self.lines()? {
            for p in &parts {
                chart.draw_series(std::iter::once(PathElement::new(
                    p.clone(),
                    WHITE.stroke_width(2),
                )))?;
            }
            // Label each level once, at the middle of its longest piece.
            if let Some(p) = parts.iter().max_by_key(|p| p.len()).filter(|p| p.len() > 2) {
                let (lx, ly) = p[p.len() / 2];
                chart.draw_series(std::iter::once(Text::new(
                    level_label(level),
                    (lx, ly),
                    ("sans-serif", 15).into_font().color(&WHITE),
                )))?;
            }
        }
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(66)
            .margin_right(10)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, lo..hi.max(lo + 1e-12))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(axis_label(&self.z_name, ""))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        let steps = 100;
        cb.draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], color(0.5 * (a + b)).filled())
        }))?;
        Ok(())
    }
}

/// A level as short text: 1.8, not 1.800.
fn level_label(level: f64) -> String {
    let s = format!("{level:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
