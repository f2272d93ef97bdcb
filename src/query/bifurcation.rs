//! A campaign's Poincaré sections over one axis: the points of a bifurcation diagram
//! (`geardyn plot bifurcation`, the campaign overview). One point per section point of every
//! ok run, at the run's axis value; a period-n response gives n points per run, a non-periodic
//! one a cloud.

use crate::archive::Table;
use crate::archive::manifest::Direction;
use crate::error::{ArchiveError, Error};
use crate::query::sweep::{Series, series_over};
use crate::vocab::SectionQuantity;
use std::path::Path;

/// Which continuation branches a diagram draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branches {
    Up,
    Down,
    Both,
}

impl Branches {
    fn keeps(self, d: Option<Direction>) -> bool {
        match (self, d) {
            (Branches::Both, _) | (_, None) => true,
            (Branches::Up, Some(d)) => d == Direction::Up,
            (Branches::Down, Some(d)) => d == Direction::Down,
        }
    }
}

/// The axis a diagram or a band list runs over: `x` if given (it must be an axis), else the
/// campaign's only axis, else its continuation axis.
pub fn one_axis(
    manifest: &crate::archive::Manifest,
    dir: &Path,
    x: Option<&str>,
) -> Result<String, Error> {
    let axes: Vec<&str> = manifest.axes.iter().map(|a| a.name.as_str()).collect();
    let chosen = match (x, axes.as_slice()) {
        (Some(x), _) => Some(x),
        (None, [only]) => Some(*only),
        (None, _) => manifest
            .axes
            .iter()
            .find(|a| a.continuation.is_some())
            .map(|a| a.name.as_str()),
    };
    match chosen {
        Some(x) if axes.contains(&x) => Ok(x.to_string()),
        Some(x) => Err(ArchiveError::invalid(
            dir,
            format!(
                "--x `{x}` is no axis of the campaign (axes: {})",
                axes.join(", ")
            ),
        )
        .into()),
        None => Err(ArchiveError::invalid(
            dir,
            format!(
                "has {} axes and none is a continuation axis: choose one with --x",
                axes.len()
            ),
        )
        .into()),
    }
}

/// A section quantity as a diagram shows it: deflections in um, rates in mm/s (the size of a
/// tooth's deflection and of its rate at mesh frequencies).
pub fn display(q: SectionQuantity) -> (f64, &'static str) {
    match q {
        SectionQuantity::Deflection => (1e6, "um"),
        SectionQuantity::DeflectionRate => (1e3, "mm/s"),
    }
}

/// The diagram of `signal` (`<mesh>_deflection` or `<mesh>_deflection_rate`) over axis `x`
/// of a campaign's sections table: one series per value of the other axes and per direction
/// (those `branches` keeps), values in display units. Also returns the quantity.
pub fn bifurcation_series(
    sections: &Table,
    source: &Path,
    axes: &[String],
    meshes: &[&str],
    x: &str,
    signal: &str,
    branches: Branches,
) -> Result<(Vec<Series>, SectionQuantity), Error> {
    let Some((_, quantity)) = SectionQuantity::parse(signal, meshes) else {
        let known: Vec<String> = meshes
            .iter()
            .flat_map(|m| SectionQuantity::ALL.map(|q| q.column(m)))
            .collect();
        return Err(ArchiveError::invalid(
            source,
            format!(
                "--signal `{signal}` is no section column; the sections have {}",
                known.join(", ")
            ),
        )
        .into());
    };
    if !axes.iter().any(|a| a == x) {
        return Err(ArchiveError::invalid(
            source,
            format!(
                "--x `{x}` is no axis of the campaign (axes: {})",
                axes.join(", ")
            ),
        )
        .into());
    }
    let column = sections
        .column(signal)
        .ok_or_else(|| ArchiveError::invalid(source, format!("has no column `{signal}`")))?;
    let (factor, _) = display(quantity);
    let values: Vec<Option<f64>> = (0..sections.rows())
        .map(|i| column.f64(i).map(|v| v * factor))
        .collect();
    let series = series_over(sections, axes, x, &values)?
        .into_iter()
        .filter(|s| branches.keeps(s.direction))
        .collect();
    Ok((series, quantity))
}

