//! Default layouts (blueprints) written with the blueprint archetypes directly: the SDK's
//! builder API cannot yet set view properties, and a run's plots must open on its last cycles
//! (`TimeAxis` view range) and its 3D view framed on the train (`EyeControls3D`).
//!
//! Ids are derived from the recording id, so the same run always writes the same blueprint.

use super::view::View;
use crate::sample::{
    AXIAL_FORCE_QUANTITY, ChannelLayout, LSC_QUANTITY, PAIR_FORCE_QUANTITY, Source,
};
use rerun::external::re_log_types::BlueprintActivationCommand;
use rerun::external::re_sdk_types::blueprint::archetypes as bp;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::external::re_sdk_types::datatypes as dt;
use rerun::{AsComponents, RecordingStream, RecordingStreamResult};

/// A node of the layout tree.
pub enum Node {
    Container {
        kind: bpc::ContainerKind,
        name: Option<String>,
        children: Vec<Node>,
        shares: Option<Vec<f32>>,
    },
    View {
        class: &'static str,
        name: String,
        origin: String,
        contents: Vec<String>,
        /// Properties by archetype name (`TimeAxis`, `EyeControls3D`, ...).
        properties: Vec<(&'static str, Box<dyn AsComponents>)>,
    },
}

impl Node {
    pub fn horizontal(children: Vec<Node>, shares: Option<Vec<f32>>) -> Self {
        Node::Container {
            kind: bpc::ContainerKind::Horizontal,
            name: None,
            children,
            shares,
        }
    }

    pub fn vertical(children: Vec<Node>, shares: Option<Vec<f32>>) -> Self {
        Node::Container {
            kind: bpc::ContainerKind::Vertical,
            name: None,
            children,
            shares,
        }
    }

    pub fn tabs(name: &str, children: Vec<Node>) -> Self {
        Node::Container {
            kind: bpc::ContainerKind::Tabs,
            name: Some(name.into()),
            children,
            shares: None,
        }
    }

    pub fn view(class: &'static str, name: impl Into<String>, origin: impl Into<String>) -> Self {
        let origin = origin.into();
        Node::View {
            class,
            name: name.into(),
            contents: vec![format!("{origin}/**"), origin.clone()],
            origin,
            properties: Vec::new(),
        }
    }

