//! Time integration of a compiled model: the stepping loop that splits every step at the
//! stiffness and modification breakpoints of all meshes (MODEL.md section 4), the two
//! integrators, divergence detection, metrics, and the recorded samples handed to an observer.

pub mod auto_record;
mod dopri;
mod events;
pub mod lyapunov;
pub mod rhs;
mod rk4;

use crate::metrics::{MetricsAccumulator, RunMetrics};
use crate::model::mesh::BreakpointCursor;
use crate::model::{MeshState, Model, ModelError, Segment};
use crate::response::{ResponseAccumulator, Section, SectionRing};
use crate::sample::{MeshSample, Sample};
use crate::scenario::{IntegratorKind, StartState};
pub use auto_record::{AUTO_RECORD_TOLERANCE, MAX_AUTO_RECORD_FACTOR};
use dopri::Dopri5;
pub use dopri::{MAX_STEPS_PER_GRID_STEP, STEP_BUDGET_SLACK};
use lyapunov::Lyapunov;
use rk4::Rk4;
use std::time::Instant;

/// Breakpoints (and grid times) closer than this fraction of the grid step are one instant:
/// breakpoint times are products of periods and phases, exact to ~1e-15 relative, so 1e-9 of a
/// step merges only what is meant to coincide (equal phases of two meshes) and never two real
/// sub-steps (the shortest real one is ~1e-4 of a step).
pub const BREAKPOINT_TOLERANCE: f64 = 1e-9;

/// Why a run's physics stopped it (a result, recorded as a failed run).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("diverged at t = {t_s:.6e} s: {what}")]
    Diverged { t_s: f64, what: String },
    /// Dormand-Prince needed a step below the smallest that still advances time.
    #[error(
        "diverged at t = {t_s:.6e} s: Dormand-Prince step size too small ({h_s:.3e} s, largest error in {place}); the solution is too stiff or the tolerances too tight"
    )]
    StepSizeTooSmall { t_s: f64, h_s: f64, place: String },
    /// Dormand-Prince rejected this many steps in a row.
    #[error(
        "diverged at t = {t_s:.6e} s: Dormand-Prince rejected {count} steps in a row (largest error in {place})"
    )]
    TooManyErrorTestFailures { t_s: f64, count: u32, place: String },
    /// Dormand-Prince took more steps than its budget (`dopri::MAX_STEPS_PER_GRID_STEP`).
    #[error(
        "too stiff: by t = {t_s:.6e} s Dormand-Prince had taken {steps} steps (its budget is {} per grid step), the last of {h_s:.3e} s (largest error in {place}); the stiffest mode needs far shorter steps than the grid: check masses, inertias and stiffnesses, or use rk4 with a finer grid",
        dopri::MAX_STEPS_PER_GRID_STEP
    )]
    StepBudget {
        t_s: f64,
        h_s: f64,
        steps: u64,
        place: String,
    },
    /// More integration steps than the run was allowed (`--limit-steps`).
    #[error(
        "stopped at t = {t_s:.6e} s: the run reached its limit of {limit} integration steps (--limit-steps; --yes lifts it)"
    )]
    StepLimit { t_s: f64, limit: u64 },
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("the run is too long: {0}")]
    TooLong(String),
    /// A given start state that does not fit the model (a continuation chain's stored state).
    #[error("start state: {0}")]
    StartState(String),
}

/// What sees every recorded grid step, with an error type of its own (ripgrep's `Sink`
/// pattern): the solver passes the error through untouched.
pub trait Observer {
    type Error;
    fn sample(&mut self, sample: &Sample) -> Result<(), Self::Error>;
}

impl<E, F: FnMut(&Sample) -> Result<(), E>> Observer for F {
    type Error = E;
    fn sample(&mut self, sample: &Sample) -> Result<(), E> {
        self(sample)
    }
}

/// An observer that keeps nothing.
pub struct Discard;

impl Observer for Discard {
    type Error = std::convert::Infallible;
    fn sample(&mut self, _: &Sample) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Why [`Simulation::run`] stopped: the physics, or the observer.
#[derive(Debug, thiserror::Error)]
pub enum RunError<E> {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("at t = {t_s:.6e} s: {error}")]
    Observer { t_s: f64, error: E },
}

