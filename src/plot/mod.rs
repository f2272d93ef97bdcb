//! Figures with plotters, as PNG or SVG by the output file's extension: Kv time series (the
//! paper's Fig. 4), peak-Kv contour maps over two campaign axes (Figs. 5 and 6), spectra and
//! speed sweeps. Labels use an embedded DejaVu Sans (so plots work on any machine);
//! `GEARDYN_FONT=/path/to/font.ttf` overrides it.

pub mod bifurcation;
pub mod contour;
pub mod distribution;
pub mod series;
pub mod share;
pub mod spectrum;
pub mod ste;
pub mod sweep;

use crate::error::OutputError;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans, subset to Latin, Greek and math symbols (src/plot/fonts/LICENSE).
const EMBEDDED_FONT: &[u8] = include_bytes!("fonts/DejaVuSans-subset.ttf");

/// Register the label font with plotters once: GEARDYN_FONT if set, else the embedded one.
pub fn ensure_font() -> Result<(), OutputError> {
    static FONT: OnceLock<Result<(), FontError>> = OnceLock::new();
    FONT.get_or_init(|| {
        let bytes: &'static [u8] = match std::env::var("GEARDYN_FONT") {
            Ok(path) if !path.is_empty() => Box::leak(
                read_font(std::path::Path::new(&path))
                    .map_err(|e| FontError::Unreadable(path, e))?
                    .into_boxed_slice(),
            ),
            _ => EMBEDDED_FONT,
        };
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| FontError::NotTtf)
    })
    .clone()
    .map_err(|e| OutputError::Plot(e.to_string()))
}

/// A font file is a few megabytes (DejaVu Sans is 0.7 MB, a full CJK font about 20).
const MAX_FONT_BYTES: u64 = 64 << 20;

/// The font file's bytes: a regular file (a FIFO would block, /dev/zero never end) of at most
/// `MAX_FONT_BYTES`, read no further than that even if it grows meanwhile.
fn read_font(path: &std::path::Path) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_FONT_BYTES {
        return Err(format!(
            "{} bytes: a font may be at most {MAX_FONT_BYTES}",
            meta.len()
        ));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_FONT_BYTES).read_to_end(&mut bytes))
        .map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Why the label font cannot be used (kept for every later figure of the process).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
enum FontError {
    #[error("GEARDYN_FONT={0}: {1}")]
    Unreadable(String, String),
    #[error("GEARDYN_FONT: not a usable TTF font")]
    NotTtf,
}

/// A drawing error of plotters, as an output error.
pub fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> OutputError {
    OutputError::Plot(format!("drawing failed: {e}"))
}

/// A figure that can draw itself on any plotters backend, and says where its plot areas went.
pub trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Drawn, OutputError>
    where
        DB::ErrorType: 'static;
}

/// The pixel rectangle of a chart's plot area, where its data is drawn: columns `x.0..x.1`,
/// rows `y.0..y.1` of the canvas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelBox {
    pub x: (i32, i32),
    pub y: (i32, i32),
}

/// What a figure drew: the plot area of each of its charts (data only; colour bars and
/// legends are outside them). Tests check that no series colour lands outside them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drawn {
    pub plot_areas: Vec<PixelBox>,
}

impl Drawn {
    /// The figure of one chart.
    pub fn of<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
        chart: &ChartContext<'_, DB, CT>,
    ) -> Self {
        Self::default().and(chart)
    }

    /// This figure and one chart more.
    pub fn and<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
        mut self,
        chart: &ChartContext<'_, DB, CT>,
    ) -> Self {
        let (x, y) = chart.plotting_area().get_pixel_range();
        self.plot_areas.push(PixelBox {
            x: (x.start, x.end),
            y: (y.start, y.end),
        });
        self
    }
}

