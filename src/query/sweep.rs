//! A campaign's summary as curves over one axis (`geardyn plot sweep`, the campaign overview):
//! the values of a column, stage columns folded from their meshes as the vocabulary says, one
//! series per value of the other axes and per continuation direction; and where the sweep
//! meets a resonance, from the modes the manifest stores.

use crate::archive::Table;
use crate::archive::manifest::{Direction, Manifest, MeshInfo};
use crate::error::{ArchiveError, Error};
use crate::vocab::{Column as Col, DIRECTION, MeshMetric};

/// The values of a column per row: a stored column as it is, a stage column (`stage1_peak_kv`)
/// folded from its meshes' columns. None: no such column, stored or derived.
pub fn column_values(t: &Table, meshes: &[MeshInfo], name: &str) -> Option<Vec<Option<f64>>> {
    if let Some(c) = t.column(name) {
        return Some((0..t.rows()).map(|i| c.f64(i)).collect());
    }
    let ids: Vec<&str> = meshes.iter().map(|m| m.id.as_str()).collect();
    match Col::parse(name, &ids)? {
        Col::Stage { stage, metric } => Some(stage_values(t, meshes, stage, metric)),
        Col::StagePeak { stage, stat } => Some(stage_peak_values(t, meshes, stage, stat)),
        _ => None,
    }
}

/// A stage's column of `metric` per run: its meshes' values folded as the vocabulary says (the
/// larger peak, the smaller minimum; None where one is missing, or for a metric with no stage
/// column).
pub fn stage_values(
    t: &Table,
    meshes: &[MeshInfo],
    stage: u32,
    metric: MeshMetric,
) -> Vec<Option<f64>> {
    let Some(fold) = metric.stage_fold() else {
        return vec![None; t.rows()];
    };
    let cols: Vec<Option<&crate::archive::Column>> = meshes
        .iter()
        .filter(|m| m.stage == stage)
        .map(|m| t.column(&Col::mesh(&m.id, metric).name()))
        .collect();
    (0..t.rows())
        .map(|i| fold.apply(cols.iter().map(|c| c.and_then(|c| c.f64(i)))))
        .collect()
}

/// A stage's per-cycle peak statistic per run: the largest of its meshes' (None where one is
/// missing).
pub fn stage_peak_values(
    t: &Table,
    meshes: &[MeshInfo],
    stage: u32,
    stat: crate::vocab::PeakStat,
) -> Vec<Option<f64>> {
    let cols: Vec<Option<&crate::archive::Column>> = meshes
        .iter()
        .filter(|m| m.stage == stage)
        .map(|m| t.column(&stat.mesh_column(&m.id).name()))
        .collect();
    (0..t.rows())
        .map(|i| crate::vocab::Fold::Max.apply(cols.iter().map(|c| c.and_then(|c| c.f64(i)))))
        .collect()
}

/// The rows of one series: the same values of the other axes and one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The other axes' values, `name=value` joined by spaces (empty over one axis).
    pub group: String,
    pub direction: Option<Direction>,
    /// (x, value) of the rows with both, ascending in x.
    pub points: Vec<(f64, f64)>,
}

