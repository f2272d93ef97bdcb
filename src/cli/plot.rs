use super::SpectrumInput;
use crate::outln;
use geardyn::archive::{self, Table, Target, Window};
use geardyn::plot::contour::ContourPlot;
use geardyn::plot::render;
use geardyn::plot::series::SeriesPlot;
use geardyn::plot::spectrum::SpectrumPlot;
use geardyn::query::peak_kv;
use geardyn::rerun::view::SPECTRUM_BAND_MESH_HARMONICS;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Time histories of trajectory columns (the paper's Fig. 4).
    Series(SeriesArgs),
    /// Map of a metric over two campaign axes with labelled contours (Figs. 5 and 6).
    Contour(ContourArgs),
    /// Amplitude spectra of trajectory columns with the mesh harmonics marked.
    Spectrum(SpectrumArgs),
    /// Dynamic factor over speed of a continuation sweep: up and down curves, resonances
    /// marked where a mesh harmonic meets a natural frequency.
    Sweep(SweepArgs),
}

#[derive(clap::Args)]
pub struct SweepArgs {
    /// Campaign directory (of `geardyn sweep` or a campaign with a continuation axis).
    campaign: PathBuf,
    /// Axis on the x axis.
    #[arg(long, default_value = "input_speed_rpm")]
    x: String,
    /// Columns to draw (summary.parquet or peak-kv names), e.g. stage1_peak_kv; repeatable
    /// [default: every stage's peak Kv].
    #[arg(long)]
    y: Vec<String>,
    /// Also draw the minimum Kv of the meshes behind each y column.
    #[arg(long)]
    min: bool,
    /// Leave out the resonance marks.
    #[arg(long)]
    no_modes: bool,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
pub struct Common {
    /// Output file, .png or .svg.
    #[arg(long)]
    out: PathBuf,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1200x700", value_parser = parse_size)]
    size: (u32, u32),
    /// Figure title [default: derived from the data].
    #[arg(long)]
    title: Option<String>,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT"))?;
    let p = |v: &str| {
        v.parse::<u32>()
            .ok()
            .filter(|v| (100..=10000).contains(v))
            .ok_or_else(|| format!("`{v}` is not a size in 100..10000"))
    };
    Ok((p(w)?, p(h)?))
}

#[derive(clap::Args)]
pub struct SeriesArgs {
    /// Run directory (or its trajectory.parquet).
    run: PathBuf,
    /// Columns to plot [default: every <mesh>_kv].
    #[arg(long, num_args = 1..)]
    signal: Vec<String>,
    /// Start [s].
    #[arg(long)]
    from: Option<f64>,
    /// End [s].
    #[arg(long)]
    to: Option<f64>,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
pub struct ContourArgs {
    /// Campaign directory.
    campaign: PathBuf,
    /// Axis on the horizontal.
    #[arg(long)]
    x: String,
    /// Axis on the vertical.
    #[arg(long)]
    y: String,
    /// Metric: a summary column such as m1_peak_kv, or stage1_peak_kv.
    #[arg(long)]
    z: String,
    /// About this many contour levels.
    #[arg(long, default_value_t = 10)]
    levels: usize,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
pub struct SpectrumArgs {
    #[command(flatten)]
    input: SpectrumInput,
    /// Highest frequency shown [Hz; default: 4 x the highest mesh frequency].
    #[arg(long)]
    max_hz: Option<f64>,
    #[command(flatten)]
    common: Common,
}

pub fn main(cmd: Command) -> anyhow::Result<ExitCode> {
    let out = match cmd {
        Command::Series(a) => series(a)?,
        Command::Contour(a) => contour(a)?,
        Command::Spectrum(a) => spectrum(a)?,
        Command::Sweep(a) => sweep(a)?,
    };
    outln!("wrote {}", out.display())?;
    Ok(ExitCode::SUCCESS)
}

fn series(a: SeriesArgs) -> anyhow::Result<PathBuf> {
    let path = archive::trajectory_path(&a.run)?;
    let signals = if a.signal.is_empty() {
        archive::trajectory_columns(&path)?
            .into_iter()
            .filter(|c| c.ends_with("_kv"))
            .collect()
    } else {
        a.signal
    };
    let data = archive::read_signals(
        &path,
        &signals,
        Window {
            from_s: a.from,
            to_s: a.to,
        },
    )?;
    let title = a
        .common
        .title
        .clone()
        .unwrap_or_else(|| format!("{} ({})", signals.join(", "), a.run.display()));
    render(
        &a.common.out,
        a.common.size,
        &SeriesPlot {
            title,
            signals: data,
        },
    )?;
    Ok(a.common.out)
}

/// A column of the peak-Kv table (which has the stage columns) or of summary.parquet.
pub(super) fn lookup<'a>(
    tables: [&'a Table; 2],
    dir: &std::path::Path,
    name: &str,
) -> anyhow::Result<&'a geardyn::archive::Column> {
    tables.iter().find_map(|t| t.column(name)).ok_or_else(|| {
        let mut names = tables[0].names.clone();
        names.extend(
            tables[1]
                .names
                .iter()
                .filter(|x| !tables[0].names.contains(x))
                .cloned(),
        );
        anyhow::anyhow!(
            "{}: no column `{name}` (columns: {})",
            dir.display(),
            names.join(", ")
        )
    })
}

/// A campaign directory's peak-Kv table and summary.parquet, the columns a figure draws.
fn campaign_tables(path: &std::path::Path) -> anyhow::Result<(PathBuf, Table, Table)> {
    let Target::Campaign(dir) = archive::classify(path)? else {
        anyhow::bail!("{} is a run, not a campaign directory", path.display());
    };
    let opts = peak_kv::Options {
        by: vec![],
        from_trajectories: false,
        sort: None,
    };
    let (table, _) = peak_kv::peak_kv(std::slice::from_ref(&dir), &opts)?;
    let summary = archive::read_table(&dir.join(geardyn::archive::names::SUMMARY_PARQUET))?;
    Ok((dir, table, summary))
}

fn contour(a: ContourArgs) -> anyhow::Result<PathBuf> {
    let (dir, table, summary) = campaign_tables(&a.campaign)?;
    let col = |n: &str| lookup([&table, &summary], &dir, n);
    let (x, y, z) = (col(&a.x)?, col(&a.y)?, col(&a.z)?);
    let pts: Vec<(f64, f64, f64)> = (0..table.rows())
        .filter_map(|i| Some((x.f64(i)?, y.f64(i)?, z.f64(i).unwrap_or(f64::NAN))))
        .collect();
    let title = a
        .common
        .title
        .clone()
        .unwrap_or_else(|| format!("{} over {} and {}", a.z, a.x, a.y));
    let plot = ContourPlot::from_points(title, [a.x, a.y, a.z], &pts, a.levels)?;
    render(&a.common.out, a.common.size, &plot)?;
    Ok(a.common.out)
}

fn spectrum(a: SpectrumArgs) -> anyhow::Result<PathBuf> {
    let opts = a.input.options(3, 5);
    let report = geardyn::query::spectrum::spectrum(&a.input.run, &opts)?;
    let (spectra, units, excitation) = (report.spectra, report.units, report.excitation);
    let names: Vec<String> = report.table.names[2..].to_vec();
    let max_hz = a.max_hz.unwrap_or_else(|| {
        SPECTRUM_BAND_MESH_HARMONICS * excitation.mesh_hz.iter().map(|m| m.1).fold(0.0, f64::max)
    });
    if !(max_hz > 0.0 && max_hz.is_finite()) {
        anyhow::bail!("--max-hz must be a positive number, got {max_hz}");
    }
    let title = a.common.title.clone().unwrap_or_else(|| {
        format!(
            "Spectrum of {} ({})",
            names.join(", "),
            a.input.run.display()
        )
    });
    let plot = SpectrumPlot {
        title,
        names,
        units,
        spectra,
        excitation,
        max_hz,
    };
    render(&a.common.out, a.common.size, &plot)?;
    Ok(a.common.out)
}

/// A mode is marked on a sweep when at least this share of its strain energy is in mesh
/// springs: the mesh stiffness variation excites a mode through its mesh deflection, and on
/// the calibrated set modes with 2-4 % (lightly damped, zeta ~ 0.01) still give the main peaks;
/// modes the meshes do not deform at all (axial, and lateral ones across the line of action)
/// are left out, or the marks would bury the curves.
const MESH_STRAIN_MARK: f64 = 0.01;

fn sweep(a: SweepArgs) -> anyhow::Result<PathBuf> {
    use geardyn::plot::sweep::{Curve, SweepPlot, crossings};
    let (dir, table, summary) = campaign_tables(&a.campaign)?;
    let c = geardyn::campaign::Campaign::load_archived(&dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    let col = |n: &str| lookup([&table, &summary], &dir, n);
    let x = col(&a.x)?;
    let direction = summary.column(geardyn::campaign::summary::DIRECTION);
    let stages: Vec<u32> = {
        let mut s: Vec<u32> = c.meshes.iter().map(|m| m.stage).collect();
        s.sort();
        s.dedup();
        s
    };
    let ys: Vec<String> = if a.y.is_empty() {
        stages.iter().map(|s| format!("stage{s}_peak_kv")).collect()
    } else {
        a.y.clone()
    };
    // (label, values per row)
    let mut columns: Vec<(String, Vec<Option<f64>>)> = Vec::new();
    let rows = table.rows();
    for y in &ys {
        let yc = col(y)?;
        columns.push((y.clone(), (0..rows).map(|r| yc.f64(r)).collect()));
        if a.min {
            // The meshes behind the column: one mesh (m1_peak_kv) or a stage's.
            let meshes: Vec<&str> = match y.strip_suffix("_peak_kv") {
                Some(stem) => c
                    .meshes
                    .iter()
                    .filter(|m| m.id == stem || format!("stage{}", m.stage) == stem)
                    .map(|m| m.id.as_str())
                    .collect(),
                None => vec![],
            };
            if meshes.is_empty() {
                anyhow::bail!("--min: `{y}` is not a mesh's or a stage's peak Kv");
            }
            let mins: Vec<&geardyn::archive::Column> = meshes
                .iter()
                .map(|m| col(&format!("{m}_min_kv")))
                .collect::<anyhow::Result<_>>()?;
            let label = y.replace("_peak_kv", "_min_kv");
            let values = (0..rows)
                .map(|r| {
                    mins.iter()
                        .map(|m| m.f64(r))
                        .try_fold(f64::INFINITY, |acc, v| v.map(|v| acc.min(v)))
                })
                .collect();
            columns.push((label, values));
        }
    }
    let dir_of = |r: usize| direction.map(|d| d.text(r));
    // One curve per value of the other axes (e.g. each relief of a sweep over two), per
    // direction.
    let others: Vec<&geardyn::archive::Column> = c
        .axes
        .iter()
        .filter(|ax| ax.name != a.x)
        .map(|ax| col(&ax.name))
        .collect::<anyhow::Result<_>>()?;
    let other_names: Vec<&str> = c
        .axes
        .iter()
        .filter(|ax| ax.name != a.x)
        .map(|ax| ax.name.as_str())
        .collect();
    let group_of = |r: usize| -> String {
        others
            .iter()
            .zip(&other_names)
            .map(|(o, n)| format!("{n}={}", o.text(r)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut groups: Vec<String> = (0..rows).map(group_of).collect();
    groups.dedup();
    groups.sort();
    groups.dedup();
    let mut curves = Vec::new();
    let mut colour = 0;
    for (label, values) in &columns {
        for g in &groups {
            let mut drawn = false;
            for d in ["up", "down", ""] {
                let mut points: Vec<(f64, f64)> = (0..rows)
                    .filter(|&r| dir_of(r).as_deref().unwrap_or("") == d && &group_of(r) == g)
                    .filter_map(|r| Some((x.f64(r)?, values[r]?)))
                    .collect();
                if points.is_empty() {
                    continue;
                }
                points.sort_by(|p, q| p.0.total_cmp(&q.0));
                let name = if g.is_empty() {
                    label.clone()
                } else {
                    format!("{label} {g}")
                };
                curves.push(Curve {
                    label: if d.is_empty() {
                        name
                    } else {
                        format!("{name} {d}")
                    },
                    colour,
                    down: d == "down",
                    points,
                });
                drawn = true;
            }
            if drawn {
                colour += 1;
            }
        }
    }
    if curves.is_empty() {
        anyhow::bail!(
            "{}: no completed runs with `{}` to draw",
            dir.display(),
            a.x
        );
    }
    // Resonances: only when x is the input speed, from the modes of the base with the
    // campaign's constant settings.
    let is_speed = c
        .axes
        .iter()
        .any(|ax| ax.name == a.x && ax.keys.iter().any(|k| k == "operating.input_speed_rpm"));
    let model = geardyn::model::compile(
        c.base
            .with_overrides(&c.constant)
            .map_err(|e| anyhow::anyhow!("{e}"))?,
    )
    .model;
    let per_rpm = |stage: u32| {
        model
            .meshes
            .iter()
            .find(|m| m.common.stage == stage)
            .map(|m| (stage, 1.0 / m.common.period_s / model.input_speed_rpm))
    };
    let mesh_hz_per_x: Vec<(u32, f64)> = stages.iter().filter_map(|&s| per_rpm(s)).collect();
    let plot_x = {
        let xs: Vec<f64> = curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .collect();
        (
            xs.iter().copied().fold(f64::INFINITY, f64::min),
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let marks = if is_speed && !a.no_modes {
        let stage_of = |id: &str| {
            model
                .meshes
                .iter()
                .find(|m| m.common.id == id)
                .map(|m| m.common.stage)
        };
        let modes: Vec<(usize, f64, Vec<u32>)> = geardyn::model::modes::modes(&model)?
            .into_iter()
            .filter(|m| m.damping_ratio.is_some() && m.mesh_strain_fraction >= MESH_STRAIN_MARK)
            .map(|m| {
                let stages = m.meshes.iter().filter_map(|id| stage_of(id)).collect();
                (m.index, m.frequency_hz, stages)
            })
            .collect();
        crossings(&modes, &mesh_hz_per_x, plot_x)
    } else {
        vec![]
    };
    for m in &marks {
        eprintln!("{:>9.1} {}: {}", m.speed, a.x, m.label());
    }
    let y_label = if ys.iter().all(|y| y.ends_with("_kv")) {
        "dynamic factor Kv [-]".to_string()
    } else {
        ys.join(", ")
    };
    let plot = SweepPlot {
        title: a
            .common
            .title
            .clone()
            .unwrap_or_else(|| format!("{} over {} ({})", ys.join(", "), a.x, c.name)),
        x_label: format!(
            "{}{}",
            geardyn::scale::axis_label(&a.x, ""),
            if is_speed && !a.no_modes {
                "     marks Mn hxs: mode n meets harmonic h of the stage-s mesh frequency"
            } else {
                ""
            }
        ),
        y_label,
        curves,
        crossings: marks,
        mesh_hz_per_x: is_speed
            .then(|| mesh_hz_per_x.first().map(|p| p.1))
            .flatten(),
    };
    render(&a.common.out, a.common.size, &plot)?;
    Ok(a.common.out)
}
