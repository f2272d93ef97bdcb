//! Run metrics at integration resolution (MODEL.md section 5): per mesh peak and minimum Kv
//! (right-hand limits after every jump included), mean force, RMS Kv, separation and back-side
//! contact fractions. Never computed from the decimated output.

use crate::model::mesh::{BACK_SIDE, SEPARATED};
use crate::model::{MeshState, Model};
use crate::vocab::{MeshMetric, PeakStat, RunMetric};
use serde::{Deserialize, Serialize};

/// The metrics of one mesh. Stored as a row of a small table ([`crate::rows`]),
/// whose columns come from [`MeshMetrics::fields`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshMetrics {
    pub id: String,
    pub peak_kv: f64,
    pub peak_kv_time_s: f64,
    pub min_kv: f64,
    pub min_kv_time_s: f64,
    pub mean_force_n: f64,
    pub mean_kv: f64,
    pub rms_kv: f64,
    /// Fraction of recorded time in free flight (F = 0).
    pub separation_fraction: f64,
    /// Fraction of recorded time in back-side contact.
    pub back_contact_fraction: f64,
}

/// Number of numeric metrics of a mesh.
pub const MESH_METRICS: usize = MeshMetric::ALL.len();

impl MeshMetrics {
    /// Every numeric metric with its value, in table order ([`MeshMetric::ALL`]).
    pub fn fields(&self) -> [(MeshMetric, f64); MESH_METRICS] {
        MeshMetric::ALL.map(|m| (m, self.value(m)))
    }

    /// The value of one metric. Exhaustive destructuring: a new field does not compile until
    /// it is a metric here (and so a column in summary.json and summary.parquet).
    pub fn value(&self, metric: MeshMetric) -> f64 {
        let Self {
            id: _,
            peak_kv,
            peak_kv_time_s,
            min_kv,
            min_kv_time_s,
            mean_force_n,
            mean_kv,
            rms_kv,
            separation_fraction,
            back_contact_fraction,
        } = self;
        *match metric {
            MeshMetric::PeakKv => peak_kv,
            MeshMetric::PeakKvTimeS => peak_kv_time_s,
            MeshMetric::MinKv => min_kv,
            MeshMetric::MinKvTimeS => min_kv_time_s,
            MeshMetric::MeanKv => mean_kv,
            MeshMetric::RmsKv => rms_kv,
            MeshMetric::MeanForceN => mean_force_n,
            MeshMetric::SeparationFraction => separation_fraction,
            MeshMetric::BackContactFraction => back_contact_fraction,
        }
    }

    /// The inverse of [`Self::fields`].
    pub fn from_values(id: String, v: [f64; MESH_METRICS]) -> Self {
        let [
            peak_kv,
            peak_kv_time_s,
            min_kv,
            min_kv_time_s,
            mean_kv,
            rms_kv,
            mean_force_n,
            separation_fraction,
            back_contact_fraction,
        ] = v;
        Self {
            id,
            peak_kv,
            peak_kv_time_s,
            min_kv,
            min_kv_time_s,
            mean_force_n,
            mean_kv,
            rms_kv,
            separation_fraction,
            back_contact_fraction,
        }
    }

    /// Column names of the stored table: `id`, then the numeric metrics.
    pub fn column_names() -> Vec<&'static str> {
        std::iter::once("id")
            .chain(MeshMetric::ALL.iter().map(|m| m.name()))
            .collect()
    }
}

impl RunMetrics {
    /// Every run-level metric with its value, in column order ([`RunMetric::ALL`]); counts as
    /// integers. Exhaustive destructuring: a new field has a column or does not compile.
    pub fn fields(&self) -> [(RunMetric, RunValue); 7] {
        let Self {
            meshes: _,
            steps,
            rejected_steps,
            rhs_evals,
            record_start_s,
            record_end_s,
            rigid_mode_drift_rad,
            wall_time_s,
            response: _,
            cycle_peaks: _,
            // Its own columns (the summary's lyapunov_*).
            lyapunov: _,
            // Told by record_start_s and record_end_s.
            auto_record: _,
            // Per mesh: its own columns (the summary's <mesh>_lsc_*).
            load_sharing: _,
            // Per gear and helical mesh: in summary.json (no campaign columns yet).
            axial_forces: _,
        } = self;
        let count = |v: u64| RunValue::Count(v);
        RunMetric::ALL.map(|m| {
            let v = match m {
                RunMetric::Steps => count(*steps),
                RunMetric::RejectedSteps => count(*rejected_steps),
                RunMetric::RhsEvals => count(*rhs_evals),
                RunMetric::RecordStartS => RunValue::Real(*record_start_s),
                RunMetric::RecordEndS => RunValue::Real(*record_end_s),
                RunMetric::RigidModeDriftRad => RunValue::Real(*rigid_mode_drift_rad),
                RunMetric::WallTimeS => RunValue::Real(*wall_time_s),
            };
            (m, v)
        })
    }
}

