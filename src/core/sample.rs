//! What the solver hands to sinks: one sample per recorded step, and the channel layout that
//! names, types and units every value. The solver knows no file format; sinks know no physics.
//!
//! The layout is one typed table, built once per model: every channel says where its value
//! comes from ([`Source`]), so no sink does index arithmetic and no quantity is named twice.

use crate::gear::geometry::MAX_PAIRS;
use crate::model::{Dof, GearInfo, MeshModel, Model};
use crate::vocab;
use serde::Serialize;

/// One mesh at one recorded instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MeshSample {
    pub lambda_m: f64,
    /// The deflection's rate (not a trajectory column: the phase portrait's other axis).
    pub lambda_dot_m_s: f64,
    pub k_n_m: f64,
    pub g_m: f64,
    pub force_n: f64,
    pub kv: f64,
    pub contact: i8,
    /// Tooth pairs in contact.
    pub pairs: i8,
    /// Force on each tooth pair by column, when the mesh records them
    /// ([`MeshModel::pair_forces`](crate::model::MeshModel::pair_forces)); zeros otherwise.
    pub pair_force_n: [f64; MAX_PAIRS],
    /// A branch mesh's load-sharing coefficient over the last whole window of one mesh
    /// period of the record (NaN before the first, after an unloaded one, and for a mesh of
    /// no branch set).
    pub lsc: f64,
    /// A helical mesh's axial force on its driven gear along +z (the driver's is its
    /// opposite); 0 for spur.
    pub axial_force_n: f64,
}

/// One recorded step.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    pub t_s: f64,
    /// Displacements, DOF order of the model (per gear x, y, z, theta).
    pub q: &'a [f64],
    pub v: &'a [f64],
    pub meshes: &'a [MeshSample],
    /// Per gear, the force on its axial support k_z z + c_z z' along +z [N], when a helical
    /// mesh drives the axial DOFs (empty otherwise).
    pub bearing_axial_n: &'a [f64],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ChannelType {
    Float64,
    Int8,
}

/// A recorded quantity of a gear: the displacement or the velocity of one of its DOFs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GearQuantity {
    Displacement(Dof),
    Velocity(Dof),
}

impl GearQuantity {
    /// Column order: the four displacements, then the four velocities.
    pub const ALL: [GearQuantity; 8] = [
        GearQuantity::Displacement(Dof::X),
        GearQuantity::Displacement(Dof::Y),
        GearQuantity::Displacement(Dof::Z),
        GearQuantity::Displacement(Dof::Theta),
        GearQuantity::Velocity(Dof::X),
        GearQuantity::Velocity(Dof::Y),
        GearQuantity::Velocity(Dof::Z),
        GearQuantity::Velocity(Dof::Theta),
    ];

    pub fn name(self) -> &'static str {
        match self {
            GearQuantity::Displacement(d) => d.name(),
            GearQuantity::Velocity(Dof::X) => "vx",
            GearQuantity::Velocity(Dof::Y) => "vy",
            GearQuantity::Velocity(Dof::Z) => "vz",
            GearQuantity::Velocity(Dof::Theta) => "omega",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            GearQuantity::Displacement(Dof::Theta) => "rad",
            GearQuantity::Displacement(_) => "m",
            GearQuantity::Velocity(Dof::Theta) => "rad/s",
            GearQuantity::Velocity(_) => "m/s",
        }
    }

    pub fn meaning(self) -> &'static str {
        match self {
            GearQuantity::Displacement(Dof::X) => "displacement of the centre along global x",
            GearQuantity::Displacement(Dof::Y) => "displacement of the centre along global y",
            GearQuantity::Displacement(Dof::Z) => "axial displacement",
            GearQuantity::Displacement(Dof::Theta) => {
                "vibratory rotation in the gear's own running sense"
            }
            GearQuantity::Velocity(Dof::X) => "velocity along x",
            GearQuantity::Velocity(Dof::Y) => "velocity along y",
            GearQuantity::Velocity(Dof::Z) => "axial velocity",
            GearQuantity::Velocity(Dof::Theta) => {
                "vibratory angular velocity (nominal speed excluded)"
            }
        }
    }
}

/// A recorded quantity of a mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshQuantity {
    Lambda,
    K,
    G,
    Force,
    Kv,
    Contact,
    Pairs,
}

impl MeshQuantity {
    pub const ALL: [MeshQuantity; 7] = [
        MeshQuantity::Lambda,
        MeshQuantity::K,
        MeshQuantity::G,
        MeshQuantity::Force,
        MeshQuantity::Kv,
        MeshQuantity::Contact,
        MeshQuantity::Pairs,
    ];

