//! The dynamic factor over speed (`geardyn plot sweep`): up and down curves of a continuation
//! sweep, where each mesh frequency or its 2nd or 3rd harmonic meets a natural frequency, and
//! the stage-1 mesh frequency as a secondary axis.

use super::{Figure, draw_err, line_colour};
use crate::error::OutputError;
use crate::scale::{padded_range, tick_label};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One curve: its label, colour, direction (a down sweep is drawn dashed) and points.
pub use crate::query::sweep::SweepCurve as Curve;

fn is_down(c: &Curve) -> bool {
    c.direction == Some(crate::archive::manifest::Direction::Down)
}

/// A resonance: harmonic `harmonic` of stage `stage`'s mesh frequency equals mode `mode`'s
/// natural frequency at input speed `speed`.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    pub speed: f64,
    pub mode: usize,
    pub frequency_hz: f64,
    pub stage: u32,
    pub harmonic: u32,
}

impl Crossing {
    pub fn label(&self) -> String {
        format!(
            "mode {} ({:.0} Hz) = {}x stage {} mesh",
            self.mode, self.frequency_hz, self.harmonic, self.stage
        )
    }
}

/// The speeds in `range` at which harmonic h (1..=3) of a stage's mesh frequency (in Hz per
/// unit of x: `mesh_hz_per_x`, by stage) equals a natural frequency. `modes`: (index, Hz,
/// stages whose meshes hold the mode's strain energy).
pub fn crossings(
    modes: &[(usize, f64, Vec<u32>)],
    mesh_hz_per_x: &[(u32, f64)],
    range: (f64, f64),
) -> Vec<Crossing> {
    let mut out = Vec::new();
    for (mode, f, stages) in modes {
        for &(stage, per_x) in mesh_hz_per_x {
            if !stages.contains(&stage) || per_x.is_nan() || per_x <= 0.0 {
                continue;
            }
            for harmonic in 1..=3u32 {
                let speed = f / (harmonic as f64 * per_x);
                if speed >= range.0 && speed <= range.1 {
                    out.push(Crossing {
                        speed,
                        mode: *mode,
                        frequency_hz: *f,
                        stage,
                        harmonic,
                    });
                }
            }
        }
    }
    out.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    out
}

pub struct SweepPlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    pub crossings: Vec<Crossing>,
    /// Stage-1 mesh frequency per unit of x, for the secondary axis [Hz].
    pub mesh_hz_per_x: Option<f64>,
}

impl SweepPlot {
    /// The legend's entries: one per colour (a quantity and group), in curve order.
    fn legend_entries(&self) -> Vec<(String, usize)> {
        let mut entries: Vec<(String, usize)> = Vec::new();
        for c in &self.curves {
            if !entries.iter().any(|e| e.1 == c.colour) {
                entries.push((c.name.clone(), c.colour));
            }
        }
        entries
    }

    /// The legend column's width: [`LEGEND_PX`] at least, wider for the longest entry (as
    /// the label font measures it), at most half the figure.
    fn legend_px<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> u32 {
        let font = ("sans-serif", LEGEND_FONT_PX).into_font();
        let widest = self
            .legend_entries()
            .iter()
            .filter_map(|(name, _)| root.estimate_text_size(name, &font.clone().into()).ok())
            .map(|(w, _)| w + LEGEND_TEXT_X_PX as u32 + LEGEND_RIGHT_PX)
            .max()
            .unwrap_or(0);
        widest.max(LEGEND_PX).min(root.dim_in_pixel().0 / 2)
    }

    /// One entry per quantity (its colour), then what solid and dashed mean.
    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), OutputError>
    where
        DB::ErrorType: 'static,
    {
        // The legend rows' font is LEGEND_FONT_PX and their text starts at LEGEND_TEXT_X_PX:
        // what legend_px measures.
        let entries = self.legend_entries();
        let line = |colour, dashed, width| super::Swatch::Line {
            colour,
            dashed,
            width,
        };
        for (k, (name, colour)) in entries.iter().enumerate() {
            let swatch = line(line_colour(*colour), false, 3);
            super::legend_row(area, k, &swatch, name, LEGEND_TEXT_X_PX)?;
        }
        if !self.curves.iter().any(is_down) {
            return Ok(());
        }
        let k = entries.len() + 1;
        let black = BLACK.to_rgba();
        super::legend_row(area, k, &line(black, false, 2), "up", LEGEND_TEXT_X_PX)?;
        super::legend_row(area, k + 1, &line(black, true, 2), "down", LEGEND_TEXT_X_PX)?;
        Ok(())
    }

    /// The x range drawn: the data's, unpadded (a sweep's ends are its limits).
    pub fn x_range(&self) -> (f64, f64) {
        let (lo, hi) = self
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        if lo < hi {
            (lo, hi)
        } else {
            (lo - 1.0, lo + 1.0)
        }
    }
}

/// Label rows at the top of the plot, so neighbouring marks do not overlap.
const LABEL_ROWS: usize = 4;
/// Width of the legend column, at least.
const LEGEND_PX: u32 = 250;
/// The legend's text: its size, where it starts (after the line sample) and the room after it.
const LEGEND_FONT_PX: u32 = 16;
const LEGEND_TEXT_X_PX: i32 = 48;
const LEGEND_RIGHT_PX: u32 = 12;
/// Height of the secondary (mesh frequency) axis strip.
const TOP_AXIS_PX: u32 = 70;

