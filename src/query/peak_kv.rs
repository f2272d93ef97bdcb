//! `geardyn query peak-kv`: peak Kv per mesh and per stage of every run, with its axis values,
//! optionally grouped by axes, and the optimum run of each stage.

use crate::archive::names::{RUNS_DIR, run_dir_name};
use crate::archive::{self, AxisValue, Column, RunStatus, Table, Target, Window};
use crate::error::{ArchiveError, Error};
use crate::response::ResponseKind;
use crate::vocab::{Column as Col, MeshMetric, PeakStat};
use indexmap::IndexMap;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One run's answer.
#[derive(Debug, Clone)]
struct Record {
    source: String,
    run_id: String,
    params: IndexMap<String, ParamValue>,
    status: String,
    /// A continuation sweep's chain direction (`up`, `down`), which tells apart the two runs
    /// at one speed.
    direction: Option<String>,
    /// The response class (None: an archive from before geardyn classified responses).
    response: Option<ResponseKind>,
    /// Mesh id -> (stage, peak Kv).
    peaks: IndexMap<String, (u32, Option<f64>)>,
}

#[derive(Debug, Clone, PartialEq)]
enum ParamValue {
    Num(f64),
    Text(String),
}

impl ParamValue {
    fn text(&self) -> String {
        match self {
            ParamValue::Num(x) => format!("{x}"),
            ParamValue::Text(s) => s.clone(),
        }
    }
}

pub struct Options {
    pub by: Vec<String>,
    pub from_trajectories: bool,
    pub sort: Option<String>,
    /// Which peak: the record's (`max`, the default) or the median or 95th percentile of the
    /// per-cycle peaks, which settle where the response does not repeat.
    pub stat: PeakStat,
}

/// The result table and the optimum lines.
pub fn peak_kv(paths: &[PathBuf], opts: &Options) -> Result<(Table, Vec<String>), Error> {
    let mut records = Vec::new();
    for p in paths {
        match archive::classify(p)? {
            Target::Campaign(dir) => records.extend(campaign_records(&dir, opts)?),
            Target::Run(dir) => records.push(run_record(&dir, opts)?),
        }
    }
    if records.is_empty() {
        let all: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        return Err(
            ArchiveError::not_found(Path::new(&all.join(", ")), "no completed runs here").into(),
        );
    }
    let notes = optimum_notes(&records, opts.stat);
    let mut table = if opts.by.is_empty() {
        per_run(&records, paths.len() > 1, opts.stat)
    } else {
        grouped(&records, &opts.by, opts.stat)?
    };
    if let Some(col) = &opts.sort {
        sort_by(&mut table, col)?;
    }
    Ok((table, notes))
}

/// Each stage's peak: its meshes' peaks folded as the vocabulary says (None if one is missing).
fn stage_peaks(r: &Record) -> BTreeMap<u32, Option<f64>> {
    let mut stages: BTreeMap<u32, Vec<Option<f64>>> = BTreeMap::new();
    for (stage, peak) in r.peaks.values() {
        stages.entry(*stage).or_default().push(*peak);
    }
    let fold = MeshMetric::PeakKv.stage_fold();
    stages
        .into_iter()
        .map(|(s, peaks)| (s, fold.and_then(|f| f.apply(peaks))))
        .collect()
}

fn campaign_records(dir: &Path, opts: &Options) -> Result<Vec<Record>, Error> {
    let from_trajectories = trajectories_for(opts)?;
    let summary = super::finished_summary(dir)?;
    let table = archive::read_table(&summary)?;
    let manifest = archive::read_manifest(dir)?;
    let col = |n: &str| {
        table
            .column(n)
            .ok_or_else(|| ArchiveError::invalid(&summary, format!("no column `{n}`")))
    };
    let (ids, status) = (col(crate::vocab::RUN_ID)?, col(crate::vocab::STATUS)?);
    check_summary(&summary, &table, &manifest, opts.stat)?;
    let mesh_ids: Vec<String> = manifest.meshes.iter().map(|m| m.id.clone()).collect();
    let mut out = Vec::new();
    for i in 0..table.rows() {
        let mut params = IndexMap::new();
        for a in &manifest.axes {
            let c = col(&a.name)?;
            params.insert(
                a.name.clone(),
                c.f64(i)
                    .map_or_else(|| ParamValue::Text(c.text(i)), ParamValue::Num),
            );
        }
        let run_id = ids.text(i);
        let recomputed = if from_trajectories && status.text(i) == RunStatus::Ok.as_str() {
            if !crate::names::is_run_id(&run_id) {
                return Err(ArchiveError::invalid(
                    &summary,
                    format!("row {i}: `{}` is not a run id", run_id.escape_debug()),
                )
                .into());
            }
            Some(trajectory_peaks(
                &dir.join(RUNS_DIR).join(run_dir_name(&run_id)),
                &mesh_ids,
            )?)
        } else {
            None
        };
        let mut peaks = IndexMap::new();
        for (k, m) in manifest.meshes.iter().enumerate() {
            let peak = match &recomputed {
                Some(p) => Some(p[k]),
                None => col(&opts.stat.mesh_column(&m.id).name())?.f64(i),
            };
            peaks.insert(m.id.clone(), (m.stage, peak));
        }
        out.push(Record {
            source: manifest.campaign.clone(),
            run_id,
            params,
            status: status.text(i),
            direction: table
                .column(crate::vocab::DIRECTION)
                .map(|c| c.text(i))
                .filter(|d| !d.is_empty()),
            response: table
                .column(crate::vocab::RESPONSE)
                .and_then(|c| ResponseKind::from_name(&c.text(i))),
            peaks,
        });
    }
    Ok(out)
}

