//! One vocabulary for what geardyn writes and reads back: the names of the summary, query and
//! trajectory columns, built from what they are (an owner and a metric) and parsed back into
//! it, the names no campaign axis may take, and the names of enum values on disk (their serde
//! names). Producers (metrics, the summary table, the Rerun properties) and consumers (query,
//! plots, the campaign overview) all go through here, so a column is spelled in one place.

use serde::{Deserialize, Serialize};

/// The time column of a trajectory.
pub const TIME: &str = "t";
/// Columns of a campaign summary (and of query results) that belong to no mesh.
pub const RUN_ID: &str = "run_id";
pub const STATUS: &str = "status";
pub const ERROR: &str = "error";
pub const DIRECTION: &str = "direction";
/// Query results: the archive a row came from, and the runs of a group.
pub const SOURCE: &str = "source";
pub const RUNS: &str = "runs";
/// The response class of a run (`periodic`, ...), its period in T_e, and its transient
/// residue ([`crate::response`]).
pub const RESPONSE: &str = "response";
pub const RESPONSE_PERIOD: &str = "response_period";
pub const TRANSIENT_RESIDUE: &str = "transient_residue";
/// The largest Lyapunov exponent [1/s], and its estimates over each half of the record.
pub const LYAPUNOV: &str = "lyapunov_per_s";
pub const LYAPUNOV_FIRST_HALF: &str = "lyapunov_first_half_per_s";
pub const LYAPUNOV_SECOND_HALF: &str = "lyapunov_second_half_per_s";
/// A section table's point index, in periods T_e from the start of the record.
pub const PERIOD: &str = "period";
/// A grouped query's best (smallest) value of a column over the group: `best_<column>`.
const BEST_PREFIX: &str = "best_";
const STAGE_PREFIX: &str = "stage";

/// A column of a distribution query (`geardyn query quantiles`): a statistic of one metric
/// over the runs of a group (the random draws at one point of the fixed axes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DistributionColumn {
    /// Runs of the group that failed or have no value of the metric.
    Failed,
    /// Runs whose response is not periodic (their extremes are samples, not exact values).
    NotPeriodic,
    Mean,
    Std,
    Min,
    Max,
    /// The nearest-rank quantile q = permille / 1000: `p5`, `p50`, `p97_5`.
    Quantile {
        permille: u32,
    },
    /// Runs whose value exceeds the limit, and that fraction with its 95 % Wilson interval.
    Exceeding,
    PAbove,
    PAboveLow,
    PAboveHigh,
}

impl DistributionColumn {
    pub fn name(self) -> String {
        match self {
            DistributionColumn::Failed => "failed".into(),
            DistributionColumn::NotPeriodic => "not_periodic".into(),
            DistributionColumn::Mean => "mean".into(),
            DistributionColumn::Std => "std".into(),
            DistributionColumn::Min => "min".into(),
            DistributionColumn::Max => "max".into(),
            DistributionColumn::Quantile { permille } => match permille % 10 {
                0 => format!("p{}", permille / 10),
                tenth => format!("p{}_{tenth}", permille / 10),
            },
            DistributionColumn::Exceeding => "exceeding".into(),
            DistributionColumn::PAbove => "p_above".into(),
            DistributionColumn::PAboveLow => "p_above_lo95".into(),
            DistributionColumn::PAboveHigh => "p_above_hi95".into(),
        }
    }
}

/// The name an enum value has on disk: its serde name (`"potential_energy"`, `"up"`), so a
/// message, a column value and a file all spell it the same way. A value that serialises to
/// something other than a string (never an enum of unit variants) gives its Debug text.
pub fn serde_name<T: Serialize + std::fmt::Debug>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        _ => format!("{value:?}"),
    }
}

/// A metric of one mesh over a run: one summary column per mesh, `<mesh>_<metric>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshMetric {
    PeakKv,
    PeakKvTimeS,
    MinKv,
    MinKvTimeS,
    MeanKv,
    RmsKv,
    MeanForceN,
    SeparationFraction,
    BackContactFraction,
}

