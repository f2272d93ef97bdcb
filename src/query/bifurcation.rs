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