/// The observer as the stepping loop sees it: one call per recorded step, `Stopped` to end the
/// run (the caller keeps the observer's own error).
type ErasedObserver<'a> = dyn FnMut(&Sample) -> Result<(), Stopped> + 'a;

/// An observer asked the run to stop.
#[derive(Debug)]
struct Stopped;

/// See [`Simulation::pending`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pending {
    None,
    RecordStart,
    ChunkBoundary,
}

enum Stepper {
    Rk4(Rk4),
    Dopri5(Dopri5),
}

/// The instruction set the stepping loop runs on, chosen once per run from what the CPU has
/// ([`Simulation::run`]). Both give the same trajectory bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// x86-64 baseline (SSE2) or any other architecture.
    Baseline,
    /// x86-64 with AVX2 and FMA.
    Avx2,
}

impl Isa {
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Self::Avx2;
        }
        Self::Baseline
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Avx2 => "AVX2",
        }
    }
}

/// The mutable data of one run (the model stays immutable and shared).
pub struct Simulation<'m> {
    model: &'m Model,
    stepper: Stepper,
    t: f64,
    y: Vec<f64>,
    exc: Vec<(f64, f64)>,
    /// Where a fixed step puts its end: y and exc stay its start until it is taken.
    y_next: Vec<f64>,
    exc_next: Vec<(f64, f64)>,
    segs: Vec<Segment>,
    cursors: Vec<BreakpointCursor>,
    start_states: Vec<MeshState>,
    end_states: Vec<MeshState>,
    samples: Vec<MeshSample>,
    /// The axial forces of a train with helical meshes.
    axial: crate::metrics::AxialTracker,
    events: events::EventLocator,
    h: f64,
    /// Grid index of the next grid time.
    k_next: u64,
    k_record: u64,
    k_end: u64,
    /// The loop stops after this grid index (k_end, or the end of a Lyapunov interval).
    k_stop: u64,
    /// A sample the loop owes before its first step: the start state when the record starts at
    /// t = 0, or the end of a record that was extended (`record = "auto"`).
    pending: Pending,
    steps: u64,
    /// Integration steps allowed in all (`--limit-steps`): RK4's steps, Dormand-Prince's
    /// accepted and rejected ones.
    step_limit: u64,
    rhs_evals: u64,
    metrics: MetricsAccumulator,
    response: ResponseAccumulator,
    /// The stored section when it is at a mesh's period (`output.section`).
    mesh_section: Option<SectionRing>,
    rigid_start_rad: f64,
    /// Told the share of the run done, between chunks of the loop ([`Self::set_progress`]).
    progress: Option<Progress<'m>>,
}

/// A run's progress report: the share of its grid steps done, 0 to 1.
pub type Progress<'a> = Box<dyn FnMut(f64) + Send + 'a>;

/// A run that reports its progress is cut into this many chunks: the loop stops and resumes
/// between them (as the Lyapunov twin's does, every mesh period), itself untouched.
pub const PROGRESS_CHUNKS: u64 = 200;

impl<'m> Simulation<'m> {
    pub fn new(model: &'m Model) -> Result<Self, SimError> {
        Self::start_at(model, None)
    }

    /// Allow at most `limit` integration steps in all; the run stops with
    /// [`SimError::StepLimit`] beyond.
    pub fn set_step_limit(&mut self, limit: u64) {
        self.step_limit = limit;
    }

    /// Report the share of the run done to `report`, [`PROGRESS_CHUNKS`] times (not with the
    /// Lyapunov estimate, whose own chunks are mesh periods, nor while `record = "auto"`
    /// extends the record).
    pub fn set_progress(&mut self, report: Progress<'m>) {
        self.progress = Some(report);
    }

