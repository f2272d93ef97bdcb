//! Load sharing between the branches of a power-split train.
//!
//! **Branches.** Power flows from the input through the meshes in stages ([`crate::topology`]):
//! a stage with n >= 2 meshes divides (or gathers) the power over n parallel branches. Each
//! such stage is a [`BranchSet`]; a train without one (a single pair, a serial train) has no
//! load sharing to report.
//!
//! **The coefficient.** For mesh b of a set of n meshes, with F the mesh force along the line
//! of action and F_nom its nominal share (the Kv denominator, MODEL.md section 5):
//!
//! ```text
//! LSC_b = (F_b / F_nom,b) / ((1/n) sum_k F_k / F_nom,k)
//! ```
//!
//! which is `n F_b / sum_k F_k` when the branches' nominal forces are equal (the Dong train's
//! are), and averages to 1 over the set in every case. 1 is perfect sharing; 1.05 means the
//! branch carries 5 % more than its share.
//!
//! - *static*: from the static solution (mean mesh stiffness; per-pair meshes at t = 0);
//! - *dynamic*: the mean over the record (from the mean forces), and the largest and smallest
//!   over the record's whole windows of one mesh period of the set's first mesh, each window's
//!   from the forces integrated over it (an instantaneous ratio is meaningless when a branch
//!   is in free flight, and the mesh-phase stiffness swing is not a load-sharing error).

use crate::model::{MeshState, Model, ModelError, StaticLoad};
use serde::{Deserialize, Serialize};

/// A window in which the set carries less than this share of its nominal load on average is
/// not counted (the branches rattle in free flight; their ratio is noise): 5 %.
pub const MIN_WINDOW_LOAD_SHARE: f64 = 0.05;

/// Most window boundaries one integration step may cross (a step is a small fraction of a
/// mesh period; more means a grid coarser than any geardyn makes).
const MAX_WINDOWS_PER_STEP: usize = 64;

/// The meshes of one stage that share its power: indices into the model's meshes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BranchSet {
    pub stage: u32,
    pub meshes: Vec<usize>,
}

/// The branch sets of meshes with these stage numbers: every stage of two meshes or more.
pub fn branch_sets(stages: &[u32]) -> Vec<BranchSet> {
    let mut out: Vec<BranchSet> = Vec::new();
    for (s, &stage) in stages.iter().enumerate() {
        match out.iter_mut().find(|b| b.stage == stage) {
            Some(b) => b.meshes.push(s),
            None => out.push(BranchSet {
                stage,
                meshes: vec![s],
            }),
        }
    }
    out.retain(|b| b.meshes.len() >= 2);
    out.sort_by_key(|b| b.stage);
    out
}

/// The branch sets of `model`'s meshes ([`branch_sets`] of their stages).
pub fn branch_sets_of(model: &Model) -> Vec<BranchSet> {
    let stages: Vec<u32> = model.meshes.iter().map(|m| m.common.stage).collect();
    branch_sets(&stages)
}

/// LSC of each mesh of `set` from per-mesh loads `load` (forces, or forces integrated over a
/// window) and nominal forces; None when the set carries nothing on average (below
/// `floor` in units of the nominal force).
fn coefficients(set: &BranchSet, load: &[f64], nominal: &[f64], floor: f64) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(set.meshes.len());
    coefficients_into(set, load, nominal, floor, &mut out).then_some(out)
}

/// [`coefficients`] into `out` (cleared first; allocation-free once it has room): false, and
/// `out` empty, when the set carries nothing on average.
fn coefficients_into(
    set: &BranchSet,
    load: &[f64],
    nominal: &[f64],
    floor: f64,
    out: &mut Vec<f64>,
) -> bool {
    out.clear();
    let share = |s: usize| load[s] / nominal[s];
    let mean = set.meshes.iter().map(|&s| share(s)).sum::<f64>() / set.meshes.len() as f64;
    let carries = mean > floor && mean.is_finite();
    if carries {
        out.extend(set.meshes.iter().map(|&s| share(s) / mean));
    }
    carries
}

/// The load sharing of one mesh of a branch set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshLoadSharing {
    pub id: String,
    pub stage: u32,
    /// Branches of its stage.
    pub branches: u32,
    /// From the static solution (absent: it could not be solved).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub static_lsc: Option<f64>,
    /// From the mean forces over the record (absent: the stage carried nothing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_lsc: Option<f64>,
    /// Largest and smallest over the record's whole windows (absent: no window counted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_lsc: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_lsc: Option<f64>,
    /// Windows counted, and left out for carrying under [`MIN_WINDOW_LOAD_SHARE`].
    pub windows: u64,
    pub windows_unloaded: u64,
}