impl MeshMetric {
    /// Table order (summary.json's mesh table, summary.parquet's columns per mesh).
    pub const ALL: [MeshMetric; 9] = [
        MeshMetric::PeakKv,
        MeshMetric::PeakKvTimeS,
        MeshMetric::MinKv,
        MeshMetric::MinKvTimeS,
        MeshMetric::MeanKv,
        MeshMetric::RmsKv,
        MeshMetric::MeanForceN,
        MeshMetric::SeparationFraction,
        MeshMetric::BackContactFraction,
    ];

    pub fn name(self) -> &'static str {
        match self {
            MeshMetric::PeakKv => "peak_kv",
            MeshMetric::PeakKvTimeS => "peak_kv_time_s",
            MeshMetric::MinKv => "min_kv",
            MeshMetric::MinKvTimeS => "min_kv_time_s",
            MeshMetric::MeanKv => "mean_kv",
            MeshMetric::RmsKv => "rms_kv",
            MeshMetric::MeanForceN => "mean_force_n",
            MeshMetric::SeparationFraction => "separation_fraction",
            MeshMetric::BackContactFraction => "back_contact_fraction",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            MeshMetric::PeakKvTimeS | MeshMetric::MinKvTimeS => "s",
            MeshMetric::MeanForceN => "N",
            MeshMetric::PeakKv
            | MeshMetric::MinKv
            | MeshMetric::MeanKv
            | MeshMetric::RmsKv
            | MeshMetric::SeparationFraction
            | MeshMetric::BackContactFraction => "1",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// How a stage's column combines its meshes' values; None: the metric has no stage column
    /// (a time or a mean of one mesh says nothing of the stage).
    pub fn stage_fold(self) -> Option<Fold> {
        match self {
            MeshMetric::PeakKv => Some(Fold::Max),
            MeshMetric::MinKv => Some(Fold::Min),
            MeshMetric::PeakKvTimeS
            | MeshMetric::MinKvTimeS
            | MeshMetric::MeanKv
            | MeshMetric::RmsKv
            | MeshMetric::MeanForceN
            | MeshMetric::SeparationFraction
            | MeshMetric::BackContactFraction => None,
        }
    }
}

/// Which statistic of a mesh's peak Kv: the record's peak (today's `peak_kv`), or the median or
/// A load-sharing coefficient of a branch mesh ([`crate::load_sharing`]): from the static
/// solution, from the record's mean forces, or the largest and smallest over its windows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LscStat {
    Static,
    Mean,
    Max,
    Min,
}

impl LscStat {
    pub const ALL: [LscStat; 4] = [LscStat::Static, LscStat::Mean, LscStat::Max, LscStat::Min];

    pub fn name(self) -> &'static str {
        match self {
            LscStat::Static => "static",
            LscStat::Mean => "mean",
            LscStat::Max => "max",
            LscStat::Min => "min",
        }
    }

    /// Its column of mesh `mesh`: `<mesh>_lsc_<stat>`.
    pub fn mesh_column(self, mesh: &str) -> Column {
        Column::MeshLsc {
            mesh: mesh.to_string(),
            stat: self,
        }
    }

    /// Its column of a stage: `stage<N>_lsc_<stat>`, the worst branch's.
    pub fn stage_column(self, stage: u32) -> Column {
        Column::StageLsc { stage, stat: self }
    }

    /// How a stage's branch coefficients fold into the stage's: the worst branch, which is the
    /// most loaded one except for `min`, the least loaded one's.
    pub fn stage_fold(self) -> Fold {
        match self {
            LscStat::Static | LscStat::Mean | LscStat::Max => Fold::Max,
            LscStat::Min => Fold::Min,
        }
    }
}

/// `lsc_<stat>`, the part of a column name after the mesh.
fn lsc_stat_name(stat: LscStat) -> String {
    format!("lsc_{}", stat.name())
}

/// A statistic of an axial force over the record (a helical train's `axial_forces`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxialStat {
    Mean,
    Min,
    Max,
}

impl AxialStat {
    pub const ALL: [AxialStat; 3] = [AxialStat::Mean, AxialStat::Min, AxialStat::Max];

