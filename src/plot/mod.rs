//! Figures with plotters, as PNG or SVG by the output file's extension: Kv time series (the
//! paper's Fig. 4), peak-Kv contour maps over two campaign axes (Figs. 5 and 6) and spectra.

pub mod contour;
pub mod series;
pub mod spectrum;

use anyhow::{Context, bail};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// Font families tried in order; GEARDYN_FONT names a TTF file to use instead.
const FONT_CANDIDATES: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Register a sans-serif font with plotters once (ab_glyph needs the bytes of a TTF file).
pub fn ensure_font() -> anyhow::Result<()> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let env = std::env::var("GEARDYN_FONT").ok();
        let path = env.iter().map(String::as_str).chain(FONT_CANDIDATES).find(|p| Path::new(p).exists()).ok_or_else(|| {
            "no TTF font found for plot labels: install DejaVu Sans (Debian: fonts-dejavu-core) or set GEARDYN_FONT=/path/to/font.ttf"
                .to_string()
        })?;
        let bytes: &'static [u8] = Box::leak(std::fs::read(path).map_err(|e| format!("{path}: {e}"))?.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).map_err(|_| format!("{path}: not a usable TTF font"))
    })
    .clone()
    .map_err(anyhow::Error::msg)
}

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static;
}

/// Draw `fig` into a PNG or SVG file of `size` pixels, chosen by the extension of `out`,
/// written under a temporary name and renamed when complete.
pub fn render(out: &Path, size: (u32, u32), fig: &impl Figure) -> anyhow::Result<()> {
    ensure_font()?;
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let tmp = crate::sinks::atomic::AtomicPath::reserve(out);
    match ext.as_deref() {
        Some("png") => {
            // The bitmap backend picks its encoder from the file name: keep a .png ending.
            let tmp_png = tmp.tmp().with_extension("tmp.png");
            let result = (|| -> anyhow::Result<()> {
                let root = BitMapBackend::new(&tmp_png, size).into_drawing_area();
                root.fill(&WHITE)?;
                fig.draw(&root)?;
                root.present()
                    .with_context(|| format!("cannot write {}", out.display()))?;
                Ok(())
            })();
            if let Err(e) = result {
                let _ = std::fs::remove_file(&tmp_png);
                return Err(e);
            }
            std::fs::rename(&tmp_png, tmp.tmp())?;
        }
        Some("svg") => {
            let root = SVGBackend::new(tmp.tmp(), size).into_drawing_area();
            root.fill(&WHITE)?;
            fig.draw(&root)?;
            root.present()
                .with_context(|| format!("cannot write {}", out.display()))?;
        }
        _ => bail!("{}: the file name must end in .png or .svg", out.display()),
    }
    tmp.commit()?;
    Ok(())
}

/// A readable axis label from a column name and its unit: `rho_stage1_um` -> `rho_stage1 [um]`.
pub fn axis_label(name: &str, unit: &str) -> String {
    for (suffix, u) in [
        ("_um", "um"),
        ("_rpm", "rpm"),
        ("_hz", "Hz"),
        ("_Nm", "N m"),
        ("_s", "s"),
        ("_m", "m"),
    ] {
        if let Some(stem) = name.strip_suffix(suffix) {
            return format!("{stem} [{u}]");
        }
    }
    if unit.is_empty() || unit == "1" {
        if name.ends_with("kv") {
            return format!("{name} [-]");
        }
        return name.to_string();
    }
    format!("{name} [{unit}]")
}

/// A chart with f64 axes, as every figure here has.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Series `i` as a line in the i-th palette colour, with its legend entry.
pub fn draw_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    i: usize,
    label: String,
    points: impl IntoIterator<Item = (f64, f64)>,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let color = Palette99::pick(i).to_rgba();
    chart
        .draw_series(LineSeries::new(points, color.stroke_width(2)))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
    Ok(())
}

/// The legend box, upper right.
pub fn draw_legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}
