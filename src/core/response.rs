//! What kind of response a run had: periodic with the train's common excitation period T_e,
//! subharmonic (period n T_e), non-periodic, or undetermined (a window too short to tell), and
//! how far the transient had died out. A backlash train can be any of them, and a peak of a
//! non-periodic response is a sample that moves with round-off: the class says how far the
//! run's numbers can be trusted.
//!
//! The state is sampled at every T_e of the recorded window (a Poincaré section): each mesh's
//! deflection lambda and rate, compared between periods in units of each one's fluctuation
//! over the window (its standard deviation over every recorded step).

use crate::model::{MeshState, Model};
use serde::{Deserialize, Serialize};

/// Two section points of the same phase agree when every component differs by less than this
/// share of its fluctuation. Measured over 540 recorded cycles (10 T_e) at 100, 200 and 400
/// steps per period and with dopri5: the periodic Dong cases (reference rho = 0 and 9 um,
/// calibrated rho = 6 um) end at 2e-7 to 2e-6; the non-periodic calibrated rho = 0 case at
/// 0.65 to 2.3, and never settles. Three decades either side.
pub const SAME_STATE: f64 = 1e-3;
/// A subharmonic's consecutive periods differ by at least this much: a settled period-n orbit
/// differs by a finite amount (2.5 on the period-2 test pair), while a flip-type transient
/// still dying out (alternating, 2e-3 on the same pair 1000 rpm higher) matches itself two
/// periods apart sooner than one. Between the two, the run has not settled: non-periodic.
pub const DIFFERENT_STATE: f64 = 1e-2;
/// Most section points kept (a record of more periods keeps its last ones).
pub const MAX_SECTIONS: u64 = 1 << 16;
/// The longest subharmonic looked for, in periods T_e.
pub const MAX_SUBHARMONIC: u32 = 8;
/// A component whose fluctuation is below this share of its mean (or 1e-30 absolute) is taken
/// as constant: it is compared against its mean's round-off instead.
const CONSTANT: f64 = 1e-12;

/// The class of a run's response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "class", rename_all = "snake_case")]
pub enum ResponseClass {
    /// Repeats every T_e.
    Periodic,
    /// Repeats every n T_e (2 <= n <= [`MAX_SUBHARMONIC`]), and not every T_e.
    Subharmonic { n: u32 },
    /// Repeats at no n T_e up to `checked_up_to` (the longest the window can show, at most
    /// [`MAX_SUBHARMONIC`]).
    NonPeriodic { checked_up_to: u32 },
    /// The window holds fewer than 2 T_e (or the train has no common period within bounds):
    /// `cycles_needed` recorded cycles would tell (None: no common period).
    Undetermined { cycles_needed: Option<u64> },
}

/// The class without its details: what a summary table's `response` column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseKind {
    Periodic,
    Subharmonic,
    NonPeriodic,
    Undetermined,
}

impl ResponseKind {
    pub const ALL: [ResponseKind; 4] = [
        ResponseKind::Periodic,
        ResponseKind::Subharmonic,
        ResponseKind::NonPeriodic,
        ResponseKind::Undetermined,
    ];

    /// The name on disk (its serde name).
    pub fn name(self) -> String {
        crate::vocab::serde_name(&self)
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether a peak of such a response repeats every period (a result, not a sample).
    pub fn is_repeatable(self) -> bool {
        self.caution().is_none()
    }

    /// What a peak of such a response is, when it is not a result that repeats.
    pub fn caution(self) -> Option<&'static str> {
        match self {
            ResponseKind::Periodic | ResponseKind::Subharmonic => None,
            ResponseKind::NonPeriodic => {
                Some("a sample of a response that does not repeat, not a result")
            }
            ResponseKind::Undetermined => {
                Some("the record is too short to tell whether it repeats")
            }
        }
    }
}

impl ResponseClass {
    pub fn kind(&self) -> ResponseKind {
        match self {
            ResponseClass::Periodic => ResponseKind::Periodic,
            ResponseClass::Subharmonic { .. } => ResponseKind::Subharmonic,
            ResponseClass::NonPeriodic { .. } => ResponseKind::NonPeriodic,
            ResponseClass::Undetermined { .. } => ResponseKind::Undetermined,
        }
    }

    /// The class's name on disk (`periodic`, `subharmonic`, `non_periodic`, `undetermined`):
    /// the serde tag of [`ResponseClass`] and the name of its [`ResponseKind`].
    pub fn name(&self) -> String {
        self.kind().name()
    }