    /// A run from a given state, `q` then `v` (2 n_dof values, vibratory coordinates), at
    /// t = 0: the final state of the previous point of a continuation chain. `None` starts as
    /// the settings say.
    pub fn start_at(model: &'m Model, start: Option<&[f64]>) -> Result<Self, SimError> {
        let s = &model.settings;
        let n = model.n_dof;
        let n_mesh = model.meshes.len();
        let h = model.grid_step_s();
        let k_end = model.grid_steps().ok_or_else(|| {
            SimError::TooLong(format!(
                "({} + {}) cycles x {} steps overflow a 64-bit step count",
                s.discard_cycles, s.record_cycles, model.grid.steps_per_mesh_period
            ))
        })?;
        let stepper = match s.integrator {
            IntegratorKind::Rk4 => Stepper::Rk4(Rk4::for_grid(model, h)),
            IntegratorKind::Dopri5 => {
                let w = std::f64::consts::TAU / model.reference_period_s;
                Stepper::Dopri5(Dopri5::new(n, n_mesh, s.rtol, s.atol, s.atol * w, h))
            }
        };
        let mut y = vec![0.0; 2 * n];
        match start {
            Some(given) if given.len() != 2 * n => {
                return Err(SimError::StartState(format!(
                    "{} values for a model of {} (2 x {n} degrees of freedom)",
                    given.len(),
                    2 * n
                )));
            }
            Some(given) if given.iter().any(|x| !x.is_finite()) => {
                return Err(SimError::StartState("a value is not finite".into()));
            }
            Some(given) => y.copy_from_slice(given),
            None if s.start == StartState::Static => {
                y[..n].copy_from_slice(&model.static_start()?);
            }
            None => {}
        }
        let mut sim = Self {
            model,
            stepper,
            t: 0.0,
            y_next: vec![0.0; 2 * n],
            y,
            exc: vec![(0.0, 0.0); n_mesh],
            exc_next: vec![(0.0, 0.0); n_mesh],
            segs: vec![Segment::default(); n_mesh],
            cursors: model
                .meshes
                .iter()
                .map(|m| BreakpointCursor::after(&m.common, 0.0, BREAKPOINT_TOLERANCE * h))
                .collect(),
            start_states: vec![MeshState::default(); n_mesh],
            end_states: vec![MeshState::default(); n_mesh],
            samples: vec![MeshSample::default(); n_mesh],
            axial: crate::metrics::AxialTracker::new(model),
            events: events::EventLocator::new(2 * n, n_mesh),
            h,
            k_next: 1,
            // discard <= discard + record, whose product with N did not overflow.
            k_record: s.discard_cycles * model.grid.steps_per_mesh_period,
            k_end,
            k_stop: k_end,
            pending: if s.discard_cycles == 0 {
                Pending::RecordStart
            } else {
                Pending::None
            },
            steps: 0,
            step_limit: u64::MAX,
            progress: None,
            rhs_evals: 0,
            metrics: MetricsAccumulator::new(model),
            response: ResponseAccumulator::new(model),
            mesh_section: crate::response::mesh_section_ring(model),
            rigid_start_rad: 0.0,
        };
        sim.rigid_start_rad = model.rigid_modal_coordinate_rad(&sim.y[..n]);
        rhs::excitations(&model.meshes, 0.0, &mut sim.exc);
        Ok(sim)
    }

    /// The current state, `q` then `v` (after [`run`](Self::run): the final one).
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// The run's Poincaré section, after [`run`](Self::run): the state at every T_e of the
    /// record (None: the excitations have no common period).
    pub fn section(&self) -> Option<Section> {
        match &self.mesh_section {
            Some(ring) => ring.to_section(self.model),
            None => self.response.section_points(self.model),
        }
    }

    /// Grid step [s]: reference mesh period / steps_per_mesh_period.
    pub fn grid_step_s(&self) -> f64 {
        self.h
    }

    /// Run to the end of the recorded window. `observer` sees every recorded grid step. The
    /// loop runs on the best instruction set the CPU has ([`Isa::detect`]).
    pub fn run<O: Observer>(&mut self, observer: &mut O) -> Result<RunMetrics, RunError<O::Error>> {
        self.run_on(Isa::detect(), observer)
    }

