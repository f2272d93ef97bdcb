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
//! the scenario as a text document, the 3D train of [`View`](crate::view::View) with force
//! arrows, the Kv spectra, and a default layout (blueprint).

use super::atomic::AtomicPath;
use super::{RunEnd, Sink, SinkContext};
use crate::archive::run_summary::AxisValue;
use crate::error::OutputError;
use crate::sample::{GearQuantity, Sample};
use crate::view::{
    DISPLACEMENT_AMPLIFICATION, POSE_EVERY, SeriesGroup, SeriesLayout, View, series_groups,
};
use arrow::array::{ArrayRef, BooleanArray, Float64Array, Int64Array, StringArray};
use indexmap::IndexMap;
use rerun::{RecordingStream, TimeColumn};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

pub mod blueprint;

/// Rows per `send_columns` chunk.
const CHUNK_ROWS: usize = 16384;
pub const TIMELINE: &str = "sim_time";
/// How long the recording may take to reach the disk at the end before the run fails (a full
/// or stuck disk must not hang the run).
const FLUSH_TIMEOUT: Duration = Duration::from_secs(120);
/// Application id of every geardyn recording (the viewer groups recordings by it).
pub const APPLICATION_ID: &str = "geardyn";

/// How a recording names itself.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingInfo {
    /// Stable id (the catalog's segment id): deterministic, so a rerun replaces it.
    pub recording_id: String,
    /// What the viewer lists, e.g. `fig5 r00178 rho_stage1_um=8 rho_stage2_um=10`.
    pub name: String,
    pub campaign: Option<String>,
    pub run_id: Option<String>,
    pub params: IndexMap<String, AxisValue>,
}

impl RecordingInfo {
    pub fn standalone(scenario: &str) -> Self {
        Self {
            recording_id: scenario.to_string(),
            name: scenario.to_string(),
            campaign: None,
            run_id: None,
            params: IndexMap::new(),
        }
    }

    pub fn campaign_run(campaign: &str, run_id: &str, params: IndexMap<String, AxisValue>) -> Self {
        let mut name = format!("{campaign} {run_id}");
        for (k, v) in &params {
            name.push_str(&format!(" {k}={}", v.text()));
        }
        Self {
            recording_id: format!("{campaign}_{run_id}"),
            name,
            campaign: Some(campaign.to_string()),
            run_id: Some(run_id.to_string()),
            params,
        }
    }
}

/// Stream to a viewer while the file is written.
#[derive(Debug, Clone, PartialEq)]
pub enum Live {
    /// A running viewer or server at this gRPC URL (default: Rerun's local proxy).
    Connect(Option<String>),
    /// Start a native viewer and connect to it.
    Spawn,
}

fn rerun_err(path: &Path) -> impl Fn(rerun::RecordingStreamError) -> OutputError + '_ {
    move |e| OutputError::chain(path, "cannot write the recording", &e)
}

/// The local viewer's gRPC proxy (Rerun's default port).
fn default_url() -> String {
    format!(
        "rerun+http://127.0.0.1:{}/proxy",
        rerun::DEFAULT_SERVER_PORT
    )
}

/// The gRPC sink of a live view (starting a viewer first for `--spawn`); `dest` names the
/// output in errors.
fn live_sink(live: &Live, dest: &Path) -> Result<rerun::sink::GrpcSink, OutputError> {
    let (url, flag) = match live {
        Live::Connect(url) => (url.clone().unwrap_or_else(default_url), "--connect"),
        Live::Spawn => {
            rerun::spawn(&rerun::SpawnOptions::default())
                .map_err(|e| OutputError::new(dest, format!("--spawn: {e}")))?;
            (default_url(), "--spawn")
        }
    };
    let parsed = url
        .parse()
        .map_err(|e| OutputError::new(dest, format!("{flag} {url}: {e}")))?;
    Ok(rerun::sink::GrpcSink::new(parsed))
}

fn builder(recording_id: &str) -> rerun::RecordingStreamBuilder {
    rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_id(recording_id)
        .send_properties(false)
}