/// Draw `fig` into a PNG or SVG file of `size` pixels, chosen by the extension of `out`,
/// written under a temporary name and renamed when complete. Returns where its plot areas are.
pub fn render(out: &Path, size: (u32, u32), fig: &impl Figure) -> Result<Drawn, OutputError> {
    ensure_font()?;
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| OutputError::io(dir, "cannot create folder", e))?;
    }
    let tmp = crate::archive::atomic::AtomicPath::reserve(out);
    let located = |e: OutputError| e.of_figure(out);
    match ext.as_deref() {
        Some("png") => {
            // The bitmap backend picks its encoder from the file name: keep a .png ending.
            let tmp_png = tmp.tmp().with_extension("tmp.png");
            let result = (|| -> Result<Drawn, OutputError> {
                let root = BitMapBackend::new(&tmp_png, size).into_drawing_area();
                root.fill(&WHITE).map_err(draw_err)?;
                let drawn = fig.draw(&root)?;
                root.present().map_err(draw_err)?;
                Ok(drawn)
            })();
            let drawn = match result {
                Ok(d) => d,
                Err(e) => {
                    let _ = std::fs::remove_file(&tmp_png);
                    return Err(located(e));
                }
            };
            std::fs::rename(&tmp_png, tmp.tmp())
                .map_err(|e| OutputError::io(out, "cannot write", e))?;
            tmp.commit()?;
            Ok(drawn)
        }
        Some("svg") => {
            let drawn = {
                let root = SVGBackend::new(tmp.tmp(), size).into_drawing_area();
                root.fill(&WHITE).map_err(draw_err).map_err(located)?;
                let drawn = fig.draw(&root).map_err(located)?;
                root.present().map_err(draw_err).map_err(located)?;
                drawn
            };
            tmp.commit()?;
            Ok(drawn)
        }
        _ => Err(OutputError::new(
            out,
            "the file name must end in .png or .svg",
        )),
    }
}

/// A chart with f64 axes, as every figure here has.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A part of a figure's canvas.
pub type Area<DB> = DrawingArea<DB, Shift>;

/// The figure's title on top, and below it the plot area and a legend column `legend_px` wide
/// on the right (inside the plot a legend would hide data).
pub fn titled_with_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend_px: u32,
) -> Result<(Area<DB>, Area<DB>), OutputError>
where
    DB::ErrorType: 'static,
{
    let root = root.titled(title, ("sans-serif", 26)).map_err(draw_err)?;
    let (w, _) = root.dim_in_pixel();
    Ok(root.split_horizontally(w.saturating_sub(legend_px)))
}

/// A chart over `x` and `y` in the house style (margins, label areas, tick labels, axis names),
/// its grid and axes drawn; `y_label_px` is the room for the y tick labels.
pub fn labelled_chart<'a, DB: DrawingBackend + 'a>(
    area: &DrawingArea<DB, Shift>,
    (x, y): ((f64, f64), (f64, f64)),
    (x_label, y_label): (&str, &str),
    y_label_px: u32,
) -> Result<Chart<'a, DB>, OutputError>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(y_label_px)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|v| crate::scale::tick_label(*v))
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

/// A line in `color`, with its legend entry.
pub fn draw_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    color: RGBAColor,
    label: String,
    points: impl IntoIterator<Item = (f64, f64)>,
) -> Result<(), OutputError>
where
    DB::ErrorType: 'static,
{
    let points = pixel_distinct(points, |p| chart.backend_coord(p));
    chart
        .draw_series(segments(&points, color.stroke_width(2)))
        .map_err(draw_err)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
    Ok(())
}

/// A polyline wider than 1 px as its segments, each a path of two points. plotters draws a wide
/// polyline as one polygon whose corners are the miters of its joints, and the inner miter of
/// an acute joint (a sharp peak of Kv) lies far away, uncapped: the stroke then runs out of its
/// plot area, up through the title (plotters issue #549). A two-point path has no joint.
/// `points` must be [`pixel_distinct`]: a zero-length segment has no direction either.
pub fn segments(
    points: &[(f64, f64)],
    style: ShapeStyle,
) -> impl Iterator<Item = PathElement<(f64, f64)>> + '_ {
    points
        .windows(2)
        .map(move |w| PathElement::new(vec![w[0], w[1]], style))
}