/// A run-level metric's value: a count or a real number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunValue {
    Count(u64),
    Real(f64),
}

impl crate::rows::Row for MeshMetrics {
    type Values = crate::rows::IdAndNumbers<MESH_METRICS>;

    fn columns() -> Vec<&'static str> {
        Self::column_names()
    }

    fn to_values(&self) -> Self::Values {
        crate::rows::IdAndNumbers(self.id.clone(), self.fields().map(|f| f.1))
    }

    fn from_values(crate::rows::IdAndNumbers(id, v): Self::Values) -> Self {
        Self::from_values(id, v)
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunMetrics {
    /// Stored as a table: column names once, a row per mesh.
    #[serde(with = "crate::rows")]
    pub meshes: Vec<MeshMetrics>,
    /// Accepted integration steps (sub-steps at breakpoints included).
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evals: u64,
    pub record_start_s: f64,
    pub record_end_s: f64,
    /// Change of the rigid-rotation modal coordinate over the run [rad of the input gear]:
    /// 0 to round-off when the output torque balances the input.
    pub rigid_mode_drift_rad: f64,
    pub wall_time_s: f64,
    /// Periodic, subharmonic, non-periodic or undetermined, from the section points of the
    /// record (absent in summaries written before geardyn classified responses).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response: Option<crate::response::Response>,
    /// Per mesh with a whole cycle in the record: the distribution of its per-cycle peak Kv
    /// (absent in summaries before geardyn kept it). A table, like `meshes`.
    #[serde(default, skip_serializing_if = "Vec::is_empty", with = "crate::rows")]
    pub cycle_peaks: Vec<CyclePeaks>,
    /// How far `[solver] record = "auto"` extended the record (absent: it did not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto_record: Option<AutoRecord>,
    /// The largest Lyapunov exponent (`[analysis] lyapunov = true` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<Lyapunov>,
    /// Per mesh of a stage shared by parallel branches: its load-sharing coefficients
    /// ([`crate::load_sharing`]; absent for a train without branches, and before geardyn
    /// reported them).
    #[serde(default, skip_serializing_if = "Vec::is_empty", with = "crate::rows")]
    pub load_sharing: Vec<crate::load_sharing::MeshLoadSharing>,
    /// Per gear of a helical mesh its axial support's force, and per helical mesh its axial
    /// component, over the record (absent for a spur train). A table, like `meshes`.
    #[serde(default, skip_serializing_if = "Vec::is_empty", with = "crate::rows")]
    pub axial_forces: Vec<AxialForce>,
}

/// Whose axial force a row of `axial_forces` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxialOwner {
    /// The force on the gear's axial support (thrust bearing), `<gear>_axial_force`.
    Gear,
    /// A helical mesh's axial component on its driven gear, `<mesh>_axial_force`.
    Mesh,
}

/// An axial force over the record's samples [N]: mean, smallest and largest (signed, along
/// +z).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxialForce {
    pub id: String,
    pub owner: AxialOwner,
    pub mean_n: f64,
    pub min_n: f64,
    pub max_n: f64,
}

impl crate::rows::Row for AxialForce {
    type Values = (String, AxialOwner, f64, f64, f64);

    fn columns() -> Vec<&'static str> {
        vec!["id", "owner", "mean_N", "min_N", "max_N"]
    }

    fn to_values(&self) -> Self::Values {
        let Self {
            id,
            owner,
            mean_n,
            min_n,
            max_n,
        } = self;
        (id.clone(), *owner, *mean_n, *min_n, *max_n)
    }

    fn from_values((id, owner, mean_n, min_n, max_n): Self::Values) -> Self {
        Self {
            id,
            owner,
            mean_n,
            min_n,
            max_n,
        }
    }
}

/// Running mean and extremes of the axial forces of the record's samples, in the order of
/// the channel layout's axial channels (gears, then meshes).
#[derive(Debug, Clone, Default)]
pub struct AxialTracker {
    /// The gears and meshes tracked, by index.
    gears: Vec<usize>,
    meshes: Vec<usize>,
    /// (id, owner, sum, min, max), gears first.
    rows: Vec<(String, AxialOwner, f64, f64, f64)>,
    samples: u64,
    /// Per gear, k_z z + c_z z' at the last sample (sized 0 for a spur train).
    bearing_n: Vec<f64>,
}