/// summary.parquet is what geardyn writes, or refused (readers coerced a forged one silently:
/// text became empty, NaN was skipped by the optimum, a duplicated row was listed twice): run
/// ids and statuses are text, run ids unique, statuses `ok` or `failed`, and every peak of an
/// ok run a finite number.
fn check_summary(
    path: &Path,
    table: &Table,
    manifest: &archive::Manifest,
    stat: PeakStat,
) -> Result<(), ArchiveError> {
    let bad = |m: String| ArchiveError::invalid(path, format!("not a geardyn summary: {m}"));
    let text = |name: &str| match table.column(name) {
        Some(Column::Str(v)) => Ok(v),
        _ => Err(bad(format!("column `{name}` is not text"))),
    };
    let (ids, status) = (text(crate::vocab::RUN_ID)?, text(crate::vocab::STATUS)?);
    let mut seen = std::collections::HashSet::new();
    for (i, id) in ids.iter().enumerate() {
        let id = id.as_deref().unwrap_or("");
        if !seen.insert(id) {
            return Err(bad(format!(
                "row {i}: run `{}` is listed twice",
                id.escape_debug()
            )));
        }
    }
    for m in &manifest.meshes {
        let name = stat.mesh_column(&m.id).name();
        let Some(Column::F64(peaks)) = table.column(&name) else {
            return Err(bad(format!("column `{name}` is missing or not a number")));
        };
        for (i, (st, p)) in status.iter().zip(peaks).enumerate() {
            let ok = match st.as_deref() {
                Some(s) if s == RunStatus::Ok.as_str() => true,
                Some(s) if s == RunStatus::Failed.as_str() => false,
                other => return Err(bad(format!("row {i}: status {other:?}"))),
            };
            if ok && !p.is_some_and(f64::is_finite) {
                return Err(bad(format!("row {i}: `{name}` of an ok run is {p:?}")));
            }
        }
    }
    Ok(())
}

/// Whether to recompute the peaks from the trajectories: only the record's peak can be.
fn trajectories_for(opts: &Options) -> Result<bool, Error> {
    if opts.from_trajectories && opts.stat != PeakStat::Max {
        return Err(usage(format!(
            "--from-trajectories recomputes the record's peak (--stat max), not --stat {}",
            opts.stat.name()
        )));
    }
    Ok(opts.from_trajectories)
}

