//! The run as a Rerun recording (.rrd) on a `sim_time` timeline: every trajectory channel as a
//! scalar series (`/gears/<id>/<q>`, `/meshes/<id>/<q>`) sent column-wise in chunks (memory
//! flat in run length), the scenario as a text document, a 3D view of the train, Kv spectra of
//! every mesh, and a default layout (blueprint). Settings per shared/design/FORMATS.md.

use super::Sink;
use super::atomic::AtomicPath;
use crate::analysis::spectrum::{Welch, Window};
use crate::model::Model;
use crate::sample::{self, Sample};
use anyhow::Context;
use rerun::blueprint::{
    BarChartView, Blueprint, BlueprintActivation, Horizontal, Spatial3DView, Tabs,
    TextDocumentView, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, TimeColumn};
use std::path::Path;

/// Rows per `send_columns` chunk.
const CHUNK_ROWS: usize = 4096;
/// Gear centre displacements are drawn magnified by this factor in the 3D view.
pub const DISPLACEMENT_AMPLIFICATION: f64 = 1000.0;
/// The 3D view gets every N-th recorded step: at 100 steps per mesh period that is still
/// about 270 poses per revolution of the input gear, and it keeps the file small.
const TRANSFORM_EVERY: usize = 10;
/// Axial distance between the stage planes in the 3D view [m].
const STAGE_PLANE_M: f64 = 0.06;
pub const TIMELINE: &str = "sim_time";

pub struct RerunSink {
    path: AtomicPath,
    rec: RecordingStream,
    /// Entity path of every channel but `t`.
    entities: Vec<String>,
    times: Vec<f64>,
    columns: Vec<Vec<f64>>,
    gears: Vec<GearView>,
    rows: usize,
    transform_times: Vec<f64>,
    translations: Vec<Vec<[f32; 3]>>,
    rotations: Vec<Vec<rerun::RotationAxisAngle>>,
    spectra: Vec<(String, Welch)>,
}

struct GearView {
    id: String,
    center: [f64; 2],
    plane_z: f64,
    sense: f64,
    speed_rad_s: f64,
}

/// Entity path of a trajectory channel: `g1_theta` -> `/gears/g1/theta`.
pub fn entity_path(model: &Model, channel: &str) -> String {
    let (owner, quantity) = channel
        .split_once('_')
        .expect("channels are <owner>_<quantity>");
    let kind = if model.gears.iter().any(|g| g.id == owner) {
        "gears"
    } else {
        "meshes"
    };
    format!("/{kind}/{owner}/{quantity}")
}

impl RerunSink {
    /// `recording_id` names the recording in the viewer and in catalog queries.
    pub fn create(
        path: &Path,
        model: &Model,
        recording_id: &str,
        every: u32,
    ) -> anyhow::Result<Self> {
        let target = AtomicPath::reserve(path);
        let rec = rerun::RecordingStreamBuilder::new("geardyn")
            .recording_id(recording_id)
            .save(target.tmp())
            .with_context(|| format!("cannot create {}", path.display()))?;
        let channels = sample::channels(model);
        let entities: Vec<String> = channels[1..]
            .iter()
            .map(|c| entity_path(model, &c.name))
            .collect();
        for (c, e) in channels[1..].iter().zip(&entities) {
            rec.log_static(
                e.as_str(),
                &rerun::SeriesLines::new().with_names([format!("{} [{}]", c.name, c.unit)]),
            )?;
        }
        rec.log_static(
            "/scenario",
            &rerun::TextDocument::new(format!("```toml\n{}\n```", model.resolved_toml))
                .with_media_type(rerun::MediaType::markdown()),
        )?;
        let gears = train_geometry(&rec, model)?;
        send_blueprint(&rec, model)?;

        // Samples arrive every `every` grid steps. One segment = the common period of all
        // excitations when the window allows (54 cycles of the reference mesh in the Dong
        // train), so the mesh lines of both stages fall on bins.
        let every = every.max(1) as usize;
        let dt =
            every as f64 * model.reference_period_s / model.settings.steps_per_mesh_period as f64;
        let per_cycle = model.settings.steps_per_mesh_period as usize;
        let cycles = (model.settings.record_cycles as usize).clamp(1, 54);
        let spectra = model
            .meshes
            .iter()
            .map(|m| {
                (
                    m.id.clone(),
                    Welch::new((per_cycle * cycles / every).max(2), dt, Window::Hann),
                )
            })
            .collect();
        let n = entities.len();
        Ok(Self {
            path: target,
            rec,
            entities,
            times: Vec::with_capacity(CHUNK_ROWS),
            columns: vec![Vec::with_capacity(CHUNK_ROWS); n],
            rows: 0,
            transform_times: Vec::with_capacity(CHUNK_ROWS),
            translations: vec![Vec::with_capacity(CHUNK_ROWS); gears.len()],
            rotations: vec![Vec::with_capacity(CHUNK_ROWS); gears.len()],
            gears,
            spectra,
        })
    }

    fn flush_chunk(&mut self) -> anyhow::Result<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = || TimeColumn::new_duration_secs(TIMELINE, self.times.iter().copied());
        for (e, col) in self.entities.iter().zip(self.columns.iter_mut()) {
            self.rec.send_columns(
                e.as_str(),
                [time()],
                rerun::Scalars::new(col.drain(..)).columns_of_unit_batches()?,
            )?;
        }
        for (g, (tr, rot)) in self
            .gears
            .iter()
            .zip(self.translations.iter_mut().zip(self.rotations.iter_mut()))
        {
            if tr.is_empty() {
                continue;
            }
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(tr.drain(..))
                .with_many_rotation_axis_angle(rot.drain(..))
                .columns_of_unit_batches()?;
            let times =
                TimeColumn::new_duration_secs(TIMELINE, self.transform_times.iter().copied());
            self.rec
                .send_columns(format!("/train/{}", g.id), [times], cols)?;
        }
        self.times.clear();
        self.transform_times.clear();
        Ok(())
    }
}

