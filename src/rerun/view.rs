//! What a run's recording shows, decided once from the model: the 3D train (centres, pitch
//! circles, stage planes, rotation, force arrows along the lines of action), the spectra (which
//! signal, segment length, useful band) and the opening time window. The Rerun sink draws what
//! this hands it; it knows no physics.

use crate::analysis::spectrum::{Spectrum, Welch, Window};
use crate::model::Model;
use crate::sample::{
    AXIAL_FORCE_QUANTITY, ChannelLayout, LSC_QUANTITY, PAIR_FORCE_QUANTITY, Sample, Source,
};

/// Axial distance between the planes of successive stages in the 3D view [m], as a multiple of
/// the largest pitch radius (so a two-stage train reads as two layers at any size).
const STAGE_GAP_RADII: f64 = 0.6;
/// Gear centre displacements are drawn magnified by this factor: micrometres become visible
/// without moving a gear off its place (20 um -> 2 mm on a 40 mm pitch radius).
pub const DISPLACEMENT_AMPLIFICATION: f64 = 100.0;
/// A force arrow of Kv = 1 is this fraction of the smaller pitch radius of its mesh.
const ARROW_PER_KV_RADII: f64 = 0.5;
/// The 3D view gets a pose every this many recorded samples (at 100 steps per mesh period,
/// 10 poses per tooth passing: the rotation reads smoothly and the file stays small).
pub const POSE_EVERY: usize = 20;
/// Spectra are drawn up to this many times the highest mesh frequency.
pub const SPECTRUM_BAND_MESH_HARMONICS: f64 = 4.0;
/// Plots open on this many reference-mesh cycles at the end of the record.
pub const OPENING_CYCLES: f64 = 3.0;

/// How the recorded channels are grouped into time-series entities.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SeriesLayout {
    /// `/gears/<q>`, `/meshes/<q>`: one entity per quantity kind with a series per gear or
    /// mesh, so every plot has one unit (the default).
    #[default]
    PerQuantity,
    /// `/gears/<id>`, `/meshes/<id>`: one entity per gear or mesh, its quantities as series
    /// (fewer entities, mixed units per plot; measured for comparison in `geardyn bench`).
    PerOwner,
}

/// One time-series entity: its path, the name of each series and where each value comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesGroup {
    pub entity: String,
    pub names: Vec<String>,
    pub sources: Vec<Source>,
}

/// The recorded channels (all but `t`) grouped by `layout`, in layout order.
pub fn series_groups(layout: &ChannelLayout, how: SeriesLayout) -> Vec<SeriesGroup> {
    use crate::sample::Channel;
    let key = |c: &Channel| -> (String, String) {
        // Entity kind, quantity, the plot it is drawn in; the series' name in that plot and in
        // its owner's entity.
        let (kind, quantity, plot) = match c.source {
            Source::Gear { quantity, .. } => ("gears", quantity.name(), quantity.name()),
            Source::Mesh { quantity, .. } => ("meshes", quantity.name(), quantity.plot()),
            Source::PairForce { .. } => ("meshes", PAIR_FORCE_QUANTITY, PAIR_FORCE_QUANTITY),
            Source::Lsc { .. } => ("meshes", LSC_QUANTITY, LSC_QUANTITY),
            Source::MeshAxial { .. } => ("meshes", AXIAL_FORCE_QUANTITY, AXIAL_FORCE_QUANTITY),
            Source::BearingAxial { .. } => ("gears", AXIAL_FORCE_QUANTITY, AXIAL_FORCE_QUANTITY),
            Source::Time => ("", "", ""),
        };
        let (who, own) = match c.source {
            // One plot of every pair of every mesh: `m1 pair0 [N]`.
            Source::PairForce { slot, .. } => (
                format!("{} pair{slot}", c.owner),
                format!("pair{slot} force"),
            ),
            _ => (c.owner.clone(), quantity.to_string()),
        };
        match how {
            // A quantity drawn in another's plot says which it is: `m1 pairs [1]`.
            SeriesLayout::PerQuantity if plot != quantity => (
                format!("/{kind}/{plot}"),
                format!("{who} {quantity} [{}]", c.unit),
            ),
            SeriesLayout::PerQuantity => {
                (format!("/{kind}/{quantity}"), format!("{who} [{}]", c.unit))
            }
            SeriesLayout::PerOwner => (
                format!("/{kind}/{}", c.owner),
                format!("{own} [{}]", c.unit),
            ),
        }
    };
    let mut groups: Vec<SeriesGroup> = Vec::new();
    for c in layout
        .channels()
        .iter()
        .filter(|c| c.source != Source::Time)
    {
        let (entity, name) = key(c);
        match groups.iter_mut().find(|g| g.entity == entity) {
            Some(g) => {
                g.names.push(name);
                g.sources.push(c.source);
            }
            None => groups.push(SeriesGroup {
                entity,
                names: vec![name],
                sources: vec![c.source],
            }),
        }
    }
    groups
}