fn run_record(dir: &Path, opts: &Options) -> Result<Record, Error> {
    let from_trajectories = trajectories_for(opts)?;
    let s = archive::read_run_summary(dir)?
        .ok_or_else(|| ArchiveError::not_found(dir, "no summary.json: not a complete run"))?;
    let mut params = IndexMap::new();
    if let Some(id) = &s.run {
        for (k, v) in &id.params {
            params.insert(
                k.clone(),
                match v {
                    AxisValue::Int(_) | AxisValue::Float(_) => {
                        ParamValue::Num(v.as_f64().unwrap_or(f64::NAN))
                    }
                    other => ParamValue::Text(other.text()),
                },
            );
        }
    }
    let facts = s.facts.as_ref();
    let ids: Vec<String> = s.mesh_ids().iter().map(|m| m.to_string()).collect();
    let recomputed = if from_trajectories {
        Some(trajectory_peaks(dir, &ids)?)
    } else {
        None
    };
    let mut peaks = IndexMap::new();
    for (k, id) in ids.iter().enumerate() {
        let stage = facts.map_or(0, |f| f.meshes[k].stage);
        let peak = match &recomputed {
            Some(p) => Some(p[k]),
            None => s.metrics.as_ref().and_then(|m| match opts.stat {
                PeakStat::Max => m.meshes.get(k).map(|m| m.peak_kv),
                stat => m.cycle_peaks_of(id).map(|c| c.get(stat)),
            }),
        };
        peaks.insert(id.clone(), (stage, peak));
    }
    Ok(Record {
        source: dir.display().to_string(),
        run_id: s.run.as_ref().map(|r| r.run_id.clone()).unwrap_or_else(|| {
            dir.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        }),
        params,
        status: s.status.as_str().to_string(),
        direction: s.run.as_ref().and_then(|r| r.direction).map(|d| d.name()),
        response: s
            .metrics
            .as_ref()
            .and_then(|m| m.response.as_ref())
            .map(|r| r.class.kind()),
        peaks,
    })
}

/// Peak of `<mesh>_kv` of every mesh in one read of the trajectory file: at output
/// resolution, so it can miss the right-hand limits at jumps that the summaries include.
fn trajectory_peaks(run_dir: &Path, meshes: &[String]) -> Result<Vec<f64>, Error> {
    let path = archive::trajectory_path(run_dir)?;
    let kv = crate::sample::MeshQuantity::Kv.name();
    let columns: Vec<String> = meshes
        .iter()
        .map(|m| crate::vocab::trajectory_column(m, kv))
        .collect();
    let s = archive::read_signals(&path, &columns, Window::default())?;
    Ok(s.values
        .iter()
        .map(|v| v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        .collect())
}

/// One column per axis the records name, in order of first appearance: numbers where every
/// value is one, text otherwise.
fn param_columns(records: &[Record]) -> Vec<(String, Column)> {
    let mut params: Vec<String> = Vec::new();
    for r in records {
        for k in r.params.keys() {
            if !params.contains(k) {
                params.push(k.clone());
            }
        }
    }
    params
        .into_iter()
        .map(|p| {
            let vals: Vec<Option<&ParamValue>> = records.iter().map(|r| r.params.get(&p)).collect();
            let numeric = vals.iter().all(|v| !matches!(v, Some(ParamValue::Text(_))));
            let col = if numeric {
                Column::F64(
                    vals.iter()
                        .map(|v| match v {
                            Some(ParamValue::Num(x)) => Some(*x),
                            _ => None,
                        })
                        .collect(),
                )
            } else {
                Column::Str(vals.iter().map(|v| v.map(ParamValue::text)).collect())
            };
            (p, col)
        })
        .collect()
}

fn per_run(records: &[Record], with_source: bool, stat: PeakStat) -> Table {
    let mut t = Table::default();
    let mut push = |name: String, col: Column| t.push(name, col);
    if with_source {
        push(
            Col::Source.name(),
            Column::Str(records.iter().map(|r| Some(r.source.clone())).collect()),
        );
    }
    push(
        Col::RunId.name(),
        Column::Str(records.iter().map(|r| Some(r.run_id.clone())).collect()),
    );
    for (name, col) in param_columns(records) {
        push(name, col);
    }
    if records.iter().any(|r| r.direction.is_some()) {
        push(
            Col::Direction.name(),
            Column::Str(records.iter().map(|r| r.direction.clone()).collect()),
        );
    }
    push(
        Col::Status.name(),
        Column::Str(records.iter().map(|r| Some(r.status.clone())).collect()),
    );
    push(
        Col::Response.name(),
        Column::Str(
            records
                .iter()
                .map(|r| r.response.map(ResponseKind::name))
                .collect(),
        ),
    );
    for m in records[0].peaks.keys() {
        push(
            stat.mesh_column(m).name(),
            Column::F64(
                records
                    .iter()
                    .map(|r| r.peaks.get(m).and_then(|p| p.1))
                    .collect(),
            ),
        );
    }
    for stage in stage_peaks(&records[0]).keys() {
        push(
            stat.stage_column(*stage).name(),
            Column::F64(
                records
                    .iter()
                    .map(|r| stage_peaks(r).get(stage).copied().flatten())
                    .collect(),
            ),
        );
    }
    t
}

/// Group by axis values: per group the number of runs and the smallest peak of each column.
fn grouped(records: &[Record], by: &[String], stat: PeakStat) -> Result<Table, Error> {
    for b in by {
        if !records[0].params.contains_key(b) {
            let known: Vec<&str> = records[0].params.keys().map(String::as_str).collect();
            return Err(usage(format!(
                "--by {b}: no such axis (axes: {})",
                known.join(", ")
            )));
        }
    }
    let flat = per_run(records, false, stat);
    let mut groups: IndexMap<Vec<String>, Vec<usize>> = IndexMap::new();
    for (i, r) in records.iter().enumerate() {
        groups
            .entry(by.iter().map(|b| r.params[b].text()).collect())
            .or_default()
            .push(i);
    }
    let mut t = Table::default();
    for (j, b) in by.iter().enumerate() {
        let col = flat.column(b).expect("axis column");
        let firsts: Vec<usize> = groups.values().map(|g| g[0]).collect();
        t.names.push(b.clone());
        t.columns.push(match col {
            Column::F64(v) => Column::F64(firsts.iter().map(|&i| v[i]).collect()),
            _ => Column::Str(groups.keys().map(|k| Some(k[j].clone())).collect()),
        });
    }
    t.names.push(Col::Runs.name());
    t.columns.push(Column::I64(
        groups.values().map(|g| Some(g.len() as i64)).collect(),
    ));
    let meshes: Vec<&str> = records[0].peaks.keys().map(String::as_str).collect();
    for (name, col) in flat.names.iter().zip(&flat.columns) {
        let peak = match Col::parse(name, &meshes) {
            Some(c @ (Col::Mesh { metric, .. } | Col::Stage { metric, .. }))
                if metric == MeshMetric::PeakKv =>
            {
                Some(c)
            }
            Some(c @ (Col::MeshPeak { .. } | Col::StagePeak { .. })) => Some(c),
            _ => None,
        };
        if let Some(c) = peak {
            t.names.push(Col::Best(Box::new(c)).name());
            t.columns.push(Column::F64(
                groups
                    .values()
                    .map(|g| g.iter().filter_map(|&i| col.f64(i)).reduce(f64::min))
                    .collect(),
            ));
        }
    }
    Ok(t)
}

fn sort_by(t: &mut Table, name: &str) -> Result<(), Error> {
    let Some(col) = t.column(name).cloned() else {
        return Err(usage(format!(
            "--sort {name}: no such column (columns: {})",
            t.names.join(", ")
        )));
    };
    let mut order: Vec<usize> = (0..t.rows()).collect();
    order.sort_by(|&a, &b| match (col.f64(a), col.f64(b)) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => col.text(a).cmp(&col.text(b)),
    });
    for c in &mut t.columns {
        *c = c.reordered(&order);
    }
    Ok(())
}