impl Sink for RerunSink {
    fn write(&mut self, s: &Sample) -> anyhow::Result<()> {
        self.times.push(s.t_s);
        for (i, col) in self.columns.iter_mut().enumerate() {
            col.push(s.value(i + 1));
        }
        let pose = self.rows.is_multiple_of(TRANSFORM_EVERY);
        self.rows += 1;
        if pose {
            self.transform_times.push(s.t_s);
        }
        for (g, view) in self.gears.iter().enumerate().filter(|_| pose) {
            let (x, y, theta) = (s.q[4 * g], s.q[4 * g + 1], s.q[4 * g + 3]);
            self.translations[g].push([
                (view.center[0] + DISPLACEMENT_AMPLIFICATION * x) as f32,
                (view.center[1] + DISPLACEMENT_AMPLIFICATION * y) as f32,
                view.plane_z as f32,
            ]);
            // Nominal rotation plus vibration, in the global frame (positive counter-clockwise).
            let angle = view.sense * (view.speed_rad_s * s.t_s + theta);
            self.rotations[g].push(rerun::RotationAxisAngle::new(
                [0.0, 0.0, 1.0],
                rerun::Angle::from_radians(angle as f32),
            ));
        }
        for ((_, w), m) in self.spectra.iter_mut().zip(s.meshes) {
            w.push(m.kv);
        }
        if self.times.len() == CHUNK_ROWS {
            self.flush_chunk()?;
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> anyhow::Result<()> {
        self.flush_chunk()?;
        for (id, w) in &self.spectra {
            if w.segment_len() == 0 {
                continue;
            }
            let s = w.finish();
            // Bin 0 is the mean Kv (about 1): left out so the dynamic lines are readable.
            let chart = rerun::BarChart::new(s.amplitude[1..].to_vec())
                .with_abscissa(s.frequency_hz[1..].to_vec());
            self.rec.log_static(format!("/spectra/{id}/kv"), &chart)?;
        }
        self.rec.flush_blocking()?;
        let Self { path, rec, .. } = *self;
        // The file is complete only once the stream is dropped.
        drop(rec);
        path.commit()?;
        Ok(())
    }
}

/// Static geometry of the 3D view: each gear's pitch circle and a tooth marker, in the gear's
/// own frame (the per-step Transform3D moves and turns it).
fn train_geometry(rec: &RecordingStream, model: &Model) -> anyhow::Result<Vec<GearView>> {
    rec.log_static("/train", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let mut views = Vec::new();
    for (g, gear) in model.gears.iter().enumerate() {
        let r = gear.pitch_radius_m as f32;
        let circle: Vec<[f32; 3]> = (0..=72)
            .map(|i| {
                let a = std::f32::consts::TAU * i as f32 / 72.0;
                [r * a.cos(), r * a.sin(), 0.0]
            })
            .collect();
        let marker = vec![[0.0, 0.0, 0.0], [1.15 * r, 0.0, 0.0]];
        rec.log_static(
            format!("/train/{}", gear.id),
            &rerun::LineStrips3D::new([circle, marker])
                .with_labels([gear.id.clone(), format!("{} tooth", gear.id)]),
        )?;
        let stage = model
            .meshes
            .iter()
            .filter(|m| m.driver == g || m.driven == g)
            .map(|m| m.stage)
            .min()
            .unwrap_or(1);
        views.push(GearView {
            id: gear.id.clone(),
            center: gear.center_m,
            plane_z: -STAGE_PLANE_M * (stage as f64 - 1.0),
            sense: gear.sense,
            speed_rad_s: gear.speed_rad_s,
        });
    }
    Ok(views)
}

/// Default layout: Kv and forces on the left; the train, spectra and scenario on the right.
fn send_blueprint(rec: &RecordingStream, model: &Model) -> anyhow::Result<()> {
    let per_mesh = |q: &str| {
        model
            .meshes
            .iter()
            .map(|m| format!("+ /meshes/{}/{q}", m.id))
            .collect::<Vec<_>>()
    };
    let spectra: Vec<rerun::blueprint::ContainerLike> = model
        .meshes
        .iter()
        .map(|m| {
            BarChartView::new(format!("Kv spectrum {}", m.id))
                .with_origin(format!("/spectra/{}", m.id))
                .into()
        })
        .collect();
    let left = Vertical::new([
        TimeSeriesView::new("Kv")
            .with_origin("/meshes")
            .with_contents(per_mesh("kv"))
            .into(),
        TimeSeriesView::new("Mesh forces [N]")
            .with_origin("/meshes")
            .with_contents(per_mesh("force"))
            .into(),
    ]);
    let right = Vertical::new([
        Spatial3DView::new(format!(
            "Train (displacements x{DISPLACEMENT_AMPLIFICATION})"
        ))
        .with_origin("/train")
        .into(),
        Tabs::new(spectra).into(),
        TextDocumentView::new("Scenario")
            .with_origin("/scenario")
            .into(),
    ]);
    Blueprint::new(Horizontal::new([left.into(), right.into()]))
        .send(rec, BlueprintActivation::default())?;
    Ok(())
}