/// The response over axis `x` of a campaign's summary, as bands: each run of consecutive
/// points (in x, per direction and value of the other axes) with the same class (a
/// subharmonic with its period, `subharmonic 2`). Columns: group (the other axes' values),
/// direction, from and to (x), response, runs.
pub fn response_bands(summary: &Table, axes: &[String], x: &str) -> Result<Table, Error> {
    use crate::archive::Column;
    use crate::vocab::{DIRECTION, RESPONSE, RESPONSE_PERIOD};
    let class = |r: usize| {
        let name = summary
            .column(RESPONSE)
            .map_or(String::new(), |c| c.text(r));
        match summary.column(RESPONSE_PERIOD).and_then(|c| c.f64(r)) {
            Some(n) if name == "subharmonic" => format!("{name} {n}"),
            _ => name,
        }
    };
    // The row index as the value: the series give each row's place in its band.
    let rows: Vec<Option<f64>> = (0..summary.rows()).map(|r| Some(r as f64)).collect();
    let mut cols: [Vec<Option<String>>; 3] = Default::default();
    let (mut from, mut to, mut runs) = (Vec::new(), Vec::new(), Vec::new());
    for s in series_over(summary, axes, x, &rows)? {
        let mut start = 0;
        for k in 1..=s.points.len() {
            let row = |j: usize| s.points[j].1 as usize;
            if k < s.points.len() && class(row(k)) == class(row(start)) {
                continue;
            }
            cols[0].push(Some(s.group.clone()));
            cols[1].push(s.direction.map(|d| d.name()));
            cols[2].push(Some(class(row(start))));
            from.push(Some(s.points[start].0));
            to.push(Some(s.points[k - 1].0));
            runs.push(Some((k - start) as i64));
            start = k;
        }
    }
    let [group, direction, response] = cols;
    let mut t = Table::default();
    t.push("group", Column::Str(group));
    t.push(DIRECTION, Column::Str(direction));
    t.push(format!("{x}_from"), Column::F64(from));
    t.push(format!("{x}_to"), Column::F64(to));
    t.push(RESPONSE, Column::Str(response));
    t.push(crate::vocab::RUNS, Column::I64(runs));
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::archive::Column;

    fn sections() -> Table {
        let mut t = Table::default();
        let speeds = [1.0, 1.0, 2.0, 2.0, 1.0, 2.0];
        t.push(
            "speed",
            Column::F64(speeds.iter().map(|&v| Some(v)).collect()),
        );
        let dirs = ["up", "up", "up", "up", "down", "down"];
        t.push(
            "direction",
            Column::Str(dirs.iter().map(|d| Some(d.to_string())).collect()),
        );
        let d = [1e-6, 2e-6, 3e-6, 3e-6, 5e-6, 6e-6];
        t.push(
            "m1_deflection",
            Column::F64(d.iter().map(|&v| Some(v)).collect()),
        );
        t
    }

    #[test]
    fn bands_are_runs_of_one_class_per_branch() {
        let mut t = Table::default();
        let x = [1.0, 2.0, 3.0, 4.0, 3.0, 1.0];
        t.push("speed", Column::F64(x.iter().map(|&v| Some(v)).collect()));
        let d = ["up", "up", "up", "up", "down", "down"];
        t.push(
            "direction",
            Column::Str(d.iter().map(|s| Some(s.to_string())).collect()),
        );
        let r = [
            "periodic",
            "subharmonic",
            "subharmonic",
            "periodic",
            "non_periodic",
            "non_periodic",
        ];
        t.push(
            "response",
            Column::Str(r.iter().map(|s| Some(s.to_string())).collect()),
        );
        t.push(
            "response_period",
            Column::I64(vec![Some(1), Some(2), Some(2), Some(1), None, None]),
        );
        let b = response_bands(&t, &["speed".to_string()], "speed").unwrap();
        let text: Vec<String> = (0..b.rows())
            .map(|i| {
                (1..b.names.len())
                    .map(|c| b.columns[c].text(i))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        assert_eq!(
            text,
            [
                "up 1 1 periodic 1",
                "up 2 3 subharmonic 2 2",
                "up 4 4 periodic 1",
                "down 1 3 non_periodic 2"
            ]
        );
    }

    #[test]
    fn every_section_point_is_a_point_of_its_branch() {
        let axes = ["speed".to_string()];
        let p = Path::new("c");
        let (s, q) = bifurcation_series(
            &sections(),
            p,
            &axes,
            &["m1"],
            "speed",
            "m1_deflection",
            Branches::Both,
        )
        .unwrap();
        assert_eq!(q, SectionQuantity::Deflection);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].direction, Some(Direction::Up));
        // Two points at speed 1 (a period-2 response), in um.
        let up: Vec<(f64, f64)> = s[0]
            .points
            .iter()
            .map(|&(x, y)| (x, (y * 1e3).round() / 1e3))
            .collect();
        assert_eq!(up, [(1.0, 1.0), (1.0, 2.0), (2.0, 3.0), (2.0, 3.0)]);
        let (down, _) = bifurcation_series(
            &sections(),
            p,
            &axes,
            &["m1"],
            "speed",
            "m1_deflection",
            Branches::Down,
        )
        .unwrap();
        assert_eq!(down.len(), 1);
        assert_eq!(down[0].direction, Some(Direction::Down));
        let bad = bifurcation_series(
            &sections(),
            p,
            &axes,
            &["m1"],
            "speed",
            "m1_kv",
            Branches::Both,
        );
        assert!(bad.unwrap_err().to_string().contains("m1_deflection_rate"));
        let bad = bifurcation_series(
            &sections(),
            p,
            &axes,
            &["m1"],
            "rho",
            "m1_deflection",
            Branches::Both,
        );
        assert!(bad.unwrap_err().to_string().contains("no axis"));
    }
}