    /// The period in T_e, where there is one.
    pub fn period(&self) -> Option<u32> {
        match self {
            ResponseClass::Periodic => Some(1),
            ResponseClass::Subharmonic { n } => Some(*n),
            ResponseClass::NonPeriodic { .. } | ResponseClass::Undetermined { .. } => None,
        }
    }

    /// Whether a peak of this response is a result (the same every period), not a sample.
    pub fn is_repeatable(&self) -> bool {
        self.kind().is_repeatable()
    }
}

/// The response of a run.
// No deny_unknown_fields: serde cannot combine it with the flattened class.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Response {
    #[serde(flatten)]
    pub class: ResponseClass,
    /// Whole periods T_e in the recorded window.
    pub periods: u32,
    /// The largest difference of the last two periods' section points, in units of each
    /// component's fluctuation: how far the transient had died out (None: fewer than two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residue: Option<f64>,
}

impl Response {
    /// One line for a user: the class, the period T_e (`excitation_period_cycles`, the run's
    /// fact) and how settled the record was.
    pub fn describe(&self, excitation_period_cycles: Option<u64>) -> String {
        let te = excitation_period_cycles.map_or("no common excitation period".to_string(), |p| {
            format!("T_e = {p} cycles")
        });
        let residue = self.residue.map_or(String::new(), |r| {
            format!("; the last two periods differ by {r:.1e} of their fluctuation")
        });
        let what = match self.class {
            ResponseClass::Periodic => "periodic".to_string(),
            ResponseClass::Subharmonic { n } => format!("subharmonic, period {n} T_e"),
            ResponseClass::NonPeriodic { checked_up_to } => {
                format!("non_periodic (no period up to {checked_up_to} T_e)")
            }
            ResponseClass::Undetermined {
                cycles_needed: Some(c),
            } => format!("undetermined (record at least {c} cycles to tell)"),
            ResponseClass::Undetermined {
                cycles_needed: None,
            } => "undetermined (the excitations have no common period)".to_string(),
        };
        format!("{what}: {te}, {} periods recorded{residue}", self.periods)
    }

    /// Why the run's peaks are not results that repeat, if they are not.
    pub fn caution(&self) -> Option<String> {
        let kind = self.class.kind();
        kind.caution().map(|why| {
            format!(
                "the response is {}: its peak Kv is {why} (record more cycles, or read the peak as a level)",
                kind.name()
            )
        })
    }
}

/// A run's Poincaré section: the state at every T_e of the record (the last
/// [`MAX_SECTIONS`] points), as the archive stores it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Index of the first point kept, in periods T_e from the start of the record.
    pub first_period: u64,
    /// Grid steps per T_e, and the grid step where the record starts.
    pub period_steps: u64,
    pub record_start_step: u64,
    pub grid_step_s: f64,
    pub meshes: usize,
    /// Per point and mesh: the deflection lambda - b [m] (positive: the teeth are pressed
    /// together by that much) and its rate [m/s].
    pub values: Vec<f64>,
}

impl Section {
    /// A section of `meshes` meshes with no point (its table has the columns and no row).
    pub fn empty(meshes: usize) -> Self {
        Self {
            first_period: 0,
            period_steps: 1,
            record_start_step: 0,
            grid_step_s: 0.0,
            meshes,
            values: Vec::new(),
        }
    }

    /// The points: (period index from the start of the record, time [s], per mesh
    /// deflection and rate).
    pub fn points(&self) -> impl Iterator<Item = (u64, f64, &[f64])> {
        self.values
            .chunks_exact(2 * self.meshes.max(1))
            .enumerate()
            .map(|(j, v)| {
                let period = self.first_period + j as u64;
                let step = self.record_start_step + period * self.period_steps;
                (period, step as f64 * self.grid_step_s, v)
            })
    }

    pub fn len(&self) -> usize {
        self.values.len() / (2 * self.meshes.max(1))
    }