/// Open a recording stream that saves to `tmp` (and streams live, if asked).
pub fn open_stream(
    tmp: &Path,
    dest: &Path,
    recording_id: &str,
    live: Option<&Live>,
) -> Result<RecordingStream, OutputError> {
    let file = rerun::sink::FileSink::new(tmp)
        .map_err(|e| OutputError::new(dest, format!("cannot create: {e}")))?;
    let rec = match live {
        None => builder(recording_id).set_sinks((file,)),
        Some(l) => builder(recording_id).set_sinks((file, live_sink(l, dest)?)),
    };
    rec.map_err(|e| OutputError::new(dest, format!("rerun: {e}")))
}

/// A stream to a viewer only (no file): the live campaign overview.
pub fn open_live(recording_id: &str, live: &Live) -> Result<RecordingStream, OutputError> {
    let what = Path::new("live view");
    builder(recording_id)
        .set_sinks((live_sink(live, what)?,))
        .map_err(|e| OutputError::new(what, format!("rerun: {e}")))
}

/// Flush within [`FLUSH_TIMEOUT`], then drop the stream (the file is complete only after the
/// drop) and move it into place.
pub fn finish_stream(rec: RecordingStream, path: AtomicPath) -> Result<(), OutputError> {
    let dest = path.dest().to_path_buf();
    rec.flush_with_timeout(FLUSH_TIMEOUT).map_err(|e| {
        // The SDK's writer thread only logs why it stopped: ask the folder itself.
        let cause = dest.parent().and_then(writable_error);
        let message = match cause {
            Some(c) => format!("cannot write: {e} ({c})"),
            None => format!("cannot write: {e}"),
        };
        OutputError::new(&dest, message)
    })?;
    drop(rec);
    path.commit()
}

/// Why `dir` takes no more data, if it does not: a 1 MiB probe file written and removed.
fn writable_error(dir: &Path) -> Option<String> {
    use std::io::Write;
    let probe = AtomicPath::reserve(&dir.join("write-probe"));
    let result = std::fs::File::create(probe.tmp()).and_then(|mut f| {
        f.write_all(&vec![0u8; 1 << 20])?;
        f.sync_all()
    });
    result.err().map(|e| e.to_string())
}

/// Typed properties: each value keeps its type (numbers as numbers), so the catalog can filter
/// and sort segments by them.
pub fn any_values<'a>(
    items: impl IntoIterator<Item = (&'a str, &'a AxisValue)>,
) -> rerun::AnyValues {
    items
        .into_iter()
        .fold(rerun::AnyValues::default(), |acc, (k, v)| {
            let array: ArrayRef = match v {
                AxisValue::Bool(b) => Arc::new(BooleanArray::from(vec![*b])),
                AxisValue::Int(i) => Arc::new(Int64Array::from(vec![*i])),
                AxisValue::Float(f) => Arc::new(Float64Array::from(vec![*f])),
                AxisValue::Str(s) => Arc::new(StringArray::from(vec![s.as_str()])),
            };
            // Names are validated (non-empty); an empty one is skipped rather than logged.
            match rerun::ComponentIdentifier::try_new(k) {
                Ok(id) => acc.with_component_from_data(id, array),
                Err(_) => acc,
            }
        })
}

pub struct RerunSink {
    path: AtomicPath,
    rec: RecordingStream,
    times: Vec<f64>,
    /// The time-series entities, and the row-major values of each since the last chunk.
    groups: Vec<SeriesGroup>,
    values: Vec<Vec<f64>>,
    train: Train,
    rows: usize,
}

