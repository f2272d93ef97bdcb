//! Drawing the campaign overview into a Rerun recording: curves and coloured maps drawn as 2D
//! primitives (lines, an image, labelled points) on a canvas of their own, with axes, ticks,
//! a colour bar and the optimum marked, so a user sees where the optimum is without reading a
//! number. The figures' content is decided by `campaign::overview`.

use super::blueprint::{Node, send};
use super::live::Live;
use super::stream::open_stream;
use crate::archive::atomic::AtomicPath;
use crate::error::OutputError;
use crate::scale::{
    COLOUR_BAR_BANDS, ColourScale, axis_label, nice_levels, padded_range, tick_label,
};
use rerun::RecordingStream;
use std::path::Path;

/// Plot area of every figure, in canvas units (the 2D view scales it to fit).
const WIDTH: f32 = 800.0;
/// Legend entries: right of the plot area, one row each, from the top.
const LEGEND_GAP: f32 = 120.0;
const LEGEND_ROW: f32 = 44.0;
const HEIGHT: f32 = 500.0;
/// Room for tick labels and axis names around the plot area.
const LEFT: f32 = 110.0;
const TOP: f32 = 40.0;
/// Most tick labels on a categorical (map) axis.
const MAX_TICKS: usize = 11;
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

/// How a series' points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Joined by a line, each point a dot on it.
    Lines,
    /// Dots only (section points).
    Points,
    /// A line only (a trajectory of many samples).
    Line,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub at: (f64, f64),
    pub label: String,
}

/// Curves over one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    pub series: Vec<Series>,
    pub marker: Option<Marker>,
}

/// Values on a rectilinear grid: z[j * x.len() + i] at (x[i], y[j]).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<Option<f64>>,
}

/// A coloured map over two axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    pub z_name: String,
    pub grid: Grid,
    pub marker: Option<Marker>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Figure {
    Curve(Curve),
    /// A bifurcation diagram (every section point of every run), shown in a tab group of its
    /// own.
    Sections(Curve),
    Map(Map),
    /// Nothing to draw (no numeric axis): the table says it all.
    Empty(String),
}

impl Figure {
    fn title(&self) -> String {
        match self {
            Figure::Curve(c) | Figure::Sections(c) => c.title.clone(),
            Figure::Map(m) => m.title.clone(),
            Figure::Empty(n) => format!("{n} (no numeric axis)"),
        }
    }
}

/// Canvas position of a value on an axis spanning [lo, hi] over `len` units.
fn scale(v: f64, (lo, hi): (f64, f64), len: f32) -> f32 {
    let span = hi - lo;
    if span > 0.0 {
        ((v - lo) / span) as f32 * len
    } else {
        0.5 * len
    }
}

/// Text and tick labels: dark grey, readable on the light and the dark viewer theme.
const LABEL_GREY: [u8; 3] = [40, 40, 40];

/// A dark text label at a canvas point.
fn label(
    rec: &RecordingStream,
    path: &str,
    at: [f32; 2],
    text: &str,
) -> rerun::RecordingStreamResult<()> {
    let [r, g, b] = LABEL_GREY;
    labelled_point(rec, path, at, text, 0.5, rerun::Color::from_rgb(r, g, b))
}

/// Dark text labels (tick labels) at canvas points, as one entity.
fn labels(
    rec: &RecordingStream,
    path: &str,
    points: &[([f32; 2], String)],
) -> rerun::RecordingStreamResult<()> {
    rec.log_static(
        path,
        &rerun::Points2D::new(points.iter().map(|p| p.0))
            .with_radii([0.5])
            .with_colors([rerun::Color::from_rgb(
                LABEL_GREY[0],
                LABEL_GREY[1],
                LABEL_GREY[2],
            )])
            .with_labels(points.iter().map(|p| p.1.clone()))
            .with_show_labels(true),
    )
}

fn labelled_point(
    rec: &RecordingStream,
    path: &str,
    at: [f32; 2],
    text: &str,
    radius: f32,
    colour: rerun::Color,
) -> rerun::RecordingStreamResult<()> {
    rec.log_static(
        path,
        &rerun::Points2D::new([at])
            .with_radii([radius])
            .with_colors([colour])
            .with_labels([text.to_string()])
            .with_show_labels(true),
    )
}

