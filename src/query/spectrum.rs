//! `geardyn query spectrum`: one-sided amplitude spectra of trajectory columns, the amplitudes
//! at the mesh frequencies of each stage and their harmonics, and the strongest other peaks.

use crate::analysis::spectrum::{Spectrum, Window, amplitude_spectrum};
use crate::archive::run_summary::RunFacts;
use crate::archive::{self, Column, Table};
use crate::error::{ArchiveError, Error};
use crate::scenario::{InputError, InputErrors};
use std::path::Path;

/// Samples must be spaced equally to this fraction of the mean step (the writer's grid is
/// exact to round-off; anything larger is a decimated or edited file).
const UNIFORM_TOLERANCE: f64 = 1e-6;
/// Most harmonics or peaks listed (more is never readable, and each costs a pass).
pub const MAX_LISTED: usize = 1000;

pub struct Options {
    /// Columns to analyse; empty = every `<mesh>_kv`.
    pub signals: Vec<String>,
    pub window: Window,
    pub segments: usize,
    pub from_s: Option<f64>,
    pub to_s: Option<f64>,
    /// Mesh harmonics listed per stage.
    pub harmonics: usize,
    /// Other peaks listed per signal.
    pub peaks: usize,
}

/// Frequencies that explain a gear spectrum.
pub struct Excitation {
    /// (stage, mesh frequency [Hz]) per stage.
    pub mesh_hz: Vec<(u32, f64)>,
    /// Rotation frequency of the input shaft [Hz]: the unit of orders.
    pub input_hz: f64,
}

impl Excitation {
    /// From the run's facts stored with its trajectory: no model is compiled again.
    pub fn from_facts(f: &RunFacts) -> Self {
        Self {
            mesh_hz: f.stage_mesh_hz(),
            input_hz: f.input_shaft_hz,
        }
    }
}

/// The run's facts: from the trajectory's metadata, else from the summary beside it.
fn facts_of(path: &Path, stored: Option<RunFacts>) -> Result<RunFacts, Error> {
    if let Some(f) = stored {
        return Ok(f);
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    archive::read_run_summary(dir)?
        .and_then(|s| s.facts)
        .ok_or_else(|| {
            ArchiveError::invalid(
                path,
                "no geardyn.run_facts metadata and no summary.json beside it",
            )
            .into()
        })
}

/// The facts must describe a run (positive, finite frequencies and steps; forged ones gave
/// "order NaN" and negative frequencies), and the time column must be the run's: its step a
/// whole number of grid steps (every K-th step kept), its window at least one period of
/// every mesh (a time column scaled by 1e-3 read the mean as every harmonic, at 0 Hz).
/// Returns the facts and the run's exact step: K grid steps (the step measured from the time
/// column carries its round-off into every frequency: 50.00000000000004 Hz).
fn check_time_base(
    path: &Path,
    dt: f64,
    n: usize,
    stored: Option<RunFacts>,
) -> Result<(RunFacts, f64), Error> {
    let f = facts_of(path, stored)?;
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !positive(f.grid_step_s)
        || !positive(f.input_shaft_hz)
        || !positive(f.reference_period_s)
        || !f.meshes.iter().all(|m| positive(m.mesh_hz))
    {
        return Err(ArchiveError::invalid(
            path,
            "its run facts (geardyn.run_facts) hold a frequency or step that is not a positive number: not a geardyn run",
        )
        .into());
    }
    // Grid steps are computed, not stored: 1e-6 of a step is far above their round-off.
    let every = dt / f.grid_step_s;
    if every < 0.5 || (every - every.round()).abs() > 1e-6 * every {
        return Err(ArchiveError::invalid(
            path,
            format!(
                "its time step {dt:.6e} s is not a whole number of the run's grid steps ({:.6e} s): the time column is not the run's",
                f.grid_step_s
            ),
        )
        .into());
    }
    let window_s = dt * (n - 1) as f64;
    let slowest_hz = f
        .meshes
        .iter()
        .map(|m| m.mesh_hz)
        .fold(f64::INFINITY, f64::min);
    if window_s * slowest_hz < 1.0 {
        return Err(ArchiveError::invalid(
            path,
            format!(
                "its window of {window_s:.6e} s is shorter than one period of the slowest mesh ({slowest_hz:.4} Hz): no line can be read"
            ),
        )
        .into());
    }
    let exact_dt = every.round() * f.grid_step_s;
    Ok((f, exact_dt))
}

/// The time step of a uniform, increasing grid, or why there is none.
fn uniform_step(path: &Path, t: &[f64]) -> Result<f64, ArchiveError> {
    let n = t.len();
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ArchiveError::invalid(
            path,
            format!("the time column does not increase (step {dt:e} s): no spectrum"),
        ));
    }
    if let Some(k) = t
        .windows(2)
        .position(|w| ((w[1] - w[0]) - dt).abs() > UNIFORM_TOLERANCE * dt)
    {
        return Err(ArchiveError::invalid(
            path,
            format!(
                "the samples are not uniform in time (row {}), a spectrum needs a uniform grid",
                k + 1
            ),
        ));
    }
    Ok(dt)
}