    pub fn name(self) -> &'static str {
        match self {
            MeshQuantity::Lambda => "lambda",
            MeshQuantity::K => "k",
            MeshQuantity::G => "g",
            MeshQuantity::Force => "force",
            MeshQuantity::Kv => "kv",
            MeshQuantity::Contact => "contact",
            MeshQuantity::Pairs => "pairs",
        }
    }

    /// The plot (Rerun entity) this quantity is drawn in: its own, except the tooth-pair count,
    /// which shares the contact plot (both are small integers, and a separate entity would pay a
    /// row id and a time per row for a channel that changes twice per mesh period).
    pub fn plot(self) -> &'static str {
        match self {
            MeshQuantity::Pairs => MeshQuantity::Contact.name(),
            q => q.name(),
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            MeshQuantity::Lambda | MeshQuantity::G => "m",
            MeshQuantity::K => "N/m",
            MeshQuantity::Force => "N",
            MeshQuantity::Kv | MeshQuantity::Contact | MeshQuantity::Pairs => "1",
        }
    }

    pub fn meaning(self) -> &'static str {
        match self {
            MeshQuantity::Lambda => "mesh deflection along the line of action, eq. (2)",
            MeshQuantity::K => {
                "mesh stiffness: the rectangular wave, or the sum over the tooth pairs in the zone"
            }
            MeshQuantity::G => {
                "profile-modification gap, eq. (5); per pair: its whole-mesh equivalent sum k_j delta_j / K"
            }
            MeshQuantity::Force => "dynamic mesh force, damping included, eqs. (1) and (6)",
            MeshQuantity::Kv => "dynamic load factor: force / nominal static force",
            MeshQuantity::Contact => "1 drive side, 0 separated, -1 back side",
            MeshQuantity::Pairs => "tooth pairs in contact (0 separated)",
        }
    }

    pub fn channel_type(self) -> ChannelType {
        match self {
            MeshQuantity::Contact | MeshQuantity::Pairs => ChannelType::Int8,
            _ => ChannelType::Float64,
        }
    }

    /// The value of this quantity in a mesh sample (exhaustive: a new quantity does not compile
    /// until it has a value).
    #[inline]
    pub fn of(self, m: &MeshSample) -> f64 {
        let MeshSample {
            lambda_m,
            lambda_dot_m_s: _,
            k_n_m,
            g_m,
            force_n,
            kv,
            contact,
            pairs,
            // Their own channels: Source::PairForce, Source::Lsc.
            pair_force_n: _,
            lsc: _,
            axial_force_n: _,
        } = *m;
        match self {
            MeshQuantity::Lambda => lambda_m,
            MeshQuantity::K => k_n_m,
            MeshQuantity::G => g_m,
            MeshQuantity::Force => force_n,
            MeshQuantity::Kv => kv,
            MeshQuantity::Contact => contact as f64,
            MeshQuantity::Pairs => pairs as f64,
        }
    }
}

/// Where a channel's value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Source {
    Time,
    Gear {
        gear: usize,
        quantity: GearQuantity,
    },
    Mesh {
        mesh: usize,
        quantity: MeshQuantity,
    },
    /// The force on the tooth pairs of one column of a per-pair mesh.
    PairForce {
        mesh: usize,
        slot: usize,
    },
    /// The load-sharing coefficient of a branch mesh over the last window of a mesh period.
    Lsc {
        mesh: usize,
    },
    /// A helical mesh's axial force on its driven gear.
    MeshAxial {
        mesh: usize,
    },
    /// The force on a gear's axial support (trains with a helical mesh).
    BearingAxial {
        gear: usize,
    },
}

/// What a trajectory column belongs to: a gear or a mesh, by its index in the train.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    Gear(usize),
    Mesh(usize),
}

impl Source {
    /// The gear or mesh the column belongs to (none for the time).
    pub fn owner(self) -> Option<Owner> {
        match self {
            Source::Time => None,
            Source::Gear { gear, .. } | Source::BearingAxial { gear } => Some(Owner::Gear(gear)),
            Source::Mesh { mesh, .. }
            | Source::PairForce { mesh, .. }
            | Source::Lsc { mesh, .. }
            | Source::MeshAxial { mesh } => Some(Owner::Mesh(mesh)),
        }
    }
}

/// How a column's stored meaning names its owner's kind: `gear g1: ...`, `mesh m1: ...`.
const GEAR_KIND: &str = "gear";
const MESH_KIND: &str = "mesh";

