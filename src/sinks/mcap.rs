//! The trajectory as MCAP for Foxglove: protobuf messages (schemas/geardyn.proto) whose schema
//! data is a FileDescriptorSet, one topic per gear and per mesh, log and publish time =
//! simulation time in ns, zstd chunks with message and chunk indexes (readers can seek), the
//! scenario's key values as a metadata record and the scenario TOML as an attachment.

use super::Sink;
use super::atomic::AtomicFile;
use crate::model::Model;
use crate::sample::Sample;
use anyhow::Context;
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

impl McapSink {
    pub fn create(
        path: &Path,
        model: &Model,
        metadata: &[(String, String)],
    ) -> anyhow::Result<Self> {
        let (guard, file) = AtomicFile::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        // Zstd at level 1: the same size as the default level 3 (2.0x Parquet) for about 30 %
        // less write time (measured with `geardyn bench --formats`); LZ4 is 3x cheaper still but
        // 10 % larger. Message indexes stay on: Python readers need them.
        let opts = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .chunk_size(Some(4 << 20))
            .profile("")
            .library(format!("geardyn {}", crate::VERSION));
        let mut writer = opts.create(BufWriter::new(file))?;
        let gear_schema = writer.add_schema("geardyn.GearState", "protobuf", DESCRIPTOR_SET)?;
        let mesh_schema = writer.add_schema("geardyn.MeshState", "protobuf", DESCRIPTOR_SET)?;
        let mut gear_channels = Vec::new();
        for g in &model.gears {
            let meta = BTreeMap::from([
                ("gear".to_string(), g.id.clone()),
                ("units".into(), "SI".into()),
            ]);
            gear_channels.push(writer.add_channel(
                gear_schema,
                &format!("/gears/{}", g.id),
                "protobuf",
                &meta,
            )?);
        }
        let mut mesh_channels = Vec::new();
        for m in &model.meshes {
            let meta = BTreeMap::from([
                ("mesh".to_string(), m.id.clone()),
                ("static_force_N".into(), m.static_force_n.to_string()),
                ("stage".into(), m.stage.to_string()),
            ]);
            mesh_channels.push(writer.add_channel(
                mesh_schema,
                &format!("/meshes/{}", m.id),
                "protobuf",
                &meta,
            )?);
        }
        writer.write_metadata(&mcap::records::Metadata {
            name: "geardyn.scenario".into(),
            metadata: key_values(model, metadata),
        })?;
        writer.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: std::borrow::Cow::Borrowed(model.resolved_toml.as_bytes()),
        })?;
        Ok(Self {
            guard,
            writer,
            gear_channels,
            mesh_channels,
            sequence: 0,
            buf: Vec::with_capacity(128),
        })
    }

    fn put(&mut self, channel_id: u16, time: u64, msg: &impl Message) -> anyhow::Result<()> {
        self.buf.clear();
        msg.encode(&mut self.buf)?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer.write_to_known_channel(&header, &self.buf)?;
        Ok(())
    }
}

/// The scenario's key values: operating point, solver settings and per-mesh modification.
fn key_values(model: &Model, metadata: &[(String, String)]) -> BTreeMap<String, String> {
    let sc = &model.scenario;
    let mut kv: BTreeMap<String, String> = metadata
        .iter()
        .filter(|(k, _)| k != "geardyn.scenario_toml")
        .cloned()
        .collect();
    kv.insert(
        "input_torque_Nm".into(),
        sc.operating.input_torque_Nm.to_string(),
    );
    kv.insert(
        "input_speed_rpm".into(),
        sc.operating.input_speed_rpm.to_string(),
    );
    kv.insert(
        "output_torque_Nm".into(),
        model.output_torque_nm.to_string(),
    );
    kv.insert(
        "integrator".into(),
        format!("{:?}", sc.solver.integrator).to_lowercase(),
    );
    kv.insert(
        "steps_per_mesh_period".into(),
        sc.solver.steps_per_mesh_period.to_string(),
    );
    kv.insert(
        "discard_cycles".into(),
        sc.solver.discard_cycles.to_string(),
    );
    kv.insert("record_cycles".into(), sc.solver.record_cycles.to_string());
    for m in &model.meshes {
        kv.insert(format!("{}.rho_um", m.id), (m.rho_m * 1e6).to_string());
        kv.insert(format!("{}.xi", m.id), m.xi.to_string());
    }
    kv
}

impl Sink for McapSink {
    fn write(&mut self, s: &Sample) -> anyhow::Result<()> {
        let time = time_ns(s.t_s);
        for g in 0..self.gear_channels.len() {
            let (q, v) = (&s.q[4 * g..4 * g + 4], &s.v[4 * g..4 * g + 4]);
            let msg = proto::GearState {
                t: s.t_s,
                x: q[0],
                y: q[1],
                z: q[2],
                theta: q[3],
                vx: v[0],
                vy: v[1],
                vz: v[2],
                omega: v[3],
            };
            self.put(self.gear_channels[g], time, &msg)?;
        }
        for (m, st) in s.meshes.iter().enumerate() {
            let msg = proto::MeshState {
                t: s.t_s,
                lambda: st.lambda_m,
                k: st.k_n_m,
                g: st.g_m,
                force: st.force_n,
                kv: st.kv,
                contact: st.contact as i32,
            };
            self.put(self.mesh_channels[m], time, &msg)?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> anyhow::Result<()> {
        let Self {
            guard, mut writer, ..
        } = *self;
        // finish() writes the summary section and indexes; dropping would swallow its errors.
        writer.finish()?;
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| e.into_error())?;
        guard.commit(file)?;
        Ok(())
    }
}