    /// What follows the owner in its column: `axial_force_<stat>`.
    fn suffix(self) -> &'static str {
        match self {
            AxialStat::Mean => "axial_force_mean",
            AxialStat::Min => "axial_force_min",
            AxialStat::Max => "axial_force_max",
        }
    }

    /// Its column of a gear (its axial support's force) or a mesh (its axial component on the
    /// driven gear): `<owner>_axial_force_<stat>` [N].
    pub fn column(self, owner: &str) -> Column {
        Column::Axial {
            owner: owner.to_string(),
            stat: self,
        }
    }
}

/// 95th percentile of its per-cycle peaks (which settle when the response does not repeat).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PeakStat {
    Max,
    P95,
    P50,
}

impl PeakStat {
    pub const ALL: [PeakStat; 3] = [PeakStat::Max, PeakStat::P95, PeakStat::P50];

    pub fn name(self) -> String {
        serde_name(&self)
    }

    /// The column of this statistic of a mesh's peak: `m1_peak_kv`, `m1_peak_kv_p95`.
    pub fn mesh_column(self, mesh: &str) -> Column {
        match self {
            PeakStat::Max => Column::mesh(mesh, MeshMetric::PeakKv),
            stat => Column::MeshPeak {
                mesh: mesh.to_string(),
                stat,
            },
        }
    }

    /// The column of this statistic of a stage's peak (the largest of its meshes').
    pub fn stage_column(self, stage: u32) -> Column {
        match self {
            PeakStat::Max => Column::Stage {
                stage,
                metric: MeshMetric::PeakKv,
            },
            stat => Column::StagePeak { stage, stat },
        }
    }
}

/// How several values become one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fold {
    Max,
    Min,
}

impl Fold {
    /// The fold of the values; None if there are none, or if any is missing (a stage with a
    /// failed mesh has no peak).
    pub fn apply(self, values: impl IntoIterator<Item = Option<f64>>) -> Option<f64> {
        let mut out: Option<f64> = None;
        for v in values {
            let v = v?;
            out = Some(match (self, out) {
                (_, None) => v,
                (Fold::Max, Some(a)) => a.max(v),
                (Fold::Min, Some(a)) => a.min(v),
            });
        }
        out
    }
}

/// A metric of the whole run: one summary column each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RunMetric {
    Steps,
    RejectedSteps,
    RhsEvals,
    RecordStartS,
    RecordEndS,
    RigidModeDriftRad,
    WallTimeS,
}

impl RunMetric {
    pub const ALL: [RunMetric; 7] = [
        RunMetric::Steps,
        RunMetric::RejectedSteps,
        RunMetric::RhsEvals,
        RunMetric::RecordStartS,
        RunMetric::RecordEndS,
        RunMetric::RigidModeDriftRad,
        RunMetric::WallTimeS,
    ];

    pub fn name(self) -> &'static str {
        match self {
            RunMetric::Steps => "steps",
            RunMetric::RejectedSteps => "rejected_steps",
            RunMetric::RhsEvals => "rhs_evals",
            RunMetric::RecordStartS => "record_start_s",
            RunMetric::RecordEndS => "record_end_s",
            RunMetric::RigidModeDriftRad => "rigid_mode_drift_rad",
            RunMetric::WallTimeS => "wall_time_s",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            RunMetric::Steps | RunMetric::RejectedSteps | RunMetric::RhsEvals => "",
            RunMetric::RecordStartS | RunMetric::RecordEndS | RunMetric::WallTimeS => "s",
            RunMetric::RigidModeDriftRad => "rad",
        }
    }
}

/// A summary or query column other than an axis: what it holds and whose it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Column {
    RunId,
    Status,
    Error,
    Direction,
    Source,
    Runs,
    Response,
    ResponsePeriod,
    TransientResidue,
    Lyapunov,
    LyapunovFirstHalf,
    LyapunovSecondHalf,
    /// `<mesh>_<metric>`.
    Mesh {
        mesh: String,
        metric: MeshMetric,
    },
    /// `stage<N>_<metric>`: the stage's meshes folded by [`MeshMetric::stage_fold`].
    Stage {
        stage: u32,
        metric: MeshMetric,
    },
    /// `<mesh>_peak_kv_<stat>`: a statistic of the mesh's per-cycle peak Kv (p50, p95; the
    /// max is [`MeshMetric::PeakKv`]'s column, see [`PeakStat::mesh_column`]).
    MeshPeak {
        mesh: String,
        stat: PeakStat,
    },
    /// `stage<N>_peak_kv_<stat>`: the largest of the stage's meshes'.
    StagePeak {
        stage: u32,
        stat: PeakStat,
    },
    /// `<mesh>_lsc_<stat>`: a load-sharing coefficient of a branch mesh.
    MeshLsc {
        mesh: String,
        stat: LscStat,
    },
    /// `stage<N>_lsc_<stat>`: its branches' folded by [`LscStat::stage_fold`] (queries derive
    /// it from the mesh columns; the summary does not store it).
    StageLsc {
        stage: u32,
        stat: LscStat,
    },
    Run(RunMetric),
    /// `<owner>_axial_force_<stat>`: an axial force of a gear or mesh of a helical train [N].
    Axial {
        owner: String,
        stat: AxialStat,
    },
    /// `best_<column>`: the smallest value of a group of runs.
    Best(Box<Column>),
}