/// The meaning stored with a gear's column: `gear g1: ...`.
fn gear_meaning(id: &str, what: &str) -> String {
    format!("{GEAR_KIND} {id}: {what}")
}

/// The meaning stored with a mesh's column: `mesh m1: ...`.
fn mesh_meaning(id: &str, what: &str) -> String {
    format!("{MESH_KIND} {id}: {what}")
}

/// The owners of a trajectory's columns read back from their stored meanings (as
/// [`ChannelLayout`] writes them): gears and meshes are numbered in the order their first
/// column comes, which is the train's. None for a column that is neither.
pub fn owners_of_meanings<'a>(meanings: impl IntoIterator<Item = &'a str>) -> Vec<Option<Owner>> {
    let (mut gears, mut meshes): (Vec<&str>, Vec<&str>) = (Vec::new(), Vec::new());
    let index = |list: &mut Vec<&'a str>, id: &'a str| match list.iter().position(|x| *x == id) {
        Some(k) => k,
        None => {
            list.push(id);
            list.len() - 1
        }
    };
    meanings
        .into_iter()
        .map(|m| {
            let (kind, rest) = m.split_once(' ')?;
            let (id, _) = rest.split_once(": ")?;
            match kind {
                GEAR_KIND => Some(Owner::Gear(index(&mut gears, id))),
                MESH_KIND => Some(Owner::Mesh(index(&mut meshes, id))),
                _ => None,
            }
        })
        .collect()
}

/// One column of the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channel {
    pub name: String,
    #[serde(rename = "type")]
    pub ty: ChannelType,
    pub unit: &'static str,
    pub meaning: String,
    #[serde(skip)]
    pub source: Source,
    /// Id of the gear or mesh the channel belongs to (empty for `t`).
    #[serde(skip)]
    pub owner: String,
}

/// What a per-pair force column holds (schemas/trajectory_columns.json says the same).
pub const PAIR_FORCE_MEANING: &str = "force on the tooth pairs j, j + S, j + 2S, ... of the mesh \
    as they pass the zone, S = ceil(contact ratio) columns (0 while not touching); the mesh \
    damping shared by pair stiffness, so the columns sum to the mesh force";

/// The per-pair forces as a quantity: the recording's plot `/meshes/pair_force`.
pub const PAIR_FORCE_QUANTITY: &str = "pair_force";

/// The load-sharing coefficient as a quantity: `<mesh>_lsc`, the recording's `/meshes/lsc`.
pub const LSC_QUANTITY: &str = "lsc";

/// What a load-sharing column holds (schemas/trajectory_columns.json says the same).
pub const LSC_MEANING: &str = "load-sharing coefficient over the last whole window of one mesh \
    period (the forces integrated over it; 1: its equal share), held until the next window \
    closes: the values whose extremes are the summary's lsc_max and lsc_min; NaN before the \
    first window and after one in which the stage carried under 5 % of its nominal load";

/// The axial force as a quantity: `<gear>_axial_force`, `<mesh>_axial_force`, the
/// recording's `/gears/axial_force` and `/meshes/axial_force`.
pub const AXIAL_FORCE_QUANTITY: &str = "axial_force";

/// What a gear's axial force column holds (schemas/trajectory_columns.json says the same).
pub const BEARING_AXIAL_MEANING: &str = "force on the axial support (thrust bearing), k_z z + \
    c_z z', along +z: what a helical mesh's axial component loads it with";

/// What a mesh's axial force column holds (schemas/trajectory_columns.json says the same).
pub const MESH_AXIAL_MEANING: &str = "axial component of a helical mesh's force on the driven \
    gear along +z, F tan(beta_b) with the hand's sign (the driver carries its opposite; the net \
    of both halves of a double-helical mesh)";

/// The full channel layout of a model: `t`, then per gear, then per mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChannelLayout {
    channels: Vec<Channel>,
}

impl ChannelLayout {
    /// The channels `model` records.
    pub fn of(model: &Model) -> Self {
        Self::new(&model.gears, &model.meshes)
    }

