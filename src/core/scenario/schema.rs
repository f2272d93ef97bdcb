//! The scenario file format: a transmission described as a topology of gears, supports, shafts
//! and meshes, plus an operating point and solver settings.
//!
//! Field names carry their unit (`_m`, `_N_m`, `_Ns_m`, `_rad`, ...) exactly as the reference
//! parameter files of `shared/reference/` do, so a value can be checked against its source by
//! eye. Everything is SI except the modification amount `rho_um`, which gear engineers quote in
//! micrometres (converted once, in `model::assemble`).
#![allow(non_snake_case)]

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

/// A whole scenario file. Maps keep the file's order: gear order is DOF order.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub meta: Meta,
    pub operating: Operating,
    #[serde(default)]
    pub solver: SolverSettings,
    pub gears: IndexMap<String, Gear>,
    #[serde(default)]
    pub shafts: IndexMap<String, Shaft>,
    pub meshes: IndexMap<String, Mesh>,
    /// Optional analyses that cost extra integration (absent: none).
    #[serde(default, skip_serializing_if = "Analysis::is_none")]
    pub analysis: Analysis,
    /// What the run stores beyond its trajectory files (absent: the defaults).
    #[serde(default, skip_serializing_if = "OutputSettings::is_default")]
    pub output: OutputSettings,
}

/// `[output]` of a scenario.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    /// When the Poincaré section (`section.parquet`) samples the state.
    #[serde(default)]
    pub section: SectionClock,
}

impl OutputSettings {
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// When a run's stored Poincaré section samples the state: `"excitation"` (every common
/// excitation period T_e, the points the response class is read from) or `"mesh:<id>"` (every
/// period of that mesh: a single stage's map when the other excitations are slow or absent).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum SectionClock {
    #[default]
    Excitation,
    Mesh(String),
}

const SECTION_MESH_PREFIX: &str = "mesh:";

impl TryFrom<String> for SectionClock {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        match s.strip_prefix(SECTION_MESH_PREFIX) {
            _ if s == "excitation" => Ok(SectionClock::Excitation),
            Some(id) if !id.is_empty() => Ok(SectionClock::Mesh(id.to_string())),
            _ => Err(format!(
                "`{s}`: expected \"excitation\" or \"{SECTION_MESH_PREFIX}<mesh id>\""
            )),
        }
    }
}

impl From<SectionClock> for String {
    fn from(c: SectionClock) -> String {
        match c {
            SectionClock::Excitation => "excitation".into(),
            SectionClock::Mesh(id) => format!("{SECTION_MESH_PREFIX}{id}"),
        }
    }
}

/// `[analysis]`: what a run computes beyond its response.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Analysis {
    /// The largest Lyapunov exponent, from a twin trajectory (Benettin's method): about twice
    /// the run's integration.
    #[serde(default)]
    pub lyapunov: bool,
}