impl Column {
    /// The columns that belong to no mesh, stage or run metric.
    pub const FIXED: [Column; 12] = [
        Column::RunId,
        Column::Status,
        Column::Error,
        Column::Direction,
        Column::Source,
        Column::Runs,
        Column::Response,
        Column::ResponsePeriod,
        Column::TransientResidue,
        Column::Lyapunov,
        Column::LyapunovFirstHalf,
        Column::LyapunovSecondHalf,
    ];

    pub fn mesh(mesh: &str, metric: MeshMetric) -> Self {
        Column::Mesh {
            mesh: mesh.to_string(),
            metric,
        }
    }

    pub fn name(&self) -> String {
        match self {
            Column::RunId => RUN_ID.into(),
            Column::Status => STATUS.into(),
            Column::Error => ERROR.into(),
            Column::Direction => DIRECTION.into(),
            Column::Source => SOURCE.into(),
            Column::Runs => RUNS.into(),
            Column::Response => RESPONSE.into(),
            Column::ResponsePeriod => RESPONSE_PERIOD.into(),
            Column::TransientResidue => TRANSIENT_RESIDUE.into(),
            Column::Lyapunov => LYAPUNOV.into(),
            Column::LyapunovFirstHalf => LYAPUNOV_FIRST_HALF.into(),
            Column::LyapunovSecondHalf => LYAPUNOV_SECOND_HALF.into(),
            Column::Mesh { mesh, metric } => owned(mesh, metric.name()),
            Column::Stage { stage, metric } => {
                owned(&format!("{STAGE_PREFIX}{stage}"), metric.name())
            }
            Column::MeshPeak { mesh, stat } => owned(mesh, &peak_stat_name(*stat)),
            Column::MeshLsc { mesh, stat } => owned(mesh, &lsc_stat_name(*stat)),
            Column::StageLsc { stage, stat } => {
                owned(&format!("{STAGE_PREFIX}{stage}"), &lsc_stat_name(*stat))
            }
            Column::StagePeak { stage, stat } => {
                owned(&format!("{STAGE_PREFIX}{stage}"), &peak_stat_name(*stat))
            }
            Column::Run(m) => m.name().into(),
            Column::Axial { owner, stat } => owned(owner, stat.suffix()),
            Column::Best(c) => format!("{BEST_PREFIX}{}", c.name()),
        }
    }