/// A bad command-line choice, as an input error.
fn usage(message: String) -> Error {
    Error::Usage(message)
}

/// "optimum stage 1: run r00185 (rho_stage1_um = 8, rho_stage2_um = 10): peak Kv 1.6414".
fn optimum_notes(records: &[Record], stat: PeakStat) -> Vec<String> {
    let which = match stat {
        PeakStat::Max => "peak Kv".to_string(),
        stat => format!("{} of the cycle peaks' Kv", stat.name()),
    };
    let stages: Vec<u32> = stage_peaks(&records[0]).keys().copied().collect();
    let mut notes = Vec::new();
    for s in stages {
        let best = records
            .iter()
            .filter(|r| r.status == RunStatus::Ok.as_str())
            .filter_map(|r| stage_peaks(r).get(&s).copied().flatten().map(|p| (p, r)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((peak, r)) = best {
            let params: Vec<String> = r
                .params
                .iter()
                .map(|(k, v)| format!("{k} = {}", v.text()))
                .collect();
            let meshes: Vec<String> = r
                .peaks
                .iter()
                .filter(|(_, (st, _))| *st == s)
                .map(|(m, (_, p))| format!("{m} {:.4}", p.unwrap_or(f64::NAN)))
                .collect();
            let sample = match r.response.and_then(|k| Some((k, k.caution()?))) {
                Some((k, why)) => format!(" [{}: {why}]", k.name()),
                None => String::new(),
            };
            // Over several campaigns, say whose run it is.
            let of = if records.iter().any(|o| o.source != r.source) {
                format!(" of {}", r.source)
            } else {
                String::new()
            };
            notes.push(format!(
                "optimum stage {s}: run {}{of} ({}): {which} {peak:.4} ({}){sample}",
                r.run_id,
                if params.is_empty() {
                    r.source.clone()
                } else {
                    params.join(", ")
                },
                meshes.join(", ")
            ));
        }
    }
    notes
}