impl AxialTracker {
    /// The gears of helical meshes and the helical meshes of `model` (none for spur).
    pub fn new(model: &Model) -> Self {
        let axial = crate::sample::axial_gears(model.gears.len(), &model.meshes);
        let gears: Vec<usize> = (0..model.gears.len()).filter(|g| axial[*g]).collect();
        let meshes: Vec<usize> = (0..model.meshes.len())
            .filter(|s| model.meshes[*s].is_helical())
            .collect();
        let row = |id: &str, owner| (id.to_string(), owner, 0.0, f64::INFINITY, f64::NEG_INFINITY);
        let rows = gears
            .iter()
            .map(|g| row(&model.gears[*g].id, AxialOwner::Gear))
            .chain(
                meshes
                    .iter()
                    .map(|s| row(&model.meshes[*s].common.id, AxialOwner::Mesh)),
            )
            .collect();
        let n_bearing = if meshes.is_empty() {
            0
        } else {
            model.gears.len()
        };
        Self {
            gears,
            meshes,
            rows,
            samples: 0,
            bearing_n: vec![0.0; n_bearing],
        }
    }

    /// The support forces of the last sample, per gear (empty for a spur train).
    pub fn bearing_n(&self) -> &[f64] {
        &self.bearing_n
    }

    /// One recorded sample: displacements q, velocities v and the mesh samples.
    pub fn point(
        &mut self,
        model: &Model,
        (q, v): (&[f64], &[f64]),
        meshes: &[crate::sample::MeshSample],
    ) {
        if self.rows.is_empty() {
            return;
        }
        for (g, (f, gear)) in self.bearing_n.iter_mut().zip(&model.gears).enumerate() {
            let z = crate::model::dof_index(g, crate::model::Dof::Z);
            let [k, c] = gear.axial_support;
            *f = k * q[z] + c * v[z];
        }
        self.samples += 1;
        let bearing = &self.bearing_n;
        let values = self
            .gears
            .iter()
            .map(|g| bearing[*g])
            .chain(self.meshes.iter().map(|s| meshes[*s].axial_force_n));
        for (row, f) in self.rows.iter_mut().zip(values) {
            row.2 += f;
            row.3 = row.3.min(f);
            row.4 = row.4.max(f);
        }
    }

    pub fn finish(&self) -> Vec<AxialForce> {
        let n = self.samples.max(1) as f64;
        self.rows
            .iter()
            .filter(|_| self.samples > 0)
            .map(|(id, owner, sum, min, max)| AxialForce {
                id: id.clone(),
                owner: *owner,
                mean_n: sum / n,
                min_n: *min,
                max_n: *max,
            })
            .collect()
    }
}

/// The largest Lyapunov exponent of the record, and how far it converged
/// ([`crate::solver::lyapunov`] computes it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lyapunov {
    /// The mean growth rate of the twin's separation over the record [1/s].
    pub exponent_per_s: f64,
    /// The same over the first and over the second half of the record (absent under two
    /// intervals): their difference tells how far the estimate has converged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_half_per_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_half_per_s: Option<f64>,
    /// Pull-backs in the record, and the time between two (one reference mesh period) [s].
    pub intervals: u64,
    pub interval_s: f64,
}

/// A record that `[solver] record = "auto"` extended ([`crate::solver::auto_record`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutoRecord {
    /// Cycles recorded in all.
    pub record_cycles: u64,
    /// Whether the p95 settled (false: the bound was reached first).
    pub settled: bool,
    /// The largest relative change of a mesh's p95 over the last chunk.
    pub p95_change: f64,
}

impl RunMetrics {
    /// The per-cycle peaks of mesh `id`, if kept.
    pub fn cycle_peaks_of(&self, id: &str) -> Option<&CyclePeaks> {
        self.cycle_peaks.iter().find(|c| c.id == id)
    }
}

/// Running sums over the recorded window.
#[derive(Debug, Clone, Default)]
struct Acc {
    peak: f64,
    peak_t: f64,
    min: f64,
    min_t: f64,
    force_dt: f64,
    kv2_dt: f64,
    separated_dt: f64,
    back_dt: f64,
}

pub struct MetricsAccumulator {
    acc: Vec<Acc>,
    cycles: Vec<CycleTracker>,
    load_sharing: crate::load_sharing::LoadSharingTracker,
    static_force: Vec<f64>,
    duration: f64,
}