/// A point (x, y) of a plot as canvas coordinates (y up on the plot, down on the canvas).
fn canvas(x: f32, y: f32) -> [f32; 2] {
    [LEFT + x, TOP + HEIGHT - y]
}

/// Frame, ticks and their labels, axis names.
fn axes(
    rec: &RecordingStream,
    base: &str,
    x_ticks: &[(f32, String)],
    y_ticks: &[(f32, String)],
    names: (&str, &str),
) -> rerun::RecordingStreamResult<()> {
    let frame = vec![
        canvas(0.0, 0.0),
        canvas(WIDTH, 0.0),
        canvas(WIDTH, HEIGHT),
        canvas(0.0, HEIGHT),
        canvas(0.0, 0.0),
    ];
    let mut strips = vec![frame];
    strips.extend(
        x_ticks
            .iter()
            .map(|(x, _)| vec![canvas(*x, 0.0), canvas(*x, -8.0)]),
    );
    strips.extend(
        y_ticks
            .iter()
            .map(|(y, _)| vec![canvas(0.0, *y), canvas(-8.0, *y)]),
    );
    rec.log_static(
        format!("{base}/axes"),
        &rerun::LineStrips2D::new(strips)
            .with_colors([rerun::Color::from_rgb(60, 60, 60)])
            .with_radii([0.8]),
    )?;
    // Tick labels and the axis names: one entity.
    let ticks: Vec<([f32; 2], String)> = x_ticks
        .iter()
        .map(|(x, t)| (canvas(*x, -24.0), t.clone()))
        .chain(y_ticks.iter().map(|(y, t)| (canvas(-50.0, *y), t.clone())))
        .chain([
            (canvas(0.5 * WIDTH, -55.0), axis_label(names.0, "")),
            (canvas(-100.0, HEIGHT + 25.0), axis_label(names.1, "")),
        ])
        .collect();
    labels(rec, &format!("{base}/ticks"), &ticks)
}

fn numeric_ticks((lo, hi): (f64, f64), len: f32) -> Vec<(f32, String)> {
    nice_levels(lo, hi, 6)
        .into_iter()
        .map(|v| (scale(v, (lo, hi), len), tick_label(v)))
        .collect()
}

/// Points of several colours and sizes, optionally labelled, logged as one entity.
#[derive(Default)]
struct Points {
    at: Vec<[f32; 2]>,
    colors: Vec<rerun::Color>,
    radii: Vec<rerun::components::Radius>,
    labels: Vec<String>,
}

impl Points {
    fn extend(
        &mut self,
        at: &[[f32; 2]],
        color: rerun::Color,
        radius: rerun::components::Radius,
        label: Option<&str>,
    ) {
        self.at.extend_from_slice(at);
        self.colors.extend(std::iter::repeat_n(color, at.len()));
        self.radii.extend(std::iter::repeat_n(radius, at.len()));
        if let Some(l) = label {
            self.labels
                .extend(std::iter::repeat_n(l.to_string(), at.len()));
        }
    }

    fn log(self, rec: &RecordingStream, path: &str) -> rerun::RecordingStreamResult<()> {
        if self.at.is_empty() {
            return Ok(());
        }
        let labelled = self.labels.len() == self.at.len();
        let mut p = rerun::Points2D::new(self.at)
            .with_colors(self.colors)
            .with_radii(self.radii);
        if labelled {
            p = p.with_labels(self.labels).with_show_labels(true);
        }
        rec.log_static(path, &p)
    }
}