fn bad_option(message: String) -> Error {
    InputErrors::from(InputError::whole("spectrum", message)).into()
}

/// What `spectrum` finds.
pub struct SpectrumReport {
    /// frequency_hz, order, then one amplitude column per signal.
    pub table: Table,
    /// The line report, one string per line.
    pub notes: Vec<String>,
    pub spectra: Vec<Spectrum>,
    /// Unit of each signal.
    pub units: Vec<String>,
    /// The gear or mesh of each signal (its fixed colour).
    pub owners: Vec<Option<crate::sample::Owner>>,
    pub excitation: Excitation,
}

/// The spectra as a table (frequency, order, one column per signal) and the line report.
pub fn spectrum(run: &Path, opts: &Options) -> Result<SpectrumReport, Error> {
    let path = archive::trajectory_path(run)?;
    let signals = if opts.signals.is_empty() {
        archive::trajectory_columns(&path)?
            .into_iter()
            .filter(|c| c.ends_with("_kv"))
            .collect()
    } else {
        opts.signals.clone()
    };
    if opts.harmonics > MAX_LISTED || opts.peaks > MAX_LISTED {
        return Err(bad_option(format!(
            "--harmonics and --peaks list at most {MAX_LISTED}"
        )));
    }
    if signals.is_empty() {
        return Err(ArchiveError::invalid(
            &path,
            "no `<mesh>_kv` columns: name signals with --signal",
        )
        .into());
    }
    let data = archive::read_signals(
        &path,
        &signals,
        archive::Window {
            from_s: opts.from_s,
            to_s: opts.to_s,
        },
    )?;
    let n = data.t.len();
    let measured_dt = uniform_step(&path, &data.t)?;
    if opts.segments == 0 || n / opts.segments < 8 {
        return Err(bad_option(format!(
            "--segments {}: {n} samples give fewer than 8 per segment",
            opts.segments
        )));
    }
    let (facts, dt) = check_time_base(&path, measured_dt, n, data.facts.clone())?;
    let exc = Excitation::from_facts(&facts);
    let spectra: Vec<Spectrum> = data
        .values
        .iter()
        .filter_map(|x| amplitude_spectrum(x, dt, opts.window, opts.segments))
        .collect();
    let f = &spectra[0].frequency_hz;
    let mut table = Table {
        names: vec!["frequency_hz".into(), "order".into()],
        columns: vec![
            Column::F64(f.iter().map(|&x| Some(x)).collect()),
            Column::F64(f.iter().map(|&x| Some(x / exc.input_hz)).collect()),
        ],
        ..Default::default()
    };
    for (name, s) in signals.iter().zip(&spectra) {
        table.names.push(name.clone());
        table
            .columns
            .push(Column::F64(s.amplitude.iter().map(|&a| Some(a)).collect()));
    }
    let notes = report_notes(&path, (n, dt), &signals, &data, &spectra, &exc, opts);
    Ok(SpectrumReport {
        table,
        notes,
        spectra,
        units: data.units,
        owners: data.owners,
        excitation: exc,
    })
}

/// The report: a header line (samples, resolution, window), then per signal its mean, its
/// mesh lines (fitted at their frequencies) and its strongest other peaks.
fn report_notes(
    path: &Path,
    (n, dt): (usize, f64),
    signals: &[String],
    data: &archive::Signals,
    spectra: &[Spectrum],
    exc: &Excitation,
    opts: &Options,
) -> Vec<String> {
    let mut notes = vec![format!(
        "{}: {n} samples, dt = {:.4e} s, {} segment(s) of {:.3} Hz resolution, {:?} window; orders of the input shaft ({:.3} Hz)",
        path.display(),
        dt,
        spectra[0].segments,
        spectra[0].resolution_hz,
        opts.window,
        exc.input_hz
    )];
    for (((name, unit), s), x) in signals
        .iter()
        .zip(&data.units)
        .zip(spectra)
        .zip(&data.values)
    {
        let fitted = mesh_lines(x, dt, exc, opts.harmonics);
        notes.extend(lines_report(name, unit, s, exc, opts, &fitted));
    }
    notes
}

