//! The trajectory as MCAP for Foxglove: protobuf messages (schemas/geardyn.proto) whose schema
//! data is a FileDescriptorSet, one message per recorded step on each of two topics, `/gears`
//! (every gear) and `/meshes` (every mesh), log and publish time = simulation time in ns, LZ4
//! chunks with message and chunk indexes (readers can seek), the scenario's key values as a
//! metadata record and the scenario TOML as an attachment.
//!
//! Why two topics and not one per gear and mesh: MCAP indexes every message with 16
//! uncompressed bytes (Python's seeking reader needs the indexes), so ten topics cost 1.7 MB of
//! index alone on a standard Dong run, and the file was 2.0x the Parquet size; two topics make
//! it 1.4x. Foxglove plots a member as `/meshes.meshes[:]{id=="m1"}.kv`.

use super::{RunEnd, Sink, SinkContext};
use crate::archive::atomic::AtomicFile;
use crate::archive::names::{MCAP_METADATA_RECORD, MCAP_SCENARIO_ATTACHMENT, META_SCENARIO_TOML};
use crate::error::OutputError;
use crate::model::{Dof, Model};
use crate::sample::{GearQuantity, MeshQuantity, Sample, Source};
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

/// The two topics.
pub const GEAR_TOPIC: &str = "/gears";
pub const MESH_TOPIC: &str = "/meshes";

pub struct McapSink {
    guard: AtomicFile,
    writer: mcap::Writer<BufWriter<File>>,
    gear_channel: u16,
    mesh_channel: u16,
    sequence: u32,
    gears: proto::GearStates,
    meshes: proto::MeshStates,
    /// The branch meshes (their load-sharing channels), from the channel layout.
    lsc_sources: Vec<usize>,
    /// The gears and meshes with an axial-force channel, from the channel layout.
    axial_gears: Vec<usize>,
    axial_meshes: Vec<usize>,
    buf: Vec<u8>,
}

/// LZ4's "fast acceleration": the compressor probes one position in every `acceleration`
/// after a run of misses instead of every one. On a standard Dong run 4 writes the same file
/// size as 1 (5.62 MB) for 24 % fewer instructions in the MCAP sink (callgrind: 312M -> 238M);
/// 8 is 3 % larger, 16 is 16 % larger. Any LZ4 frame decoder reads every acceleration.
pub const LZ4_ACCELERATION: u32 = 4;

/// The `compression_level` that selects LZ4's fast mode with `acceleration`.
///
/// lz4frame.h's `compressionLevel` is a C `int` whose negative values select fast mode with
/// acceleration `1 - level`; the mcap and lz4 crates carry it as a `u32` that lz4-sys hands to C
/// unchanged, so the level is the two's-complement bit pattern of `1 - acceleration`.
pub fn lz4_level(acceleration: u32) -> u32 {
    1u32.wrapping_sub(acceleration.max(1))
}

/// Simulation time in integer nanoseconds (MCAP's clock).
pub fn time_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}

fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> OutputError + '_ {
    move |e| OutputError::chain(path, "cannot write MCAP", &e)
}

/// The two topics of a run.
#[derive(Debug, Clone, Copy)]
enum Topic {
    Gears,
    Meshes,
}

impl McapSink {
    pub fn create(path: &Path, ctx: &SinkContext) -> Result<Self, OutputError> {
        let err = mcap_err(path);
        let (guard, file) = AtomicFile::create(path)?;
        let mut writer = writer_options()
            .create(BufWriter::new(file))
            .map_err(&err)?;
        let (gear_channel, mesh_channel) = add_channels(&mut writer, ctx.model).map_err(&err)?;
        write_scenario(&mut writer, ctx).map_err(&err)?;
        let (gears, meshes) = message_templates(ctx.model);
        let layout = crate::sample::ChannelLayout::of(ctx.model);
        let sources = |pick: fn(Source) -> Option<usize>| -> Vec<usize> {
            layout
                .channels()
                .iter()
                .filter_map(|c| pick(c.source))
                .collect()
        };
        Ok(Self {
            guard,
            writer,
            gear_channel,
            mesh_channel,
            sequence: 0,
            gears,
            meshes,
            lsc_sources: sources(|s| match s {
                Source::Lsc { mesh } => Some(mesh),
                _ => None,
            }),
            axial_gears: sources(|s| match s {
                Source::BearingAxial { gear } => Some(gear),
                _ => None,
            }),
            axial_meshes: sources(|s| match s {
                Source::MeshAxial { mesh } => Some(mesh),
                _ => None,
            }),
            buf: Vec::with_capacity(1024),
        })
    }