impl Analysis {
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub source: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operating {
    /// Gear that receives the input torque (in its own rotation sense).
    pub input_gear: String,
    /// Gear that carries the output (load) torque, against its rotation sense.
    pub output_gear: String,
    pub input_torque_Nm: f64,
    pub input_speed_rpm: f64,
    /// Load torque. Omitted = balanced (input torque times the overall ratio), which keeps the
    /// free rigid rotation of the train at rest. A given value must balance to 1e-6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_torque_Nm: Option<f64>,
}

/// Running sense of a gear: `"cw"` or `"ccw"` (the topology's own type).
pub use crate::topology::Sense as RotationSense;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gear {
    pub teeth: u32,
    pub module_m: f64,
    pub face_width_m: f64,
    /// Base radius: the lever arm of the mesh force (MODEL.md section 1). Optional when the
    /// gear is given by geometry (derived, G1); a given value must agree to 1e-9.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_radius_m: Option<f64>,
    /// Optional with `bore_radius_m` (derived as a disc with a bore, G12); a given value wins.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polar_inertia_kgm2: Option<f64>,
    /// Centre in the global x-y frame (layout and 3D view; the meshes carry their own angle).
    pub center_m: [f64; 2],
    pub rotation: RotationSense,
    #[serde(default)]
    pub runout_m: f64,
    #[serde(default)]
    pub runout_phase_rad: f64,
    /// Assembly error: where the gear's bearing seat is, off its nominal centre, in the
    /// global frame [um]. Each of its meshes' deflections moves by its projection on the line
    /// of action (eq. 2's (e_i - e_j) . n_s, held constant). Gears on one shaft move together.
    #[serde(default, skip_serializing_if = "is_zero_pair")]
    pub center_error_um: [f64; 2],
    /// Tooth thickness error along the line of action (what a base-tangent span measurement
    /// reads), positive for thicker teeth [um]: each of its meshes' half backlash closes by
    /// half of it, on both flanks.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tooth_thickness_error_um: f64,
    /// Single pitch deviations of the teeth, along the line of action: measured per tooth, or
    /// drawn. Each mesh of the gear sees the cumulative deviation of the tooth in contact, a
    /// step per tooth that repeats every revolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_errors: Option<PitchErrors>,
    pub support: Support,
    /// Helix angle beta on the reference cylinder [deg]; 0 (the default) is a spur gear. A
    /// helical gear gives `module_m`, `pressure_angle_deg`, `profile_shift` and the rack
    /// coefficients in the normal section (module_m is the normal module m_n).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub helix_angle_deg: f64,
    /// Hand of the helix, `"left"` or `"right"`: required with a helix angle. External gears
    /// that mesh have opposite hands.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand: Option<crate::gear::helical::Hand>,
    /// Double-helical (herringbone): two halves of opposite hand, `hand` the first's, each of
    /// half of `face_width_m` (the active width, the gap excluded).
    #[serde(default, skip_serializing_if = "is_false")]
    pub double_helical: bool,
    /// Gap between the halves of a double-helical gear [m]: the layout of the 3D view (the
    /// tilting moments the halves' spacing would carry are outside the 4-DOF node).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_m: Option<f64>,
    /// Tooth geometry (CONTACT.md section 6); defaults: 20 deg, x = 0, ha* = 1, hf* = 1.25.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_angle_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_shift: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub addendum_coeff: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dedendum_coeff: Option<f64>,
    /// Rack tip radius / module; omitted = (hf* - ha*) / (1 - sin alpha).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rack_tip_radius_coeff: Option<f64>,
    /// Inner (bore or rim) radius of the body: needed by the potential-energy stiffness and to
    /// derive mass and inertia.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bore_radius_m: Option<f64>,
    /// Omitted = steel (E 2.06e11 Pa, nu 0.3, 7850 kg/m^3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<Material>,
}

impl Gear {
    /// Whether any tooth-geometry field is given (then the given radii are checked against it).
    pub fn has_geometry(&self) -> bool {
        let Self {
            pressure_angle_deg,
            profile_shift,
            addendum_coeff,
            dedendum_coeff,
            rack_tip_radius_coeff,
            bore_radius_m,
            material,
            ..
        } = self;
        pressure_angle_deg.is_some()
            || profile_shift.is_some()
            || addendum_coeff.is_some()
            || dedendum_coeff.is_some()
            || rack_tip_radius_coeff.is_some()
            || bore_radius_m.is_some()
            || material.is_some()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub E_Pa: f64,
    pub nu: f64,
    pub density_kg_m3: f64,
}

/// Bearing of one gear node: translational springs and dampers to ground (no torsional support).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Support {
    pub kx_N_m: f64,
    pub ky_N_m: f64,
    pub kz_N_m: f64,
    pub cx_Ns_m: f64,
    pub cy_Ns_m: f64,
    pub cz_Ns_m: f64,
}

/// A shaft couples two gear nodes: bending (x, y), axial (z) and torsion (theta).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shaft {
    pub gears: [String; 2],
    pub kt_Nm_rad: f64,
    pub kb_N_m: f64,
    pub kte_N_m: f64,
    pub ct_Nms_rad: f64,
    pub cb_Ns_m: f64,
    pub cte_Ns_m: f64,
    /// Assembly error: the second gear of `gears` is fixed on the shaft turned by this angle
    /// from its nominal clocking, in its own running sense [rad]. It shifts that gear's meshes
    /// in phase and in deflection (the loop winds up: load sharing, MODEL.md section 2).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub clocking_error_rad: f64,
    /// The same error in pitches of that gear (0.1: a tenth of a tooth); give one of the two.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub clocking_error_pitch: f64,
}

impl Shaft {
    /// The clocking error [rad] of its second gear of `teeth` teeth: the angle given, or the
    /// pitches given times 2 pi / z (validation refuses both at once).
    pub fn clocking_rad(&self, teeth: u32) -> f64 {
        if self.clocking_error_pitch == 0.0 {
            return self.clocking_error_rad;
        }
        self.clocking_error_rad
            + self.clocking_error_pitch * std::f64::consts::TAU / f64::from(teeth.max(1))
    }
}

/// A gear's single pitch deviations f_p (along the line of action: ISO 1328's f_pt on the
/// reference circle times cos alpha_t), tooth 0 first, in the gear's running sense.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PitchErrors {
    /// Measured: one deviation per tooth [um] (as many as the gear has teeth).
    Values { um: Vec<f64> },
    /// Drawn: independent normal deviations of standard deviation `std_um`, reproducible from
    /// `seed` (on the gear id's stream, so two gears given one seed differ).
    Normal { std_um: f64, seed: u64 },
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_false(x: &bool) -> bool {
    !*x
}