    pub fn with_property(mut self, name: &'static str, p: impl AsComponents + 'static) -> Self {
        if let Node::View { properties, .. } = &mut self {
            properties.push((name, Box::new(p)));
        }
        self
    }
}

/// Deterministic ids: SHA-256 of the seed and a counter.
struct Ids {
    seed: String,
    next: u32,
}

impl Ids {
    fn next(&mut self) -> dt::Uuid {
        use sha2::Digest;
        self.next += 1;
        let h = sha2::Sha256::digest(format!("{}/{}", self.seed, self.next).as_bytes());
        let mut bytes = [0u8; 16];
        bytes.copy_from_slice(&h[..16]);
        // RFC 4122 version 4 / variant bits, so every reader takes it for a UUID.
        bytes[6] = (bytes[6] & 0x0f) | 0x40;
        bytes[8] = (bytes[8] & 0x3f) | 0x80;
        dt::Uuid { bytes }
    }
}

/// Log `node` and its children; returns its blueprint path.
fn log_node(
    rec: &RecordingStream,
    ids: &mut Ids,
    node: &Node,
) -> RecordingStreamResult<(String, dt::Uuid)> {
    let id = ids.next();
    match node {
        Node::View {
            class,
            name,
            origin,
            contents,
            properties,
        } => {
            let path = format!("view/{id}");
            rec.log(
                format!("{path}/ViewContents"),
                &bp::ViewContents::new(
                    contents
                        .iter()
                        .map(|q| bpc::QueryExpression(q.clone().into())),
                ),
            )?;
            for (prop, value) in properties {
                rec.log(format!("{path}/{prop}"), value.as_ref())?;
            }
            rec.log(
                path.clone(),
                &bp::ViewBlueprint::new(bpc::ViewClass((*class).into()))
                    .with_display_name(rerun::components::Name(name.clone().into()))
                    .with_space_origin(origin.clone()),
            )?;
            Ok((path, id))
        }
        Node::Container {
            kind,
            name,
            children,
            shares,
        } => {
            let mut paths = Vec::new();
            for c in children {
                paths.push(log_node(rec, ids, c)?.0);
            }
            let mut arch = bp::ContainerBlueprint::new(*kind).with_contents(
                paths
                    .iter()
                    .map(|p| bpc::IncludedContent(dt::EntityPath::from(p.as_str()))),
            );
            if let Some(n) = name {
                arch = arch.with_display_name(rerun::components::Name(n.clone().into()));
            }
            if let Some(s) = shares {
                let f = |v: f32| dt::Float32(v);
                arch = match kind {
                    bpc::ContainerKind::Horizontal => {
                        arch.with_col_shares(s.iter().map(|&v| bpc::ColumnShare(f(v))))
                    }
                    _ => arch.with_row_shares(s.iter().map(|&v| bpc::RowShare(f(v)))),
                };
            }
            let path = format!("container/{id}");
            rec.log(path.clone(), &arch)?;
            Ok((path, id))
        }
    }
}

/// Send `root` as the default (and active) blueprint of `rec`.
/// Send the layout `root` as the default blueprint of `rec`. Ids derive from the recording id,
/// so the same recording always gets the same blueprint.
pub fn send(rec: &RecordingStream, root: Node) -> RecordingStreamResult<()> {
    let seed = rec
        .store_info()
        .map(|i| i.store_id.recording_id().to_string())
        .unwrap_or_default();
    let (bp_rec, storage) = rerun::RecordingStreamBuilder::new(super::stream::APPLICATION_ID)
        .recording_id(format!("{seed}_blueprint"))
        .blueprint()
        .memory()?;
    // Required for the viewer to identify blueprint data.
    bp_rec.set_time_sequence("blueprint", 0);
    let mut ids = Ids { seed, next: 0 };
    // The root of a layout is a container.
    let root = match root {
        v @ Node::View { .. } => Node::tabs("", vec![v]),
        c => c,
    };
    let (_, root_id) = log_node(&bp_rec, &mut ids, &root)?;
    bp_rec.log(
        "viewport",
        &bp::ViewportBlueprint::new()
            .with_root_container(bpc::RootContainer(root_id))
            .with_auto_layout(bpc::AutoLayout(dt::Bool(false)))
            .with_auto_views(bpc::AutoViews(dt::Bool(false))),
    )?;
    bp_rec.flush_blocking().ok();
    let msgs = storage.take();
    let Some(blueprint_id) = msgs.first().map(|m| m.store_id().clone()) else {
        return Ok(());
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}

/// A time axis opening on [from, to] seconds of `sim_time`.
pub fn time_axis(from_s: f64, to_s: f64) -> bp::TimeAxis {
    let ns = |t: f64| dt::TimeInt((t * 1e9).round() as i64);
    bp::TimeAxis::new()
        .with_link(bpc::LinkAxis::Independent)
        .with_view_range(bpc::TimeRange(dt::TimeRange {
            start: dt::TimeRangeBoundary::Absolute(ns(from_s)),
            end: dt::TimeRangeBoundary::Absolute(ns(to_s)),
        }))
}

/// A camera that frames a sphere of `radius` around `center`, looking at the gear planes from
/// the front, above and a little to the side, so stacked stage planes separate.
pub fn eye_on(center: [f64; 3], radius: f64) -> bp::EyeControls3D {
    let c = center.map(|v| v as f32);
    let r = radius as f32;
    bp::EyeControls3D::new()
        .with_kind(bpc::Eye3DKind::Orbital)
        .with_position(rerun::components::Position3D::new(
            c[0],
            c[1] - 1.6 * r,
            c[2] + 2.2 * r,
        ))
        .with_look_target(rerun::components::Position3D::new(c[0], c[1], c[2]))
        .with_eye_up(rerun::components::Vector3D::from([0.0, 0.0, 1.0]))
}

/// The run view's plots of channels only some trains record: per-pair forces, load sharing,
/// axial support forces.
fn optional_plots(layout: &ChannelLayout, (from, to): (f64, f64)) -> Vec<Node> {
    let series = |name: &str, origin: &str| {
        Node::view("TimeSeries", name, origin).with_property("TimeAxis", time_axis(from, to))
    };
    let mut plots = Vec::new();
    // Recorded only on request (contact.pair_forces): then the load sharing under the total.
    let pair_forces = layout
        .channels()
        .iter()
        .any(|c| matches!(c.source, Source::PairForce { .. }));
    if pair_forces {
        plots.push(series(
            "Tooth pair forces [N]",
            &format!("/meshes/{PAIR_FORCE_QUANTITY}"),
        ));
    }
    // A train with parallel branches: how they share the load, instant by instant.
    if layout
        .channels()
        .iter()
        .any(|c| matches!(c.source, Source::Lsc { .. }))
    {
        // Over the whole record: one value per window, so the last cycles would show one.
        plots.push(Node::view(
            "TimeSeries",
            "Load sharing: LSC over each mesh period (1 = equal share)",
            format!("/meshes/{LSC_QUANTITY}"),
        ));
    }
    // A train with helical meshes: the thrust bearings' loads, and the meshes' components.
    if layout
        .channels()
        .iter()
        .any(|c| matches!(c.source, Source::BearingAxial { .. }))
    {
        plots.push(series(
            "Axial support forces [N] (helical meshes)",
            &format!("/gears/{AXIAL_FORCE_QUANTITY}"),
        ));
    }
    plots
}

/// What a run shows when opened: Kv and forces on the left (last cycles), the train, the
/// spectra and the scenario on the right.
pub fn send_run_blueprint(
    rec: &RecordingStream,
    layout: &ChannelLayout,
    view: &View,
) -> RecordingStreamResult<()> {
    let (from, to) = view.opening_window_s;
    let series = |name: &str, origin: &str| {
        Node::view("TimeSeries", name, origin).with_property("TimeAxis", time_axis(from, to))
    };
    let spectra: Vec<Node> = view
        .meshes
        .iter()
        .map(|m| {
            Node::view(
                "BarChart",
                format!("Kv spectrum {} [Hz]", m.id),
                format!("/spectra/{}", m.id),
            )
        })
        .collect();
    let mut plots = vec![
        series(
            "Kv (last 3 mesh cycles; double-click for all)",
            "/meshes/kv",
        ),
        series("Mesh force [N]", "/meshes/force"),
    ];
    plots.extend(optional_plots(layout, view.opening_window_s));
    plots.push(Node::view(
        "2D",
        "Phase portraits: deflection against rate, section points every T_e",
        super::phase::PHASE_ENTITY,
    ));
    let left = Node::vertical(plots, None);
    let right = Node::vertical(
        vec![
            Node::view(
                "3D",
                "Train (centre displacements x100, force arrows ~ Kv)",
                "/train",
            )
            .with_property(
                "EyeControls3D",
                eye_on(view.scene_center_m, view.scene_radius_m),
            ),
            Node::tabs("Spectra", spectra),
            Node::view("TextDocument", "Scenario", "/scenario"),
        ],
        Some(vec![1.2, 1.0, 0.6]),
    );
    send(
        rec,
        Node::horizontal(vec![left, right], Some(vec![1.3, 1.0])),
    )
}
