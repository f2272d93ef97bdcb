//! `geardyn query spectrum`: one-sided amplitude spectra of trajectory columns, the amplitudes
//! at the mesh frequencies of each stage and their harmonics, and the strongest other peaks.

use crate::analysis::spectrum::{Spectrum, Window, amplitude_spectrum};
use crate::archive::{self, Column, Table};
use anyhow::{Context, bail};
use std::path::Path;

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

pub fn excitation(scenario_toml: &str, origin: &str) -> anyhow::Result<Excitation> {
    let loaded = crate::scenario::from_str(scenario_toml, origin, &[])
        .map_err(|e| anyhow::anyhow!("stored scenario: {e}"))?;
    let model = crate::model::compile(&loaded)?;
    let mut mesh_hz: Vec<(u32, f64)> = Vec::new();
    for m in &model.meshes {
        if !mesh_hz.iter().any(|(s, _)| *s == m.stage) {
            mesh_hz.push((m.stage, 1.0 / m.period_s));
        }
    }
    mesh_hz.sort_by_key(|(s, _)| *s);
    Ok(Excitation {
        mesh_hz,
        input_hz: model.gears[model.input_gear].speed_rad_s / std::f64::consts::TAU,
    })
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
    pub excitation: Excitation,
}

/// The spectra as a table (frequency, order, one column per signal) and the line report.
pub fn spectrum(run: &Path, opts: &Options) -> anyhow::Result<SpectrumReport> {
    let path = archive::trajectory_path(run)?;
    let signals = if opts.signals.is_empty() {
        archive::trajectory_columns(&path)?
            .into_iter()
            .filter(|c| c.ends_with("_kv"))
            .collect()
    } else {
        opts.signals.clone()
    };
    let data = archive::read_signals(&path, &signals, opts.from_s, opts.to_s)?;
    let n = data.t.len();
    let dt = (data.t[n - 1] - data.t[0]) / (n - 1) as f64;
    if data
        .t
        .windows(2)
        .any(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt)
    {
        bail!(
            "{}: the samples are not uniform in time, a spectrum needs a uniform grid",
            path.display()
        );
    }
    if opts.segments == 0 || n / opts.segments < 8 {
        bail!(
            "--segments {}: {n} samples give fewer than 8 per segment",
            opts.segments
        );
    }
    let toml = data
        .scenario_toml
        .as_deref()
        .with_context(|| format!("{}: no geardyn.scenario_toml metadata", path.display()))?;
    let exc = excitation(toml, &path.display().to_string())?;
    let spectra: Vec<Spectrum> = data
        .values
        .iter()
        .map(|x| {
            amplitude_spectrum(x, dt, opts.window, opts.segments).expect("segment length checked")
        })
        .collect();
    let f = &spectra[0].frequency_hz;
    let mut table = Table {
        names: vec!["frequency_hz".into(), "order".into()],
        columns: vec![
            Column::F64(f.iter().map(|&x| Some(x)).collect()),
            Column::F64(f.iter().map(|&x| Some(x / exc.input_hz)).collect()),
        ],
    };
    for (name, s) in signals.iter().zip(&spectra) {
        table.names.push(name.clone());
        table
            .columns
            .push(Column::F64(s.amplitude.iter().map(|&a| Some(a)).collect()));
    }
    let mut notes = vec![format!(
        "{}: {n} samples, dt = {:.4e} s, {} segment(s) of {:.3} Hz resolution, {:?} window; orders of the input shaft ({:.3} Hz)",
        path.display(),
        dt,
        spectra[0].segments,
        spectra[0].resolution_hz,
        opts.window,
        exc.input_hz
    )];
    for ((name, unit), s) in signals.iter().zip(&data.units).zip(&spectra) {
        notes.extend(lines_report(name, unit, s, &exc, opts));
    }
    Ok(SpectrumReport {
        table,
        notes,
        spectra,
        units: data.units,
        excitation: exc,
    })
}

fn bin_of(s: &Spectrum, f_hz: f64) -> Option<usize> {
    let k = (f_hz / s.resolution_hz).round() as usize;
    (k < s.amplitude.len()).then_some(k)
}

fn lines_report(
    name: &str,
    unit: &str,
    s: &Spectrum,
    exc: &Excitation,
    opts: &Options,
) -> Vec<String> {
    let mut out = vec![format!("{name} [{unit}]: mean {:.6}", s.amplitude[0])];
    let mut explained = Vec::new();
    for &(stage, fm) in &exc.mesh_hz {
        let mut parts = Vec::new();
        for h in 1..=opts.harmonics {
            if let Some(k) = bin_of(s, h as f64 * fm) {
                parts.push(format!(
                    "{h}x {:.3} Hz: {:.6}",
                    s.frequency_hz[k], s.amplitude[k]
                ));
            }
        }
        out.push(format!(
            "  stage {stage} mesh {fm:.3} Hz (order {:.3}): {}",
            fm / exc.input_hz,
            parts.join(", ")
        ));
        let mut h = 1.0;
        while let Some(k) = bin_of(s, h * fm) {
            explained.extend([k.saturating_sub(1), k, k + 1]);
            h += 1.0;
        }
    }
    let a = &s.amplitude;
    let mut peaks: Vec<usize> = (1..a.len().saturating_sub(1))
        .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && !explained.contains(&k))
        .collect();
    peaks.sort_by(|&x, &y| a[y].total_cmp(&a[x]));
    let listed: Vec<String> = peaks
        .iter()
        .take(opts.peaks)
        .map(|&k| {
            format!(
                "{:.3} Hz (order {:.3}): {:.6}",
                s.frequency_hz[k],
                s.frequency_hz[k] / exc.input_hz,
                a[k]
            )
        })
        .collect();
    out.push(format!(
        "  strongest other peaks: {}",
        if listed.is_empty() {
            "none".into()
        } else {
            listed.join(", ")
        }
    ));
    out
}
