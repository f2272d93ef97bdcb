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
use crate::sample::{GearQuantity, MeshQuantity, Sample};
use crate::view::{DISPLACEMENT_AMPLIFICATION, POSE_EVERY, View};
use arrow::array::{ArrayRef, BooleanArray, Float64Array, Int64Array, StringArray};
use indexmap::IndexMap;
use rerun::{RecordingStream, TimeColumn};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

mod blueprint;

/// Rows per `send_columns` chunk.
const CHUNK_ROWS: usize = 4096;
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

/// Open a recording stream that saves to `tmp` (and streams live, if asked).
pub fn open_stream(
    tmp: &Path,
    dest: &Path,
    recording_id: &str,
    live: Option<&Live>,
) -> Result<RecordingStream, OutputError> {
    let builder = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_id(recording_id)
        .send_properties(false);
    let file = rerun::sink::FileSink::new(tmp)
        .map_err(|e| OutputError::new(dest, format!("cannot create: {e}")))?;
    let url = match live {
        None => None,
        Some(Live::Connect(url)) => Some((url.clone().unwrap_or_else(default_url), "--connect")),
        Some(Live::Spawn) => {
            rerun::spawn(&rerun::SpawnOptions::default())
                .map_err(|e| OutputError::new(dest, format!("--spawn: {e}")))?;
            Some((default_url(), "--spawn"))
        }
    };
    let rec = match url {
        None => builder.set_sinks((file,)),
        Some((url, flag)) => {
            let parsed = url
                .parse()
                .map_err(|e| OutputError::new(dest, format!("{flag} {url}: {e}")))?;
            builder.set_sinks((file, rerun::sink::GrpcSink::new(parsed)))
        }
    };
    rec.map_err(|e| OutputError::new(dest, format!("rerun: {e}")))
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

/// Entity of a quantity kind: `/gears/theta`, `/meshes/kv`.
pub fn gear_entity(q: GearQuantity) -> String {
    format!("/gears/{}", q.name())
}

pub fn mesh_entity(q: MeshQuantity) -> String {
    format!("/meshes/{}", q.name())
}

pub struct RerunSink {
    path: AtomicPath,
    rec: RecordingStream,
    n_gears: usize,
    n_meshes: usize,
    times: Vec<f64>,
    /// Row-major values per quantity kind: gear quantities then mesh quantities.
    gear_values: Vec<Vec<f64>>,
    mesh_values: Vec<Vec<f64>>,
    train: Train,
    rows: usize,
}

impl RerunSink {
    pub fn create(
        path: &Path,
        ctx: &SinkContext,
        info: &RecordingInfo,
        live: Option<&Live>,
    ) -> Result<Self, OutputError> {
        let target = AtomicPath::reserve(path);
        let rec = open_stream(target.tmp(), path, &info.recording_id, live)?;
        let err = rerun_err(path);
        let model = ctx.model;
        send_properties(&rec, ctx, info).map_err(&err)?;
        for q in GearQuantity::ALL {
            let names: Vec<String> = model
                .gears
                .iter()
                .map(|g| format!("{} [{}]", g.id, q.unit()))
                .collect();
            rec.log_static(gear_entity(q), &rerun::SeriesLines::new().with_names(names))
                .map_err(&err)?;
        }
        for q in MeshQuantity::ALL {
            let names: Vec<String> = model
                .meshes
                .iter()
                .map(|m| format!("{} [{}]", m.id, q.unit()))
                .collect();
            rec.log_static(mesh_entity(q), &rerun::SeriesLines::new().with_names(names))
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
            n_gears: model.gears.len(),
            n_meshes: model.meshes.len(),
            times: Vec::with_capacity(CHUNK_ROWS),
            gear_values: vec![
                Vec::with_capacity(CHUNK_ROWS * model.gears.len());
                GearQuantity::ALL.len()
            ],
            mesh_values: vec![
                Vec::with_capacity(CHUNK_ROWS * model.meshes.len());
                MeshQuantity::ALL.len()
            ],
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
        let (rec, ng, nm) = (&self.rec, self.n_gears, self.n_meshes);
        let send =
            |entity: String, values: &mut Vec<f64>, width: usize| -> Result<(), OutputError> {
                let columns = rerun::Scalars::new(values.drain(..))
                    .columns(std::iter::repeat_n(width, rows))
                    .map_err(|e| OutputError::new(self.path.dest(), format!("rerun: {e}")))?;
                rec.send_columns(entity, [time()], columns).map_err(&err)
            };
        for (q, values) in GearQuantity::ALL.iter().zip(self.gear_values.iter_mut()) {
            send(gear_entity(*q), values, ng)?;
        }
        for (q, values) in MeshQuantity::ALL.iter().zip(self.mesh_values.iter_mut()) {
            send(mesh_entity(*q), values, nm)?;
        }
        self.train.flush(rec).map_err(&err)?;
        self.times.clear();
        Ok(())
    }
}

impl Sink for RerunSink {
    fn write(&mut self, s: &Sample) -> Result<(), OutputError> {
        self.times.push(s.t_s);
        for (q, values) in GearQuantity::ALL.iter().zip(self.gear_values.iter_mut()) {
            values.extend((0..self.n_gears).map(|g| s.gear(g, *q)));
        }
        for (q, values) in MeshQuantity::ALL.iter().zip(self.mesh_values.iter_mut()) {
            values.extend(s.meshes.iter().map(|m| q.of(m)));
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
                let chart =
                    rerun::BarChart::new(s.amplitude.clone()).with_abscissa(s.frequency_hz.clone());
                self.rec
                    .log_static(format!("/spectra/{m}/kv"), &chart)
                    .map_err(&err)?;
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
                    .with_labels([m.id.clone()]),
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