    /// The column a name spells, given the meshes of the archive (ids may contain `_`, so the
    /// owner is found among them, not by splitting). None: an axis, or no column of geardyn.
    pub fn parse(name: &str, meshes: &[&str]) -> Option<Column> {
        if let Some(c) = Column::FIXED.into_iter().find(|c| c.name() == name) {
            return Some(c);
        }
        if let Some(m) = RunMetric::ALL.into_iter().find(|m| m.name() == name) {
            return Some(Column::Run(m));
        }
        if let Some(rest) = name.strip_prefix(BEST_PREFIX)
            && let Some(c) = Column::parse(rest, meshes)
        {
            return Some(Column::Best(Box::new(c)));
        }
        // The suffix names the statistic and the owner is what precedes it: a gear's or a
        // mesh's id, which the meshes alone do not list.
        for stat in AxialStat::ALL {
            if let Some(owner) = name
                .strip_suffix(stat.suffix())
                .and_then(|o| o.strip_suffix('_'))
                .filter(|o| !o.is_empty())
            {
                return Some(stat.column(owner));
            }
        }
        for mesh in meshes {
            let Some(what) = owned_part(name, mesh) else {
                continue;
            };
            if let Some(metric) = MeshMetric::from_name(what) {
                return Some(Column::mesh(mesh, metric));
            }
            if let Some(stat) = peak_stat_of(what) {
                return Some(Column::MeshPeak {
                    mesh: mesh.to_string(),
                    stat,
                });
            }
            if let Some(stat) = LscStat::ALL.into_iter().find(|s| lsc_stat_name(*s) == what) {
                return Some(stat.mesh_column(mesh));
            }
        }
        let rest = name.strip_prefix(STAGE_PREFIX)?;
        let (digits, what) = rest.split_once('_')?;
        let stage = digits
            .parse()
            .ok()
            .filter(|_| digits.bytes().all(|b| b.is_ascii_digit()))?;
        if let Some(stat) = peak_stat_of(what) {
            return Some(Column::StagePeak { stage, stat });
        }
        if let Some(stat) = LscStat::ALL.into_iter().find(|s| lsc_stat_name(*s) == what) {
            return Some(stat.stage_column(stage));
        }
        let metric = MeshMetric::from_name(what).filter(|m| m.stage_fold().is_some())?;
        Some(Column::Stage { stage, metric })
    }

    /// The same column of another metric (`m1_peak_kv` -> `m1_min_kv`); None for a column
    /// that has no metric.
    pub fn with_metric(&self, metric: MeshMetric) -> Option<Column> {
        match self {
            Column::Mesh { mesh, .. } => Some(Column::mesh(mesh, metric)),
            Column::Stage { stage, .. } => metric.stage_fold().map(|_| Column::Stage {
                stage: *stage,
                metric,
            }),
            Column::Best(c) => c.with_metric(metric).map(|c| Column::Best(Box::new(c))),
            Column::MeshPeak { .. }
            | Column::StagePeak { .. }
            | Column::MeshLsc { .. }
            | Column::StageLsc { .. } => None,
            Column::RunId
            | Column::Status
            | Column::Error
            | Column::Direction
            | Column::Source
            | Column::Runs
            | Column::Response
            | Column::ResponsePeriod
            | Column::TransientResidue
            | Column::Lyapunov
            | Column::LyapunovFirstHalf
            | Column::LyapunovSecondHalf
            | Column::Axial { .. }
            | Column::Run(_) => None,
        }
    }
}

/// Every column name a summary or a query result can have for these meshes and stages: no
/// campaign axis may take one.
pub fn reserved_names(meshes: &[&str], stages: &[u32]) -> Vec<String> {
    let mut columns = Column::FIXED.to_vec();
    for m in meshes {
        columns.extend(MeshMetric::ALL.map(|metric| Column::mesh(m, metric)));
        columns.extend(PeakStat::ALL.map(|stat| stat.mesh_column(m)));
        columns.extend(LscStat::ALL.map(|stat| stat.mesh_column(m)));
        columns.extend(AxialStat::ALL.map(|stat| stat.column(m)));
    }
    for &stage in stages {
        columns.extend(
            MeshMetric::ALL
                .into_iter()
                .filter(|m| m.stage_fold().is_some())
                .map(|metric| Column::Stage { stage, metric }),
        );
        columns.extend(PeakStat::ALL.map(|stat| stat.stage_column(stage)));
        columns.extend(LscStat::ALL.map(|stat| stat.stage_column(stage)));
    }
    columns.extend(RunMetric::ALL.map(Column::Run));
    // The section tables' own columns.
    let section: Vec<String> = [TIME.to_string(), PERIOD.to_string()]
        .into_iter()
        .chain(
            meshes
                .iter()
                .flat_map(|m| SectionQuantity::ALL.map(|q| q.column(m))),
        )
        .collect();
    let best: Vec<Column> = columns
        .iter()
        .filter(|c| {
            matches!(
                c,
                Column::Mesh { .. }
                    | Column::Stage { .. }
                    | Column::MeshPeak { .. }
                    | Column::StagePeak { .. }
            )
        })
        .map(|c| Column::Best(Box::new(c.clone())))
        .collect();
    columns
        .into_iter()
        .chain(best)
        .map(|c| c.name())
        .chain(section)
        .collect()
}

