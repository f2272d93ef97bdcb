//! A run's Poincaré section on disk: `section.parquet` in the run folder, one row per section
//! point (a period T_e of the record) with each mesh's deflection and rate, and a campaign's
//! `sections.parquet`, every ok run's points with its run id and axis values (so DuckDB reads
//! a bifurcation diagram with one query). Every name comes from the vocabulary.

use super::names::{META_SECTION_CLOCK, META_VERSION, SECTION_FILE};
use super::table::{Column, Table, read_table, write_table};
use crate::error::{ArchiveError, OutputError};
use crate::response::Section;
use crate::vocab::{PERIOD, SectionQuantity, TIME};
use std::path::Path;

/// Most rows a campaign's sections table takes from one run's file (a file with more is not
/// one of ours: a run keeps at most [`crate::response::MAX_SECTIONS`] points).
pub const MAX_RUN_SECTION_ROWS: usize = crate::response::MAX_SECTIONS as usize;

/// The section as a table: `period`, `t`, then `<mesh>_deflection` and
/// `<mesh>_deflection_rate` per mesh; and the units of its columns.
pub fn section_table(section: &Section, meshes: &[&str]) -> (Table, Vec<&'static str>) {
    let mut t = Table::default();
    let mut units = vec!["", "s"];
    let points: Vec<(u64, f64, &[f64])> = section.points().collect();
    t.push(
        PERIOD,
        Column::I64(
            points
                .iter()
                .map(|p| Some(i64::try_from(p.0).unwrap_or(i64::MAX)))
                .collect(),
        ),
    );
    t.push(
        TIME,
        Column::F64(points.iter().map(|p| Some(p.1)).collect()),
    );
    for (k, mesh) in meshes.iter().enumerate() {
        for (j, q) in SectionQuantity::ALL.into_iter().enumerate() {
            let values = points.iter().map(|p| Some(p.2[2 * k + j])).collect();
            t.push(q.column(mesh), Column::F64(values));
            units.push(q.unit());
        }
    }
    (t, units)
}

/// Write `dir/section.parquet`.
pub fn write_section(
    dir: &Path,
    section: &Section,
    meshes: &[&str],
    metadata: &[(String, String)],
) -> Result<(), OutputError> {
    let (table, units) = section_table(section, meshes);
    write_table(&dir.join(SECTION_FILE), &table, &units, |_| false, metadata)
}

/// A run folder's section table, if it has one (runs of older versions, and runs whose
/// excitations have no common period, have none).
pub fn read_section(run_dir: &Path) -> Result<Option<Table>, ArchiveError> {
    let path = run_dir.join(SECTION_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    super::checksum::verify(&path)?;
    let table = read_table(&path)?;
    if table.rows() > MAX_RUN_SECTION_ROWS {
        return Err(ArchiveError::invalid(
            &path,
            format!(
                "{} rows: more than a run keeps ({MAX_RUN_SECTION_ROWS})",
                table.rows()
            ),
        ));
    }
    Ok(Some(table))
}

/// The campaign's sections table: `ident` holds one row per run (its run id, axis values and
/// direction), `sections` each run's section table in the same order; each run's identity
/// is repeated over its points. Every section must have the columns of the first (one
/// campaign: the same meshes).
pub fn concat_sections(
    ident: &Table,
    sections: &[Table],
    dir: &Path,
) -> Result<Table, ArchiveError> {
    let Some(first) = sections.first() else {
        return Ok(Table::default());
    };
    let mut order = Vec::new();
    for (run, s) in sections.iter().enumerate() {
        if s.names != first.names {
            return Err(ArchiveError::invalid(
                dir,
                format!(
                    "a run's {SECTION_FILE} has the columns {:?}, another's {:?}",
                    s.names, first.names
                ),
            ));
        }
        order.extend(std::iter::repeat_n(run, s.rows()));
    }
    let mut out = Table::default();
    for (name, col) in ident.names.iter().zip(&ident.columns) {
        out.push(name.clone(), col.reordered(&order));
    }
    for (k, name) in first.names.iter().enumerate() {
        let mut col = first.columns[k].reordered(&[]);
        for s in sections {
            append_column(&mut col, &s.columns[k]);
        }
        out.push(name.clone(), col);
    }
    Ok(out)
}

/// Append `src` to `col` (the same column of another run: the same type, as geardyn writes it;
/// a value of another type is null).
fn append_column(col: &mut Column, src: &Column) {
    let n = src.len();
    match col {
        Column::F64(d) => d.extend((0..n).map(|i| src.f64(i))),
        Column::I64(d) => d.extend((0..n).map(|i| match src {
            Column::I64(s) => s[i],
            _ => None,
        })),
        Column::Str(d) => d.extend((0..n).map(|i| Some(src.text(i)))),
        Column::Bool(d) => d.extend((0..n).map(|i| match src {
            Column::Bool(s) => s[i],
            _ => None,
        })),
    }
}

/// The metadata of a section file: the version, and the clock of its points (`excitation`:
/// every T_e; `mesh:<id>`: every period of that mesh).
pub fn section_metadata(clock: &str) -> Vec<(String, String)> {
    vec![
        (META_VERSION.to_string(), crate::VERSION.to_string()),
        (META_SECTION_CLOCK.to_string(), clock.to_string()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> Section {
        Section {
            first_period: 3,
            period_steps: 10,
            record_start_step: 100,
            grid_step_s: 0.5,
            meshes: 2,
            values: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0],
        }
    }

    #[test]
    fn a_section_table_names_its_points() {
        let (t, units) = section_table(&section(), &["m1", "m2"]);
        assert_eq!(
            t.names,
            [
                "period",
                "t",
                "m1_deflection",
                "m1_deflection_rate",
                "m2_deflection",
                "m2_deflection_rate"
            ]
        );
        assert_eq!(units, ["", "s", "m", "m/s", "m", "m/s"]);
        assert_eq!(
            t.column("period"),
            Some(&Column::I64(vec![Some(3), Some(4)]))
        );
        // Step 100 + 3 x 10 = 130, 140 at 0.5 s.
        assert_eq!(
            t.column("t"),
            Some(&Column::F64(vec![Some(65.0), Some(70.0)]))
        );
        assert_eq!(
            t.column("m2_deflection_rate"),
            Some(&Column::F64(vec![Some(4.0), Some(8.0)]))
        );
    }

    #[test]
    fn runs_concatenate_with_their_identity_repeated() {
        let (s, _) = section_table(&section(), &["m1", "m2"]);
        let mut ident = Table::default();
        ident.push(
            "run_id",
            Column::Str(vec![Some("r1".into()), Some("r2".into())]),
        );
        ident.push("speed", Column::F64(vec![Some(1.0), Some(2.0)]));
        let t = concat_sections(&ident, &[s.clone(), s.clone()], Path::new("c")).unwrap();
        assert_eq!(t.rows(), 4);
        assert_eq!(
            t.column("speed"),
            Some(&Column::F64(vec![
                Some(1.0),
                Some(1.0),
                Some(2.0),
                Some(2.0)
            ]))
        );
        assert_eq!(
            t.column("period"),
            Some(&Column::I64(vec![Some(3), Some(4), Some(3), Some(4)]))
        );
        assert_eq!(t.names.len(), 2 + 6);
        let mut other = s.clone();
        other.names[2] = "m3_deflection".into();
        assert!(concat_sections(&ident, &[s, other], Path::new("c")).is_err());
    }
}