    /// Is this a section a run of `meshes` meshes keeps (read back from an archive)?
    pub fn check(&self, meshes: usize) -> Result<(), String> {
        let per_point = 2 * meshes.max(1);
        if self.meshes != meshes {
            return Err(format!("{} meshes, the campaign has {meshes}", self.meshes));
        }
        if !self.values.len().is_multiple_of(per_point) {
            return Err(format!(
                "{} values: not whole points of {per_point}",
                self.values.len()
            ));
        }
        if self.len() as u64 > MAX_SECTIONS {
            return Err(format!(
                "{} points, more than a run keeps ({MAX_SECTIONS})",
                self.len()
            ));
        }
        if self.period_steps == 0 || !(self.grid_step_s.is_finite() && self.grid_step_s >= 0.0) {
            return Err("no clock (zero steps per period, or a step that is no time)".into());
        }
        Ok(())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The last section points at one clock (every `period_steps` recorded grid steps), in a ring
/// allocated once (the stepping loop allocates nothing). The last ones are kept: the class and
/// the residue are read at the end of the window, and so are settled points.
#[derive(Debug, Clone)]
pub struct SectionRing {
    /// None: no such clock (no common excitation period).
    period_steps: Option<u64>,
    /// 2 x meshes values per point: each mesh's lambda and lambda'.
    ring: Vec<f64>,
    capacity: usize,
    /// Points seen.
    count: u64,
    comps: usize,
}

impl SectionRing {
    /// A ring for `points` points (at most [`MAX_SECTIONS`]) of `meshes` meshes.
    pub fn new(period_steps: Option<u64>, points: u64, meshes: usize) -> Self {
        let comps = 2 * meshes;
        let capacity = if period_steps.is_some() {
            points.min(MAX_SECTIONS) as usize
        } else {
            0
        };
        Self {
            period_steps,
            ring: Vec::with_capacity(capacity * comps),
            capacity,
            count: 0,
            comps,
        }
    }

    /// Room for `points` points in all (between chunks of the loop). A ring that has wrapped
    /// keeps its size.
    fn grow(&mut self, points: u64) {
        let points = points.min(MAX_SECTIONS) as usize;
        let wrapped = self.count > self.capacity as u64;
        if self.period_steps.is_some() && !wrapped && points > self.capacity {
            self.ring
                .reserve_exact((points - self.capacity) * self.comps);
            self.capacity = points;
        }
    }

    /// Room for `extra_steps` more recorded grid steps (between chunks of the loop).
    pub fn reserve_steps(&mut self, extra_steps: u64) {
        if let Some(p) = self.period_steps {
            self.grow(self.capacity as u64 + extra_steps / p.max(1));
        }
    }

    /// Is recorded grid step `k` (counted from the start of the record) a point?
    #[inline]
    pub fn is_section(&self, k: u64) -> bool {
        self.period_steps.is_some_and(|p| k.is_multiple_of(p))
    }

    /// A point: the mesh states now.
    pub fn push(&mut self, states: &[MeshState]) {
        if self.capacity == 0 {
            return;
        }
        let values = states.iter().flat_map(|s| [s.lambda_m, s.lambda_dot_m_s]);
        if self.ring.len() < self.capacity * self.comps {
            self.ring.extend(values);
        } else {
            let at = (self.count % self.capacity as u64) as usize * self.comps;
            for (slot, v) in self.ring[at..at + self.comps].iter_mut().zip(values) {
                *slot = v;
            }
        }
        self.count += 1;
    }

    /// The points kept, oldest first: each mesh's lambda and lambda' in mesh order.
    pub fn points(&self) -> impl Iterator<Item = &[f64]> {
        let kept = self.ring.len() / self.comps.max(1);
        let oldest = if self.count > kept as u64 {
            (self.count % kept.max(1) as u64) as usize
        } else {
            0
        };
        let (newer, older) = self.ring.split_at(oldest * self.comps);
        older
            .chunks_exact(self.comps.max(1))
            .chain(newer.chunks_exact(self.comps.max(1)))
    }

    /// The points for the archive (None: no such clock).
    pub fn to_section(&self, model: &Model) -> Option<Section> {
        let period_steps = self.period_steps?;
        let kept = self.ring.len() / self.comps.max(1);
        let mut values = Vec::with_capacity(self.ring.len());
        for point in self.points() {
            for (pair, m) in point.chunks_exact(2).zip(&model.meshes) {
                values.extend([pair[0] - m.common.half_backlash_m, pair[1]]);
            }
        }
        Some(Section {
            first_period: self.count - kept as u64,
            period_steps,
            record_start_step: model.settings.discard_cycles * model.grid.steps_per_mesh_period,
            grid_step_s: model.grid_step_s(),
            meshes: model.meshes.len(),
            values,
        })
    }
}

/// The stored section at every period of one mesh (`output.section = "mesh:<id>"`; None for
/// the default, whose points are the response's own).
pub fn mesh_section_ring(model: &Model) -> Option<SectionRing> {
    let s = model.section_mesh?;
    let n = model.grid.steps_per_mesh_period;
    // Validation and the grid make n a multiple of den.
    let period_steps = (n / s.den.max(1)).checked_mul(s.num).filter(|&p| p > 0);
    let points = period_steps.map_or(0, |p| {
        model.settings.record_cycles.saturating_mul(n) / p + 1
    });
    Some(SectionRing::new(period_steps, points, model.meshes.len()))
}

/// Collects the section points at every T_e and the fluctuation of every component over the
/// window.
#[derive(Debug, Clone)]
pub struct ResponseAccumulator {
    period_cycles: Option<u64>,
    record_cycles: u64,
    /// Per component (lambda, lambda' of every mesh): count, sum and sum of squares.
    n: f64,
    sum: Vec<f64>,
    sum2: Vec<f64>,
    sections: SectionRing,
}

impl ResponseAccumulator {
    pub fn new(model: &Model) -> Self {
        let comps = 2 * model.meshes.len();
        let period_cycles = model.excitation_period_cycles;
        let points = period_cycles.map_or(0, |p| model.settings.record_cycles / p.max(1) + 1);
        let period_steps =
            period_cycles.and_then(|p| p.checked_mul(model.grid.steps_per_mesh_period));
        Self {
            period_cycles,
            record_cycles: model.settings.record_cycles,
            n: 0.0,
            sum: vec![0.0; comps],
            sum2: vec![0.0; comps],
            sections: SectionRing::new(period_steps, points, model.meshes.len()),
        }
    }

    /// Room for `extra_cycles` more of record (between chunks of the stepping loop).
    pub fn reserve_record(&mut self, extra_cycles: u64) {
        self.record_cycles += extra_cycles;
        if let Some(p) = self.period_cycles.filter(|&p| p > 0) {
            self.sections.grow(self.record_cycles / p + 1);
        }
    }

    /// Is recorded grid step `k` (counted from the start of the record) a section point?
    #[inline]
    pub fn is_section(&self, k: u64) -> bool {
        self.sections.is_section(k)
    }

    /// One recorded grid step's mesh states (for the fluctuation).
    #[inline]
    pub fn sample(&mut self, states: &[MeshState]) {
        self.n += 1.0;
        for ((st, s), s2) in states
            .iter()
            .zip(self.sum.chunks_exact_mut(2))
            .zip(self.sum2.chunks_exact_mut(2))
        {
            s[0] += st.lambda_m;
            s[1] += st.lambda_dot_m_s;
            s2[0] += st.lambda_m * st.lambda_m;
            s2[1] += st.lambda_dot_m_s * st.lambda_dot_m_s;
        }
    }

    /// A section point: the mesh states at a multiple of T_e into the record.
    pub fn section(&mut self, states: &[MeshState]) {
        self.sections.push(states);
    }

    /// The section points kept, oldest first: each mesh's lambda and lambda' in mesh order.
    pub fn sections(&self) -> impl Iterator<Item = &[f64]> {
        self.sections.points()
    }

    /// The section points of the record, for the archive (None: no common period).
    pub fn section_points(&self, model: &Model) -> Option<Section> {
        self.sections.to_section(model)
    }

    pub fn finish(&self) -> Response {
        let points: Vec<&[f64]> = self.sections().collect();
        let kept_periods = points.len().saturating_sub(1) as u32;
        let scale = self.scales();
        let distance = |a: usize, b: usize| state_distance(points[a], points[b], &scale);
        let last = points.len().saturating_sub(1);
        let residue = (kept_periods >= 1).then(|| distance(last, last - 1));
        Response {
            class: classify(kept_periods, self.needed_cycles(), distance),
            periods: u32::try_from(self.sections.count.saturating_sub(1)).unwrap_or(u32::MAX),
            residue,
        }
    }

    /// Cycles a window needs to hold 2 T_e (None: no common period).
    fn needed_cycles(&self) -> Option<u64> {
        self.period_cycles
            .and_then(|p| p.checked_mul(2))
            .filter(|&c| c > self.record_cycles || self.record_cycles == 0)
    }

    /// Each component's fluctuation over the window (its standard deviation), with a floor
    /// for constant components.
    fn scales(&self) -> Vec<f64> {
        let n = self.n.max(1.0);
        self.sum
            .iter()
            .zip(&self.sum2)
            .map(|(s, s2)| {
                let mean = s / n;
                let var = (s2 / n - mean * mean).max(0.0);
                var.sqrt().max(CONSTANT * mean.abs()).max(1e-30)
            })
            .collect()
    }
}

/// The largest difference of two section points, component by component in units of `scale`.
fn state_distance(a: &[f64], b: &[f64], scale: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(scale)
        .map(|((x, y), s)| (x - y).abs() / s)
        .fold(0.0, f64::max)
}

/// The class from `periods` whole periods of section points 0..=periods and their pairwise
/// distance: the smallest n whose last n points each repeat the point n periods before
/// (the window must hold 2n periods).
fn classify(
    periods: u32,
    needed: Option<u64>,
    distance: impl Fn(usize, usize) -> f64,
) -> ResponseClass {
    if periods < 2 {
        return ResponseClass::Undetermined {
            cycles_needed: needed,
        };
    }
    let longest = (periods / 2).min(MAX_SUBHARMONIC);
    let k = periods as usize;
    let not_periodic = ResponseClass::NonPeriodic {
        checked_up_to: longest,
    };
    for n in 1..=longest {
        let n_us = n as usize;
        let last = || k + 1 - n_us..=k;
        if !last().all(|j| distance(j, j - n_us) < SAME_STATE) {
            continue;
        }
        if n == 1 {
            return ResponseClass::Periodic;
        }
        // Period n T_e only if the orbit really differs from one period to the next.
        let settled = last().all(|j| distance(j, j - 1) >= DIFFERENT_STATE);
        return if settled {
            ResponseClass::Subharmonic { n }
        } else {
            not_periodic
        };
    }
    not_periodic
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Section points of a sequence: point j is `f(j)`, scalar.
    fn class_of(periods: u32, f: impl Fn(usize) -> f64) -> ResponseClass {
        classify(periods, None, |a, b| (f(a) - f(b)).abs())
    }

    #[test]
    fn periods_are_told_apart() {
        assert_eq!(class_of(2, |_| 1.0), ResponseClass::Periodic);
        // Period 2 and 3, with a decaying transient on top (1e-4 at the end: within SAME_STATE).
        let p2 =
            |j: usize| if j.is_multiple_of(2) { 1.0 } else { -1.0 } + 1e-4 * 0.5f64.powi(j as i32);
        assert_eq!(class_of(4, p2), ResponseClass::Subharmonic { n: 2 });
        assert_eq!(
            class_of(3, p2),
            ResponseClass::NonPeriodic { checked_up_to: 1 },
            "2 x 2 periods needed"
        );
        let p3 = |j: usize| [0.0, 1.0, 3.0][j % 3];
        assert_eq!(class_of(6, p3), ResponseClass::Subharmonic { n: 3 });
        // An irrational rotation never repeats.
        let chaos = |j: usize| (j as f64 * 2f64.sqrt()).fract();
        assert_eq!(
            class_of(20, chaos),
            ResponseClass::NonPeriodic {
                checked_up_to: MAX_SUBHARMONIC
            }
        );
        // A transient that has not died out.
        assert_eq!(
            class_of(4, |j| 0.1 * 0.5f64.powi(j as i32)),
            ResponseClass::NonPeriodic { checked_up_to: 2 }
        );
        // A flip-type transient still dying out matches itself two periods apart first.
        let flip = |j: usize| 2e-3 * (-0.999f64).powi(j as i32);
        assert_eq!(
            class_of(4, flip),
            ResponseClass::NonPeriodic { checked_up_to: 2 }
        );
        assert_eq!(
            classify(1, Some(108), |_, _| 0.0),
            ResponseClass::Undetermined {
                cycles_needed: Some(108)
            }
        );
    }

    #[test]
    fn distances_are_in_units_of_the_fluctuation() {
        let d = state_distance(&[1.0, 10.0], &[1.5, 10.0], &[0.5, 1.0]);
        assert_eq!(d, 1.0);
        let names: Vec<String> = [
            ResponseClass::Periodic,
            ResponseClass::Subharmonic { n: 2 },
            ResponseClass::NonPeriodic { checked_up_to: 1 },
            ResponseClass::Undetermined {
                cycles_needed: None,
            },
        ]
        .iter()
        .map(|c| c.name())
        .collect();
        assert_eq!(
            names,
            ["periodic", "subharmonic", "non_periodic", "undetermined"]
        );
        // On disk the class is its serde tag, the same name.
        let json = serde_json::to_string(&ResponseClass::Subharmonic { n: 2 }).unwrap();
        assert_eq!(json, r#"{"class":"subharmonic","n":2}"#);
    }
}