/// The strongest local maxima of `s` above the floor that no listed harmonic explains.
fn other_peaks(s: &Spectrum, explained: &[bool], exc: &Excitation, count: usize) -> String {
    let a = &s.amplitude;
    // Only local maxima above the floor: bins of round-off (1e-16) are no peaks.
    let floor = PEAK_FLOOR * a[1..].iter().copied().fold(0.0, f64::max);
    let mut peaks: Vec<usize> = (1..a.len().saturating_sub(1))
        .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && !explained[k] && a[k] > floor)
        .collect();
    peaks.sort_by(|&x, &y| a[y].total_cmp(&a[x]));
    let listed: Vec<String> = peaks
        .iter()
        .take(count)
        .map(|&k| {
            format!(
                "{:.3} Hz (order {:.3}): {}",
                s.frequency_hz[k],
                s.frequency_hz[k] / exc.input_hz,
                amp(a[k])
            )
        })
        .collect();
    format!(
        "  strongest other peaks: {}",
        if listed.is_empty() {
            "none".into()
        } else {
            listed.join(", ")
        }
    )
}

/// A peak is listed only above this fraction of the spectrum's largest bin (the 0 Hz mean
/// aside): 1e-6 is 120 dB down, far above the round-off of double precision.
const PEAK_FLOOR: f64 = 1e-6;

/// An amplitude with 4 significant digits whatever its scale (displacements in metres read
/// as 0.000011 with fixed decimals).
fn amp(x: f64) -> String {
    crate::scale::significant(x, 4)
}

fn bin_of(s: &Spectrum, f_hz: f64) -> Option<usize> {
    let k = (f_hz / s.resolution_hz).round();
    (k.is_finite() && k >= 0.0 && (k as usize) < s.amplitude.len()).then_some(k as usize)
}

/// Mesh harmonics fitted besides the ones reported (at least this many per stage), so that
/// the strong higher harmonics do not leak into the fit of the reported ones.
const FITTED_HARMONICS: usize = 8;

/// (stage, harmonic) -> amplitude of every mesh harmonic, fitted together by least squares
/// at its true frequency (`analysis::lines`): exact off the FFT's bins, for any window. Lines
/// that cannot be resolved from a neighbour (closer than 1 / T) are left out of the fit, the
/// higher harmonic first, and read from the FFT with a warning.
fn mesh_lines(x: &[f64], dt: f64, exc: &Excitation, harmonics: usize) -> LineReading {
    use crate::analysis::lines::{LineFit, fit_lines};
    let nyquist = 0.5 / dt;
    let mut lines: Vec<(u32, usize, f64)> = Vec::new();
    for &(stage, fm) in &exc.mesh_hz {
        for h in 1..=harmonics.max(FITTED_HARMONICS) {
            let f = h as f64 * fm;
            // One line per frequency: two stages' harmonics may coincide exactly.
            if f < nyquist && !lines.iter().any(|l| (l.2 - f).abs() <= 1e-9 * f) {
                lines.push((stage, h, f));
            }
        }
    }
    let mut unresolved = Vec::new();
    // Each pass leaves out one line: bounded by their number.
    for _ in 0..=lines.len() {
        let freqs: Vec<f64> = lines.iter().map(|l| l.2).collect();
        match fit_lines(x, dt, &freqs) {
            LineFit::Amplitudes(a) => {
                return LineReading {
                    fitted: lines.iter().zip(a).map(|(l, a)| (l.2, a)).collect(),
                    unresolved,
                };
            }
            LineFit::Unresolved { i, j } => {
                let drop = if lines[i].1 >= lines[j].1 { i } else { j };
                unresolved.push((lines[drop].2, lines[i + j - drop].2));
                lines.remove(drop);
            }
            LineFit::Invalid(_) => break,
        }
    }
    LineReading {
        fitted: Vec::new(),
        unresolved,
    }
}

/// Fitted mesh lines: (frequency, amplitude), and the pairs of lines too close to tell apart.
struct LineReading {
    fitted: Vec<(f64, f64)>,
    unresolved: Vec<(f64, f64)>,
}

impl LineReading {
    fn amplitude_at(&self, f_hz: f64) -> Option<f64> {
        self.fitted
            .iter()
            .find(|(f, _)| (f - f_hz).abs() <= 1e-9 * f_hz)
            .map(|l| l.1)
    }
}