/// A row of the summary's `load_sharing` table (column names once, as `meshes`).
impl crate::rows::Row for MeshLoadSharing {
    #[allow(clippy::type_complexity)]
    type Values = (
        String,
        u32,
        u32,
        Option<f64>,
        Option<f64>,
        Option<f64>,
        Option<f64>,
        u64,
        u64,
    );

    fn columns() -> Vec<&'static str> {
        vec![
            "id",
            "stage",
            "branches",
            "static",
            "mean",
            "max",
            "min",
            "windows",
            "windows_unloaded",
        ]
    }

    fn to_values(&self) -> Self::Values {
        let Self {
            id,
            stage,
            branches,
            static_lsc,
            mean_lsc,
            max_lsc,
            min_lsc,
            windows,
            windows_unloaded,
        } = self;
        (
            id.clone(),
            *stage,
            *branches,
            *static_lsc,
            *mean_lsc,
            *max_lsc,
            *min_lsc,
            *windows,
            *windows_unloaded,
        )
    }

    fn from_values(v: Self::Values) -> Self {
        let (
            id,
            stage,
            branches,
            static_lsc,
            mean_lsc,
            max_lsc,
            min_lsc,
            windows,
            windows_unloaded,
        ) = v;
        Self {
            id,
            stage,
            branches,
            static_lsc,
            mean_lsc,
            max_lsc,
            min_lsc,
            windows,
            windows_unloaded,
        }
    }
}

impl MeshLoadSharing {
    /// One of its coefficients.
    pub fn get(&self, stat: crate::vocab::LscStat) -> Option<f64> {
        use crate::vocab::LscStat;
        match stat {
            LscStat::Static => self.static_lsc,
            LscStat::Mean => self.mean_lsc,
            LscStat::Max => self.max_lsc,
            LscStat::Min => self.min_lsc,
        }
    }
}

/// Static mesh forces of `model`, each mesh's LSC in its set (None where it is in none, or
/// the static solution failed).
pub fn static_lsc(model: &Model, sets: &[BranchSet]) -> Vec<Option<f64>> {
    let mut out = vec![None; model.meshes.len()];
    if sets.is_empty() {
        return out;
    }
    let Ok(q) = model.static_solution() else {
        return out;
    };
    let forces = model.static_mesh_forces_n(StaticLoad::Mean, &q);
    let nominal: Vec<f64> = model
        .meshes
        .iter()
        .map(|m| m.common.static_force_n)
        .collect();
    for set in sets {
        if let Some(c) = coefficients(set, &forces, &nominal, 0.0) {
            for (&s, lsc) in set.meshes.iter().zip(c) {
                out[s] = Some(lsc);
            }
        }
    }
    out
}

/// Instants of a quasi-static scan per reference mesh cycle, and at most in all.
pub const QUASI_STATIC_PER_CYCLE: u64 = 32;
pub const MAX_QUASI_STATIC_INSTANTS: u64 = 4096;

/// The quasi-static load sharing over the excitation period: the static state at each of
/// `instants` instants (every law with its stiffness, gap and excitation there), and each
/// branch mesh's smallest and largest coefficient over them.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiStatic {
    pub instants: u64,
    /// The span scanned [s]: the common period of the excitations (T_e), or as many
    /// reference cycles as [`MAX_QUASI_STATIC_INSTANTS`] allows.
    pub span_s: f64,
    /// Per mesh (None outside a branch set): (min, max).
    pub range: Vec<Option<(f64, f64)>>,
}

/// The quasi-static load sharing of `model`'s branch sets.
pub fn quasi_static(model: &Model, sets: &[BranchSet]) -> Result<QuasiStatic, ModelError> {
    let cycles = model
        .excitation_period_cycles
        .unwrap_or(1)
        .clamp(1, MAX_QUASI_STATIC_INSTANTS / QUASI_STATIC_PER_CYCLE);
    let instants = cycles * QUASI_STATIC_PER_CYCLE;
    let span_s = cycles as f64 * model.reference_period_s;
    let nominal: Vec<f64> = model
        .meshes
        .iter()
        .map(|m| m.common.static_force_n)
        .collect();
    let mut range: Vec<Option<(f64, f64)>> = vec![None; model.meshes.len()];
    for i in 0..instants {
        let load = StaticLoad::At {
            t_s: span_s * i as f64 / instants as f64,
        };
        let q = model.static_solution_for(load)?;
        let forces = model.static_mesh_forces_n(load, &q);
        for set in sets {
            let Some(c) = coefficients(set, &forces, &nominal, 0.0) else {
                continue;
            };
            for (&s, lsc) in set.meshes.iter().zip(c) {
                let r = range[s].get_or_insert((lsc, lsc));
                *r = (r.0.min(lsc), r.1.max(lsc));
            }
        }
    }
    Ok(QuasiStatic {
        instants,
        span_s,
        range,
    })
}