    /// The topic's message, encoded and written at `time`.
    fn put(&mut self, topic: Topic, time: u64) -> Result<(), OutputError> {
        self.buf.clear();
        let (encoded, channel_id) = match topic {
            Topic::Gears => (self.gears.encode(&mut self.buf), self.gear_channel),
            Topic::Meshes => (self.meshes.encode(&mut self.buf), self.mesh_channel),
        };
        encoded.map_err(|e| OutputError::new(self.guard.dest(), e))?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(mcap_err(self.guard.dest()))
    }
}

/// The writer's settings. The default 1 MiB chunks (the maintainers measured compression flat
/// from 256 KiB to 32 MiB, while large chunks cost readers memory) and message indexes
/// (Python's reader needs them). LZ4, not zstd: on a standard Dong run zstd at the
/// maintainers' level 3 gives 1.48x the Parquet size for 110 % of the simulation's CPU time,
/// level 1 the same size for 100 %, LZ4 1.68x for 60 % (instructions counted with callgrind);
/// writing all three formats must cost at most twice the simulation, so LZ4, in its fast mode
/// (LZ4_ACCELERATION).
fn writer_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .compression_level(lz4_level(LZ4_ACCELERATION))
        .profile("")
        .library(format!("geardyn {}", crate::VERSION))
}

/// The two topics, with the ids, static forces and stages their channels list.
fn add_channels<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
    model: &Model,
) -> Result<(u16, u16), mcap::McapError> {
    let gear_schema = writer.add_schema("geardyn.GearStates", "protobuf", DESCRIPTOR_SET)?;
    let mesh_schema = writer.add_schema("geardyn.MeshStates", "protobuf", DESCRIPTOR_SET)?;
    let list = |v: Vec<String>| v.join(",");
    let gear_meta = BTreeMap::from([
        (
            "gears".to_string(),
            list(model.gears.iter().map(|g| g.id.clone()).collect()),
        ),
        ("units".into(), "SI".into()),
    ]);
    let meshes = || model.meshes.iter().map(|m| &m.common);
    let mesh_meta = BTreeMap::from([
        (
            "meshes".to_string(),
            list(meshes().map(|m| m.id.clone()).collect()),
        ),
        (
            "static_force_N".into(),
            list(meshes().map(|m| m.static_force_n.to_string()).collect()),
        ),
        (
            "stage".into(),
            list(meshes().map(|m| m.stage.to_string()).collect()),
        ),
    ]);
    let gears = writer.add_channel(gear_schema, GEAR_TOPIC, "protobuf", &gear_meta)?;
    let meshes = writer.add_channel(mesh_schema, MESH_TOPIC, "protobuf", &mesh_meta)?;
    Ok((gears, meshes))
}

/// The scenario's key values as a metadata record, and its TOML as an attachment.
fn write_scenario<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
    ctx: &SinkContext,
) -> Result<(), mcap::McapError> {
    writer.write_metadata(&mcap::records::Metadata {
        name: MCAP_METADATA_RECORD.into(),
        metadata: key_values(ctx.model, &ctx.metadata),
    })?;
    writer.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: MCAP_SCENARIO_ATTACHMENT.into(),
        media_type: "application/toml".into(),
        data: std::borrow::Cow::Borrowed(ctx.provenance.resolved_toml.as_bytes()),
    })
}