/// The peak Kv of each whole cycle of one mesh in the record (the first, begun before the
/// record, and the last, unfinished, are left out).
#[derive(Debug, Clone)]
struct CycleTracker {
    period_s: f64,
    phase: f64,
    /// The cycle the last point fell in (None before the record's first point).
    index: Option<i64>,
    /// Whether that cycle began inside the record.
    whole: bool,
    peak: f64,
    /// Allocated once for every whole cycle the record can hold.
    peaks: Vec<f64>,
}

impl CycleTracker {
    fn new(period_s: f64, phase: f64, record_s: f64) -> Self {
        let cycles = (record_s / period_s)
            .ceil()
            .clamp(0.0, MAX_CYCLE_PEAKS as f64) as usize;
        Self {
            period_s,
            phase,
            index: None,
            whole: false,
            peak: f64::NEG_INFINITY,
            peaks: Vec::with_capacity(cycles + 1),
        }
    }

    #[inline]
    fn point(&mut self, t: f64, kv: f64) {
        let index = (t / self.period_s + self.phase).floor() as i64;
        if self.index == Some(index) {
            self.peak = self.peak.max(kv);
            return;
        }
        if self.whole && self.peaks.len() < self.peaks.capacity() {
            self.peaks.push(self.peak);
        }
        self.whole = self.index.is_some();
        self.index = Some(index);
        self.peak = kv;
    }

    /// The distribution of the whole cycles' peaks, if there was a whole cycle.
    fn finish(&self, id: &str) -> Option<CyclePeaks> {
        let mut p = self.peaks.clone();
        p.sort_by(f64::total_cmp);
        // Nearest rank: the smallest value with at least q of the cycles at or below it.
        let rank = |q: f64| p[((q * p.len() as f64).ceil() as usize).clamp(1, p.len()) - 1];
        (!p.is_empty()).then(|| CyclePeaks {
            id: id.to_string(),
            cycles: p.len() as u64,
            p50: rank(0.5),
            p95: rank(0.95),
            max: p[p.len() - 1],
        })
    }
}

/// Most whole mesh cycles a mesh keeps the peak of (a longer record keeps its first ones).
const MAX_CYCLE_PEAKS: usize = 1 << 22;

/// The per-cycle peak Kv of one mesh over the record: the peak of every whole mesh cycle, as a
/// distribution. Unlike the record's single peak, its median and 95th percentile settle when
/// the response does not repeat (a non-periodic peak is a sample of it).
#[derive(Debug, Clone, PartialEq)]
pub struct CyclePeaks {
    pub id: String,
    /// Whole mesh cycles in the record.
    pub cycles: u64,
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
}

impl CyclePeaks {
    /// The value of one statistic.
    pub fn get(&self, stat: PeakStat) -> f64 {
        match stat {
            PeakStat::P50 => self.p50,
            PeakStat::P95 => self.p95,
            PeakStat::Max => self.max,
        }
    }
}

impl crate::rows::Row for CyclePeaks {
    type Values = (String, u64, f64, f64, f64);

    fn columns() -> Vec<&'static str> {
        vec!["id", "cycles", "p50", "p95", "max"]
    }

    fn to_values(&self) -> Self::Values {
        let Self {
            id,
            cycles,
            p50,
            p95,
            max,
        } = self;
        (id.clone(), *cycles, *p50, *p95, *max)
    }

    fn from_values((id, cycles, p50, p95, max): Self::Values) -> Self {
        Self {
            id,
            cycles,
            p50,
            p95,
            max,
        }
    }
}

impl MetricsAccumulator {
    /// Mesh `s`'s load-sharing coefficient over the last whole window of the record.
    #[inline]
    pub fn last_window_lsc(&self, s: usize) -> f64 {
        self.load_sharing.last_window(s)
    }

    pub fn new(model: &Model) -> Self {
        Self {
            load_sharing: crate::load_sharing::LoadSharingTracker::new(model),
            acc: vec![
                Acc {
                    peak: f64::NEG_INFINITY,
                    min: f64::INFINITY,
                    ..Default::default()
                };
                model.meshes.len()
            ],
            cycles: model
                .meshes
                .iter()
                .map(|m| {
                    let record_s = model.settings.record_cycles as f64 * model.reference_period_s;
                    CycleTracker::new(m.common.period_s, m.common.phase, record_s)
                })
                .collect(),
            static_force: model
                .meshes
                .iter()
                .map(|m| m.common.static_force_n)
                .collect(),
            duration: 0.0,
        }
    }

