//! The run as a Rerun recording (.rrd) on a `sim_time` timeline.
//!
//! Layout: one entity per quantity kind, `/gears/<q>` and `/meshes/<q>`, each holding one named
//! series per gear or mesh (`SeriesLines` names) as a `Scalars` batch per row. One unit per
//! entity makes one unit per plot, and a row id and a time are paid per quantity kind instead
//! of per scalar (the file is 2.3x smaller than one entity per channel; one entity per gear or
//! mesh would be 3 % smaller still but mixes metres, newtons and Kv in one plot).
//!
//! Besides the series: typed recording properties (scenario, version, campaign and run id,
//! every axis value, speed and torque, and at the end each mesh's peak Kv and separation),
//! the scenario as a text document, the 3D train of [`View`](crate::rerun::view::View) with force
//! arrows, the Kv spectra, and a default layout (blueprint).

use super::live::Live;
use super::stream::{RecordingInfo, Stream, TIMELINE, any_values, open_stream, rerun_err};
use super::view::{
    DISPLACEMENT_AMPLIFICATION, POSE_EVERY, SeriesGroup, SeriesLayout, SpectraAccumulator, View,
    series_groups,
};
use crate::archive::atomic::AtomicPath;
use crate::archive::run_summary::AxisValue;
use crate::error::OutputError;
use crate::sample::{GearQuantity, Sample};
use crate::sinks::{RunEnd, Sink, SinkContext};
use crate::vocab::MeshMetric;
use arrow::array::Float64Array;
use rerun::{RecordingStream, TimeColumn};
use std::path::Path;
use std::sync::Arc;

/// Rows per `send_columns` chunk.
const CHUNK_ROWS: usize = 16384;

/// How a run's recording is made.
pub struct Options<'a> {
    pub info: &'a RecordingInfo,
    /// Stream to a viewer too.
    pub live: Option<&'a Live>,
    pub layout: SeriesLayout,
    /// Every K-th recorded step is written (the spectra's sample interval).
    pub every: u32,
}

pub struct RerunSink {
    path: AtomicPath,
    rec: Stream,
    spectra: SpectraAccumulator,
    times: Vec<f64>,
    /// The time-series entities, and the row-major values of each since the last chunk.
    groups: Vec<SeriesGroup>,
    values: Vec<Vec<f64>>,
    /// The load-sharing plot, logged only where a window closes (its values are held between).
    held: Option<Held>,
    train: Train,
    phase: super::phase::PhaseAccumulator,
    rows: usize,
}

/// A series group whose values change only now and then (each window's load-sharing
/// coefficient, held for a mesh period): a row is logged only when a value changes, so the
/// recording pays for the windows, not for every step.
struct Held {
    group: SeriesGroup,
    times: Vec<f64>,
    values: Vec<f64>,
    /// The last row logged (meaningful once `logged`), reused: no allocation per sample.
    last: Vec<f64>,
    logged: bool,
}

impl Held {
    /// The load-sharing group of `groups`, taken out (one entity of Lsc sources only).
    fn take(groups: &mut Vec<SeriesGroup>) -> Option<Self> {
        let k = groups.iter().position(|g| {
            g.sources
                .iter()
                .all(|s| matches!(s, crate::sample::Source::Lsc { .. }))
        })?;
        let group = groups.remove(k);
        let width = group.sources.len();
        Some(Self {
            group,
            times: Vec::new(),
            values: Vec::new(),
            last: vec![0.0; width],
            logged: false,
        })
    }

    fn push(&mut self, s: &Sample) {
        let sources = &self.group.sources;
        // Bitwise, so a NaN row equals the NaN row before it.
        let same = self.logged
            && sources
                .iter()
                .zip(&self.last)
                .all(|(src, x)| s.value(*src).to_bits() == x.to_bits());
        if same {
            return;
        }
        for (src, x) in sources.iter().zip(self.last.iter_mut()) {
            *x = s.value(*src);
        }
        self.times.push(s.t_s);
        self.values.extend(&self.last);
        self.logged = true;
    }
}