    /// [`run`](Self::run) on a given instruction set: `Baseline` forces the portable code
    /// (the same results bit for bit; tests and `geardyn bench` compare the two), `Avx2` is
    /// taken only where the CPU has it.
    ///
    /// The observer reaches the loop type-erased, one call per recorded step: the loop is then
    /// compiled once, in this crate, with everything it calls inlined, whichever crate's
    /// observer it serves (a generic loop would be compiled again in the caller's crate, where
    /// this crate's functions do not inline: 3 % more instructions on the standard run).
    pub fn run_on<O: Observer>(
        &mut self,
        isa: Isa,
        observer: &mut O,
    ) -> Result<RunMetrics, RunError<O::Error>> {
        let mut failed = None;
        let mut erased = |s: &Sample| {
            observer.sample(s).map_err(|e| {
                failed = Some(e);
                Stopped
            })
        };
        self.run_erased(isa, &mut erased)
            .map_err(|e| match (e, failed.take()) {
                (RunError::Sim(e), _) => RunError::Sim(e),
                (RunError::Observer { t_s, .. }, Some(error)) => RunError::Observer { t_s, error },
                (RunError::Observer { .. }, None) => {
                    unreachable!("the observer stops the run only with an error, kept in `failed`")
                }
            })
    }

    fn run_erased(
        &mut self,
        isa: Isa,
        observer: &mut ErasedObserver,
    ) -> Result<RunMetrics, RunError<Stopped>> {
        let started = Instant::now();
        let lyapunov = if self.model.analysis.lyapunov {
            lyapunov::run_with_twin(self, isa, observer)?
        } else {
            self.advance_reporting(isa, observer)?;
            None
        };
        let auto = match self.model.settings.record {
            crate::scenario::RecordMode::Fixed => None,
            crate::scenario::RecordMode::Auto => {
                auto_record::extend_until_settled(self, isa, observer)?
            }
        };
        Ok(self.finish(started, lyapunov, auto))
    }

    /// [`advance_erased`](Self::advance_erased) to `k_stop`, in [`PROGRESS_CHUNKS`] chunks
    /// with a report after each when a progress report is set.
    fn advance_reporting(
        &mut self,
        isa: Isa,
        observer: &mut ErasedObserver,
    ) -> Result<(), RunError<Stopped>> {
        let Some(mut report) = self.progress.take() else {
            return self.advance_erased(isa, observer);
        };
        let end = self.k_stop;
        let chunk = (end / PROGRESS_CHUNKS).max(1);
        let mut k = self.k_next.min(end);
        let result = loop {
            k = (k + chunk).min(end);
            self.k_stop = k;
            if let Err(e) = self.advance_erased(isa, observer) {
                break Err(e);
            }
            report(k as f64 / end.max(1) as f64);
            if k >= end {
                break Ok(());
            }
        };
        self.progress = Some(report);
        result
    }

    /// Step to grid index `k_stop` (the loop's entry recomputes the segments and mesh states,
    /// so it may be stopped and resumed, and its state changed in between).
    fn advance_erased(
        &mut self,
        isa: Isa,
        observer: &mut ErasedObserver,
    ) -> Result<(), RunError<Stopped>> {
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx2 && Isa::detect() == Isa::Avx2 {
            // SAFETY: the CPU has AVX2 and FMA (detected at run time just above).
            return unsafe { self.run_avx2(observer) };
        }
        let _ = isa;
        self.run_loop(observer)
    }

    /// The run's metrics, after the loop reached k_end.
    fn finish(
        &self,
        started: Instant,
        lyapunov: Option<Lyapunov>,
        auto_record: Option<auto_record::AutoRecord>,
    ) -> RunMetrics {
        let (rejected, accepted) = match &self.stepper {
            Stepper::Rk4(_) => (0, self.steps),
            Stepper::Dopri5(d) => (d.rejected, d.accepted),
        };
        let meshes = self.metrics.finish(self.model);
        RunMetrics {
            load_sharing: self.metrics.load_sharing(self.model, &meshes),
            axial_forces: self.axial.finish(),
            meshes,
            steps: accepted,
            rejected_steps: rejected,
            rhs_evals: self.rhs_evals,
            record_start_s: self.k_record as f64 * self.h,
            record_end_s: self.k_end as f64 * self.h,
            rigid_mode_drift_rad: self
                .model
                .rigid_modal_coordinate_rad(&self.y[..self.model.n_dof])
                - self.rigid_start_rad,
            wall_time_s: started.elapsed().as_secs_f64(),
            response: Some(self.response.finish()),
            cycle_peaks: self.metrics.cycle_peaks(self.model),
            lyapunov,
            auto_record,
        }
    }