fn is_zero_pair(x: &[f64; 2]) -> bool {
    x[0] == 0.0 && x[1] == 0.0
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    pub driver: String,
    pub driven: String,
    /// psi_s: direction of the contact force on the driven gear (MODEL.md section 1).
    pub line_of_action_rad: f64,
    /// Optional when both gears are given by geometry (derived, G8); a given value must agree
    /// to 1e-6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_ratio: Option<f64>,
    /// The rectangular wave (`stiffness.model = "rectangular"`, the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_single_N_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_double_N_m: Option<f64>,
    /// Working centre distance; omitted = from the profile shifts (G2, G3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_distance_m: Option<f64>,
    /// Tip shortening for shifted pairs (G4).
    #[serde(default = "defaults::yes")]
    pub tip_shortening: bool,
    #[serde(default)]
    pub stiffness: Stiffness,
    #[serde(default)]
    pub contact: Contact,
    /// Tip and root relief of a per-pair mesh (CONTACT.md section 4); on a helical pair it acts
    /// on every slice's transverse profile (`gear::slices`).
    #[serde(default)]
    pub relief: ReliefSet,
    /// Lead crowning of the pair across the face width (per-pair contact; the pair is then
    /// taken as slices, `gear::slices`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_crowning: Option<LeadCrowning>,
    /// Meshing phase p_s as a fraction of the mesh period.
    #[serde(default)]
    pub phase: f64,
    pub damping_Ns_m: f64,
    pub half_backlash_m: f64,
    #[serde(default)]
    pub te_amplitude_m: f64,
    #[serde(default)]
    pub te_phase_rad: f64,
    #[serde(default)]
    pub modification: Modification,
}

/// How a mesh's stiffness is obtained (CONTACT.md section 6).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stiffness {
    #[serde(default)]
    pub model: StiffnessModel,
    /// Potential-energy conventions (CONTACT.md section 3).
    #[serde(default)]
    pub root_segment: Option<bool>,
    #[serde(default)]
    pub foundation: Option<bool>,
    #[serde(default)]
    pub theta_f: Option<crate::gear::pe::ThetaF>,
    #[serde(default)]
    pub load_distance: Option<crate::gear::pe::LoadDistance>,
    /// `table`: pair stiffness k_N_m at normalised path positions sigma in [0, eps], ascending.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<Vec<f64>>,
    /// `table`: the positions as mm along the line of action from the start of contact
    /// (instead of sigma; needs the gears' geometry for the base pitch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s_mm: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_N_m: Option<Vec<f64>>,
    /// `table`: a CSV file (see [`super::pair_table`]) relative to the scenario file's folder,
    /// read when the scenario is loaded and written inline into the resolved scenario.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StiffnessModel {
    /// MODEL.md's wave from k_single_N_m and k_double_N_m.
    #[default]
    Rectangular,
    /// ISO 6336-1 method B as a wave with the right mean (I6).
    Iso6336,
    /// Per tooth pair along the path, from the teeth's energies (section 3).
    PotentialEnergy,
    /// A per-pair table k(sigma), piecewise linear.
    Table,
}

impl StiffnessModel {
    /// The name in a scenario file (its serde name).
    pub fn name(self) -> String {
        crate::vocab::serde_name(&self)
    }
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    #[serde(default)]
    pub model: ContactModel,
    /// Record the force of every tooth pair (`<mesh>_pair<j>_force`; per-pair contact only).
    /// Off by default: the default trajectory stays as small as without it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub pair_forces: bool,
    /// Slices across the face width of a sliced pair (relief on a helical pair, or lead
    /// crowning); omitted = the STE convergence criterion of `gear::slices` picks the count.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slices: Option<usize>,
}

/// Lead crowning: the pair's separation at either face end, parabolic across the face width
/// and none at mid-face (the two gears' crownings summed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeadCrowning {
    pub amount_um: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactModel {
    /// One spring K(t) on lambda - b - g (MODEL.md, eq. 5 modification).
    #[default]
    WholeMesh,
    /// Every tooth pair its own spring on lambda - b - delta_j, separating on its own.
    PerPair,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReliefSet {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driver_tip: Option<ReliefSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driven_tip: Option<ReliefSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driver_root: Option<ReliefSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driven_root: Option<ReliefSpec>,
}

impl ReliefSet {
    /// (name, relief) of every relief given, in a fixed order.
    pub fn given(&self) -> Vec<(&'static str, &ReliefSpec)> {
        let Self {
            driver_tip,
            driven_tip,
            driver_root,
            driven_root,
        } = self;
        [
            ("driver_tip", driver_tip),
            ("driven_tip", driven_tip),
            ("driver_root", driver_root),
            ("driven_root", driven_root),
        ]
        .into_iter()
        .filter_map(|(n, r)| r.as_ref().map(|r| (n, r)))
        .collect()
    }
}

/// One relief: amount along the line of action over a length of the path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReliefSpec {
    pub amount_um: f64,
    /// Length along the line of action [mm]; or `length_fraction` of the double-contact length
    /// (eps - 1) p_b; omitted both = 1 ("long" relief).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_fraction: Option<f64>,
    #[serde(default)]
    pub shape: crate::gear::contact::ReliefShape,
}

