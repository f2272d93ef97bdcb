//! `geardyn share`: static load sharing between parallel branches: at the scenario's
//! clocking (mean stiffness, and quasi-statically over the excitation period), and over a scan
//! of one shaft's clocking error, with the clocking that equalises the branches and the band
//! that keeps every coefficient under a limit.

use super::ScenarioArgs;
use crate::outln;
use geardyn::load_sharing::{BranchSet, QuasiStatic, branch_sets_of, quasi_static, static_lsc};
use geardyn::model::Model;
use geardyn::scenario::Override;
use std::path::PathBuf;
use std::process::ExitCode;

/// Most points of a clocking scan (each is a static solve at every quasi-static instant).
const MAX_SCAN_POINTS: usize = 401;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Scan the clocking error of shaft SHAFT (its second gear turned on it, rad) from FROM
    /// to TO by STEP, e.g. s23=-5e-4:5e-4:5e-5.
    #[arg(long, value_name = "SHAFT=FROM:TO:STEP")]
    clocking: Option<String>,
    /// The largest coefficient allowed: the clocking band that keeps every branch under it.
    #[arg(long, default_value_t = 1.05)]
    limit: f64,
    /// Draw the coefficients against the clocking error (.png or .svg; needs --clocking).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

/// A parsed `--clocking`.
struct Scan {
    shaft: String,
    values_rad: Vec<f64>,
}

fn parse_scan(text: &str) -> anyhow::Result<Scan> {
    let bad = |why: &str| {
        anyhow::anyhow!("--clocking `{text}`: {why} (expected SHAFT=FROM:TO:STEP in rad)")
    };
    let (shaft, range) = text.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let v: Vec<f64> = range
        .split(':')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| bad(&e.to_string()))?;
    let [from, to, step] = v[..] else {
        return Err(bad("three numbers are needed"));
    };
    if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from) {
        return Err(bad("FROM <= TO and STEP > 0 must hold"));
    }
    let n = ((to - from) / step + 1e-9).floor() + 1.0;
    if n > MAX_SCAN_POINTS as f64 {
        return Err(bad(&format!("{n} points, more than {MAX_SCAN_POINTS}")));
    }
    let values_rad = (0..n as usize).map(|i| from + step * i as f64).collect();
    Ok(Scan {
        shaft: shaft.trim().to_string(),
        values_rad,
    })
}

/// One scan point: each mesh's static LSC and quasi-static range.
struct Point {
    statics: Vec<Option<f64>>,
    quasi: QuasiStatic,
    /// The mesh the errors leave without load at rest (a run there is refused), if any.
    open: Option<String>,
}

impl Point {
    fn of(model: &Model, sets: &[BranchSet]) -> anyhow::Result<Self> {
        let open = match model.static_start() {
            Err(geardyn::model::ModelError::OpenAtRest { mesh, .. }) => Some(mesh),
            _ => None,
        };
        Ok(Self {
            statics: static_lsc(model, sets),
            quasi: quasi_static(model, sets)?,
            open,
        })
    }