/// The fixed colour of each series of a group: its gear's or mesh's ([`crate::palette`]), so a
/// mesh wears one colour in every plot; a per-pair column a lighter shade of its mesh's.
pub fn series_colours(sources: &[Source]) -> Vec<crate::palette::Rgb> {
    let slots = |mesh: usize| {
        sources
            .iter()
            .filter(|s| matches!(s, Source::PairForce { mesh: m, .. } if *m == mesh))
            .count()
    };
    sources
        .iter()
        .enumerate()
        .map(|(i, s)| match *s {
            Source::PairForce { mesh, slot } => crate::palette::pair(mesh, slot, slots(mesh)),
            _ => s
                .owner()
                .map_or_else(|| crate::palette::series(i), crate::palette::owner),
        })
        .collect()
}

#[derive(Debug, Clone)]
pub struct GearView {
    pub id: String,
    /// Centre of the gear in the 3D view (x, y of the layout, z of its stage plane) [m].
    pub center_m: [f64; 3],
    pub pitch_radius_m: f64,
    pub teeth: u32,
    /// +1 counter-clockwise, -1 clockwise.
    pub sense: f64,
    pub speed_rad_s: f64,
    /// Spur, or the helix whose tooth traces the view draws across the face width.
    pub trace: crate::gear::helical::Trace,
    pub face_width_m: f64,
}

#[derive(Debug, Clone)]
pub struct MeshView {
    pub id: String,
    pub driver: usize,
    pub driven: usize,
    /// Unit vector of the force on the driven gear (the line of action) in the view plane.
    pub direction: [f64; 2],
    /// Where the arrow starts: the pitch point on the centre line, in the driver's plane [m].
    pub origin_m: [f64; 3],
    /// Arrow length per unit Kv [m].
    pub length_per_kv_m: f64,
    /// The nominal static force [N]: a helical mesh's axial component, over it, is the
    /// arrow's z (so the arrow leans out of the plane by beta_b, along the axial force).
    pub static_force_n: f64,
}

#[derive(Debug, Clone)]
pub struct SpectrumView {
    /// Samples per Welch segment: the common excitation period when the record holds it, so
    /// every mesh harmonic falls on a bin; else the whole record.
    pub segment_len: usize,
    pub dt_s: f64,
    /// Upper end of the useful band [Hz].
    pub max_hz: f64,
    pub window: Window,
    /// The mesh harmonics inside the band, to be told from the other lines [Hz].
    pub harmonics_hz: Vec<f64>,
}

/// Everything the recording shows that is not a recorded channel.
#[derive(Debug, Clone)]
pub struct View {
    pub gears: Vec<GearView>,
    pub meshes: Vec<MeshView>,
    pub spectrum: SpectrumView,
    /// Half-extent of the scene around its centre, for the camera [m].
    pub scene_center_m: [f64; 3],
    pub scene_radius_m: f64,
    /// Plots open on [end - opening, end] of the record [s].
    pub opening_window_s: (f64, f64),
    /// Stage mesh frequencies, for labels.
    pub stage_mesh_hz: Vec<(u32, f64)>,
}