    pub fn new(gears: &[GearInfo], meshes: &[MeshModel]) -> Self {
        let mut channels = vec![Channel {
            name: vocab::TIME.into(),
            ty: ChannelType::Float64,
            unit: "s",
            meaning: "simulation time".into(),
            source: Source::Time,
            owner: String::new(),
        }];
        let axial_gears = axial_gears(gears.len(), meshes);
        for (gear, g) in gears.iter().enumerate() {
            for quantity in GearQuantity::ALL {
                channels.push(Channel {
                    name: vocab::trajectory_column(&g.id, quantity.name()),
                    ty: ChannelType::Float64,
                    unit: quantity.unit(),
                    meaning: gear_meaning(&g.id, quantity.meaning()),
                    source: Source::Gear { gear, quantity },
                    owner: g.id.clone(),
                });
            }
            if axial_gears[gear] {
                channels.push(Channel {
                    name: vocab::trajectory_column(&g.id, AXIAL_FORCE_QUANTITY),
                    ty: ChannelType::Float64,
                    unit: "N",
                    meaning: gear_meaning(&g.id, BEARING_AXIAL_MEANING),
                    source: Source::BearingAxial { gear },
                    owner: g.id.clone(),
                });
            }
        }
        mesh_channels(&mut channels, meshes);
        Self { channels }
    }

    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    pub fn len(&self) -> usize {
        self.channels.len()
    }

    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    pub fn by_name(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }
}

/// Every mesh's channels: its quantities, a helical mesh's axial force, a branch mesh's
/// load-sharing coefficient, a per-pair mesh's pair forces.
fn mesh_channels(channels: &mut Vec<Channel>, meshes: &[MeshModel]) {
    // The branch meshes, as load sharing finds them: each gets its coefficient's column.
    let stages: Vec<u32> = meshes.iter().map(|m| m.common.stage).collect();
    let branch: Vec<usize> = crate::load_sharing::branch_sets(&stages)
        .into_iter()
        .flat_map(|b| b.meshes)
        .collect();
    for (mesh, m) in meshes.iter().enumerate() {
        for quantity in MeshQuantity::ALL {
            channels.push(Channel {
                name: vocab::trajectory_column(&m.common.id, quantity.name()),
                ty: quantity.channel_type(),
                unit: quantity.unit(),
                meaning: mesh_meaning(&m.common.id, quantity.meaning()),
                source: Source::Mesh { mesh, quantity },
                owner: m.common.id.clone(),
            });
        }
        // A float channel of the mesh: (quantity, unit, meaning, source).
        let own = |(quantity, unit, meaning, source): (&str, &'static str, &str, Source)| Channel {
            name: vocab::trajectory_column(&m.common.id, quantity),
            ty: ChannelType::Float64,
            unit,
            meaning: mesh_meaning(&m.common.id, meaning),
            source,
            owner: m.common.id.clone(),
        };
        if m.is_helical() {
            let axial = Source::MeshAxial { mesh };
            channels.push(own((AXIAL_FORCE_QUANTITY, "N", MESH_AXIAL_MEANING, axial)));
        }
        if branch.contains(&mesh) {
            channels.push(own((LSC_QUANTITY, "1", LSC_MEANING, Source::Lsc { mesh })));
        }
        let slots = m.pair_force_columns();
        for slot in 0..slots {
            channels.push(Channel {
                name: vocab::pair_force_column(&m.common.id, slot),
                ty: ChannelType::Float64,
                unit: "N",
                meaning: mesh_meaning(
                    &m.common.id,
                    &format!("column {slot} of {slots}: {PAIR_FORCE_MEANING}"),
                ),
                source: Source::PairForce { mesh, slot },
                owner: m.common.id.clone(),
            });
        }
    }
}

/// The gears whose axial support a helical mesh loads: each gear of a helical mesh.
pub fn axial_gears(n_gears: usize, meshes: &[MeshModel]) -> Vec<bool> {
    let mut out = vec![false; n_gears];
    for m in meshes.iter().filter(|m| m.is_helical()) {
        out[m.common.driver] = true;
        out[m.common.driven] = true;
    }
    out
}

impl Sample<'_> {
    /// The value of a channel, as f64 (contact as -1, 0, 1).
    #[inline]
    pub fn value(&self, source: Source) -> f64 {
        match source {
            Source::Time => self.t_s,
            Source::Gear { gear, quantity } => self.gear(gear, quantity),
            Source::Mesh { mesh, quantity } => quantity.of(&self.meshes[mesh]),
            Source::PairForce { mesh, slot } => self.meshes[mesh].pair_force_n[slot],
            Source::Lsc { mesh } => self.meshes[mesh].lsc,
            Source::MeshAxial { mesh } => self.meshes[mesh].axial_force_n,
            Source::BearingAxial { gear } => self.bearing_axial_n[gear],
        }
    }

    #[inline]
    pub fn gear(&self, gear: usize, quantity: GearQuantity) -> f64 {
        match quantity {
            GearQuantity::Displacement(d) => self.q[crate::model::dof_index(gear, d)],
            GearQuantity::Velocity(d) => self.v[crate::model::dof_index(gear, d)],
        }
    }
}