/// A quantity of a Poincaré section point, one column per mesh: `<mesh>_deflection` and
/// `<mesh>_deflection_rate` (a run's `section.parquet`, a campaign's `sections.parquet`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SectionQuantity {
    /// lambda - b [m]: the teeth are pressed together by that much (negative: apart).
    Deflection,
    /// Its rate [m/s].
    DeflectionRate,
}

impl SectionQuantity {
    pub const ALL: [SectionQuantity; 2] =
        [SectionQuantity::Deflection, SectionQuantity::DeflectionRate];

    pub fn name(self) -> &'static str {
        match self {
            SectionQuantity::Deflection => "deflection",
            SectionQuantity::DeflectionRate => "deflection_rate",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            SectionQuantity::Deflection => "m",
            SectionQuantity::DeflectionRate => "m/s",
        }
    }

    /// The column of this quantity of `mesh`.
    pub fn column(self, mesh: &str) -> String {
        owned(mesh, self.name())
    }

    /// The mesh (one of `meshes`) and quantity a section column names.
    pub fn parse<'a>(name: &str, meshes: &[&'a str]) -> Option<(&'a str, SectionQuantity)> {
        meshes.iter().find_map(|m| {
            let what = owned_part(name, m)?;
            Self::ALL
                .into_iter()
                .find(|q| q.name() == what)
                .map(|q| (*m, q))
        })
    }
}

/// Why a gear, shaft or mesh id would make a column name ambiguous, if it would: `stage<N>`
/// is a stage's column owner, and `best_...` a grouped query's prefix.
pub fn ambiguous_owner(id: &str) -> Option<String> {
    if id.starts_with(BEST_PREFIX) {
        return Some(format!(
            "`{id}` starts with `{BEST_PREFIX}`, which names a query's best-of-group columns"
        ));
    }
    let digits = id.strip_prefix(STAGE_PREFIX)?;
    (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())).then(|| {
        format!("`{id}` is the owner of the stage columns (`{id}_peak_kv`): choose another id")
    })
}

/// `peak_kv_p95`: the part after the owner of a per-cycle peak statistic's column (the max has
/// none of its own).
fn peak_stat_name(stat: PeakStat) -> String {
    format!("{}_{}", MeshMetric::PeakKv.name(), stat.name())
}

fn peak_stat_of(what: &str) -> Option<PeakStat> {
    PeakStat::ALL
        .into_iter()
        .filter(|s| *s != PeakStat::Max)
        .find(|s| peak_stat_name(*s) == what)
}

/// A trajectory column of a gear or a mesh: `<owner>_<quantity>` (`g1_x`, `m1_kv`).
pub fn trajectory_column(owner: &str, quantity: &str) -> String {
    owned(owner, quantity)
}

/// A per-pair force column: `<mesh>_pair<slot>_force`.
pub fn pair_force_column(mesh: &str, slot: usize) -> String {
    owned(mesh, &format!("pair{slot}_force"))
}

fn owned(owner: &str, what: &str) -> String {
    format!("{owner}_{what}")
}