/// The points of a polyline that each land on a pixel of their own: a point on the pixel of
/// the one before is dropped (plotters' wide-line polygon takes the direction of a
/// zero-length segment as NaN and casts it to pixel 0). Non-finite points are dropped too.
pub fn pixel_distinct<T: PartialEq>(
    points: impl IntoIterator<Item = (f64, f64)>,
    to_pixel: impl Fn(&(f64, f64)) -> T,
) -> Vec<(f64, f64)> {
    let mut kept: Vec<(f64, f64)> = Vec::new();
    let mut last: Option<T> = None;
    for p in points
        .into_iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
    {
        let px = to_pixel(&p);
        if last.as_ref() != Some(&px) {
            kept.push(p);
            last = Some(px);
        }
    }
    kept
}

fn rgba([r, g, b]: crate::palette::Rgb) -> RGBAColor {
    RGBColor(r, g, b).to_rgba()
}

/// The colour of line `i` of a figure whose lines are not meshes or gears.
pub fn line_colour(i: usize) -> RGBAColor {
    rgba(crate::palette::series(i))
}

/// The colour of a line of `owner`'s (its fixed mesh or gear colour), or of line `i`.
pub fn colour_of(owner: Option<crate::sample::Owner>, i: usize) -> RGBAColor {
    owner.map_or_else(|| line_colour(i), |o| rgba(crate::palette::owner(o)))
}

/// What a row of a legend column shows before its label.
pub enum Swatch {
    /// A line, solid or dashed (three dashes), `width` px wide.
    Line {
        colour: RGBAColor,
        dashed: bool,
        width: u32,
    },
    /// A dot, filled or a ring.
    Dot { colour: RGBAColor, ring: bool },
    /// A filled patch (a shaded band of the chart).
    Band(RGBAColor),
}

/// Row `k` of a legend column beside the plot (see [`titled_with_legend`]): the swatch from
/// x = 10 px to 8 px short of `text_x` (a dot 16 px short), the label at `text_x`, rows 26 px
/// apart from y = 40.
pub fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    k: usize,
    swatch: &Swatch,
    label: &str,
    text_x: i32,
) -> Result<(), OutputError>
where
    DB::ErrorType: 'static,
{
    let y = 40 + 26 * k as i32;
    let end = text_x - 8;
    match swatch {
        Swatch::Line {
            colour,
            dashed: false,
            width,
        } => area.draw(&PathElement::new(
            [(10, y), (end, y)],
            colour.stroke_width(*width),
        )),
        Swatch::Line {
            colour,
            dashed: true,
            width,
        } => (0..3).try_for_each(|seg| {
            let x0 = 10 + seg * (end - 10 + 4) / 3;
            let x1 = x0 + (end - 10 - 8) / 3;
            area.draw(&PathElement::new(
                [(x0, y), (x1, y)],
                colour.stroke_width(*width),
            ))
        }),
        Swatch::Dot { colour, ring } => {
            let style = if *ring {
                colour.stroke_width(2)
            } else {
                colour.filled()
            };
            area.draw(&Circle::new((end - 8, y), 5, style))
        }
        Swatch::Band(colour) => area.draw(&Rectangle::new(
            [(10, y - 7), (end, y + 7)],
            colour.filled(),
        )),
    }
    .map_err(draw_err)?;
    area.draw(&Text::new(
        label,
        (text_x, y - 8),
        ("sans-serif", 16).into_font(),
    ))
    .map_err(draw_err)?;
    Ok(())
}

/// Candidate spots of an in-chart legend, in order of preference.
pub const LEGEND_SPOTS: [SeriesLabelPosition; 8] = [
    SeriesLabelPosition::UpperRight,
    SeriesLabelPosition::MiddleRight,
    SeriesLabelPosition::LowerRight,
    SeriesLabelPosition::UpperLeft,
    SeriesLabelPosition::MiddleLeft,
    SeriesLabelPosition::LowerLeft,
    SeriesLabelPosition::UpperMiddle,
    SeriesLabelPosition::LowerMiddle,
];