    /// The largest quasi-static coefficient of any branch mesh.
    fn worst(&self) -> f64 {
        self.quasi
            .range
            .iter()
            .flatten()
            .map(|r| r.1)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let scan = a.clocking.as_deref().map(parse_scan).transpose()?;
    if a.plot.is_some() && scan.is_none() {
        anyhow::bail!("--plot draws the clocking scan: give --clocking SHAFT=FROM:TO:STEP");
    }
    if !(a.limit.is_finite() && a.limit > 1.0) {
        anyhow::bail!("--limit {}: must be a number above 1", a.limit);
    }
    let compiled = a.scenario.load()?;
    let model = &compiled.model;
    let sets = branch_sets_of(model);
    if sets.is_empty() {
        anyhow::bail!(
            "{}: no stage has parallel branches (two meshes or more): there is no load to share",
            compiled.provenance.name
        );
    }
    let here = Point::of(model, &sets)?;
    outln!(
        "{}: static load sharing (mean stiffness), and quasi-static over {:.4} ms ({} instants)",
        compiled.provenance.name,
        here.quasi.span_s * 1e3,
        here.quasi.instants
    )?;
    print_point(model, &sets, &here)?;
    if let Some(scan) = scan {
        run_scan(&a, &scan, model, &sets)?;
    }
    Ok(ExitCode::SUCCESS)
}

fn print_point(model: &Model, sets: &[BranchSet], p: &Point) -> anyhow::Result<()> {
    outln!(
        "{:<6} {:>5} {:>9} {:>9} {:>9}",
        "mesh",
        "stage",
        "static",
        "qs min",
        "qs max"
    )?;
    for set in sets {
        for &s in &set.meshes {
            let (lo, hi) = p.quasi.range[s].unwrap_or((f64::NAN, f64::NAN));
            let st = p.statics[s].map_or("-".into(), |v| format!("{v:.4}"));
            outln!(
                "{:<6} {:>5} {:>9} {:>9.4} {:>9.4}",
                model.meshes[s].common.id,
                set.stage,
                st,
                lo,
                hi
            )?;
        }
    }
    Ok(())
}

/// The scan: a table, the clocking of equal sharing, the band under the limit, the plot.
fn run_scan(a: &Args, scan: &Scan, model: &Model, sets: &[BranchSet]) -> anyhow::Result<()> {
    let key = format!("shafts.{}.clocking_error_rad", scan.shaft);
    let mut points = Vec::with_capacity(scan.values_rad.len());
    for &delta in &scan.values_rad {
        let mut sets_given: Vec<Override> = a.scenario.set.set.clone();
        sets_given.push(
            format!("{key}={delta:e}")
                .parse()
                .map_err(|e| anyhow::anyhow!("{e}"))?,
        );
        let m = super::load_model(&a.scenario.scenario, &sets_given)
            .map_err(|e| anyhow::anyhow!("--clocking {}={delta}: {e:#}", scan.shaft))?;
        points.push(Point::of(&m.model, sets)?);
    }
    let branch: Vec<usize> = sets.iter().flat_map(|s| s.meshes.iter().copied()).collect();
    let ids: Vec<&str> = branch
        .iter()
        .map(|&s| model.meshes[s].common.id.as_str())
        .collect();
    outln!(
        "clocking scan of shaft {} ({} points): static coefficient per branch mesh, and the largest quasi-static one",
        scan.shaft,
        points.len()
    )?;
    outln!(
        "{:>10} {} {:>9}",
        "delta mrad",
        ids.iter().map(|i| format!("{i:>9}")).collect::<String>(),
        "qs max"
    )?;
    for (delta, p) in scan.values_rad.iter().zip(&points) {
        let cells: String = branch
            .iter()
            .map(|&s| format!("{:>9.4}", p.statics[s].unwrap_or(f64::NAN)))
            .collect();
        let open = p
            .open
            .as_ref()
            .map_or(String::new(), |m| format!("  {m} open"));
        outln!("{:>10.4} {cells} {:>9.4}{open}", delta * 1e3, p.worst())?;
    }
    if points.iter().any(|p| p.open.is_some()) {
        outln!(
            "`open`: the error leaves that mesh without load at rest; the linear coefficients there are no loads, and a run is refused"
        )?;
    }
    let worst: Vec<f64> = points.iter().map(Point::worst).collect();
    let (optimum, band) = report_optimum(&scan.values_rad, &points, &worst, sets, a.limit)?;
    if let Some(out) = &a.plot {
        let plot = geardyn::plot::share::SharePlot {
            title: format!("load sharing against the clocking of shaft {}", scan.shaft),
            clocking_mrad: scan.values_rad.iter().map(|d| d * 1e3).collect(),
            meshes: branch
                .iter()
                .map(|&s| {
                    let v = points
                        .iter()
                        .map(|p| p.statics[s].unwrap_or(f64::NAN))
                        .collect();
                    let m = &model.meshes[s].common;
                    (s, m.id.clone(), m.stage, v)
                })
                .collect(),
            quasi_static_max: worst,
            limit: a.limit,
            optimum_mrad: optimum.map(|d| d * 1e3),
            band_mrad: band.map(|(lo, hi)| (lo * 1e3, hi * 1e3)),
        };
        geardyn::plot::render(out, (1200, 700), &plot)?;
        outln!("wrote {}", out.display())?;
    }
    Ok(())
}

/// A clocking interval (from, to) [rad].
type Band = (f64, f64);

/// The clocking of equal static sharing of the first branch set, and the band in which the
/// quasi-static max (`worst`, per scan point) stays at most `limit`, each said.
fn report_optimum(
    values_rad: &[f64],
    points: &[Point],
    worst: &[f64],
    sets: &[BranchSet],
    limit: f64,
) -> anyhow::Result<(Option<f64>, Option<Band>)> {
    let first = sets[0].meshes[0];
    let lsc: Vec<f64> = points
        .iter()
        .map(|p| p.statics[first].unwrap_or(f64::NAN))
        .collect();
    let optimum = crossing(values_rad, &lsc, 1.0);
    match optimum {
        Some(d) => outln!(
            "equal static sharing of stage {} at {:.4} mrad (linear between scan points; the static coefficient is linear in the error)",
            sets[0].stage,
            d * 1e3
        )?,
        None => outln!("equal static sharing: not within the scan (widen --clocking)")?,
    }
    let band = band_under(values_rad, worst, limit, optimum);
    match band {
        Some((lo, hi)) => outln!(
            "every coefficient stays at most {} over the mesh cycle for clocking {:.4} to {:.4} mrad (a band of {:.4} mrad)",
            limit,
            lo * 1e3,
            hi * 1e3,
            (hi - lo) * 1e3
        )?,
        None => outln!(
            "no clocking in the scan keeps every coefficient at most {} (the least largest is {:.4})",
            limit,
            worst.iter().copied().fold(f64::INFINITY, f64::min)
        )?,
    }
    Ok((optimum, band))
}

/// Where the piecewise-linear y(x) first crosses `level` (None: it does not in the scan).
fn crossing(x: &[f64], y: &[f64], level: f64) -> Option<f64> {
    (0..x.len().saturating_sub(1)).find_map(|i| {
        let (a, b) = (y[i] - level, y[i + 1] - level);
        if a == 0.0 {
            return Some(x[i]);
        }
        (a * b < 0.0).then(|| x[i] + (x[i + 1] - x[i]) * a / (a - b))
    })
}

/// The interval of x around `around` (or around the smallest y) where y <= limit, its ends
/// interpolated linearly; None if y exceeds the limit there.
fn band_under(x: &[f64], y: &[f64], limit: f64, around: Option<f64>) -> Option<(f64, f64)> {
    let centre = match around {
        Some(c) => (0..x.len()).min_by(|&i, &j| (x[i] - c).abs().total_cmp(&(x[j] - c).abs()))?,
        None => (0..y.len()).min_by(|&i, &j| y[i].total_cmp(&y[j]))?,
    };
    if y[centre] > limit {
        return None;
    }
    let mut lo = centre;
    while lo > 0 && y[lo - 1] <= limit {
        lo -= 1;
    }
    let mut hi = centre;
    while hi + 1 < x.len() && y[hi + 1] <= limit {
        hi += 1;
    }
    let end = |inside: usize, outside: usize| {
        let (a, b) = (y[inside] - limit, y[outside] - limit);
        x[inside] + (x[outside] - x[inside]) * a / (a - b)
    };
    let lo_x = if lo > 0 { end(lo, lo - 1) } else { x[0] };
    let hi_x = if hi + 1 < x.len() {
        end(hi, hi + 1)
    } else {
        x[x.len() - 1]
    };
    Some((lo_x, hi_x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scan_parses_and_is_bounded() {
        let s = parse_scan("s23=-1e-3:1e-3:5e-4").unwrap();
        assert_eq!(s.shaft, "s23");
        assert_eq!(s.values_rad, vec![-1e-3, -5e-4, 0.0, 5e-4, 1e-3]);
        for bad in [
            "s23",
            "s23=1:0:0.1",
            "s23=0:1",
            "s23=0:1:0",
            "s23=0:1:1e-5",
            "s23=a:1:0.1",
        ] {
            assert!(parse_scan(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn crossings_and_bands_interpolate_between_points() {
        let x = [-2.0, -1.0, 0.0, 1.0, 2.0];
        let y = [0.8, 0.9, 1.0, 1.1, 1.2];
        assert_eq!(crossing(&x, &y, 1.0), Some(0.0));
        assert!((crossing(&x, &y, 1.05).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(crossing(&x, &y, 2.0), None);
        // |d| + 1: under 1.5 from -0.5 to 0.5.
        let v = [3.0, 2.0, 1.0, 2.0, 3.0];
        let (lo, hi) = band_under(&x, &v, 1.5, Some(0.0)).unwrap();
        assert!(
            (lo + 0.5).abs() < 1e-12 && (hi - 0.5).abs() < 1e-12,
            "{lo} {hi}"
        );
        assert_eq!(band_under(&x, &v, 0.5, None), None);
        assert_eq!(band_under(&x, &v, 5.0, None), Some((-2.0, 2.0)));
    }
}