impl RerunSink {
    pub fn create(
        path: &Path,
        ctx: &SinkContext,
        info: &RecordingInfo,
        live: Option<&Live>,
        layout: SeriesLayout,
    ) -> Result<Self, OutputError> {
        let target = AtomicPath::reserve(path);
        let rec = open_stream(target.tmp(), path, &info.recording_id, live)?;
        let err = rerun_err(path);
        let model = ctx.model;
        send_properties(&rec, ctx, info).map_err(&err)?;
        let groups = series_groups(&model.layout, layout);
        for g in &groups {
            rec.log_static(
                g.entity.as_str(),
                &rerun::SeriesLines::new().with_names(g.names.clone()),
            )
            .map_err(&err)?;
        }
        rec.log_static(
            "/scenario",
            &rerun::TextDocument::new(format!("```toml\n{}\n```", ctx.provenance.resolved_toml))
                .with_media_type(rerun::MediaType::markdown()),
        )
        .map_err(&err)?;
        let train = Train::log_static(&rec, ctx.view).map_err(&err)?;
        blueprint::send_run_blueprint(&rec, ctx.model, ctx.view).map_err(&err)?;
        Ok(Self {
            path: target,
            rec,
            values: groups
                .iter()
                .map(|g| Vec::with_capacity(CHUNK_ROWS * g.sources.len()))
                .collect(),
            groups,
            times: Vec::with_capacity(CHUNK_ROWS),
            train,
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
        for (g, values) in self.groups.iter().zip(self.values.iter_mut()) {
            // The values as one Float64 array handed to Arrow without a per-value conversion
            // (Scalars::new would wrap and re-serialise each value), then cut into rows.
            let width = g.sources.len();
            let array = Arc::new(Float64Array::from(std::mem::replace(
                values,
                Vec::with_capacity(CHUNK_ROWS * width),
            )));
            let column =
                rerun::SerializedComponentBatch::new(array, rerun::Scalars::descriptor_scalars())
                    .partitioned(std::iter::repeat_n(width, rows))
                    .map_err(|e| OutputError::new(self.path.dest(), format!("rerun: {e}")))?;
            rec.send_columns(g.entity.as_str(), [time()], [column])
                .map_err(&err)?;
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
            &bars(s.frequency_hz.clone(), s.amplitude.clone(), [90, 120, 170]),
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
                [230, 120, 30],
            ),
        )
    }
}

impl Sink for RerunSink {
    fn write(&mut self, s: &Sample) -> Result<(), OutputError> {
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
        if let Some(spectra) = &end.spectra {
            for (m, s) in self.train.mesh_ids.iter().zip(spectra) {
                self.log_spectrum(m, s).map_err(&err)?;
            }
        }
        let mut results: Vec<(String, AxisValue)> = Vec::new();
        for m in &end.metrics.meshes {
            results.push((format!("{}_peak_kv", m.id), AxisValue::Float(m.peak_kv)));
            results.push((
                format!("{}_separation_fraction", m.id),
                AxisValue::Float(m.separation_fraction),
            ));
        }
        self.rec
            .send_property(
                "results",
                &any_values(results.iter().map(|(k, v)| (k.as_str(), v))),
            )
            .map_err(&err)?;
        let Self { path, rec, .. } = *self;
        finish_stream(rec, path)
    }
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
        for g in &view.gears {
            let r = g.pitch_radius_m as f32;
            let circle: Vec<[f32; 3]> = (0..=96)
                .map(|i| {
                    let a = std::f32::consts::TAU * i as f32 / 96.0;
                    [r * a.cos(), r * a.sin(), 0.0]
                })
                .collect();
            // A spoke shows the rotation: one line from the centre to the pitch circle.
            let spoke = vec![[0.0, 0.0, 0.0], [r, 0.0, 0.0]];
            rec.log_static(
                format!("/train/{}", g.id),
                &rerun::LineStrips3D::new([circle, spoke])
                    .with_labels([g.id.clone(), String::new()])
                    .with_show_labels(true),
            )?;
        }
        for m in &view.meshes {
            rec.log_static(
                format!("/train/forces/{}", m.id),
                &rerun::Arrows3D::update_fields()
                    .with_origins([[
                        m.origin_m[0] as f32,
                        m.origin_m[1] as f32,
                        m.origin_m[2] as f32,
                    ]])
                    .with_colors([rerun::Color::from_rgb(220, 60, 40)]),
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
            self.arrows[k].push([
                (m.direction[0] * len) as f32,
                (m.direction[1] * len) as f32,
                0.0,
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