/// Tooth profile modification entered as a time-varying backlash (eq. 5).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Modification {
    /// TPMQ rho_s, micrometres.
    #[serde(default)]
    pub rho_um: f64,
    /// TPML xi_s as a fraction of the mesh period; omitted = contact_ratio - 1 (the paper's default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xi: Option<f64>,
    #[serde(default)]
    pub shape: ModificationShape,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModificationShape {
    /// Eq. (5): a linear ramp from rho down to 0 over the window.
    #[default]
    Ramp,
    /// A constant gap rho over the window (a test shape: with rho = F (1/k_s - 1/k_d) over the
    /// whole double-contact zone it makes the static transmission error flat).
    Step,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorKind {
    /// Fixed-step RK4 split at every stiffness and modification breakpoint (MODEL.md section 4).
    #[default]
    Rk4,
    /// Adaptive Dormand-Prince 5(4) (the ode45 equivalent), also split at breakpoints.
    Dopri5,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StartState {
    /// Mean-stiffness static solution, zero velocity (MODEL.md section 3).
    #[default]
    Static,
    /// q = v = 0.
    Rest,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Output grid (and RK4 step) per period of the reference mesh (the first mesh driven by the
    /// input gear).
    #[serde(default = "defaults::steps_per_mesh_period")]
    pub steps_per_mesh_period: u64,
    /// Reference-mesh cycles simulated and thrown away before recording (transient).
    #[serde(default = "defaults::discard_cycles")]
    pub discard_cycles: u64,
    /// Reference-mesh cycles recorded (metrics and trajectory).
    #[serde(default = "defaults::record_cycles")]
    pub record_cycles: u64,
    #[serde(default)]
    pub start: StartState,
    /// Dormand-Prince relative tolerance.
    #[serde(default = "defaults::rtol")]
    pub rtol: f64,
    /// Dormand-Prince absolute tolerance on displacements [m or rad]; velocities use atol times
    /// the reference mesh's angular frequency.
    #[serde(default = "defaults::atol")]
    pub atol: f64,
    /// A mesh deflection beyond this is taken as divergence and stops the run.
    #[serde(default = "defaults::max_deflection_m")]
    pub max_deflection_m: f64,
    /// `"auto"`: a non-periodic run records on until its per-cycle peak p95 settles.
    #[serde(default, skip_serializing_if = "RecordMode::is_fixed")]
    pub record: RecordMode,
}

/// The p95 has settled when no mesh's moves by more than this share between two chunks:
/// the spread of the p95 over 100/200/400 steps per period on the unmodified calibrated set
/// over 540 cycles is 4 %, so 1 % is within what the integration itself leaves.
pub const AUTO_RECORD_TOLERANCE: f64 = 0.01;
/// The record grows to at most this many times `record_cycles`.
pub const MAX_AUTO_RECORD_FACTOR: u64 = 16;

/// How long the record is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RecordMode {
    /// `record_cycles`, always.
    #[default]
    Fixed,
    /// `record_cycles`, then, while the response is non-periodic, as many more (rounded up to
    /// whole excitation periods) as it takes the 95th percentile of every mesh's per-cycle peaks
    /// to change by less than [`AUTO_RECORD_TOLERANCE`], at most
    /// [`MAX_AUTO_RECORD_FACTOR`] times `record_cycles` in all.
    Auto,
}

impl RecordMode {
    pub fn is_fixed(&self) -> bool {
        *self == RecordMode::Fixed
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            integrator: IntegratorKind::default(),
            steps_per_mesh_period: defaults::steps_per_mesh_period(),
            discard_cycles: defaults::discard_cycles(),
            record_cycles: defaults::record_cycles(),
            start: StartState::default(),
            rtol: defaults::rtol(),
            atol: defaults::atol(),
            max_deflection_m: defaults::max_deflection_m(),
            record: RecordMode::Fixed,
        }
    }
}

mod defaults {
    pub fn yes() -> bool {
        true
    }
    pub fn steps_per_mesh_period() -> u64 {
        100
    }
    pub fn discard_cycles() -> u64 {
        400
    }
    pub fn record_cycles() -> u64 {
        108
    }
    pub fn rtol() -> f64 {
        1e-8
    }
    pub fn atol() -> f64 {
        1e-12
    }
    pub fn max_deflection_m() -> f64 {
        1e-3
    }
}