/// The stage-1 mesh frequency axis: the same margins and left label area as the plot below,
/// so its ticks line up with the speeds.
fn top_axis<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    hz: (f64, f64),
) -> Result<(), OutputError>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .margin_left(16)
        .margin_right(16)
        .margin_top(4)
        .y_label_area_size(70)
        .top_x_label_area_size(60)
        .build_cartesian_2d(hz.0..hz.1, 0.0..1.0)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_y_axis()
        .x_desc("stage-1 mesh frequency [Hz]")
        .x_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

impl Figure for SweepPlot {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<super::Drawn, OutputError>
    where
        DB::ErrorType: 'static,
    {
        let (root, legend) = super::titled_with_legend(root, &self.title, self.legend_px(root))?;
        let x = self.x_range();
        self.draw_legend(&legend)?;
        // The secondary axis is its own strip above the plot, aligned with it (a secondary
        // coordinate system would repeat the primary labels on the top edge).
        let (top, root) = match self.mesh_hz_per_x {
            Some(per_x) => {
                let (top, rest) = root.split_vertically(TOP_AXIS_PX);
                top_axis(&top, (x.0 * per_x, x.1 * per_x))?;
                (Some(()), rest)
            }
            None => (None, root),
        };
        let _ = top;
        let y = padded_range(
            self.curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.1))
                .chain([1.0]),
        );
        // Room above the data for the resonance labels.
        let headroom = if self.crossings.is_empty() { 0.0 } else { 0.25 };
        let y = (y.0, y.1 + (y.1 - y.0) * headroom);
        let mut chart = super::labelled_chart(&root, (x, y), (&self.x_label, &self.y_label), 70)?;
        // Resonance marks: a dotted vertical line and a numbered label in rows at the top.
        let label_y = |row: usize| y.1 - (y.1 - y.0) * (0.03 + 0.05 * row as f64);
        for (k, c) in self.crossings.iter().enumerate() {
            let grey = RGBColor(110, 110, 110);
            chart
                .draw_series(DashedLineSeries::new(
                    [(c.speed, y.0), (c.speed, label_y(LABEL_ROWS))],
                    4,
                    4,
                    grey.stroke_width(1),
                ))
                .map_err(draw_err)?;
            chart
                .draw_series([Text::new(
                    format!("M{} {}x{}", c.mode, c.harmonic, c.stage),
                    (c.speed, label_y(k % LABEL_ROWS)),
                    ("sans-serif", 14).into_font().color(&grey),
                )])
                .map_err(draw_err)?;
        }
        for c in &self.curves {
            let style = line_colour(c.colour).stroke_width(2);
            let points =
                super::pixel_distinct(c.points.iter().copied(), |p| chart.backend_coord(p));
            if is_down(c) {
                chart.draw_series(DashedLineSeries::new(points, 8, 5, style))
            } else {
                chart.draw_series(super::segments(&points, style))
            }
            .map_err(draw_err)?;
        }
        Ok(super::Drawn::of(&chart))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_column_holds_its_longest_entry() {
        crate::plot::ensure_font().unwrap();
        let curve = |name: &str, colour| Curve {
            name: name.into(),
            colour,
            direction: None,
            points: vec![(0.0, 1.0), (1.0, 2.0)],
        };
        let long = "m1_peak_kv relief_length=0.75 and more words";
        let plot = SweepPlot {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            curves: vec![curve("short", 0), curve(long, 1)],
            crossings: vec![],
            mesh_hz_per_x: None,
        };
        let mut buf = vec![0u8; 1200 * 600 * 3];
        let root = BitMapBackend::with_buffer(&mut buf, (1200, 600)).into_drawing_area();
        let font: TextStyle = ("sans-serif", LEGEND_FONT_PX).into_font().into();
        let (text_w, _) = root.estimate_text_size(long, &font).unwrap();
        let px = plot.legend_px(&root);
        assert!(px > LEGEND_PX, "{px}");
        assert!(
            px >= text_w + LEGEND_TEXT_X_PX as u32,
            "{px} < {text_w} + the line sample"
        );
    }

    #[test]
    fn crossings_lie_where_a_harmonic_meets_a_mode() {
        // Stage 1 meshes at 0.5 Hz per rpm, stage 2 at 0.2: the 1000 Hz mode (stage 1) is met
        // by 1x at 2000 rpm and 2x at 1000 (3x at 666.7 is out of range); the 600 Hz mode
        // (stage 2) by 1x at 3000, 2x at 1500 and 3x at 1000. Stage 1 never meets mode 5.
        let modes = vec![(3, 1000.0, vec![1]), (5, 600.0, vec![2])];
        let c = crossings(&modes, &[(1, 0.5), (2, 0.2)], (900.0, 3500.0));
        let mut at: Vec<(i64, usize, u32)> = c
            .iter()
            .map(|c| ((c.speed * 1e6).round() as i64, c.mode, c.harmonic))
            .collect();
        at.sort();
        let k = 1_000_000;
        assert_eq!(
            at,
            vec![
                (1000 * k, 3, 2),
                (1000 * k, 5, 3),
                (1500 * k, 5, 2),
                (2000 * k, 3, 1),
                (3000 * k, 5, 1)
            ]
        );
        assert!(c.iter().all(|x| x.speed >= 900.0 && x.speed <= 3500.0));
        let m3 = c.iter().find(|x| x.mode == 3 && x.harmonic == 2).unwrap();
        assert!(m3.label().contains("mode 3 (1000 Hz) = 2x stage 1"));
    }
}