/// Draw a curve figure (axes, ticks, names, its series and the legend) under `base`.
pub fn draw_curve(
    rec: &RecordingStream,
    base: &str,
    c: &Curve,
) -> rerun::RecordingStreamResult<()> {
    let xr = padded_range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let yr = padded_range(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let to_canvas = |(x, y): (f64, f64)| canvas(scale(x, xr, WIDTH), scale(y, yr, HEIGHT));
    axes(
        rec,
        base,
        &numeric_ticks(xr, WIDTH),
        &numeric_ticks(yr, HEIGHT),
        (&c.x_name, &c.y_name),
    )?;
    // Every series in three entities (lines, dots, legend): each entity costs the recording a
    // chunk of its own, several kB, more than a figure's data.
    let mut strips = Vec::new();
    let mut dots = Points::default();
    let mut legend = Points::default();
    for (k, s) in c.series.iter().enumerate() {
        // Series k wears the palette's colour k: a figure of every mesh (the phase
        // portraits) gives each mesh its fixed colour.
        let [r, g, b] = crate::palette::series(k);
        let color = rerun::Color::from_rgb(r, g, b);
        let pts: Vec<[f32; 2]> = s.points.iter().copied().map(to_canvas).collect();
        // A curve of a few points in scene units (as thick as the axes); a trajectory of
        // thousands of samples and clouds of section points in screen points, so they stay
        // fine and visible at any zoom.
        use rerun::components::Radius;
        let (line, dot) = match s.style {
            Style::Lines => (
                Some(Radius::new_scene_units(1.5)),
                Some(Radius::new_scene_units(3.0)),
            ),
            Style::Line => (Some(Radius::new_ui_points(0.5)), None),
            Style::Points => (None, Some(Radius::new_ui_points(2.5))),
        };
        if let Some(radius) = dot {
            dots.extend(&pts, color, radius, None);
        }
        if let Some(radius) = line {
            strips.push((pts, color, radius));
        }
        // A legend right of the plot: labels on the strips themselves sit at their middles
        // and overlap when series run close (the up and down branches of a sweep).
        let at = canvas(WIDTH + LEGEND_GAP, HEIGHT - LEGEND_ROW * (k as f32 + 1.0));
        legend.extend(&[at], color, Radius::new_scene_units(5.0), Some(&s.name));
    }
    if !strips.is_empty() {
        rec.log_static(
            format!("{base}/lines"),
            &rerun::LineStrips2D::new(strips.iter().map(|s| s.0.clone()))
                .with_colors(strips.iter().map(|s| s.1))
                .with_radii(strips.iter().map(|s| s.2)),
        )?;
    }
    dots.log(rec, &format!("{base}/points"))?;
    legend.log(rec, &format!("{base}/legend"))?;
    if let Some(m) = &c.marker {
        mark(rec, base, to_canvas(m.at), &m.label)?;
    }
    Ok(())
}

/// The optimum: a big red point with its label.
fn mark(
    rec: &RecordingStream,
    base: &str,
    at: [f32; 2],
    text: &str,
) -> rerun::RecordingStreamResult<()> {
    let red = rerun::Color::from_rgb(230, 30, 30);
    labelled_point(rec, &format!("{base}/optimum"), at, text, 9.0, red)
}

/// Tick labels of a categorical axis: at cell centres, every k-th value.
fn cell_ticks(values: &[f64], len: f32) -> Vec<(f32, String)> {
    let n = values.len().max(1);
    let every = n.div_ceil(MAX_TICKS).max(1);
    values
        .iter()
        .enumerate()
        .filter(|(i, _)| i % every == 0)
        .map(|(i, v)| ((i as f32 + 0.5) * len / n as f32, tick_label(*v)))
        .collect()
}

fn draw_map(rec: &RecordingStream, base: &str, m: &Map) -> rerun::RecordingStreamResult<()> {
    let g = &m.grid;
    let (nx, ny) = (g.x.len().max(1), g.y.len().max(1));
    let zr = ColourScale::over(g.z.iter().flatten().copied());
    // One pixel per cell, top row = largest y; scaled onto the plot area.
    let mut bytes = Vec::with_capacity(nx * ny * 3);
    for j in (0..ny).rev() {
        for i in 0..nx {
            bytes.extend(zr.rgb_or_missing(g.z.get(j * nx + i).copied().flatten()));
        }
    }
    rec.log_static(
        format!("{base}/map"),
        &rerun::Transform3D::from_translation_scale(
            [LEFT, TOP, 0.0],
            rerun::Scale3D::from([WIDTH / nx as f32, HEIGHT / ny as f32, 1.0]),
        ),
    )?;
    rec.log_static(
        format!("{base}/map"),
        &rerun::Image::from_rgb24(bytes, [nx as u32, ny as u32]).with_draw_order(-10.0),
    )?;
    axes(
        rec,
        base,
        &cell_ticks(&g.x, WIDTH),
        &cell_ticks(&g.y, HEIGHT),
        (&m.x_name, &m.y_name),
    )?;
    colour_bar(rec, base, zr, &m.z_name)?;
    if let Some(mk) = &m.marker {
        let cell = |v: f64, axis: &[f64], len: f32| {
            axis.iter()
                .position(|a| *a == v)
                .map_or(0.5 * len, |i| (i as f32 + 0.5) * len / axis.len() as f32)
        };
        mark(
            rec,
            base,
            canvas(cell(mk.at.0, &g.x, WIDTH), cell(mk.at.1, &g.y, HEIGHT)),
            &mk.label,
        )?;
    }
    Ok(())
}

fn colour_bar(
    rec: &RecordingStream,
    base: &str,
    zr: ColourScale,
    name: &str,
) -> rerun::RecordingStreamResult<()> {
    const STEPS: usize = COLOUR_BAR_BANDS;
    // One pixel per band, the top row first (the image's first row is drawn at the top).
    let bytes: Vec<u8> = zr
        .bands(STEPS)
        .into_iter()
        .rev()
        .flat_map(|b| b.2)
        .collect();
    let x0 = LEFT + WIDTH + 30.0;
    rec.log_static(
        format!("{base}/colour_bar"),
        &rerun::Transform3D::from_translation_scale(
            [x0, TOP, 0.0],
            rerun::Scale3D::from([24.0, HEIGHT / STEPS as f32, 1.0]),
        ),
    )?;
    rec.log_static(
        format!("{base}/colour_bar"),
        &rerun::Image::from_rgb24(bytes, [1, STEPS as u32]).with_draw_order(-10.0),
    )?;
    let ticks = numeric_ticks((zr.lo, zr.hi), HEIGHT);
    let ticks: Vec<([f32; 2], String)> = ticks
        .into_iter()
        .map(|(y, t)| ([x0 + 44.0, TOP + HEIGHT - y], t))
        .collect();
    labels(rec, &format!("{base}/colour_bar_ticks"), &ticks)?;
    label(
        rec,
        &format!("{base}/colour_bar_name"),
        [x0 + 12.0, TOP - 20.0],
        &axis_label(name, ""),
    )
}

/// Log every figure and the table, with a layout: the figures as tabs (the bifurcation
/// diagrams, `Figure::Scatter`, as tabs of their own beside them, so a peak and the response
/// behind it are seen together), the table below.
pub fn log_figures(
    rec: &RecordingStream,
    figures: &[Figure],
    table: &str,
) -> rerun::RecordingStreamResult<()> {
    let mut views = Vec::new();
    let mut sections = Vec::new();
    for (k, f) in figures.iter().enumerate() {
        let base = format!("/figures/{k}");
        match f {
            Figure::Curve(c) | Figure::Sections(c) => draw_curve(rec, &base, c)?,
            Figure::Map(m) => draw_map(rec, &base, m)?,
            Figure::Empty(_) => {}
        }
        let view = Node::view("2D", f.title(), base);
        match f {
            Figure::Sections(_) => sections.push(view),
            _ => views.push(view),
        }
    }
    rec.log_static(
        "/summary",
        &rerun::TextDocument::new(table).with_media_type(rerun::MediaType::plain_text()),
    )?;
    let figures = if sections.is_empty() {
        Node::tabs("Peak Kv", views)
    } else {
        Node::horizontal(
            vec![
                Node::tabs("Peak Kv", views),
                Node::tabs("Poincaré sections", sections),
            ],
            None,
        )
    };
    send(
        rec,
        Node::vertical(
            vec![
                figures,
                Node::view("TextDocument", "summary.parquet", "/summary"),
            ],
            Some(vec![3.0, 1.0]),
        ),
    )
}

/// Write the overview recording to `path` (and stream it live, if asked).
pub fn write(
    path: &Path,
    recording_id: &str,
    name: &str,
    figures: &[Figure],
    table: &str,
    live: Option<&Live>,
) -> Result<(), OutputError> {
    let target = AtomicPath::reserve(path);
    let rec = open_stream(target.tmp(), path, recording_id, live)?;
    let err =
        |e: rerun::RecordingStreamError| OutputError::chain(path, "cannot write the recording", &e);
    rec.send_recording_name(name).map_err(err)?;
    log_figures(&rec, figures, table).map_err(err)?;
    rec.finish(target)
}