impl RerunSink {
    pub fn create(path: &Path, ctx: &SinkContext, how: &Options) -> Result<Self, OutputError> {
        let target = AtomicPath::reserve(path);
        let rec = open_stream(target.tmp(), path, &how.info.recording_id, how.live)?;
        let err = rerun_err(path);
        let view = View::new(ctx.model, how.every);
        send_properties(&rec, ctx, how.info).map_err(&err)?;
        let mut groups = series_groups(ctx.layout, how.layout);
        for g in &groups {
            rec.log_static(
                g.entity.as_str(),
                &rerun::SeriesLines::new()
                    .with_names(g.names.clone())
                    .with_colors(
                        super::view::series_colours(&g.sources)
                            .into_iter()
                            .map(colour),
                    ),
            )
            .map_err(&err)?;
        }
        rec.log_static(
            "/scenario",
            &rerun::TextDocument::new(format!("```toml\n{}\n```", ctx.provenance.resolved_toml))
                .with_media_type(rerun::MediaType::markdown()),
        )
        .map_err(&err)?;
        let train = Train::log_static(&rec, &view).map_err(&err)?;
        super::blueprint::send_run_blueprint(&rec, ctx.layout, &view).map_err(&err)?;
        let held = Held::take(&mut groups);
        Ok(Self {
            path: target,
            rec,
            spectra: SpectraAccumulator::new(&view),
            values: groups
                .iter()
                .map(|g| Vec::with_capacity(CHUNK_ROWS * g.sources.len()))
                .collect(),
            groups,
            held,
            times: Vec::with_capacity(CHUNK_ROWS),
            train,
            phase: super::phase::PhaseAccumulator::new(ctx.model, how.every),
            rows: 0,
        })
    }

    fn flush_chunk(&mut self) -> Result<(), OutputError> {
        if self.times.is_empty() {
            return Ok(());
        }
        let err = rerun_err(self.path.dest());
        let rows = self.times.len();
        let time = || TimeColumn::new_duration_secs(TIMELINE, self.times.iter().copied());
        let rec = &self.rec;
        let dest = self.path.dest();
        for (g, values) in self.groups.iter().zip(self.values.iter_mut()) {
            let values =
                std::mem::replace(values, Vec::with_capacity(CHUNK_ROWS * g.sources.len()));
            send_rows(rec, g, time(), values, rows, dest)?;
        }
        if let Some(h) = self.held.as_mut().filter(|h| !h.times.is_empty()) {
            let times = TimeColumn::new_duration_secs(TIMELINE, h.times.drain(..));
            let n = times.num_rows();
            send_rows(rec, &h.group, times, std::mem::take(&mut h.values), n, dest)?;
        }
        self.train.flush(rec).map_err(&err)?;
        self.times.clear();
        Ok(())
    }
}

impl RerunSink {
    /// A Kv spectrum as bars one bin wide, and the bins of the mesh harmonics (as the view
    /// lists them) again in a second colour on top, so they can be told from the rest.
    fn log_spectrum(
        &self,
        index: usize,
        mesh: &str,
        s: &crate::analysis::spectrum::Spectrum,
    ) -> rerun::RecordingStreamResult<()> {
        let width = s.resolution_hz as f32;
        let bars = |f: Vec<f64>, a: Vec<f64>, color: [u8; 3]| {
            rerun::BarChart::new(a)
                .with_widths(std::iter::repeat_n(width, f.len()))
                .with_abscissa(f)
                .with_color(rerun::Color::from_rgb(color[0], color[1], color[2]))
        };
        self.rec.log_static(
            format!("/spectra/{mesh}/kv"),
            &bars(
                s.frequency_hz.clone(),
                s.amplitude.clone(),
                crate::palette::mesh(index),
            ),
        )?;
        let marked: Vec<usize> = self
            .train
            .view
            .spectrum
            .harmonics_hz
            .iter()
            .filter_map(|f| {
                let k = ((f - s.frequency_hz.first()?) / s.resolution_hz).round();
                (k >= 0.0 && (k as usize) < s.frequency_hz.len()).then_some(k as usize)
            })
            .collect();
        self.rec.log_static(
            format!("/spectra/{mesh}/mesh_harmonics"),
            &bars(
                marked.iter().map(|&k| s.frequency_hz[k]).collect(),
                marked.iter().map(|&k| s.amplitude[k]).collect(),
                HARMONIC_BIN_RGB,
            ),
        )
    }
}

