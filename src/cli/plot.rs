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
    /// Bifurcation diagram: the Poincaré section points of every run over one axis (one point
    /// per period of a periodic run, n of a period-n one, a cloud where it is not periodic).
    Bifurcation(BifurcationArgs),
    /// Histogram of a metric over a campaign's random draws, one outline per point of the
    /// fixed axes, with a limit and the fraction above it.
    Distribution(DistributionArgs),
}

#[derive(clap::Args)]
pub struct DistributionArgs {
    /// Campaign directory (a campaign with random axes).
    campaign: PathBuf,
    /// A numeric summary column (`m1_lsc_max`), or a stage's worst branch (`stage1_lsc_max`).
    #[arg(long)]
    metric: String,
    /// Mark this value and give each group's fraction above it.
    #[arg(long)]
    limit: Option<f64>,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
pub struct BifurcationArgs {
    /// Campaign directory (with sections.parquet: every campaign and sweep writes one).
    campaign: PathBuf,
    /// Axis on the x axis [default: the continuation axis, or the only axis].
    #[arg(long)]
    x: Option<String>,
    /// Section column: <mesh>_deflection or <mesh>_deflection_rate [default: the first
    /// mesh's deflection].
    #[arg(long)]
    signal: Option<String>,
    /// Continuation branches to draw.
    #[arg(long, value_enum, default_value = "both")]
    direction: BranchArg,
    #[command(flatten)]
    common: Common,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum BranchArg {
    Up,
    Down,
    Both,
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
    /// The value of another axis to draw the map at, `AXIS=VALUE` (repeatable; needed for
    /// every other axis with more than one value).
    #[arg(long, value_name = "AXIS=VALUE")]
    at: Vec<String>,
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
        Command::Bifurcation(a) => bifurcation(a)?,
        Command::Distribution(a) => distribution(a)?,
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
        stat: geardyn::vocab::PeakStat::Max,
    };
    let (table, _) = peak_kv::peak_kv(std::slice::from_ref(&dir), &opts)?;
    let summary = archive::read_table(&dir.join(geardyn::archive::names::SUMMARY_PARQUET))?;
    Ok((dir, table, summary))
}

fn contour(a: ContourArgs) -> anyhow::Result<PathBuf> {
    if a.x == a.y {
        anyhow::bail!(
            "--x and --y both name `{}`: a map needs two different axes",
            a.x
        );
    }
    let (dir, table, summary) = campaign_tables(&a.campaign)?;
    let col = |n: &str| lookup([&table, &summary], &dir, n);
    let (x, y, z) = (col(&a.x)?, col(&a.y)?, col(&a.z)?);
    let (rows, at) = rows_at(&dir, &table, &a)?;
    let pts: Vec<(f64, f64, f64)> = rows
        .into_iter()
        .filter_map(|i| Some((x.f64(i)?, y.f64(i)?, z.f64(i).unwrap_or(f64::NAN))))
        .collect();
    let title = a.common.title.clone().unwrap_or_else(|| {
        let at = if at.is_empty() {
            String::new()
        } else {
            format!(" at {}", at.join(", "))
        };
        format!("{} over {} and {}{at}", a.z, a.x, a.y)
    });
    let plot = ContourPlot::from_points(title, [a.x, a.y, a.z], &pts, a.levels)?;
    render(&a.common.out, a.common.size, &plot)?;
    Ok(a.common.out)
}

/// The rows of the map: those at the `--at` value of every other axis (each axis with more
/// than one value must be given one), and the `axis = value` labels of the title.
fn rows_at(
    dir: &std::path::Path,
    table: &Table,
    a: &ContourArgs,
) -> anyhow::Result<(Vec<usize>, Vec<String>)> {
    let manifest = archive::read_manifest(dir)?;
    let mut given: Vec<(&str, &str)> = Vec::new();
    for s in &a.at {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--at {s}: expected AXIS=VALUE"))?;
        if !manifest.axes.iter().any(|ax| ax.name == k) || k == a.x || k == a.y {
            anyhow::bail!("--at {s}: `{k}` is not one of the campaign's other axes");
        }
        given.push((k, v));
    }
    let mut rows: Vec<usize> = (0..table.rows()).collect();
    let mut labels = Vec::new();
    for ax in manifest
        .axes
        .iter()
        .filter(|ax| ax.name != a.x && ax.name != a.y)
    {
        let Some(c) = table.column(&ax.name) else {
            continue;
        };
        let mut values: Vec<String> = rows.iter().map(|&i| c.text(i)).collect();
        values.sort();
        values.dedup();
        let pick = match given.iter().find(|(k, _)| *k == ax.name) {
            Some((_, v)) => (*v).to_string(),
            None if values.len() <= 1 => continue,
            None => anyhow::bail!(
                "the campaign's axis `{}` has {} values ({}): choose the map's with --at {}=VALUE",
                ax.name,
                values.len(),
                values.join(", "),
                ax.name
            ),
        };
        let same = |i: usize| match (c.f64(i), pick.parse::<f64>()) {
            (Some(v), Ok(p)) => (v - p).abs() <= 1e-9 * v.abs().max(1.0),
            _ => c.text(i) == pick,
        };
        rows.retain(|&i| same(i));
        if rows.is_empty() {
            anyhow::bail!(
                "--at {}={pick}: no run there (values: {})",
                ax.name,
                values.join(", ")
            );
        }
        labels.push(format!("{} = {pick}", ax.name));
    }
    Ok((rows, labels))
}

fn distribution(a: DistributionArgs) -> anyhow::Result<PathBuf> {
    let (manifest, groups) = geardyn::query::quantiles::groups(&a.campaign, &a.metric)?;
    let runs: usize = groups.iter().map(|g| g.values.len()).sum();
    let title = a.common.title.clone().unwrap_or_else(|| {
        format!(
            "{} over {runs} random draws ({})",
            a.metric, manifest.campaign
        )
    });
    let plot = geardyn::plot::distribution::DistributionPlot {
        title,
        metric: a.metric,
        groups: groups
            .iter()
            .map(|g| (g.label(), g.values.clone()))
            .collect(),
        limit: a.limit,
    };
    render(&a.common.out, a.common.size, &plot)?;
    Ok(a.common.out)
}

fn spectrum(a: SpectrumArgs) -> anyhow::Result<PathBuf> {
    let opts = a.input.options(3, 5);
    let report = geardyn::query::spectrum::spectrum(&a.input.run, &opts)?;
    let (spectra, units, excitation) = (report.spectra, report.units, report.excitation);
    let owners = report.owners;
    let names: Vec<String> = report.table.names[2..].to_vec();
    let max_hz = a.max_hz.unwrap_or_else(|| {
        SPECTRUM_BAND_MESH_HARMONICS * excitation.mesh_hz.iter().map(|m| m.1).fold(0.0, f64::max)
    });
    if !(max_hz > 0.0 && max_hz.is_finite()) {
        match a.max_hz {
            Some(_) => anyhow::bail!("--max-hz must be a positive number, got {max_hz}"),
            None => anyhow::bail!(
                "the run's mesh frequencies give no band to draw ({max_hz} Hz): give --max-hz"
            ),
        }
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
        owners,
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
    use geardyn::plot::sweep::{SweepPlot, crossings};
    use geardyn::query::sweep::{resonance_inputs, stage_names, sweep_curves};
    let Target::Campaign(dir) = archive::classify(&a.campaign)? else {
        anyhow::bail!(
            "{} is a run, not a campaign directory",
            a.campaign.display()
        );
    };
    let manifest = archive::read_manifest(&dir)?;
    let summary = archive::read_table(&dir.join(geardyn::archive::names::SUMMARY_PARQUET))?;
    let ys = if a.y.is_empty() {
        stage_names(&manifest)
    } else {
        a.y.clone()
    };
    let curves = sweep_curves(&summary, &manifest, &a.x, &ys, a.min)
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    if curves.is_empty() {
        anyhow::bail!(
            "{}: no completed runs with `{}` to draw",
            dir.display(),
            a.x
        );
    }
    // Resonances only when x is the input speed: the modes the manifest stores against each
    // stage's mesh frequency.
    let is_speed = manifest
        .axes
        .iter()
        .any(|ax| ax.name == a.x && ax.keys.iter().any(|k| k == "operating.input_speed_rpm"));
    let marked = is_speed && !a.no_modes;
    let (modes, mesh_hz_per_rpm) = resonance_inputs(&manifest, MESH_STRAIN_MARK);
    if marked && (manifest.modes.is_empty() || mesh_hz_per_rpm.is_empty()) {
        geardyn::errln!(
            "note: {} stores no modes (written before geardyn stored them): no resonance marks",
            dir.display()
        );
    }
    let plot_x =
        geardyn::scale::finite_range(curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)))
            .unwrap_or((0.0, 1.0));
    let marks = if marked {
        crossings(&modes, &mesh_hz_per_rpm, plot_x)
    } else {
        vec![]
    };
    for m in &marks {
        geardyn::errln!("{:>9.1} {}: {}", m.speed, a.x, m.label());
    }
    let y_label = if ys.iter().all(|y| y.ends_with("_kv")) {
        "dynamic factor Kv [-]".to_string()
    } else {
        ys.join(", ")
    };
    let plot =
        SweepPlot {
            title: a.common.title.clone().unwrap_or_else(|| {
                format!("{} over {} ({})", ys.join(", "), a.x, manifest.campaign)
            }),
            x_label: format!(
                "{}{}",
                geardyn::scale::axis_label(&a.x, ""),
                if marked {
                    "     marks Mn hxs: mode n meets harmonic h of the stage-s mesh frequency"
                } else {
                    ""
                }
            ),
            y_label,
            curves,
            crossings: marks,
            mesh_hz_per_x: is_speed
                .then(|| mesh_hz_per_rpm.first().map(|p| p.1))
                .flatten(),
        };
    render(&a.common.out, a.common.size, &plot)?;
    Ok(a.common.out)
}