/// Angle between the labels of coaxial gears of near one size on successive stage planes [rad].
const LABEL_STAGE_TURN_RAD: f64 = 0.9;
/// Coaxial gears whose pitch radii differ by less than this share of the larger are "of near
/// one size": their labels on one ray would touch.
const LABEL_RADIUS_SHARE: f64 = 0.3;

/// Where on its pitch circle a gear's label goes [rad from +x]: on the side away from the
/// scene's centre, where the view has room. Coaxial gears of different stages (a lay shaft's
/// two, at one centre in the top view) then have their labels on one ray at their own radii;
/// when those radii are near one size, each stage plane turns its label by
/// [`LABEL_STAGE_TURN_RAD`].
pub fn label_angle_rad(view: &View, gear: &GearView) -> f64 {
    let mut planes: Vec<f64> = view.gears.iter().map(|g| g.center_m[2]).collect();
    planes.sort_by(f64::total_cmp);
    planes.dedup();
    let plane = planes
        .iter()
        .position(|z| *z == gear.center_m[2])
        .unwrap_or(0);
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * view.scene_radius_m;
    let crowded = view.gears.iter().any(|g| {
        g.center_m[2] != gear.center_m[2]
            && near(g.center_m[0], gear.center_m[0])
            && near(g.center_m[1], gear.center_m[1])
            && (g.pitch_radius_m - gear.pitch_radius_m).abs()
                < LABEL_RADIUS_SHARE * g.pitch_radius_m.max(gear.pitch_radius_m)
    });
    let (dx, dy) = (
        gear.center_m[0] - view.scene_center_m[0],
        gear.center_m[1] - view.scene_center_m[1],
    );
    let outward = if dx.hypot(dy) > 1e-9 * view.scene_radius_m {
        dy.atan2(dx)
    } else {
        std::f64::consts::FRAC_PI_2
    };
    outward
        + if crowded {
            LABEL_STAGE_TURN_RAD * plane as f64
        } else {
            0.0
        }
}

impl View {
    pub fn new(model: &Model, every: u32) -> Self {
        let every = every.max(1) as usize;
        let gears = gear_views(model);
        let meshes = model.meshes.iter().map(|m| mesh_view(m, &gears)).collect();
        let (center, radius) = scene_bounds(&gears);
        let s = &model.settings;
        let end_s = (s.discard_cycles + s.record_cycles) as f64 * model.reference_period_s;
        let opening = OPENING_CYCLES.min(s.record_cycles as f64) * model.reference_period_s;
        Self {
            gears,
            meshes,
            spectrum: SpectrumView::new(model, every),
            scene_center_m: center,
            scene_radius_m: radius,
            opening_window_s: (end_s - opening, end_s),
            stage_mesh_hz: model.stage_mesh_hz(),
        }
    }
}

/// Every gear at its centre, in the plane of the lowest stage it meshes in.
fn gear_views(model: &Model) -> Vec<GearView> {
    let r_max = model
        .gears
        .iter()
        .map(|g| g.pitch_radius_m)
        .fold(0.0, f64::max);
    model
        .gears
        .iter()
        .enumerate()
        .map(|(g, gear)| {
            let stage = model
                .meshes
                .iter()
                .filter(|m| m.common.driver == g || m.common.driven == g)
                .map(|m| m.common.stage)
                .min()
                .unwrap_or(1);
            GearView {
                id: gear.id.clone(),
                center_m: [
                    gear.center_m[0],
                    gear.center_m[1],
                    -STAGE_GAP_RADII * r_max * (stage as f64 - 1.0),
                ],
                pitch_radius_m: gear.pitch_radius_m,
                teeth: gear.teeth,
                sense: gear.sense,
                speed_rad_s: gear.speed_rad_s,
                trace: gear.trace,
                face_width_m: gear.face_width_m,
            }
        })
        .collect()
}

