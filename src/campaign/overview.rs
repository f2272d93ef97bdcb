//! `campaign.rrd`: the campaign at a glance in the Rerun viewer. Each mesh's and each stage's
//! peak Kv over the campaign's axes (a curve over one numeric axis, up and down chains apart; a
//! coloured map with labelled axes over two), the optimum run of each stage marked with its
//! axis values, and the summary table. Built from summary.parquet (or, live, from the runs done
//! so far), so it never disagrees with it.

use super::definition::Campaign;
use crate::archive::Table;
use crate::archive::names::{CAMPAIGN_RRD, SECTIONS_PARQUET};
use crate::error::OutputError;
use crate::query::bifurcation::{Branches, bifurcation_series, display};
use crate::query::sweep::{series_label, series_over, stage_values};
use crate::rerun::overview::{Curve, Figure, Grid, Map, Marker, Series, Style};
use crate::vocab::SectionQuantity;
use crate::vocab::{Column as Col, MeshMetric};
use std::path::Path;

/// Summary rows shown in the table document at most (a bigger campaign is in summary.parquet).
const MAX_TABLE_ROWS: usize = 500;

/// The figures of a campaign: one per stage and one per mesh, stages first.
pub fn figures(c: &Campaign, t: &Table) -> Vec<Figure> {
    let numeric = numeric_axes(c);
    let stages = c.meshes.iter().map(|m| m.stage).max().unwrap_or(1);
    let mut metrics: Vec<(String, Vec<Option<f64>>)> = (1..=stages)
        .map(|stage| {
            let col = Col::Stage {
                stage,
                metric: MeshMetric::PeakKv,
            };
            let values = stage_values(t, &c.meshes, stage, MeshMetric::PeakKv);
            (col.name(), values)
        })
        .collect();
    for m in &c.meshes {
        let name = Col::mesh(&m.id, MeshMetric::PeakKv).name();
        let values = column(t, &name);
        metrics.push((name, values));
    }
    let run_ids = text_column(t, crate::vocab::RUN_ID);
    // A sweep is drawn over its continuation axis, one series per direction and per value of
    // the other axes (a map would put the up and the down point in one cell).
    let continuation = c.axes.iter().position(|a| a.continuation.is_some());
    metrics
        .into_iter()
        .map(|(name, values)| match (continuation, numeric.as_slice()) {
            (Some(x), _) => Figure::Curve(curve(c, t, &name, &values, x, &run_ids)),
            (None, []) => Figure::Empty(name),
            (None, [x]) => Figure::Curve(curve(c, t, &name, &values, *x, &run_ids)),
            (None, [x, y, ..]) => Figure::Map(map(c, t, &name, &values, (*x, *y), &run_ids)),
        })
        .collect()
}

/// The bifurcation diagrams of a campaign over one axis (a sweep's continuation axis, or the
/// only numeric axis): each mesh's section deflection over it, one series per branch and per
/// value of the other axes. None for a campaign over two or more numeric axes without a
/// continuation axis (a diagram needs one x), or without sections.
pub fn bifurcation_figures(c: &Campaign, sections: &Table) -> Vec<Figure> {
    let numeric: Vec<&str> = numeric_axes(c)
        .into_iter()
        .map(|k| c.axes[k].name.as_str())
        .collect();
    let x = match (
        c.axes.iter().find(|a| a.continuation.is_some()),
        numeric.as_slice(),
    ) {
        (Some(a), _) => a.name.as_str(),
        (None, [only]) => only,
        _ => return Vec::new(),
    };
    if sections.rows() == 0 {
        return Vec::new();
    }
    let axes: Vec<String> = c.axes.iter().map(|a| a.name.clone()).collect();
    let meshes: Vec<&str> = c.meshes.iter().map(|m| m.id.as_str()).collect();
    let signal = |m: &str| SectionQuantity::Deflection.column(m);
    let (_, unit) = display(SectionQuantity::Deflection);
    meshes
        .iter()
        .filter_map(|m| {
            let (series, _) = bifurcation_series(
                sections,
                Path::new(SECTIONS_PARQUET),
                &axes,
                &meshes,
                x,
                &signal(m),
                Branches::Both,
            )
            .ok()?;
            Some(Figure::Sections(Curve {
                title: format!("sections of {} over {x}", signal(m)),
                x_name: x.to_string(),
                y_name: format!("{} [{unit}]", signal(m)),
                series: series
                    .iter()
                    .map(|s| Series {
                        name: match series_label("", s).trim() {
                            "" => signal(m),
                            g => format!("{} ({g})", signal(m)),
                        },
                        points: s.points.clone(),
                        style: Style::Points,
                    })
                    .collect(),
                marker: None,
            }))
        })
        .collect()
}