/// The two messages, ids filled in, reused for every sample.
fn message_templates(model: &Model) -> (proto::GearStates, proto::MeshStates) {
    let gears = proto::GearStates {
        t: 0.0,
        gears: model
            .gears
            .iter()
            .map(|g| proto::GearState {
                id: g.id.clone(),
                ..Default::default()
            })
            .collect(),
    };
    let meshes = proto::MeshStates {
        t: 0.0,
        meshes: model
            .meshes
            .iter()
            .map(|m| proto::MeshState {
                id: m.common.id.clone(),
                // Sized once: the columns this mesh records (none by default).
                pair_forces: vec![0.0; m.pair_force_columns()],
                ..Default::default()
            })
            .collect(),
    };
    (gears, meshes)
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
        model.grid.steps_per_mesh_period.to_string(),
    );
    kv.insert("discard_cycles".into(), s.discard_cycles.to_string());
    kv.insert("record_cycles".into(), s.record_cycles.to_string());
    // The eq. (5) modification of the whole-mesh laws (a per-pair mesh has relief instead,
    // in the scenario TOML).
    for m in &model.meshes {
        if let Some(md) = m.law.modification() {
            kv.insert(
                format!("{}.rho_um", m.common.id),
                (md.rho_m * 1e6).to_string(),
            );
            kv.insert(format!("{}.xi", m.common.id), md.xi.to_string());
        }
    }
    kv
}

impl Sink for McapSink {
    fn write(&mut self, s: &Sample) -> Result<(), OutputError> {
        let time = time_ns(s.t_s);
        self.gears.t = s.t_s;
        for (g, msg) in self.gears.gears.iter_mut().enumerate() {
            let q = |d| s.gear(g, GearQuantity::Displacement(d));
            let v = |d| s.gear(g, GearQuantity::Velocity(d));
            // Every field of the message from the typed layout (exhaustive: a new proto field
            // does not compile until it is set here; tests/schemas.rs checks the proto against
            // the layout).
            let proto::GearState {
                id: _,
                x,
                y,
                z,
                theta,
                vx,
                vy,
                vz,
                omega,
                // Set below, from the layout's axial sources.
                axial_force: _,
            } = msg;
            (*x, *y, *z, *theta) = (q(Dof::X), q(Dof::Y), q(Dof::Z), q(Dof::Theta));
            (*vx, *vy, *vz, *omega) = (v(Dof::X), v(Dof::Y), v(Dof::Z), v(Dof::Theta));
        }
        self.meshes.t = s.t_s;
        for (st, msg) in s.meshes.iter().zip(self.meshes.meshes.iter_mut()) {
            let proto::MeshState {
                id: _,
                lambda,
                k,
                g,
                force,
                kv,
                contact,
                pairs,
                pair_forces,
                // Set below, from the layout's load-sharing and axial sources.
                lsc: _,
                axial_force: _,
            } = msg;
            for (f, x) in pair_forces.iter_mut().zip(&st.pair_force_n) {
                *f = *x;
            }
            *lambda = MeshQuantity::Lambda.of(st);
            *k = MeshQuantity::K.of(st);
            *g = MeshQuantity::G.of(st);
            *force = MeshQuantity::Force.of(st);
            *kv = MeshQuantity::Kv.of(st);
            *contact = st.contact as i32;
            *pairs = st.pairs.max(0) as u32;
        }
        for &mesh in &self.lsc_sources {
            self.meshes.meshes[mesh].lsc = Some(s.meshes[mesh].lsc);
        }
        for &mesh in &self.axial_meshes {
            self.meshes.meshes[mesh].axial_force = Some(s.meshes[mesh].axial_force_n);
        }
        for &gear in &self.axial_gears {
            self.gears.gears[gear].axial_force = Some(s.bearing_axial_n[gear]);
        }
        self.put(Topic::Gears, time)?;
        self.put(Topic::Meshes, time)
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

#[cfg(test)]
mod tests {
    use super::lz4_level;

    #[test]
    fn lz4_level_is_the_c_int_of_fast_mode() {
        // lz4frame.c: acceleration = (level < 0) ? -level + 1 : 1.
        let acceleration = |level: u32| {
            let c = level as i32;
            if c < 0 { 1 - c } else { 1 }
        };
        assert_eq!(lz4_level(1), 0, "acceleration 1 is LZ4's default level");
        assert_eq!(lz4_level(0), 0, "0 means the default, not a wrap to +1");
        for a in [2, 4, 8, 64] {
            assert_eq!(acceleration(lz4_level(a)), a as i32);
        }
    }
}