/// What follows `<owner>_` in `name`, if the name is the owner's.
fn owned_part<'a>(name: &'a str, owner: &str) -> Option<&'a str> {
    name.strip_prefix(owner)?.strip_prefix('_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_round_trip_through_their_names() {
        // Mesh ids with `_`, and one that starts like another's column.
        let meshes = ["m1", "mesh_a", "m1_ring"];
        let mut all = vec![
            Column::RunId,
            Column::Direction,
            Column::Run(RunMetric::RigidModeDriftRad),
            Column::Stage {
                stage: 12,
                metric: MeshMetric::MinKv,
            },
        ];
        for m in meshes {
            all.extend(MeshMetric::ALL.map(|metric| Column::mesh(m, metric)));
            all.extend(LscStat::ALL.map(|stat| stat.mesh_column(m)));
        }
        all.extend(LscStat::ALL.map(|stat| stat.stage_column(3)));
        // Axial columns of gears too, whose ids the meshes do not list.
        all.extend(AxialStat::ALL.map(|stat| stat.column("g1_pinion")));
        assert_eq!(AxialStat::Min.column("m1").name(), "m1_axial_force_min");
        assert_eq!(LscStat::Max.stage_column(1).name(), "stage1_lsc_max");
        assert_eq!(
            LscStat::Mean.mesh_column("m1_ring").name(),
            "m1_ring_lsc_mean"
        );
        all.push(Column::Best(Box::new(Column::mesh(
            "m1_ring",
            MeshMetric::PeakKv,
        ))));
        for c in all {
            assert_eq!(
                Column::parse(&c.name(), &meshes),
                Some(c.clone()),
                "{}",
                c.name()
            );
        }
        assert_eq!(
            Column::mesh("mesh_a", MeshMetric::PeakKv).name(),
            "mesh_a_peak_kv"
        );
        assert_eq!(
            Column::Stage {
                stage: 1,
                metric: MeshMetric::PeakKv
            }
            .name(),
            "stage1_peak_kv"
        );
        // Axes and unknown names are no columns of geardyn.
        for other in [
            "rho_stage1_um",
            "m2_peak_kv",
            "stage1_mean_kv",
            "stage_peak_kv",
            "stagex_peak_kv",
        ] {
            assert_eq!(Column::parse(other, &meshes), None, "{other}");
        }
    }

    #[test]
    fn section_columns_round_trip() {
        let meshes = ["m1", "m1_ring"];
        for m in meshes {
            for q in SectionQuantity::ALL {
                assert_eq!(SectionQuantity::parse(&q.column(m), &meshes), Some((m, q)));
            }
        }
        assert_eq!(SectionQuantity::Deflection.column("m1"), "m1_deflection");
        assert_eq!(SectionQuantity::parse("m1_lambda", &meshes), None);
        let r = reserved_names(&["m1"], &[]);
        for name in ["t", "period", "m1_deflection", "m1_deflection_rate"] {
            assert!(r.iter().any(|n| n == name), "{name}");
        }
    }

    #[test]
    fn a_metric_swaps_within_its_owner() {
        let peak = Column::parse("stage2_peak_kv", &["m1"]).unwrap();
        assert_eq!(
            peak.with_metric(MeshMetric::MinKv).unwrap().name(),
            "stage2_min_kv"
        );
        assert_eq!(peak.with_metric(MeshMetric::MeanKv), None, "no stage mean");
        let m = Column::mesh("m1", MeshMetric::PeakKv);
        assert_eq!(
            m.with_metric(MeshMetric::MinKv).unwrap().name(),
            "m1_min_kv"
        );
        assert_eq!(Column::RunId.with_metric(MeshMetric::MinKv), None);
    }

    #[test]
    fn reserved_names_cover_every_column_of_a_summary_and_a_query() {
        let r = reserved_names(&["m1", "m2"], &[1, 2]);
        for name in [
            "run_id",
            "status",
            "error",
            "direction",
            "source",
            "runs",
            "m1_peak_kv",
            "m2_back_contact_fraction",
            "stage2_peak_kv",
            "stage1_min_kv",
            "best_stage1_peak_kv",
            "best_m1_min_kv",
            "steps",
            "wall_time_s",
        ] {
            assert!(r.iter().any(|x| x == name), "{name} not reserved");
        }
        assert!(!r.iter().any(|x| x == "rho_stage1_um"));
    }

    #[test]
    fn stage_folds_and_ambiguous_ids() {
        assert_eq!(Fold::Max.apply([Some(1.0), Some(3.0)]), Some(3.0));
        assert_eq!(Fold::Min.apply([Some(1.0), Some(3.0)]), Some(1.0));
        assert_eq!(Fold::Max.apply([Some(1.0), None]), None, "a missing mesh");
        assert_eq!(Fold::Max.apply([]), None);
        assert!(ambiguous_owner("stage1").is_some());
        assert!(ambiguous_owner("best_m1").is_some());
        for ok in ["stage", "stage_a", "m1", "stagecoach"] {
            assert_eq!(ambiguous_owner(ok), None, "{ok}");
        }
        assert_eq!(serde_name(&MeshMetric::PeakKvTimeS), "peak_kv_time_s");
        assert!(MeshMetric::ALL.iter().all(|m| serde_name(m) == m.name()));
    }
}