/// The dynamic load sharing of a record, window by window, allocated once (the stepping
/// loop feeds it and allocates nothing).
#[derive(Debug, Clone)]
pub struct LoadSharingTracker {
    sets: Vec<BranchSet>,
    /// Per set: its window (the period of its first mesh) and the time into the current one.
    window_s: Vec<f64>,
    into_s: Vec<f64>,
    /// Per set: windows counted and left out.
    windows: Vec<u64>,
    unloaded: Vec<u64>,
    /// Per mesh: force integrated over the current window, extreme window LSCs.
    impulse: Vec<f64>,
    max: Vec<f64>,
    min: Vec<f64>,
    /// Per mesh: the coefficient of the last window closed (NaN before the first, and after an
    /// unloaded one): the trajectory's `<mesh>_lsc`.
    last: Vec<f64>,
    nominal: Vec<f64>,
    /// Scratch for one set's coefficients.
    scratch: Vec<f64>,
}

impl LoadSharingTracker {
    pub fn new(model: &Model) -> Self {
        let sets = branch_sets_of(model);
        let window_s = sets
            .iter()
            .map(|b| model.meshes[b.meshes[0]].common.period_s)
            .collect();
        let nominal = model
            .meshes
            .iter()
            .map(|m| m.common.static_force_n)
            .collect();
        Self::with_sets(sets, window_s, nominal)
    }

    /// A tracker of these sets, with each set's window [s] and each mesh's nominal force [N].
    fn with_sets(sets: Vec<BranchSet>, window_s: Vec<f64>, nominal: Vec<f64>) -> Self {
        let n = nominal.len();
        let widest = sets.iter().map(|b| b.meshes.len()).max().unwrap_or(0);
        Self {
            window_s,
            into_s: vec![0.0; sets.len()],
            windows: vec![0; sets.len()],
            unloaded: vec![0; sets.len()],
            impulse: vec![0.0; n],
            max: vec![f64::NEG_INFINITY; n],
            min: vec![f64::INFINITY; n],
            last: vec![f64::NAN; n],
            nominal,
            scratch: Vec::with_capacity(widest),
            sets,
        }
    }

    /// A smooth interval of length dt from `start` to `end` (the force linear in between, as
    /// the trapezoid rule of the other metrics takes it), split where a window ends.
    #[inline]
    pub fn interval(&mut self, dt: f64, start: &[MeshState], end: &[MeshState]) {
        for k in 0..self.sets.len() {
            let mut from = 0.0;
            for _ in 0..MAX_WINDOWS_PER_STEP {
                let room = self.window_s[k] - self.into_s[k];
                let left = dt * (1.0 - from);
                if left < room {
                    self.accumulate(k, dt, from, 1.0, start, end);
                    self.into_s[k] += left;
                    break;
                }
                let to = from + room / dt;
                self.accumulate(k, dt, from, to, start, end);
                self.close_window(k);
                from = to;
            }
        }
    }

    /// Add the force integral over fractions [a, b] of the interval to set k's meshes.
    #[inline]
    fn accumulate(
        &mut self,
        k: usize,
        dt: f64,
        a: f64,
        b: f64,
        start: &[MeshState],
        end: &[MeshState],
    ) {
        for &s in &self.sets[k].meshes {
            let (f0, f1) = (start[s].force_n, end[s].force_n);
            self.impulse[s] += dt * ((b - a) * f0 + 0.5 * (b * b - a * a) * (f1 - f0));
        }
    }

    fn close_window(&mut self, k: usize) {
        let floor = MIN_WINDOW_LOAD_SHARE * self.window_s[k];
        let set = &self.sets[k];
        if coefficients_into(set, &self.impulse, &self.nominal, floor, &mut self.scratch) {
            for (&s, &lsc) in set.meshes.iter().zip(&self.scratch) {
                self.max[s] = self.max[s].max(lsc);
                self.min[s] = self.min[s].min(lsc);
                self.last[s] = lsc;
            }
            self.windows[k] += 1;
        } else {
            self.unloaded[k] += 1;
            set.meshes.iter().for_each(|&s| self.last[s] = f64::NAN);
        }
        for &s in &set.meshes {
            self.impulse[s] = 0.0;
        }
        self.into_s[k] = 0.0;
    }

    /// Mesh `s`'s coefficient over the last window closed (NaN before the first, after an
    /// unloaded one, and for a mesh of no branch set).
    #[inline]
    pub fn last_window(&self, s: usize) -> f64 {
        self.last.get(s).copied().unwrap_or(f64::NAN)
    }

