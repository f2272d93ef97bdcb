//! `geardyn query load-sharing`: the load-sharing coefficients of every branch mesh of every
//! run (static, mean, max and min over the windows), each stage's worst branch, with the run's
//! axis values and response class, from summary.parquet or a run's summary.json.

use crate::archive::{self, Column, Table, Target};
use crate::error::{ArchiveError, Error};
use crate::response::ResponseKind;
use crate::vocab::{DIRECTION, LscStat, RESPONSE, RUN_ID, SOURCE, STATUS};
use std::path::Path;

/// The table of a campaign or run directory, and notes on what its extremes are.
pub fn load_sharing(path: &Path) -> Result<(Table, Vec<String>), Error> {
    let table = match archive::classify(path)? {
        Target::Campaign(dir) => campaign_table(&dir)?,
        Target::Run(dir) => run_table(&dir)?,
    };
    let not_periodic = table.column(RESPONSE).map_or(0, |c| {
        (0..table.rows())
            .filter(|&i| {
                let r = c.text(i);
                !r.is_empty() && r != ResponseKind::Periodic.name()
            })
            .count()
    });
    let mut notes = vec![
        "LSC: a branch's load over its equal share (1 is perfect sharing); static from the static solution, mean from the record's mean forces, max and min over the record's windows of one mesh period; stage<N>_lsc_max is the stage's most loaded branch".to_string(),
    ];
    if not_periodic > 0 {
        notes.push(format!(
            "{not_periodic} run(s) did not repeat: their max and min are levels over the windows recorded, samples that move with round-off, not exact values"
        ));
    }
    Ok((table, notes))
}

/// The branch meshes (those with load-sharing columns) of a summary, by stage, in mesh order.
fn branch_meshes<'a>(t: &Table, meshes: &'a [(String, u32)]) -> Vec<&'a (String, u32)> {
    meshes
        .iter()
        .filter(|(m, _)| t.column(&LscStat::Static.mesh_column(m).name()).is_some())
        .collect()
}

fn campaign_table(dir: &Path) -> Result<Table, Error> {
    let path = super::finished_summary(dir)?;
    let summary = archive::read_table(&path)?;
    let manifest = archive::read_manifest(dir)?;
    let meshes: Vec<(String, u32)> = manifest
        .meshes
        .iter()
        .map(|m| (m.id.clone(), m.stage))
        .collect();
    let mut names: Vec<String> = vec![RUN_ID.into()];
    names.extend(manifest.axes.iter().map(|a| a.name.clone()));
    names.extend([DIRECTION.to_string(), STATUS.into(), RESPONSE.into()]);
    let mut t = Table::default();
    for n in names {
        if let Some(c) = summary.column(&n) {
            t.push(n, c.clone());
        }
    }
    push_coefficients(&mut t, &summary, &meshes, &path)?;
    Ok(t)
}

/// Every branch mesh's four coefficients, then each stage's worst branch.
fn push_coefficients(
    t: &mut Table,
    from: &Table,
    meshes: &[(String, u32)],
    path: &Path,
) -> Result<(), Error> {
    let branches = branch_meshes(from, meshes);
    if branches.is_empty() {
        return Err(ArchiveError::invalid(
            path,
            "no load-sharing columns: the train has no parallel branches (a stage of two meshes or more)",
        )
        .into());
    }
    for (m, _) in &branches {
        for stat in LscStat::ALL {
            let name = stat.mesh_column(m).name();
            if let Some(c) = from.column(&name) {
                t.push(name, c.clone());
            }
        }
    }
    let mut stages: Vec<u32> = branches.iter().map(|(_, s)| *s).collect();
    stages.sort_unstable();
    stages.dedup();
    for stage in stages {
        let stat = LscStat::Max;
        let cols: Vec<&Column> = branches
            .iter()
            .filter(|(_, s)| *s == stage)
            .filter_map(|(m, _)| from.column(&stat.mesh_column(m).name()))
            .collect();
        let fold = stat.stage_fold();
        let values = (0..from.rows())
            .map(|i| fold.apply(cols.iter().map(|c| c.f64(i))))
            .collect();
        t.push(stat.stage_column(stage).name(), Column::F64(values));
    }
    Ok(())
}

/// One run's row, from its summary.json.
fn run_table(dir: &Path) -> Result<Table, Error> {
    let s = archive::read_run_summary(dir)?
        .ok_or_else(|| ArchiveError::not_found(dir, "no summary.json: not a complete run"))?;
    let path = dir.join(crate::archive::names::SUMMARY_FILE);
    let rows = s.metrics.as_ref().map_or(&[][..], |m| &m.load_sharing[..]);
    let mut from = Table::default();
    for l in rows {
        for stat in LscStat::ALL {
            from.push(
                stat.mesh_column(&l.id).name(),
                Column::F64(vec![l.get(stat)]),
            );
        }
    }
    let meshes: Vec<(String, u32)> = rows.iter().map(|l| (l.id.clone(), l.stage)).collect();
    let mut t = Table::default();
    t.push(SOURCE, Column::Str(vec![Some(dir.display().to_string())]));
    if let Some(id) = &s.run {
        t.push(RUN_ID, Column::Str(vec![Some(id.run_id.clone())]));
    }
    let response = s.metrics.as_ref().and_then(|m| m.response.as_ref());
    t.push(
        RESPONSE,
        Column::Str(vec![response.map(|r| r.class.name())]),
    );
    push_coefficients(&mut t, &from, &meshes, &path)?;
    Ok(t)
}