/// `values` (one per row of `t`) over axis `x`, as one series per value of the other `axes`
/// and per direction: groups in text order, each up, then down, then without a direction.
pub fn series_over(
    t: &Table,
    axes: &[String],
    x: &str,
    values: &[Option<f64>],
) -> Result<Vec<Series>, Error> {
    let missing = |n: &str| ArchiveError::invalid(std::path::Path::new(n), "no such column");
    let xs = t.column(x).ok_or_else(|| missing(x))?;
    let others: Vec<(&str, &crate::archive::Column)> = axes
        .iter()
        .filter(|a| *a != x)
        .map(|a| {
            t.column(a)
                .map(|c| (a.as_str(), c))
                .ok_or_else(|| missing(a))
        })
        .collect::<Result<_, _>>()?;
    let dirs = t.column(DIRECTION);
    let group_of = |r: usize| {
        others
            .iter()
            .map(|(n, c)| format!("{n}={}", c.text(r)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let direction_of = |r: usize| dirs.and_then(|d| Direction::from_name(&d.text(r)));
    let mut groups: Vec<String> = (0..t.rows()).map(group_of).collect();
    groups.sort();
    groups.dedup();
    let mut out = Vec::new();
    for group in groups {
        for direction in [Some(Direction::Up), Some(Direction::Down), None] {
            let mut points: Vec<(f64, f64)> = (0..t.rows())
                .filter(|&r| direction_of(r) == direction && group_of(r) == group)
                .filter_map(|r| Some((xs.f64(r)?, values.get(r).copied().flatten()?)))
                .collect();
            if points.is_empty() {
                continue;
            }
            points.sort_by(|p, q| p.0.total_cmp(&q.0));
            out.push(Series {
                group: group.clone(),
                direction,
                points,
            });
        }
    }
    Ok(out)
}

/// One curve of a sweep figure.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCurve {
    /// The column and the group: `stage1_peak_kv rho_um=8` (the legend's entry).
    pub name: String,
    /// Colour index: one per column and group, the same up and down.
    pub colour: usize,
    /// Down sweeps are drawn dashed.
    pub direction: Option<Direction>,
    pub points: Vec<(f64, f64)>,
}

/// The curves of `ys` (summary or stage columns; each stage's peaks by default) over axis `x`
/// of a campaign; `with_min` adds each column's minimum Kv beside its peak.
pub fn sweep_curves(
    t: &Table,
    manifest: &Manifest,
    x: &str,
    ys: &[String],
    with_min: bool,
) -> Result<Vec<SweepCurve>, Error> {
    let axes: Vec<String> = manifest.axes.iter().map(|a| a.name.clone()).collect();
    let mut columns: Vec<(String, Vec<Option<f64>>)> = Vec::new();
    for y in ys {
        columns.push((y.clone(), values_of(t, manifest, y)?));
    }
    // The minima after every peak, so `--min` leaves the peaks' colours as they were.
    if with_min {
        for y in ys {
            let min = min_column(manifest, y)?;
            columns.push((min.clone(), values_of(t, manifest, &min)?));
        }
    }
    let mut curves = Vec::new();
    let mut colour = 0;
    for (label, values) in &columns {
        let mut last_group = None;
        for s in series_over(t, &axes, x, values)? {
            if last_group.as_ref().is_some_and(|g| *g != s.group) {
                colour += 1;
            }
            let name = if s.group.is_empty() {
                label.clone()
            } else {
                format!("{label} {}", s.group)
            };
            last_group = Some(s.group.clone());
            curves.push(SweepCurve {
                name,
                colour,
                direction: s.direction,
                points: s.points,
            });
        }
        if last_group.is_some() {
            colour += 1;
        }
    }
    Ok(curves)
}

impl SweepCurve {
    /// The name and the direction: `stage1_peak_kv rho_um=8 up`.
    pub fn label(&self) -> String {
        match self.direction {
            Some(d) => format!("{} {}", self.name, d.name()),
            None => self.name.clone(),
        }
    }
}

/// `column group direction`, leaving out what is empty.
pub fn series_label(column: &str, s: &Series) -> String {
    let mut parts = vec![column.to_string()];
    if !s.group.is_empty() {
        parts.push(s.group.clone());
    }
    if let Some(d) = s.direction {
        parts.push(d.name());
    }
    parts.join(" ")
}

fn values_of(t: &Table, manifest: &Manifest, name: &str) -> Result<Vec<Option<f64>>, Error> {
    column_values(t, &manifest.meshes, name).ok_or_else(|| {
        let mut known = t.names.clone();
        known.extend(stage_names(manifest));
        usage(format!(
            "no column `{name}` (columns: {})",
            known.join(", ")
        ))
    })
}

/// The stage peak columns a campaign can draw (derived, not stored).
pub fn stage_names(manifest: &Manifest) -> Vec<String> {
    let mut stages: Vec<u32> = manifest.meshes.iter().map(|m| m.stage).collect();
    stages.sort();
    stages.dedup();
    stages
        .into_iter()
        .map(|stage| {
            Col::Stage {
                stage,
                metric: MeshMetric::PeakKv,
            }
            .name()
        })
        .collect()
}

/// The minimum-Kv column beside a mesh's or a stage's peak-Kv column.
fn min_column(manifest: &Manifest, y: &str) -> Result<String, Error> {
    let ids: Vec<&str> = manifest.meshes.iter().map(|m| m.id.as_str()).collect();
    match Col::parse(y, &ids) {
        Some(c @ (Col::Mesh { metric, .. } | Col::Stage { metric, .. }))
            if metric == MeshMetric::PeakKv =>
        {
            c.with_metric(MeshMetric::MinKv)
                .map(|c| c.name())
                .ok_or_else(|| usage(format!("--min: `{y}` has no minimum column")))
        }
        _ => Err(usage(format!(
            "--min: `{y}` is not a mesh's or a stage's peak Kv"
        ))),
    }
}

/// A mode that a sweep marks where a mesh harmonic meets it: (index, natural frequency [Hz],
/// the stages whose meshes hold its strain energy).
pub type MarkedMode = (usize, f64, Vec<u32>);

/// The modes of the manifest worth marking on a speed sweep (damped, with at least
/// `min_mesh_strain` of their strain energy in the meshes), and each stage's mesh frequency per
/// rpm of the input. Empty when the archive predates stored modes.
pub fn resonance_inputs(
    manifest: &Manifest,
    min_mesh_strain: f64,
) -> (Vec<MarkedMode>, Vec<(u32, f64)>) {
    let stage_of = |id: &str| manifest.meshes.iter().find(|m| m.id == id).map(|m| m.stage);
    let modes = manifest
        .modes
        .iter()
        .filter(|m| m.damping_ratio.is_some() && m.mesh_strain_fraction >= min_mesh_strain)
        .map(|m| {
            let stages = m.meshes.iter().filter_map(|id| stage_of(id)).collect();
            (m.index, m.frequency_hz, stages)
        })
        .collect();
    let mut per_rpm: Vec<(u32, f64)> = Vec::new();
    for m in &manifest.meshes {
        if let Some(orders) = m.mesh_orders
            && !per_rpm.iter().any(|(s, _)| *s == m.stage)
        {
            per_rpm.push((m.stage, orders / 60.0));
        }
    }
    per_rpm.sort_by_key(|(s, _)| *s);
    (modes, per_rpm)
}

/// A bad choice of columns, as an input error.
fn usage(message: String) -> Error {
    Error::Usage(message)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::archive::Column;

    /// A speed sweep over two relief values, up and down, with the stage's two meshes.
    fn table() -> Table {
        let mut t = Table::default();
        let speeds = [1000.0, 2000.0, 3000.0];
        let mut rows: Vec<(f64, f64, &str)> = Vec::new();
        for rho in [0.0, 8.0] {
            for dir in ["up", "down"] {
                for s in speeds {
                    rows.push((s, rho, dir));
                }
            }
        }
        type Row<'a> = (f64, f64, &'a str);
        let col = |f: &dyn Fn(&Row) -> Option<f64>| Column::F64(rows.iter().map(f).collect());
        t.push("speed_rpm", col(&|r| Some(r.0)));
        t.push("rho_um", col(&|r| Some(r.1)));
        t.push(
            DIRECTION,
            Column::Str(rows.iter().map(|r| Some(r.2.to_string())).collect()),
        );
        // m1 peaks rise with speed; m2's are 0.1 higher on the way down; one m2 value missing.
        t.push("m1_peak_kv", col(&|r| Some(1.0 + r.0 / 1e4)));
        t.push(
            "m2_peak_kv",
            col(&|r| {
                (r.0 != 3000.0 || r.1 == 0.0)
                    .then_some(1.05 + r.0 / 1e4 + if r.2 == "down" { 0.1 } else { 0.0 })
            }),
        );
        t.push("m1_min_kv", col(&|r| Some(0.9 - r.0 / 1e5)));
        t.push("m2_min_kv", col(&|_| Some(0.8)));
        t
    }

    fn manifest() -> Manifest {
        let text = r#"{"geardyn_version":"0","campaign":"c","description":"","fingerprint":"","base_fingerprint":"","combine":"grid",
            "axes":[{"name":"speed_rpm","keys":["operating.input_speed_rpm"],"values":[1000.0,2000.0,3000.0],"continuation":"both"},
                    {"name":"rho_um","keys":["meshes.m1.modification.rho_um"],"values":[0.0,8.0]}],
            "meshes":[{"id":"m1","stage":1,"mesh_orders":27.0},{"id":"m2","stage":1,"mesh_orders":27.0}],
            "modes":[{"index":2,"frequency_hz":900.0,"family":"torsional","torsional_fraction":1.0,"lateral_fraction":0.0,"axial_fraction":0.0,
                      "gears":[],"damping_ratio":0.02,"mesh_strain_fraction":0.5,"meshes":["m2"]},
                     {"index":3,"frequency_hz":950.0,"family":"lateral","torsional_fraction":0.0,"lateral_fraction":1.0,"axial_fraction":0.0,
                      "gears":[],"damping_ratio":0.02,"mesh_strain_fraction":0.001,"meshes":[]}],
            "run_count":12,"run_ids":["r00000","r00011"],"started":"","ended":null,"status":{"ok":12,"failed":0,"missing":0},
            "output":{"formats":[],"every":1,"precision":"f64"},"rerun_sdk_version":"0.36.3"}"#;
        serde_json::from_str(text).unwrap()
    }

    #[test]
    fn stage_columns_fold_their_meshes() {
        let t = table();
        let m = manifest();
        let stage = column_values(&t, &m.meshes, "stage1_peak_kv").unwrap();
        // The larger of m1 and m2, and None where m2 is missing.
        assert_eq!(stage[0], Some(1.05 + 0.1));
        assert_eq!(stage[5], Some(1.05 + 0.3 + 0.1), "down: m2 + 0.1");
        assert_eq!(stage[8], None, "rho 8, 3000 rpm: m2 missing");
        let min = column_values(&t, &m.meshes, "stage1_min_kv").unwrap();
        assert_eq!(min[0], Some(0.8));
        assert!(
            column_values(&t, &m.meshes, "stage2_peak_kv")
                .unwrap()
                .iter()
                .all(Option::is_none)
        );
        assert_eq!(column_values(&t, &m.meshes, "nothing"), None);
    }

    #[test]
    fn min_leaves_the_peaks_colours_as_they_were() {
        let (t, m) = (table(), manifest());
        let ys = ["stage1_peak_kv".to_string(), "stage2_peak_kv".to_string()];
        let colours = |with_min| -> Vec<(String, usize)> {
            sweep_curves(&t, &m, "speed_rpm", &ys, with_min)
                .unwrap()
                .into_iter()
                .map(|c| (c.label(), c.colour))
                .collect()
        };
        let (plain, with_min) = (colours(false), colours(true));
        assert_eq!(with_min[..plain.len()], plain[..]);
        assert!(
            with_min[plain.len()..]
                .iter()
                .all(|(l, _)| l.contains("_min_kv"))
        );
    }

    #[test]
    fn curves_are_one_per_group_and_direction_with_one_colour_per_group() {
        let (t, m) = (table(), manifest());
        let c = sweep_curves(&t, &m, "speed_rpm", &["stage1_peak_kv".into()], true).unwrap();
        let labels: Vec<String> = c.iter().map(SweepCurve::label).collect();
        assert_eq!(
            labels,
            [
                "stage1_peak_kv rho_um=0 up",
                "stage1_peak_kv rho_um=0 down",
                "stage1_peak_kv rho_um=8 up",
                "stage1_peak_kv rho_um=8 down",
                "stage1_min_kv rho_um=0 up",
                "stage1_min_kv rho_um=0 down",
                "stage1_min_kv rho_um=8 up",
                "stage1_min_kv rho_um=8 down",
            ]
        );
        assert_eq!(
            c.iter().map(|c| c.colour).collect::<Vec<_>>(),
            [0, 0, 1, 1, 2, 2, 3, 3]
        );
        assert_eq!(c[1].direction, Some(Direction::Down));
        // Sorted in x; the missing point left out.
        assert_eq!(
            c[0].points.iter().map(|p| p.0).collect::<Vec<_>>(),
            [1000.0, 2000.0, 3000.0]
        );
        assert_eq!(c[2].points.len(), 2);
        assert!(sweep_curves(&t, &m, "speed_rpm", &["m1_mean_kv".into()], false).is_err());
        assert!(
            sweep_curves(&t, &m, "speed_rpm", &["rho_um".into()], true).is_err(),
            "--min of an axis"
        );
    }

    #[test]
    fn resonances_come_from_the_stored_modes() {
        let (modes, per_rpm) = resonance_inputs(&manifest(), 0.01);
        assert_eq!(
            modes,
            vec![(2, 900.0, vec![1])],
            "the mode the meshes barely strain is left out"
        );
        assert_eq!(per_rpm, vec![(1, 27.0 / 60.0)]);
    }
}