    /// Record `cycles` more reference cycles: the loop's end moves on, the accumulators make
    /// room (between chunks of the loop, so the loop itself still allocates nothing).
    fn extend_record(&mut self, cycles: u64) {
        let steps = cycles.saturating_mul(self.model.grid.steps_per_mesh_period);
        self.k_end = self.k_end.saturating_add(steps);
        self.k_stop = self.k_end;
        // The old end was the record's last grid point, not emitted (a record's end is not a
        // row of it); now it is a row.
        self.pending = Pending::ChunkBoundary;
        self.metrics
            .reserve_record(cycles as f64 * self.model.reference_period_s);
        self.response.reserve_record(cycles);
        if let Some(ring) = &mut self.mesh_section {
            ring.reserve_steps(steps);
        }
    }

    /// The stepping loop compiled for AVX2: every function of the loop is inlined into this
    /// one (`#[inline(always)]` down to the mesh force), so its 48-value state vectors move
    /// four doubles at a time instead of two. No fused multiply-add appears (Rust never
    /// contracts `a * b + c`), so the arithmetic, and the trajectory, are those of the
    /// baseline code bit for bit, for about a fifth fewer instructions on the standard run.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn run_avx2(&mut self, observer: &mut ErasedObserver) -> Result<(), RunError<Stopped>> {
        self.run_loop(observer)
    }

    #[inline(always)]
    fn run_loop(&mut self, observer: &mut ErasedObserver) -> Result<(), RunError<Stopped>> {
        let tol = BREAKPOINT_TOLERANCE * self.h;
        let mut fresh_segments = true;
        while self.k_next <= self.k_stop {
            // Retire breakpoints at the current time; equal times of several meshes retire
            // together, so the right-hand limit below sees all their jumps at once.
            for (m, c) in self.model.meshes.iter().zip(self.cursors.iter_mut()) {
                while c.time(&m.common) <= self.t + tol {
                    c.advance(&m.common);
                    fresh_segments = true;
                }
            }
            let t_grid = self.k_next as f64 * self.h;
            let t_break = self.next_breakpoint();
            let (target, on_grid) = if t_break < t_grid - tol {
                (t_break, false)
            } else {
                (t_grid, true)
            };
            let recording = self.k_next > self.k_record;
            if fresh_segments {
                self.refresh_segments(target);
                rhs::mesh_states(
                    self.model,
                    &self.segs,
                    self.t,
                    &self.exc,
                    &self.y,
                    &mut self.start_states,
                );
                if recording {
                    // The value just after a jump: its right-hand limit (MODEL.md section 5).
                    self.metrics.point(self.t, &self.start_states);
                }
                fresh_segments = false;
            }
            match std::mem::replace(&mut self.pending, Pending::None) {
                Pending::None => {}
                Pending::RecordStart => {
                    self.response.section(&self.start_states);
                    if let Some(ring) = self.mesh_section.as_mut() {
                        ring.push(&self.start_states);
                    }
                    self.emit(true, observer)?;
                }
                // Its section point was taken as the end of the record before.
                Pending::ChunkBoundary => self.emit(true, observer)?,
            }
            let t0 = self.t;
            // A contact change inside the step ends it early, at the change (event location).
            let reached = self.advance_to(target)?;
            let on_grid = on_grid && reached == target;
            self.check_divergence()?;
            if recording {
                self.metrics
                    .interval(reached - t0, &self.start_states, &self.end_states);
                self.metrics.point(self.t, &self.end_states);
            }
            if on_grid {
                self.grid_point(observer)?;
            }
            std::mem::swap(&mut self.start_states, &mut self.end_states);
        }
        Ok(())
    }

    fn next_breakpoint(&self) -> f64 {
        self.model
            .meshes
            .iter()
            .zip(&self.cursors)
            .map(|(m, c)| c.time(&m.common))
            .fold(f64::INFINITY, f64::min)
    }

    /// Segments for the interval (t, target), taken at its midpoint, strictly inside.
    fn refresh_segments(&mut self, target: f64) {
        let mid = 0.5 * (self.t + target);
        for (m, s) in self.model.meshes.iter().zip(self.segs.iter_mut()) {
            *s = m.segment_at(mid);
        }
        if let Stepper::Dopri5(d) = &mut self.stepper {
            d.invalidate();
        }
    }

    /// Integrate over one smooth interval; self.exc follows self.t and self.end_states holds
    /// the mesh states at the end. With RK4, a contact change (separation, re-contact, back
    /// side) inside the step is located and the step ends just after it, so no step straddles
    /// a kink of the force law (`events`). Returns the time reached.
    #[inline(always)]
    fn advance_to(&mut self, target: f64) -> Result<f64, SimError> {
        let t0 = self.t;
        let mut reached = target;
        let (model, segs) = (self.model, &self.segs);
        match &mut self.stepper {
            Stepper::Rk4(rk) => {
                // The states at t0 are those the contact check of the last step computed.
                let from = (&self.y[..], &self.exc[..]);
                let to = (&mut self.y_next[..], &mut self.exc_next[..]);
                self.rhs_evals += rk.step_from(
                    model,
                    segs,
                    (t0, target),
                    from,
                    to,
                    Some(&self.start_states),
                );
                self.steps += 1;
                if self.steps > self.step_limit {
                    return Err(SimError::StepLimit {
                        t_s: t0,
                        limit: self.step_limit,
                    });
                }
                rhs::mesh_states(
                    model,
                    segs,
                    target,
                    &self.exc_next,
                    &self.y_next,
                    &mut self.end_states,
                );
                let tol = events::TOLERANCE * self.h;
                if events::contact_changed(&self.start_states, &self.end_states)
                    && target - t0 > 2.0 * tol
                {
                    let (after, evals) = self.events.locate(
                        rk,
                        (model, segs),
                        (t0, target),
                        (&self.y, &self.exc),
                        &self.start_states,
                        &self.end_states,
                        tol,
                    );
                    self.rhs_evals += evals;
                    if after < target {
                        // A probe ended there: its state is the step to `after`.
                        let (y, exc) = (&mut self.y_next, &mut self.exc_next);
                        self.events.take_after(y, exc, &mut self.end_states);
                        reached = after;
                    }
                }
                // The step's end becomes the state; its start, scratch for the next end.
                std::mem::swap(&mut self.y, &mut self.y_next);
                std::mem::swap(&mut self.exc, &mut self.exc_next);
            }
            Stepper::Dopri5(dp) => {
                let limits = (self.k_next, self.step_limit);
                let (y, exc) = (&mut self.y, &mut self.exc);
                self.rhs_evals += dopri_interval(dp, model, segs, (t0, target), y, exc, limits)?;
                rhs::mesh_states(
                    model,
                    segs,
                    target,
                    &self.exc,
                    &self.y,
                    &mut self.end_states,
                );
            }
        }
        self.t = reached;
        Ok(reached)
    }

    #[inline(always)]
    fn check_divergence(&self) -> Result<(), SimError> {
        // x * 0 is 0 for a finite x and NaN otherwise. Summed in four independent lanes (a
        // single float sum cannot be reordered, so it would not vectorise), branch-free every
        // step; the search for the culprit only when there is one.
        let mut lanes = [0.0f64; 4];
        let chunks = self.y.chunks_exact(4);
        for x in chunks.remainder() {
            lanes[0] += x * 0.0;
        }
        for c in chunks {
            for (l, x) in lanes.iter_mut().zip(c) {
                *l += x * 0.0;
            }
        }
        let all_finite = lanes.iter().sum::<f64>() == 0.0;
        if let Some(i) = (!all_finite)
            .then(|| self.y.iter().position(|x| !x.is_finite()))
            .flatten()
        {
            let n = self.model.n_dof;
            let what = if i < n {
                format!("non-finite displacement {}", self.model.dof_label(i))
            } else {
                format!("non-finite velocity of {}", self.model.dof_label(i - n))
            };
            return Err(SimError::Diverged { t_s: self.t, what });
        }
        let bound = self.model.settings.max_deflection_m;
        for (m, st) in self.model.meshes.iter().zip(&self.end_states) {
            if st.lambda_m.abs() > bound {
                return Err(SimError::Diverged {
                    t_s: self.t,
                    what: format!(
                        "mesh {} deflection {:.3e} m exceeds solver.max_deflection_m = {:.3e} m",
                        m.common.id, st.lambda_m, bound
                    ),
                });
            }
        }
        Ok(())
    }

    /// The step reached grid point k_next: a section point of the response if it is one, a
    /// recorded sample if it is in the record.
    #[inline(always)]
    fn grid_point(&mut self, observer: &mut ErasedObserver) -> Result<(), RunError<Stopped>> {
        if self.k_next >= self.k_record {
            let k = self.k_next - self.k_record;
            if self.response.is_section(k) {
                self.response.section(&self.end_states);
            }
            if let Some(ring) = self.mesh_section.as_mut().filter(|r| r.is_section(k)) {
                ring.push(&self.end_states);
            }
        }
        if self.k_next >= self.k_record && self.k_next < self.k_end {
            self.emit(false, observer)?;
        }
        self.k_next += 1;
        Ok(())
    }

    fn emit(
        &mut self,
        use_start: bool,
        observer: &mut ErasedObserver,
    ) -> Result<(), RunError<Stopped>> {
        let states = if use_start {
            &self.start_states
        } else {
            &self.end_states
        };
        self.response.sample(states);
        let (q, v) = self.y.split_at(self.model.n_dof);
        let meshes = self.model.meshes.iter().zip(&self.segs);
        let helical = self.model.helical_meshes > 0;
        for (s, ((out, st), (m, seg))) in
            self.samples.iter_mut().zip(states).zip(meshes).enumerate()
        {
            *out = MeshSample {
                lambda_m: st.lambda_m,
                lambda_dot_m_s: st.lambda_dot_m_s,
                k_n_m: st.k_n_m,
                g_m: st.g_m,
                force_n: st.force_n,
                kv: st.force_n / m.common.static_force_n,
                contact: st.contact,
                pairs: st.pairs as i8,
                pair_force_n: m.pair_forces(seg, self.t, st),
                lsc: self.metrics.last_window_lsc(s),
                axial_force_n: if helical {
                    m.axial_force_n(st, seg, self.t, q, v)
                } else {
                    0.0
                },
            };
        }
        self.axial.point(self.model, (q, v), &self.samples);
        let sample = Sample {
            t_s: self.t,
            q,
            v,
            meshes: &self.samples,
            bearing_axial_n: self.axial.bearing_n(),
        };
        let t_s = self.t;
        observer(&sample).map_err(|error| RunError::Observer { t_s, error })
    }
}