/// A mesh's force arrow: at the pitch point, along the line of action.
fn mesh_view(m: &crate::model::MeshModel, gears: &[GearView]) -> MeshView {
    let c = &m.common;
    let (a, b) = (&gears[c.driver], &gears[c.driven]);
    let d = [b.center_m[0] - a.center_m[0], b.center_m[1] - a.center_m[1]];
    // The pitch point divides the centre distance in the ratio of the pitch radii.
    let f = a.pitch_radius_m / (a.pitch_radius_m + b.pitch_radius_m).max(f64::MIN_POSITIVE);
    MeshView {
        id: c.id.clone(),
        driver: c.driver,
        driven: c.driven,
        // G_s starts with (cos psi, sin psi) at the driver's x, y (MODEL.md 2).
        direction: [c.coef[0], c.coef[1]],
        origin_m: [
            a.center_m[0] + f * d[0],
            a.center_m[1] + f * d[1],
            a.center_m[2],
        ],
        length_per_kv_m: ARROW_PER_KV_RADII * a.pitch_radius_m.min(b.pitch_radius_m),
        static_force_n: c.static_force_n,
    }
}

impl SpectrumView {
    /// The Kv spectra of a run recording every `every`-th step: one segment over the common
    /// excitation period (or the whole record), up to a few mesh harmonics.
    fn new(model: &Model, every: usize) -> Self {
        let s = &model.settings;
        let dt_s = every as f64 * model.grid_step_s();
        let cycles = model
            .excitation_period_cycles
            .filter(|&c| c <= s.record_cycles)
            .unwrap_or(s.record_cycles);
        let samples = cycles.saturating_mul(model.grid.steps_per_mesh_period) / every as u64;
        let stage_mesh_hz = model.stage_mesh_hz();
        let top_mesh_hz = stage_mesh_hz.iter().map(|m| m.1).fold(0.0, f64::max);
        let max_hz = (SPECTRUM_BAND_MESH_HARMONICS * top_mesh_hz).min(0.5 / dt_s);
        Self {
            segment_len: (samples as usize).max(2),
            dt_s,
            max_hz,
            window: Window::Hann,
            harmonics_hz: stage_mesh_hz
                .iter()
                .flat_map(|&(_, f)| {
                    (1..=SPECTRUM_BAND_MESH_HARMONICS as usize).map(move |h| h as f64 * f)
                })
                .filter(|f| *f <= max_hz)
                .collect(),
        }
    }
}

/// Centre and radius of a sphere around every pitch circle.
fn scene_bounds(gears: &[GearView]) -> ([f64; 3], f64) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for g in gears {
        for k in 0..3 {
            let r = if k < 2 { g.pitch_radius_m } else { 0.0 };
            lo[k] = lo[k].min(g.center_m[k] - r);
            hi[k] = hi[k].max(g.center_m[k] + r);
        }
    }
    let center = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let radius = (0..3).map(|k| 0.5 * (hi[k] - lo[k])).fold(0.0, f64::max);
    (center, radius.max(1e-3))
}

/// Kv spectra of every mesh, accumulated while the run is written (bounded memory: one
/// segment per mesh).
pub struct SpectraAccumulator {
    welch: Vec<Welch>,
    max_hz: f64,
}

impl SpectraAccumulator {
    pub fn new(view: &View) -> Self {
        let sp = &view.spectrum;
        Self {
            welch: view
                .meshes
                .iter()
                .map(|_| Welch::new(sp.segment_len, sp.dt_s, sp.window))
                .collect(),
            max_hz: sp.max_hz,
        }
    }

    /// One with no meshes (what a finished accumulator leaves behind).
    pub fn empty() -> Self {
        Self {
            welch: Vec::new(),
            max_hz: 0.0,
        }
    }

    pub fn push(&mut self, s: &Sample) {
        for (w, m) in self.welch.iter_mut().zip(s.meshes) {
            w.push(m.kv);
        }
    }

    /// The spectra up to the band limit, without the 0 Hz bin (the mean Kv, about 1, would
    /// flatten every line of interest).
    pub fn finish(self) -> Vec<Spectrum> {
        self.welch
            .iter()
            .map(|w| w.finish().band(self.max_hz))
            .collect()
    }
}