impl Sink for RerunSink {
    fn write(&mut self, s: &Sample) -> Result<(), OutputError> {
        if let Some(h) = &mut self.held {
            h.push(s);
        }
        self.spectra.push(s);
        self.phase.push(s);
        self.times.push(s.t_s);
        for (g, values) in self.groups.iter().zip(self.values.iter_mut()) {
            values.extend(g.sources.iter().map(|src| s.value(*src)));
        }
        if self.rows.is_multiple_of(POSE_EVERY) {
            self.train.push(s);
        }
        self.rows += 1;
        if self.times.len() == CHUNK_ROWS {
            self.flush_chunk()?;
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>, end: &RunEnd) -> Result<(), OutputError> {
        self.flush_chunk()?;
        let dest = self.path.dest().to_path_buf();
        let err = rerun_err(&dest);
        let spectra = std::mem::replace(&mut self.spectra, SpectraAccumulator::empty()).finish();
        for (k, (m, s)) in self.train.mesh_ids.iter().zip(&spectra).enumerate() {
            self.log_spectrum(k, m, s).map_err(&err)?;
        }
        super::phase::log_portraits(&self.rec, &self.phase.figure(end.section)).map_err(&err)?;
        let mut results: Vec<(String, AxisValue)> = Vec::new();
        if let Some(r) = &end.metrics.response {
            results.push((
                crate::vocab::RESPONSE.into(),
                AxisValue::Str(r.class.name()),
            ));
        }
        for m in &end.metrics.meshes {
            for metric in [MeshMetric::PeakKv, MeshMetric::SeparationFraction] {
                let name = crate::vocab::Column::mesh(&m.id, metric).name();
                results.push((name, AxisValue::Float(m.value(metric))));
            }
        }
        // Branch meshes: their load-sharing coefficients, as summary.parquet names them.
        for l in &end.metrics.load_sharing {
            for stat in crate::vocab::LscStat::ALL {
                if let Some(v) = l.get(stat) {
                    results.push((stat.mesh_column(&l.id).name(), AxisValue::Float(v)));
                }
            }
        }
        self.rec
            .send_property(
                "results",
                &any_values(results.iter().map(|(k, v)| (k.as_str(), v))),
            )
            .map_err(&err)?;
        let Self { path, rec, .. } = *self;
        rec.finish(path)
    }
}

/// One group's rows (`rows` of its width, row-major) at `time`: one Float64 array handed to
/// Arrow without a per-value conversion (Scalars::new would wrap and re-serialise each value),
/// then cut into rows.
fn send_rows(
    rec: &RecordingStream,
    g: &SeriesGroup,
    time: TimeColumn,
    values: Vec<f64>,
    rows: usize,
    dest: &Path,
) -> Result<(), OutputError> {
    let width = g.sources.len();
    let array = Arc::new(Float64Array::from(values));
    let column = rerun::SerializedComponentBatch::new(array, rerun::Scalars::descriptor_scalars())
        .partitioned(std::iter::repeat_n(width, rows))
        .map_err(|e| OutputError::new(dest, format!("rerun: {e}")))?;
    rec.send_columns(g.entity.as_str(), [time], [column])
        .map_err(rerun_err(dest))
}

/// Recording name and typed properties.
fn send_properties(
    rec: &RecordingStream,
    ctx: &SinkContext,
    info: &RecordingInfo,
) -> rerun::RecordingStreamResult<()> {
    rec.send_recording_name(info.name.clone())?;
    let text = |s: &str| AxisValue::Str(s.to_string());
    let mut run: Vec<(&str, AxisValue)> = vec![
        ("scenario", text(&ctx.provenance.name)),
        ("geardyn_version", text(crate::VERSION)),
        (
            "input_speed_rpm",
            AxisValue::Float(ctx.model.input_speed_rpm),
        ),
        (
            "input_torque_Nm",
            AxisValue::Float(ctx.model.input_torque_nm),
        ),
    ];
    if let Some(c) = &info.campaign {
        run.push(("campaign", text(c)));
    }
    if let Some(r) = &info.run_id {
        run.push(("run_id", text(r)));
    }
    rec.send_property("run", &any_values(run.iter().map(|(k, v)| (*k, v))))?;
    if !info.params.is_empty() {
        rec.send_property(
            "params",
            &any_values(info.params.iter().map(|(k, v)| (k.as_str(), v))),
        )?;
    }
    Ok(())
}

/// The bins of the mesh harmonics, drawn over a spectrum in its mesh's colour: a light grey
/// that no mesh wears, read on the viewer's dark background.
const HARMONIC_BIN_RGB: crate::palette::Rgb = [225, 225, 225];

/// A palette colour as Rerun's.
fn colour([r, g, b]: crate::palette::Rgb) -> rerun::Color {
    rerun::Color::from_rgb(r, g, b)
}

/// The gears' labels, static (not turning with their gears), each on its pitch circle where
/// [`label_angle_rad`](super::view::label_angle_rad) puts it, apart from its neighbours'.
fn log_gear_labels(rec: &RecordingStream, view: &View) -> rerun::RecordingStreamResult<()> {
    let at: Vec<[f32; 3]> = view
        .gears
        .iter()
        .map(|g| {
            let a = super::view::label_angle_rad(view, g);
            let r = g.pitch_radius_m;
            [
                (g.center_m[0] + r * a.cos()) as f32,
                (g.center_m[1] + r * a.sin()) as f32,
                g.center_m[2] as f32,
            ]
        })
        .collect();
    rec.log_static(
        "/train/labels",
        &rerun::Points3D::new(at)
            .with_labels(view.gears.iter().map(|g| g.id.clone()))
            .with_colors((0..view.gears.len()).map(|k| colour(crate::palette::gear(k))))
            .with_radii([rerun::Radius::new_ui_points(4.0)])
            .with_show_labels(true),
    )?;
    Ok(())
}

/// Lines a helical gear draws on its pitch cylinder: three tooth traces across the face width
/// (the helix turns by z tan(beta) / r, counter-clockwise with +z for a right hand), and for a
/// double-helical gear each half's, mirrored at the gap. None for spur.
fn tooth_traces(g: &crate::rerun::view::GearView) -> Vec<Vec<[f32; 3]>> {
    use crate::gear::helical::Trace;
    const TRACES: usize = 3;
    const POINTS: usize = 12;
    let (beta, hand, halves, gap) = match g.trace {
        Trace::Spur => return Vec::new(),
        Trace::Helical { beta_rad, hand } => (beta_rad, hand, 1, 0.0),
        Trace::DoubleHelical {
            beta_rad,
            hand,
            gap_m,
        } => (beta_rad, hand, 2, gap_m),
    };
    let r = g.pitch_radius_m;
    let width = g.trace.helix_width_m(g.face_width_m);
    // Each helix as (where it starts on the axis, which way it runs, its hand's sign): a
    // single helix across the face centred on the plane; a herringbone's halves from the gap
    // outwards, the second of the other hand (a V).
    let helices: Vec<(f64, f64, f64)> = match halves {
        1 => vec![(-0.5 * width, 1.0, hand.sign())],
        _ => vec![
            (0.5 * gap, 1.0, hand.sign()),
            (-0.5 * gap, -1.0, -hand.sign()),
        ],
    };
    let mut out = Vec::new();
    for (z0, run, sign) in helices {
        for k in 0..TRACES {
            let a0 = std::f64::consts::TAU * k as f64 / TRACES as f64;
            let line = (0..=POINTS)
                .map(|i| {
                    let z = z0 + run * width * i as f64 / POINTS as f64;
                    let a = a0 + sign * (z - z0) * beta.tan() / r;
                    [(r * a.cos()) as f32, (r * a.sin()) as f32, z as f32]
                })
                .collect();
            out.push(line);
        }
    }
    out
}

/// The 3D train: static pitch circles with one label per gear, moving poses, force arrows.
struct Train {
    view: View,
    mesh_ids: Vec<String>,
    times: Vec<f64>,
    translations: Vec<Vec<[f32; 3]>>,
    rotations: Vec<Vec<rerun::RotationAxisAngle>>,
    arrows: Vec<Vec<[f32; 3]>>,
}

impl Train {
    fn log_static(rec: &RecordingStream, view: &View) -> rerun::RecordingStreamResult<Self> {
        rec.log_static("/train", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        for (k, g) in view.gears.iter().enumerate() {
            let r = g.pitch_radius_m as f32;
            let circle: Vec<[f32; 3]> = (0..=96)
                .map(|i| {
                    let a = std::f32::consts::TAU * i as f32 / 96.0;
                    [r * a.cos(), r * a.sin(), 0.0]
                })
                .collect();
            // A spoke shows the rotation: one line from the centre to the pitch circle.
            let spoke = vec![[0.0, 0.0, 0.0], [r, 0.0, 0.0]];
            let mut strips = vec![circle, spoke];
            strips.extend(tooth_traces(g));
            rec.log_static(
                format!("/train/{}", g.id),
                &rerun::LineStrips3D::new(strips).with_colors([colour(crate::palette::gear(k))]),
            )?;
        }
        log_gear_labels(rec, view)?;
        for (k, m) in view.meshes.iter().enumerate() {
            rec.log_static(
                format!("/train/forces/{}", m.id),
                &rerun::Arrows3D::update_fields()
                    .with_origins([[
                        m.origin_m[0] as f32,
                        m.origin_m[1] as f32,
                        m.origin_m[2] as f32,
                    ]])
                    .with_colors([colour(crate::palette::mesh(k))]),
            )?;
        }
        Ok(Self {
            view: view.clone(),
            mesh_ids: view.meshes.iter().map(|m| m.id.clone()).collect(),
            times: Vec::new(),
            translations: vec![Vec::new(); view.gears.len()],
            rotations: vec![Vec::new(); view.gears.len()],
            arrows: vec![Vec::new(); view.meshes.len()],
        })
    }

    fn push(&mut self, s: &Sample) {
        self.times.push(s.t_s);
        for (g, view) in self.view.gears.iter().enumerate() {
            let x = s.gear(g, GearQuantity::Displacement(crate::model::Dof::X));
            let y = s.gear(g, GearQuantity::Displacement(crate::model::Dof::Y));
            let theta = s.gear(g, GearQuantity::Displacement(crate::model::Dof::Theta));
            self.translations[g].push([
                (view.center_m[0] + DISPLACEMENT_AMPLIFICATION * x) as f32,
                (view.center_m[1] + DISPLACEMENT_AMPLIFICATION * y) as f32,
                view.center_m[2] as f32,
            ]);
            // Nominal rotation plus vibration, in the global frame (positive counter-clockwise).
            let angle = view.sense * (view.speed_rad_s * s.t_s + theta);
            self.rotations[g].push(rerun::RotationAxisAngle::new(
                [0.0, 0.0, 1.0],
                rerun::Angle::from_radians(angle as f32),
            ));
        }
        for (k, m) in self.view.meshes.iter().enumerate() {
            // No arrow while the teeth are apart: Kv is 0 then (damping acts only in contact).
            let kv = s.meshes[k].kv;
            let len = if s.meshes[k].contact == 0 {
                0.0
            } else {
                kv * m.length_per_kv_m
            };
            // A helical mesh's axial component leans the arrow out of the plane.
            let axial = if s.meshes[k].contact == 0 {
                0.0
            } else {
                s.meshes[k].axial_force_n / m.static_force_n * m.length_per_kv_m
            };
            self.arrows[k].push([
                (m.direction[0] * len) as f32,
                (m.direction[1] * len) as f32,
                axial as f32,
            ]);
        }
    }

    fn flush(&mut self, rec: &RecordingStream) -> rerun::RecordingStreamResult<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let times = || TimeColumn::new_duration_secs(TIMELINE, self.times.iter().copied());
        for (g, (tr, rot)) in self
            .view
            .gears
            .iter()
            .zip(self.translations.iter_mut().zip(self.rotations.iter_mut()))
        {
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(tr.drain(..))
                .with_many_rotation_axis_angle(rot.drain(..))
                .columns_of_unit_batches()?;
            rec.send_columns(format!("/train/{}", g.id), [times()], cols)?;
        }
        for (m, vectors) in self.view.meshes.iter().zip(self.arrows.iter_mut()) {
            let cols = rerun::Arrows3D::update_fields()
                .with_vectors(vectors.drain(..))
                .columns_of_unit_batches()?;
            rec.send_columns(format!("/train/forces/{}", m.id), [times()], cols)?;
        }
        self.times.clear();
        Ok(())
    }
}