/// One smooth interval with Dormand-Prince, within its step budget (grid steps reached `k_next`
/// times `MAX_STEPS_PER_GRID_STEP`, plus the slack) and the run's `step_limit`; which of the
/// two ran out is the error.
fn dopri_interval(
    dp: &mut Dopri5,
    model: &Model,
    segs: &[Segment],
    interval: (f64, f64),
    y: &mut [f64],
    exc: &mut [(f64, f64)],
    (k_next, step_limit): (u64, u64),
) -> Result<u64, SimError> {
    let budget = k_next
        .saturating_mul(dopri::MAX_STEPS_PER_GRID_STEP)
        .saturating_add(dopri::STEP_BUDGET_SLACK);
    dp.advance(model, segs, interval, y, exc, budget.min(step_limit))
        .map_err(|f| match f.into_error(model) {
            SimError::StepBudget { t_s, steps, .. } if steps >= step_limit => SimError::StepLimit {
                t_s,
                limit: step_limit,
            },
            e => e,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{SINGLE_PAIR, model};

    #[test]
    fn a_non_finite_value_anywhere_in_the_state_stops_the_run_naming_it() {
        // The check sums in four lanes and a remainder: every position must be seen, as NaN,
        // +inf and -inf, and a finite state must pass.
        let m = model(SINGLE_PAIR, &[]);
        let mut sim = Simulation::new(&m).unwrap();
        assert!(sim.check_divergence().is_ok());
        let n = m.n_dof;
        for i in 0..2 * n {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let keep = sim.y[i];
                sim.y[i] = bad;
                let Err(SimError::Diverged { what, .. }) = sim.check_divergence() else {
                    panic!("{bad} at {i} not caught");
                };
                let label = m.dof_label(i % n);
                assert!(what.contains(&label), "{i}: {what}");
                sim.y[i] = keep;
            }
        }
        assert!(sim.check_divergence().is_ok());
    }
}
