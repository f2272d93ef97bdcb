//! The trajectory as MCAP for Foxglove: protobuf messages (schemas/geardyn.proto) whose schema
//! data is a FileDescriptorSet, one topic per gear and per mesh, log and publish time =
//! simulation time in ns, zstd chunks with message and chunk indexes (readers can seek), the
//! scenario's key values as a metadata record and the scenario TOML as an attachment.

use super::atomic::AtomicFile;
use super::{RunEnd, Sink, SinkContext};
use crate::archive::names::{MCAP_METADATA_RECORD, MCAP_SCENARIO_ATTACHMENT, META_SCENARIO_TOML};
use crate::error::OutputError;
use crate::model::{Dof, Model};
use crate::sample::{GearQuantity, MeshQuantity, Sample};
use prost::Message;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Generated from schemas/geardyn.proto by build.rs.
pub mod proto {
    include!(concat!(env!("OUT_DIR"), "/geardyn.rs"));
}

/// FileDescriptorSet of schemas/geardyn.proto.
pub const DESCRIPTOR_SET: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/geardyn_fds.bin"));

pub struct McapSink {
    guard: AtomicFile,
    writer: mcap::Writer<BufWriter<File>>,
    gear_channels: Vec<u16>,
    mesh_channels: Vec<u16>,
    sequence: u32,
    buf: Vec<u8>,
}

/// Simulation time in integer nanoseconds (MCAP's clock).
pub fn time_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> OutputError + '_ {
    move |e| OutputError::chain(path, "cannot write MCAP", &e)
}

impl McapSink {
    pub fn create(path: &Path, ctx: &SinkContext) -> Result<Self, OutputError> {
        let model = ctx.model;
        let err = mcap_err(path);
        let (guard, file) = AtomicFile::create(path)?;
        // Zstd at level 1: the same size as the default level 3 (2.0x Parquet) for about 30 %
        // less write time (measured with `geardyn bench --formats`); LZ4 is 3x cheaper still but
        // 10 % larger. Message indexes stay on: Python readers need them.
        let opts = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .chunk_size(Some(4 << 20))
            .profile("")
            .library(format!("geardyn {}", crate::VERSION));
        let mut writer = opts.create(BufWriter::new(file)).map_err(&err)?;
        let gear_schema = writer
            .add_schema("geardyn.GearState", "protobuf", DESCRIPTOR_SET)
            .map_err(&err)?;
        let mesh_schema = writer
            .add_schema("geardyn.MeshState", "protobuf", DESCRIPTOR_SET)
            .map_err(&err)?;
        let mut gear_channels = Vec::new();
        for g in &model.gears {
            let meta = BTreeMap::from([
                ("gear".to_string(), g.id.clone()),
                ("units".into(), "SI".into()),
            ]);
            gear_channels.push(
                writer
                    .add_channel(gear_schema, &format!("/gears/{}", g.id), "protobuf", &meta)
                    .map_err(&err)?,
            );
        }
        let mut mesh_channels = Vec::new();
        for m in &model.meshes {
            let meta = BTreeMap::from([
                ("mesh".to_string(), m.id.clone()),
                ("static_force_N".into(), m.static_force_n.to_string()),
                ("stage".into(), m.stage.to_string()),
            ]);
            mesh_channels.push(
                writer
                    .add_channel(mesh_schema, &format!("/meshes/{}", m.id), "protobuf", &meta)
                    .map_err(&err)?,
            );
        }
        writer
            .write_metadata(&mcap::records::Metadata {
                name: MCAP_METADATA_RECORD.into(),
                metadata: key_values(model, &ctx.metadata),
            })
            .map_err(&err)?;
        writer
            .attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: MCAP_SCENARIO_ATTACHMENT.into(),
                media_type: "application/toml".into(),
                data: std::borrow::Cow::Borrowed(ctx.provenance.resolved_toml.as_bytes()),
            })
            .map_err(&err)?;
        Ok(Self {
            guard,
            writer,
            gear_channels,
            mesh_channels,
            sequence: 0,
            buf: Vec::with_capacity(128),
        })
    }

    fn put(&mut self, channel_id: u16, time: u64, msg: &impl Message) -> Result<(), OutputError> {
        self.buf.clear();
        msg.encode(&mut self.buf)
            .map_err(|e| OutputError::new(self.guard.dest(), e))?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(mcap_err(self.guard.dest()))?;
        Ok(())
    }
}

/// The scenario's key values: operating point, solver settings and per-mesh modification.
fn key_values(model: &Model, metadata: &[(String, String)]) -> BTreeMap<String, String> {
    let mut kv: BTreeMap<String, String> = metadata
        .iter()
        .filter(|(k, _)| k != META_SCENARIO_TOML)
        .cloned()
        .collect();
    let s = &model.settings;
    kv.insert("input_torque_Nm".into(), model.input_torque_nm.to_string());
    kv.insert("input_speed_rpm".into(), model.input_speed_rpm.to_string());
    kv.insert(
        "output_torque_Nm".into(),
        model.output_torque_nm.to_string(),
    );
    kv.insert(
        "integrator".into(),
        format!("{:?}", s.integrator).to_lowercase(),
    );
    kv.insert(
        "steps_per_mesh_period".into(),
        s.steps_per_mesh_period.to_string(),
    );
    kv.insert("discard_cycles".into(), s.discard_cycles.to_string());
    kv.insert("record_cycles".into(), s.record_cycles.to_string());
    for m in &model.meshes {
        kv.insert(format!("{}.rho_um", m.id), (m.rho_m * 1e6).to_string());
        kv.insert(format!("{}.xi", m.id), m.xi.to_string());
    }
    kv
}

impl Sink for McapSink {
    fn write(&mut self, s: &Sample) -> Result<(), OutputError> {
        let time = time_ns(s.t_s);
        for g in 0..self.gear_channels.len() {
            let q = |d| s.gear(g, GearQuantity::Displacement(d));
            let v = |d| s.gear(g, GearQuantity::Velocity(d));
            // Every field of the message from the typed layout (a new proto field does not
            // compile until it is set here; tests/schemas.rs checks the proto against the layout).
            let msg = proto::GearState {
                t: s.t_s,
                x: q(Dof::X),
                y: q(Dof::Y),
                z: q(Dof::Z),
                theta: q(Dof::Theta),
                vx: v(Dof::X),
                vy: v(Dof::Y),
                vz: v(Dof::Z),
                omega: v(Dof::Theta),
            };
            self.put(self.gear_channels[g], time, &msg)?;
        }
        for (m, st) in s.meshes.iter().enumerate() {
            let msg = proto::MeshState {
                t: s.t_s,
                lambda: MeshQuantity::Lambda.of(st),
                k: MeshQuantity::K.of(st),
                g: MeshQuantity::G.of(st),
                force: MeshQuantity::Force.of(st),
                kv: MeshQuantity::Kv.of(st),
                contact: st.contact as i32,
            };
            self.put(self.mesh_channels[m], time, &msg)?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>, _: &RunEnd) -> Result<(), OutputError> {
        let Self {
            guard, mut writer, ..
        } = *self;
        let dest = guard.dest().to_path_buf();
        let err = mcap_err(&dest);
        // finish() writes the summary section and indexes; dropping would swallow its errors.
        writer.finish().map_err(&err)?;
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| OutputError::new(&dest, e.into_error()))?;
        guard.commit(file)
    }
}