/// Where an in-chart legend of `rows` entries whose longest label has `chars` characters sits
/// at `spot`: a generous estimate of plotters' series-label box (16 px text of about 9 px a
/// character, a 20 px swatch, 10 px from the plot area's edges).
pub fn legend_box<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    (rows, chars): (usize, usize),
    spot: &SeriesLabelPosition,
) -> PixelBox {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (w, h) = (40 + 9 * chars as i32, 10 + 22 * rows as i32);
    let margin = 10;
    let left = xr.start + margin;
    let right = xr.end - margin - w;
    let centre_x = (xr.start + xr.end - w) / 2;
    let top = yr.start + margin;
    let bottom = yr.end - margin - h;
    let centre_y = (yr.start + yr.end - h) / 2;
    use SeriesLabelPosition as P;
    let (x, y) = match spot {
        P::UpperLeft => (left, top),
        P::UpperMiddle => (centre_x, top),
        P::UpperRight => (right, top),
        P::MiddleLeft => (left, centre_y),
        P::MiddleMiddle => (centre_x, centre_y),
        P::MiddleRight => (right, centre_y),
        P::LowerLeft => (left, bottom),
        P::LowerMiddle => (centre_x, bottom),
        P::LowerRight | P::Coordinate(..) => (right, bottom),
    };
    PixelBox {
        x: (x, x + w),
        y: (y, y + h),
    }
}

/// The first of `spots` whose legend box ([`legend_box`]) covers the fewest points of `lines`
/// (data coordinates; each segment sampled at eight points, so a line crossing the box between
/// two data points counts too): the legend hides as little data as the chart allows.
pub fn legend_spot<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    size: (usize, usize),
    lines: &[&[(f64, f64)]],
    spots: &[SeriesLabelPosition],
) -> SeriesLabelPosition {
    const SAMPLES_PER_SEGMENT: usize = 8;
    let mut pixels = Vec::new();
    for line in lines {
        for w in line.windows(2) {
            for k in 0..SAMPLES_PER_SEGMENT {
                let f = k as f64 / SAMPLES_PER_SEGMENT as f64;
                let p = (
                    w[0].0 + f * (w[1].0 - w[0].0),
                    w[0].1 + f * (w[1].1 - w[0].1),
                );
                pixels.push(chart.backend_coord(&p));
            }
        }
        pixels.extend(line.last().map(|p| chart.backend_coord(p)));
    }
    let covered = |spot: &SeriesLabelPosition| {
        let b = legend_box(chart, size, spot);
        pixels
            .iter()
            .filter(|(x, y)| (b.x.0..=b.x.1).contains(x) && (b.y.0..=b.y.1).contains(y))
            .count()
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for spot in spots {
        let n = covered(spot);
        if n < best.0 {
            best = (n, spot.clone());
        }
    }
    best.1
}

/// The legend box, upper right.
pub fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
) -> Result<(), OutputError>
where
    DB::ErrorType: 'static,
{
    draw_legend_at(chart, SeriesLabelPosition::UpperRight)
}

/// The legend box at `position` (where it hides no data).
pub fn draw_legend_at<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), OutputError>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .position(position)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_on_the_pixel_before_is_dropped_and_non_finite_ones_too() {
        // One pixel per unit: 0.2 and 0.4 land on pixel 0 with 0.0.
        let px = |p: &(f64, f64)| (p.0.floor() as i32, p.1.floor() as i32);
        let pts = [
            (0.0, 0.0),
            (0.2, 0.4),
            (0.4, 0.1),
            (1.0, 0.0),
            (f64::NAN, 1.0),
            (1.5, 0.5),
            (2.0, f64::INFINITY),
            (0.0, 0.0),
        ];
        let kept = pixel_distinct(pts, px);
        assert_eq!(kept, vec![(0.0, 0.0), (1.0, 0.0), (0.0, 0.0)]);
        // Two points make one segment, no joint.
        let segs: Vec<_> = segments(&kept, BLACK.stroke_width(2)).collect();
        assert_eq!(segs.len(), 2);
    }
}