    /// Every mesh of a branch set, with its static LSC (solved here) and its mean LSC
    /// from the record's mean forces (`mean_force_n`, per mesh). The unfinished last window
    /// is left out.
    pub fn finish(&self, model: &Model, mean_force_n: &[f64]) -> Vec<MeshLoadSharing> {
        let statics = static_lsc(model, &self.sets);
        let mut out = Vec::new();
        for (k, set) in self.sets.iter().enumerate() {
            let means = coefficients(set, mean_force_n, &self.nominal, 0.0);
            for (j, &s) in set.meshes.iter().enumerate() {
                let counted = self.windows[k] > 0;
                out.push(MeshLoadSharing {
                    id: model.meshes[s].common.id.clone(),
                    stage: set.stage,
                    branches: set.meshes.len() as u32,
                    static_lsc: statics[s],
                    mean_lsc: means.as_ref().map(|c| c[j]),
                    max_lsc: counted.then_some(self.max[s]),
                    min_lsc: counted.then_some(self.min[s]),
                    windows: self.windows[k],
                    windows_unloaded: self.unloaded[k],
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_of_two_meshes_or_more_are_branch_sets() {
        // The Dong train: two meshes per stage.
        assert_eq!(
            branch_sets(&[1, 1, 2, 2]),
            vec![
                BranchSet {
                    stage: 1,
                    meshes: vec![0, 1]
                },
                BranchSet {
                    stage: 2,
                    meshes: vec![2, 3]
                }
            ]
        );
        // A single pair and a serial train share nothing; a split after a serial stage does.
        assert!(branch_sets(&[1]).is_empty());
        assert!(branch_sets(&[1, 2, 3]).is_empty());
        assert_eq!(
            branch_sets(&[1, 2, 2, 2]),
            vec![BranchSet {
                stage: 2,
                meshes: vec![1, 2, 3]
            }]
        );
    }

    #[test]
    fn coefficients_average_to_one_and_reduce_to_n_f_over_the_sum() {
        let set = BranchSet {
            stage: 1,
            meshes: vec![0, 1, 2],
        };
        // Equal nominal forces: n F_b / sum F.
        let c = coefficients(&set, &[3.0, 2.0, 1.0], &[1.0; 3], 0.0).unwrap();
        assert_eq!(c, vec![1.5, 1.0, 0.5]);
        // Unequal nominal forces: each branch against its own share.
        let c = coefficients(&set, &[2.0, 1.0, 1.0], &[2.0, 1.0, 1.0], 0.0).unwrap();
        assert!(c.iter().all(|x| (x - 1.0).abs() < 1e-15), "{c:?}");
        let c = coefficients(&set, &[0.3, 0.9, 2.4], &[0.5, 1.0, 2.0], 0.0).unwrap();
        assert!((c.iter().sum::<f64>() / 3.0 - 1.0).abs() < 1e-15, "{c:?}");
        assert!(coefficients(&set, &[0.0; 3], &[1.0; 3], 0.0).is_none());
    }

    fn state(force_n: f64) -> MeshState {
        MeshState {
            force_n,
            ..Default::default()
        }
    }

    /// Steps of 0.013 s against windows of 1 s: every window boundary falls inside a step.
    fn track(forces: impl Fn(f64) -> [f64; 2], steps: usize) -> LoadSharingTracker {
        let set = BranchSet {
            stage: 1,
            meshes: vec![0, 1],
        };
        let mut t = LoadSharingTracker::with_sets(vec![set], vec![1.0], vec![1.0, 1.0]);
        let dt = 0.013;
        for i in 0..steps {
            let (a, b) = (forces(i as f64 * dt), forces((i + 1) as f64 * dt));
            t.interval(dt, &[state(a[0]), state(a[1])], &[state(b[0]), state(b[1])]);
        }
        t
    }

    #[test]
    fn windows_split_inside_a_step_integrate_exactly() {
        // A constant 60/40 split: every window's LSC is 1.2 and 0.8 (a force linear within a
        // step is integrated exactly, whatever fraction of the step a window takes).
        let t = track(|_| [1.2, 0.8], 1001);
        assert_eq!(t.windows[0], 13, "13.013 s: the unfinished 14th left out");
        for (s, want) in [(0, 1.2), (1, 0.8)] {
            assert!((t.max[s] - want).abs() < 1e-12 && (t.min[s] - want).abs() < 1e-12);
        }
        // Equal branches whose forces swing in opposite phase over each window: LSC 1 to the
        // trapezoid rule's error (steps of 1.3 % of the window).
        let t = track(
            |x| {
                let w = 0.5 * (std::f64::consts::TAU * x).sin();
                [1.0 + w, 1.0 - w]
            },
            1000,
        );
        assert!(
            (t.max[0] - 1.0).abs() < 2e-3 && (t.min[1] - 1.0).abs() < 2e-3,
            "{t:?}"
        );
        // A set in free flight (no force) counts no window.
        let t = track(|_| [0.0, 0.0], 500);
        assert_eq!((t.windows[0], t.unloaded[0]), (0, 6));
    }
}