fn bifurcation(a: BifurcationArgs) -> anyhow::Result<PathBuf> {
    use geardyn::plot::bifurcation::BifurcationPlot;
    use geardyn::query::bifurcation::{Branches, bifurcation_series, display};
    let Target::Campaign(dir) = archive::classify(&a.campaign)? else {
        anyhow::bail!(
            "{} is a run, not a campaign directory",
            a.campaign.display()
        );
    };
    let manifest = archive::read_manifest(&dir)?;
    let path = dir.join(geardyn::archive::names::SECTIONS_PARQUET);
    if !path.is_file() {
        anyhow::bail!(
            "{}: no sections (written by geardyn before it stored them, or not merged: run `geardyn campaign merge {}`)",
            path.display(),
            dir.display()
        );
    }
    let sections = archive::read_table(&path)?;
    let axes: Vec<String> = manifest.axes.iter().map(|x| x.name.clone()).collect();
    let x = geardyn::query::bifurcation::one_axis(&manifest, &dir, a.x.as_deref())?;
    let meshes: Vec<&str> = manifest.meshes.iter().map(|m| m.id.as_str()).collect();
    let signal = a.signal.clone().unwrap_or_else(|| {
        geardyn::vocab::SectionQuantity::Deflection.column(meshes.first().copied().unwrap_or("m1"))
    });
    let branches = match a.direction {
        BranchArg::Up => Branches::Up,
        BranchArg::Down => Branches::Down,
        BranchArg::Both => Branches::Both,
    };
    let (series, quantity) =
        bifurcation_series(&sections, &path, &axes, &meshes, &x, &signal, branches)?;
    if series.iter().all(|s| s.points.is_empty()) {
        anyhow::bail!("{}: no section points to draw", path.display());
    }
    let (_, unit) = display(quantity);
    let plot = BifurcationPlot {
        title: a.common.title.clone().unwrap_or_else(|| {
            format!(
                "{signal} at every excitation period T_e, over {x} ({})",
                manifest.campaign
            )
        }),
        x_label: geardyn::scale::axis_label(&x, ""),
        y_label: geardyn::scale::axis_label(&signal, unit),
        series,
    };
    render(&a.common.out, a.common.size, &plot)?;
    Ok(a.common.out)
}