/// The axes a figure can run over: numeric, with more than one value (their indices).
fn numeric_axes(c: &Campaign) -> Vec<usize> {
    c.axes
        .iter()
        .enumerate()
        .filter(|(_, a)| a.values.iter().all(|v| v.as_f64().is_some()) && a.values.len() > 1)
        .map(|(k, _)| k)
        .collect()
}

fn column(t: &Table, name: &str) -> Vec<Option<f64>> {
    t.column(name).map_or_else(
        || vec![None; t.rows()],
        |c| (0..t.rows()).map(|i| c.f64(i)).collect(),
    )
}

fn text_column(t: &Table, name: &str) -> Vec<String> {
    t.column(name).map_or_else(
        || vec![String::new(); t.rows()],
        |c| (0..t.rows()).map(|i| c.text(i)).collect(),
    )
}

/// The run with the smallest value, as a marker.
fn optimum(
    c: &Campaign,
    t: &Table,
    values: &[Option<f64>],
    run_ids: &[String],
    at: impl Fn(usize) -> (f64, f64),
) -> Option<Marker> {
    let (i, v) = values
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.map(|v| (i, v)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let params: Vec<String> = c
        .axes
        .iter()
        .filter_map(|a| {
            t.column(&a.name)
                .map(|col| format!("{} = {}", a.name, col.text(i)))
        })
        .collect();
    let label = if params.is_empty() {
        format!("optimum {}: peak Kv {v:.4}", run_ids[i])
    } else {
        format!(
            "optimum {} ({}): peak Kv {v:.4}",
            run_ids[i],
            params.join(", ")
        )
    };
    Some(Marker { at: at(i), label })
}

fn axis_values(t: &Table, name: &str) -> Vec<Option<f64>> {
    column(t, name)
}

fn curve(
    c: &Campaign,
    t: &Table,
    name: &str,
    values: &[Option<f64>],
    x: usize,
    run_ids: &[String],
) -> Curve {
    let xname = &c.axes[x].name;
    let xs = axis_values(t, xname);
    let axes: Vec<String> = c.axes.iter().map(|a| a.name.clone()).collect();
    // A summary written by this campaign has every axis column: no error to report here.
    let mut groups = series_over(t, &axes, xname, values).unwrap_or_default();
    // In the order of their names (the group and the direction), as the legend lists them.
    let inner = |s: &crate::query::sweep::Series| series_label("", s).trim_start().to_string();
    groups.sort_by_key(|s| inner(s));
    let series: Vec<Series> = groups
        .iter()
        .map(|s| Series {
            name: match inner(s) {
                g if g.is_empty() => name.to_string(),
                g => format!("{name} ({g})"),
            },
            points: s.points.clone(),
            style: Style::Lines,
        })
        .collect();
    Curve {
        title: format!("{name} over {xname}"),
        x_name: xname.clone(),
        y_name: name.to_string(),
        marker: optimum(c, t, values, run_ids, |i| {
            (xs[i].unwrap_or(f64::NAN), values[i].unwrap_or(f64::NAN))
        }),
        series,
    }
}

fn map(
    c: &Campaign,
    t: &Table,
    name: &str,
    values: &[Option<f64>],
    (x, y): (usize, usize),
    run_ids: &[String],
) -> Map {
    let (xn, yn) = (&c.axes[x].name, &c.axes[y].name);
    let sorted = |k: usize| {
        let mut v: Vec<f64> = c.axes[k].values.iter().filter_map(|v| v.as_f64()).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (xv, yv) = (sorted(x), sorted(y));
    let (xs, ys) = (axis_values(t, xn), axis_values(t, yn));
    // Over more than two axes, each cell shows the best (smallest) value of its column.
    let mut z = vec![None::<f64>; xv.len() * yv.len()];
    for i in 0..t.rows() {
        let (Some(a), Some(b), Some(v)) = (xs[i], ys[i], values[i]) else {
            continue;
        };
        let (Some(ix), Some(iy)) = (
            xv.iter().position(|q| *q == a),
            yv.iter().position(|q| *q == b),
        ) else {
            continue;
        };
        let cell = &mut z[iy * xv.len() + ix];
        *cell = Some(cell.map_or(v, |c: f64| c.min(v)));
    }
    let more = c.axes.len() > 2;
    Map {
        title: format!(
            "{name} over {xn} and {yn}{}",
            if more {
                " (best over the other axes)"
            } else {
                ""
            }
        ),
        x_name: xn.clone(),
        y_name: yn.clone(),
        z_name: name.to_string(),
        grid: Grid { x: xv, y: yv, z },
        marker: optimum(c, t, values, run_ids, |i| {
            (xs[i].unwrap_or(f64::NAN), ys[i].unwrap_or(f64::NAN))
        }),
    }
}

/// The summary table as aligned text: the columns that tell runs apart and rank them (run id,
/// axis values, status, each mesh's peak Kv), so that a row fits a viewer panel; every column
/// is in summary.parquet.
pub fn table_text(c: &Campaign, t: &Table) -> String {
    let wanted = [Col::RunId.name()]
        .into_iter()
        .chain(c.axes.iter().map(|a| a.name.clone()))
        .chain([Col::Direction.name(), Col::Status.name()])
        .chain(
            c.meshes
                .iter()
                .map(|m| Col::mesh(&m.id, MeshMetric::PeakKv).name()),
        );
    let rows: Vec<usize> = (0..t.rows().min(MAX_TABLE_ROWS)).collect();
    let (names, columns) = wanted
        .filter_map(|n| {
            let k = t.names.iter().position(|x| *x == n)?;
            Some((n, t.columns[k].reordered(&rows)))
        })
        .unzip();
    let shown = Table {
        names,
        columns,
        metadata: Vec::new(),
    };
    let mut s = format!(
        "{} of {} columns; all of them in summary.parquet\n\n",
        shown.names.len(),
        t.names.len()
    );
    s.push_str(
        &String::from_utf8(
            crate::query::output::render_text(
                &shown,
                crate::query::output::OutputFormat::Table,
                &[],
            )
            .unwrap_or_default(),
        )
        .unwrap_or_default(),
    );
    if t.rows() > MAX_TABLE_ROWS {
        s.push_str(&format!(
            "\n({} more rows in summary.parquet)\n",
            t.rows() - MAX_TABLE_ROWS
        ));
    }
    s
}

/// Write DIR/campaign.rrd: the summary's figures, then the bifurcation diagrams of `sections`.
pub fn write_overview(
    c: &Campaign,
    dir: &Path,
    t: &Table,
    sections: &Table,
) -> Result<(), OutputError> {
    let mut all = figures(c, t);
    all.extend(bifurcation_figures(c, sections));
    crate::rerun::overview::write(
        &dir.join(CAMPAIGN_RRD),
        &format!("{}_overview", c.name),
        &format!("{} overview ({} runs)", c.name, t.rows()),
        &all,
        &table_text(c, t),
        None,
    )
}

/// The overview streamed to a viewer while the campaign runs (`campaign run --connect`),
/// redrawn from the runs done so far at most every [`LIVE_EVERY`].
pub struct LiveOverview {
    rec: crate::rerun::stream::Stream,
    last: std::sync::Mutex<Option<std::time::Instant>>,
}

/// How often the live overview is redrawn.
pub const LIVE_EVERY: std::time::Duration = std::time::Duration::from_secs(2);

impl LiveOverview {
    /// None when there is no viewer to stream to (a warning, not an error).
    pub fn new(c: &Campaign, live: &crate::rerun::Live) -> Option<Self> {
        let rec = crate::rerun::open_live(&format!("{}_overview", c.name), live)?;
        let _ = rec.send_recording_name(format!("{} overview (live)", c.name));
        Some(Self {
            rec,
            last: std::sync::Mutex::new(None),
        })
    }

    /// The last redraw reaches the viewer within the live view's bound.
    pub fn finish(self) {
        self.rec.finish_live();
    }

    /// Redraw from the complete runs in `dir` (unless drawn within [`LIVE_EVERY`] and not
    /// `force`). A viewer that went away does not stop the campaign.
    pub fn update(&self, store: &super::store::RunStore, force: bool) {
        let c = store.campaign;
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        if !force && last.is_some_and(|t| t.elapsed() < LIVE_EVERY) {
            return;
        }
        *last = Some(std::time::Instant::now());
        let states: Vec<_> = c.points.iter().map(|p| (p, store.state(p))).collect();
        let done: Vec<_> = states
            .iter()
            .filter(|(_, s)| s.is_done())
            .map(|(p, s)| (*p, s))
            .collect();
        let (table, _) = super::summary::summary_table(c, &done);
        let _ = crate::rerun::overview::log_figures(
            &self.rec,
            &figures(c, &table),
            &table_text(c, &table),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::archive::table::Column;

    /// The smoke campaign's axes with a known peak-Kv surface: the optimum is where a user
    /// must see it (the smallest value, at its axis values), whatever the row order.
    fn campaign() -> Campaign {
        let text = include_str!("../../runs/dong2016/smoke.toml");
        let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("runs/dong2016");
        Campaign::from_str(text, "smoke.toml", &base).unwrap()
    }

    fn table(kv: impl Fn(f64, f64) -> f64) -> Table {
        let (mut a, mut b, mut ids, mut v) = (vec![], vec![], vec![], vec![]);
        // Rows deliberately not in grid order.
        for (k, (x, y)) in [(9.0, 0.0), (0.0, 0.0), (6.0, 9.0), (6.0, 6.0)]
            .iter()
            .enumerate()
        {
            a.push(Some(*x));
            b.push(Some(*y));
            ids.push(Some(format!("r{k:05}")));
            v.push(Some(kv(*x, *y)));
        }
        let mut names: Vec<String> = ["run_id", "rho_stage1_um", "rho_stage2_um"]
            .map(String::from)
            .into();
        let mut columns = vec![Column::Str(ids), Column::F64(a), Column::F64(b)];
        for m in ["m1", "m2", "m3", "m4"] {
            names.push(format!("{m}_peak_kv"));
            columns.push(Column::F64(v.clone()));
        }
        Table {
            names,
            columns,
            metadata: Vec::new(),
        }
    }

    #[test]
    fn map_puts_each_value_in_its_cell_and_marks_the_minimum() {
        let c = campaign();
        let figs = figures(&c, &table(|x, y| 3.0 - 0.1 * x + 0.01 * y));
        assert_eq!(figs.len(), 2 + 4, "two stages, four meshes");
        let Figure::Map(m) = &figs[0] else {
            panic!("a 2-axis campaign draws maps: {:?}", figs[0])
        };
        assert_eq!(m.x_name, "rho_stage1_um");
        assert_eq!(m.grid.x, [0.0, 6.0, 9.0]);
        assert_eq!(m.grid.y, [0.0, 6.0, 9.0]);
        // (x = 6, y = 9) is column 1, row 2; unmeasured cells stay empty.
        assert_eq!(m.grid.z[2 * 3 + 1], Some(3.0 - 0.6 + 0.09));
        assert_eq!(m.grid.z[2 * 3 + 2], None);
        let marker = m.marker.as_ref().unwrap();
        assert_eq!(marker.at, (9.0, 0.0));
        assert!(
            marker.label.contains("r00000") && marker.label.contains("rho_stage1_um = 9"),
            "{}",
            marker.label
        );
    }

    #[test]
    fn curve_over_one_axis_is_sorted_and_marks_the_minimum() {
        let mut c = campaign();
        c.axes.truncate(1);
        let figs = figures(&c, &table(|x, _| (x - 6.0).powi(2) + 1.0));
        let Figure::Curve(k) = &figs[2] else {
            panic!("a 1-axis campaign draws curves: {:?}", figs[2])
        };
        assert_eq!(k.title, "m1_peak_kv over rho_stage1_um");
        let xs: Vec<f64> = k.series[0].points.iter().map(|p| p.0).collect();
        assert!(xs.windows(2).all(|w| w[0] <= w[1]), "{xs:?}");
        assert_eq!(k.marker.as_ref().unwrap().at, (6.0, 1.0));
    }

    #[test]
    fn table_text_keeps_the_columns_that_rank_runs() {
        let c = campaign();
        let text = table_text(&c, &table(|x, _| x));
        let header = text.lines().nth(2).unwrap();
        assert!(header.starts_with("run_id"), "{text}");
        assert!(
            header.contains("rho_stage2_um") && header.contains("m4_peak_kv"),
            "{header}"
        );
    }

    #[test]
    fn sweep_draws_curves_over_its_continuation_axis_one_series_per_branch() {
        // The second axis made a continuation axis: curves over it (not a map), one series
        // per value of the first axis and direction.
        let mut c = campaign();
        c.axes[1].continuation = Some(super::super::definition::Continuation::Both);
        let mut t = table(|x, y| x + y);
        t.names.push("direction".into());
        t.columns.push(Column::Str(
            ["up", "up", "down", "up"]
                .map(|d| Some(d.to_string()))
                .into(),
        ));
        let figs = figures(&c, &t);
        let Figure::Curve(k) = &figs[0] else {
            panic!("a sweep draws curves: {:?}", figs[0])
        };
        assert_eq!(k.x_name, "rho_stage2_um");
        let names: Vec<&str> = k.series.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "stage1_peak_kv (rho_stage1_um=0 up)",
                "stage1_peak_kv (rho_stage1_um=6 down)",
                "stage1_peak_kv (rho_stage1_um=6 up)",
                "stage1_peak_kv (rho_stage1_um=9 up)"
            ]
        );
    }
}