fn lines_report(
    name: &str,
    unit: &str,
    s: &Spectrum,
    exc: &Excitation,
    opts: &Options,
    fitted: &LineReading,
) -> Vec<String> {
    // The mean is a level, read to more digits than the lines around it.
    let mut out = vec![format!(
        "{name} [{unit}]: mean {}",
        crate::scale::significant(s.amplitude[0], 7)
    )];
    // Bins next to a mesh harmonic are "explained"; the rest may hold other peaks.
    let mut explained = vec![false; s.amplitude.len() + 1];
    for &(stage, fm) in &exc.mesh_hz {
        let mut parts = Vec::new();
        for h in 1..=opts.harmonics {
            let f = h as f64 * fm;
            match (fitted.amplitude_at(f), bin_of(s, f)) {
                (Some(a), _) => parts.push(format!("{h}x {f:.3} Hz: {}", amp(a))),
                // Not fitted (unresolved): the FFT's nearest bin, said to be one.
                (None, Some(k)) => parts.push(format!(
                    "{h}x {f:.3} Hz: not resolved, FFT bin {:.3} Hz reads {}",
                    s.frequency_hz[k],
                    amp(s.amplitude[k])
                )),
                (None, None) => {}
            }
        }
        out.push(format!(
            "  stage {stage} mesh {fm:.3} Hz (order {:.3}): {}",
            fm / exc.input_hz,
            parts.join(", ")
        ));
        // The harmonics listed are explained; those beyond --harmonics stay peaks of their
        // own (a strong 4x was hidden). A bounded loop: at most --harmonics.
        if fm > 0.0 && fm.is_finite() {
            for h in 1..=opts.harmonics {
                if let Some(k) = bin_of(s, h as f64 * fm) {
                    for j in [k.saturating_sub(1), k, k + 1] {
                        explained[j] = true;
                    }
                }
            }
        }
    }
    for (f, near) in &fitted.unresolved {
        out.push(format!(
            "  warning: the line at {f:.3} Hz is closer than 1 / T ({:.3} Hz) to the one at {near:.3} Hz: not resolved in this window",
            s.resolution_hz
        ));
    }
    out.push(other_peaks(s, &explained, exc, opts.peaks));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spur pair's facts (a 2 kHz mesh on a 5 us grid), with `edit` applied to their JSON.
    fn facts(edit: impl Fn(&mut serde_json::Value)) -> RunFacts {
        let mut v = serde_json::json!({
            "reference_mesh": "m1", "reference_period_s": 0.0005, "grid_step_s": 5e-06,
            "input_shaft_hz": 100.0, "output_torque_Nm": 400.0, "excitation_period_cycles": 1,
            "meshes": {"columns": ["id", "stage", "mesh_hz", "static_force_n"],
                       "rows": [["m1", 1, 2000.0, 5320.9]]}
        });
        edit(&mut v);
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn amplitudes_keep_four_significant_digits() {
        assert_eq!(amp(1.051978), "1.052");
        assert_eq!(amp(0.012164), "0.01216");
        assert_eq!(amp(1.1e-5), "1.100e-5");
        assert_eq!(amp(-2.5e-9), "-2.500e-9");
        assert_eq!(amp(0.0), "0");
        assert_eq!(amp(1234.5), "1234");
        assert_eq!(crate::scale::significant(1.000302, 7), "1.000302");
    }

    #[test]
    fn the_time_base_must_be_the_runs() {
        let p = Path::new("t.parquet");
        let check = |dt: f64, n: usize, f: RunFacts| check_time_base(p, dt, n, Some(f));
        // 4000 samples of the grid step, or of every 3rd step: the run's.
        assert!(check(5e-6, 4000, facts(|_| {})).is_ok());
        assert!(check(15e-6, 1000, facts(|_| {})).is_ok());
        // The time column scaled by 1e-3: not a whole number of grid steps.
        let e = check(5e-9, 4000, facts(|_| {})).unwrap_err().to_string();
        assert!(
            e.contains("not a whole number of the run's grid steps"),
            "{e}"
        );
        // Less than one mesh period (0.5 ms) in the window.
        let e = check(5e-6, 50, facts(|_| {})).unwrap_err().to_string();
        assert!(e.contains("shorter than one period"), "{e}");
        // Forged facts: a negative mesh frequency, a NaN shaft frequency.
        for forged in [
            facts(|v| v["meshes"]["rows"][0][2] = serde_json::json!(-2000.0)),
            facts(|v| v["input_shaft_hz"] = serde_json::json!(0.0)),
        ] {
            let e = check(5e-6, 4000, forged).unwrap_err().to_string();
            assert!(e.contains("not a positive number"), "{e}");
        }
    }
}