    /// Room for `extra_s` more of record (between chunks of the stepping loop, not in it).
    pub fn reserve_record(&mut self, extra_s: f64) {
        for c in &mut self.cycles {
            let more = (extra_s / c.period_s)
                .ceil()
                .clamp(0.0, MAX_CYCLE_PEAKS as f64) as usize;
            let room = MAX_CYCLE_PEAKS.saturating_sub(c.peaks.capacity());
            c.peaks.reserve_exact(more.min(room));
        }
    }

    /// An instant value (interval end, or the right-hand limit just after a jump).
    #[inline]
    pub fn point(&mut self, t: f64, states: &[MeshState]) {
        for (((a, c), st), f0) in self
            .acc
            .iter_mut()
            .zip(self.cycles.iter_mut())
            .zip(states)
            .zip(&self.static_force)
        {
            let kv = st.force_n / f0;
            c.point(t, kv);
            if kv > a.peak {
                a.peak = kv;
                a.peak_t = t;
            }
            if kv < a.min {
                a.min = kv;
                a.min_t = t;
            }
        }
    }

    /// A smooth interval of length dt between `start` and `end` states (trapezoid rule).
    #[inline]
    pub fn interval(&mut self, dt: f64, start: &[MeshState], end: &[MeshState]) {
        self.duration += dt;
        self.load_sharing.interval(dt, start, end);
        for (((a, s), e), f0) in self
            .acc
            .iter_mut()
            .zip(start)
            .zip(end)
            .zip(&self.static_force)
        {
            let half = 0.5 * dt;
            a.force_dt += half * (s.force_n + e.force_n);
            a.kv2_dt += half * ((s.force_n / f0).powi(2) + (e.force_n / f0).powi(2));
            let flag = |st: &MeshState, c: i8| if st.contact == c { 1.0 } else { 0.0 };
            a.separated_dt += half * (flag(s, SEPARATED) + flag(e, SEPARATED));
            a.back_dt += half * (flag(s, BACK_SIDE) + flag(e, BACK_SIDE));
        }
    }

    /// The load sharing of every mesh of a branch set (none for a train without one): static
    /// (solved here) and over the record, whose mesh metrics are `meshes`.
    pub fn load_sharing(
        &self,
        model: &Model,
        meshes: &[MeshMetrics],
    ) -> Vec<crate::load_sharing::MeshLoadSharing> {
        let mean_force: Vec<f64> = meshes.iter().map(|m| m.mean_force_n).collect();
        self.load_sharing.finish(model, &mean_force)
    }

    /// The per-cycle peak distribution of every mesh that had a whole cycle in the record.
    pub fn cycle_peaks(&self, model: &Model) -> Vec<CyclePeaks> {
        model
            .meshes
            .iter()
            .zip(&self.cycles)
            .filter_map(|(m, c)| c.finish(&m.common.id))
            .collect()
    }

    pub fn finish(&self, model: &Model) -> Vec<MeshMetrics> {
        let d = self.duration.max(f64::MIN_POSITIVE);
        model
            .meshes
            .iter()
            .zip(&self.acc)
            .map(|(m, a)| MeshMetrics {
                id: m.common.id.clone(),
                peak_kv: a.peak,
                peak_kv_time_s: a.peak_t,
                min_kv: a.min,
                min_kv_time_s: a.min_t,
                mean_force_n: a.force_dt / d,
                mean_kv: a.force_dt / d / m.common.static_force_n,
                rms_kv: (a.kv2_dt / d).sqrt(),
                separation_fraction: a.separated_dt / d,
                back_contact_fraction: a.back_dt / d,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_peaks_take_whole_cycles_and_nearest_ranks() {
        // Period 1 s; points every 0.1 s from 0.55 s: the cycle [0, 1) is begun before the
        // first point and [20, 21) unfinished, so the whole cycles are 1..=19, cycle k peaking
        // at k.
        let mut c = CycleTracker::new(1.0, 0.0, 21.0);
        for i in 0..=200 {
            let t = 0.55 + 0.1 * i as f64;
            let cycle = t.floor();
            c.point(t, cycle * (1.0 - (t - cycle - 0.5).abs()));
        }
        let p = c.finish("m1").unwrap();
        assert_eq!(p.cycles, 19);
        assert!((p.max - 19.0 * 0.95).abs() < 1e-9, "{p:?}");
        // Nearest rank: the 10th and the 19th of 19 ascending peaks (ceil(0.5 x 19) = 10,
        // ceil(0.95 x 19) = 19).
        assert!(
            (p.p50 - 10.0 * 0.95).abs() < 1e-9 && (p.p95 - p.max).abs() < 1e-12,
            "{p:?}"
        );
        assert!(
            CycleTracker::new(1.0, 0.0, 0.5).finish("m1").is_none(),
            "no whole cycle"
        );
    }
}
