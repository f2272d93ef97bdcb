//! What the gear geometry determines, derived once during validation (CONTACT.md section 6):
//! base radii, masses and inertias of gears given by geometry, and per mesh the pair geometry,
//! the contact ratio and the stiffness model resolved to a wave or a per-pair table with its
//! reliefs. Given values that contradict the geometry are refused naming both.
//!
//! A mesh uses geometry when its stiffness model is not `rectangular`, its contact model is
//! `per_pair`, its contact ratio is omitted, or it gives a centre distance; a gear uses it when
//! it gives any tooth-geometry field or one of its meshes uses geometry. Everything else is the
//! scenario as before, value for value (existing scenarios give bit-identical results).

use super::check::{Checker, PLAUSIBLE};
use super::schema::{ContactModel, Gear, Mesh, ReliefSpec, Scenario, StiffnessModel};
use crate::gear::contact::{PairMesh, PairStiffness, Relief, ReliefEnd};
use crate::gear::geometry::{
    self, CentreDistance, GeometryError, MAX_PAIRS, Material, PairGeometry, ToothGeometry,
};
use crate::gear::helical::{self, HelicalMesh, Sliced, Trace};
use crate::gear::slices::{Lead, MAX_SLICES, SLICE_STE_ABS_M, SLICE_STE_REL, choose_slice_count};
use crate::gear::{iso6336, pe};
use crate::topology::Topology;

/// A given base radius must equal the geometry's to this relative tolerance (the contract's
/// 1e-9: a value typed with 10 digits passes, a different pressure angle does not).
pub const BASE_RADIUS_AGREEMENT: f64 = 1e-9;
/// Gear centres must be the working centre distance apart, and the line of action at the
/// geometry's angle, to this (relative; rad): the contract's tolerance for a given value the
/// geometry derives, far above the round-off of a layout computed from the geometry and far
/// below any error that would move a force.
const LAYOUT_AGREEMENT: f64 = 1e-6;
/// A given contact ratio must equal the geometry's to this relative tolerance (the contract's
/// 1e-6: the precision contact ratios are quoted with).
pub const CONTACT_RATIO_AGREEMENT: f64 = 1e-6;

/// Everything validation derived, in gear and mesh order.
#[derive(Debug, Clone, PartialEq)]
pub struct Derived {
    pub gears: Vec<DerivedGear>,
    pub meshes: Vec<DerivedMesh>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct DerivedGear {
    pub base_radius_m: f64,
    pub mass_kg: f64,
    pub polar_inertia_kgm2: f64,
    /// The tooth geometry in the transverse section (a spur gear's as given; H4).
    pub tooth: ToothGeometry,
    pub trace: Trace,
    /// Cumulative pitch deviations along the line of action [m], tooth 0 first (empty without
    /// pitch errors; drawn ones drawn here, once): [`super::pitch::cumulative_pitch_m`].
    pub cumulative_pitch_m: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct DerivedMesh {
    /// The length of a pair's path in base pitches: the transverse contact ratio of a spur
    /// pair, the total ratio eps_gamma of a helical one.
    pub contact_ratio: f64,
    /// A helical pair's angles and ratios (None: spur).
    pub helix: Option<HelicalMesh>,
    pub law: DerivedLaw,
    /// Validity notes (warned at run start and stored in the run summary).
    pub warnings: Vec<String>,
}

/// A mesh's force law as validation resolved it; the model adds the kinematics
/// ([`crate::model::ForceLaw`] has the same variants).
#[derive(Debug, Clone, PartialEq)]
pub enum DerivedLaw {
    /// MODEL.md's rectangular wave (given, or ISO 6336's I6).
    Wave {
        k_single_n_m: f64,
        k_double_n_m: f64,
    },
    /// A pair stiffness along the path summed into one whole-mesh spring (takes eq. 5).
    WholeMeshTable(PairStiffness),
    /// Every pair its own spring (or its slices' springs), with tip and root relief.
    PerPair {
        stiffness: PairStiffness,
        reliefs: Vec<Relief>,
        lead: Lead,
    },
}

fn needs_geometry(m: &Mesh) -> bool {
    m.stiffness.model != StiffnessModel::Rectangular
        || m.contact.model == ContactModel::PerPair
        || m.contact_ratio.is_none()
        || m.center_distance_m.is_some()
}

/// A gear's tooth geometry, defaults filled in (CONTACT.md section 6).
fn tooth(g: &Gear) -> ToothGeometry {
    ToothGeometry {
        teeth: g.teeth,
        module_m: g.module_m,
        pressure_angle_rad: g.pressure_angle_deg.unwrap_or(20.0).to_radians(),
        profile_shift: g.profile_shift.unwrap_or(0.0),
        addendum_coeff: g.addendum_coeff.unwrap_or(1.0),
        dedendum_coeff: g.dedendum_coeff.unwrap_or(1.25),
        rack_tip_radius_coeff: g.rack_tip_radius_coeff,
        face_width_m: g.face_width_m,
        bore_radius_m: g.bore_radius_m,
        material: g.material.map_or(Material::STEEL, |m| Material {
            youngs_modulus_pa: m.E_Pa,
            poisson_ratio: m.nu,
            density_kg_m3: m.density_kg_m3,
        }),
    }
}

fn check_geometry_fields(c: &mut Checker, id: &str, g: &Gear) {
    let at = |f: &str| format!("gears.{id}.{f}");
    let p = PLAUSIBLE;
    let within = |c: &mut Checker, f: &str, v: Option<f64>, lo: f64, hi: f64, what: &str| {
        if let Some(v) = v
            && c.finite(&at(f), v)
            && !(v > lo && v < hi)
        {
            c.fail(&at(f), format!("{what} must be in ({lo}, {hi}), got {v}"));
        }
    };
    within(
        c,
        "pressure_angle_deg",
        g.pressure_angle_deg,
        0.0,
        45.0,
        "pressure angle [deg]",
    );
    within(
        c,
        "profile_shift",
        g.profile_shift,
        -2.0,
        2.0,
        "profile shift coefficient",
    );
    within(
        c,
        "addendum_coeff",
        g.addendum_coeff,
        0.0,
        2.0,
        "addendum coefficient",
    );
    within(
        c,
        "dedendum_coeff",
        g.dedendum_coeff,
        0.0,
        3.0,
        "dedendum coefficient",
    );
    within(
        c,
        "rack_tip_radius_coeff",
        g.rack_tip_radius_coeff,
        -1e-12,
        1.0,
        "rack tip radius / module",
    );
    if let Some(b) = g.bore_radius_m {
        c.range(&at("bore_radius_m"), b, p.size_m, "m");
    }
    if let Some(m) = g.material {
        c.range(&at("material.E_Pa"), m.E_Pa, (1e8, 1e13), "Pa");
        within(c, "material.nu", Some(m.nu), 0.0, 0.5, "Poisson's ratio");
        c.range(
            &at("material.density_kg_m3"),
            m.density_kg_m3,
            (1.0, 1e5),
            "kg/m^3",
        );
    }
}

/// Base radius, mass and inertia of every gear (given, or from the geometry).
pub(super) fn gears(c: &mut Checker, sc: &Scenario) -> Vec<DerivedGear> {
    let mut uses_geometry: Vec<bool> = sc.gears.values().map(Gear::has_geometry).collect();
    for m in sc.meshes.values().filter(|m| needs_geometry(m)) {
        for id in [&m.driver, &m.driven] {
            if let Some(k) = sc.gears.get_index_of(id) {
                uses_geometry[k] = true;
            }
        }
    }
    sc.gears
        .iter()
        .zip(uses_geometry)
        .map(|((id, g), geo)| gear(c, id, g, geo))
        .collect()
}

fn gear(c: &mut Checker, id: &str, g: &Gear, uses_geometry: bool) -> DerivedGear {
    let at = |f: &str| format!("gears.{id}.{f}");
    check_geometry_fields(c, id, g);
    let trace = super::helix::trace(c, id, g);
    let t = helical::transverse_section(&tooth(g), trace.beta_rad());
    let base_radius_m = match (g.base_radius_m, uses_geometry) {
        (Some(r), false) => r,
        (given, true) => {
            let r = t.base_radius_m();
            if let Some(given) = given
                && given.is_finite()
                && (given - r).abs() > BASE_RADIUS_AGREEMENT * r
            {
                c.fail(
                    &at("base_radius_m"),
                    format!(
                        "{given} m given, but the geometry ({} teeth, module {} m, pressure angle {} deg) gives {r:.12} m; remove base_radius_m or correct the geometry",
                        g.teeth,
                        g.module_m,
                        t.pressure_angle_rad.to_degrees()
                    ),
                );
            }
            r
        }
        (None, false) => unreachable_missing(c, &at("base_radius_m")),
    };
    let body = t.body();
    let mut from_body = |given: Option<f64>, field: &str, f: fn(&geometry::Body) -> f64| match (
        given, &body,
    ) {
        (Some(v), _) => v,
        (None, Some(b)) => f(b),
        (None, None) => {
            c.fail(
                &at(field),
                format!("missing: give {field}, or bore_radius_m to derive it from the geometry (a disc with a bore)"),
            );
            f64::NAN
        }
    };
    let mass_kg = from_body(g.mass_kg, "mass_kg", |b| b.mass_kg);
    let polar_inertia_kgm2 = from_body(g.polar_inertia_kgm2, "polar_inertia_kgm2", |b| {
        b.polar_inertia_kgm2
    });
    DerivedGear {
        base_radius_m,
        mass_kg,
        polar_inertia_kgm2,
        tooth: t,
        trace,
        cumulative_pitch_m: super::pitch::cumulative_pitch_m(id, g),
    }
}

/// A field that only geometry could replace is missing and no geometry is in use: say so.
fn unreachable_missing(c: &mut Checker, path: &str) -> f64 {
    c.fail(
        path,
        "missing: give it, or give the gear's tooth geometry (pressure_angle_deg, ...) to derive it".into(),
    );
    f64::NAN
}

/// Contact ratio and force law of every mesh, in mesh order; None for a mesh that could not be
/// derived (the checker holds why).
pub(super) fn meshes(
    c: &mut Checker,
    sc: &Scenario,
    gears: &[DerivedGear],
    topo: &Topology,
) -> Vec<Option<DerivedMesh>> {
    let forces = topo.static_forces_n(sc.operating.input_torque_Nm);
    sc.meshes
        .iter()
        .enumerate()
        .map(|(s, (id, m))| {
            let (i, j) = topo.mesh_gears[s];
            let pair = MeshGears {
                derived: (&gears[i], &gears[j]),
                given: (&sc.gears[i], &sc.gears[j]),
            };
            mesh(c, id, m, &pair, forces[s])
        })
        .collect()
}

/// The two gears of a mesh, as given and as derived.
struct MeshGears<'a> {
    derived: (&'a DerivedGear, &'a DerivedGear),
    given: (&'a Gear, &'a Gear),
}

/// One mesh, pass by pass: contact ratio and geometry, the fields it leaves unused, the
/// modification and relief it may take, the pair or wave stiffness, the force law, the
/// contact-ratio range of that law, and the law's reliefs.
fn mesh(
    c: &mut Checker,
    id: &str,
    m: &Mesh,
    gears: &MeshGears,
    static_force_n: f64,
) -> Option<DerivedMesh> {
    let (eps, geometry) = contact_geometry(c, id, m, gears)?;
    let traces = (gears.derived.0.trace, gears.derived.1.trace);
    let alpha_t = gears.derived.0.tooth.pressure_angle_rad;
    let helix = super::helix::mesh(c, m, traces, gears.given, eps, alpha_t).ok()?;
    let mut warnings = unused_fields(id, m);
    check_modification_and_relief(c, id, m, eps);
    if helix.is_some() {
        check_helical_contact(c, id, m);
    }
    let beta = helix.map_or(0.0, |h| h.beta_rad);
    let stiffness = stiffness(
        c,
        id,
        m,
        (eps, beta),
        geometry.as_ref(),
        gears,
        static_force_n,
    );
    let (stiffness, notes) = stiffness?;
    warnings.extend(notes);
    let mut law = force_law(m.contact.model, stiffness);
    check_contact_ratio(c, id, &law, eps, helix.as_ref());
    if let DerivedLaw::PerPair { reliefs, .. } = &mut law {
        *reliefs = m
            .relief
            .given()
            .into_iter()
            .filter_map(|(name, r)| relief(c, id, name, r, eps, geometry.as_ref()))
            .collect();
    }
    let law = match &helix {
        Some(h) => sliced(law, h),
        None => law,
    };
    let contact_ratio = helix.map_or(eps, |h| h.total_ratio());
    let law = lead(
        c,
        (id, m),
        law,
        (contact_ratio, static_force_n),
        &mut warnings,
    );
    Some(DerivedMesh {
        contact_ratio,
        helix,
        law,
        warnings,
    })
}

/// The helical pass: a helical pair's stiffness is the spur pair stiffness (a wave as its
/// stepped table, R1) integrated over the face width (`gear::helical`), always a pair table:
/// the wave's two levels have no helical counterpart.
fn sliced(law: DerivedLaw, h: &HelicalMesh) -> DerivedLaw {
    let slice = |spur: PairStiffness| {
        PairStiffness::Sliced(Box::new(Sliced::new(
            spur,
            h.transverse_ratio,
            h.overlap_ratio,
        )))
    };
    match law {
        DerivedLaw::Wave {
            k_single_n_m,
            k_double_n_m,
        } => DerivedLaw::WholeMeshTable(slice(PairStiffness::Stepped {
            k_single_n_m,
            k_double_n_m,
        })),
        DerivedLaw::WholeMeshTable(s) => DerivedLaw::WholeMeshTable(slice(s)),
        DerivedLaw::PerPair {
            stiffness,
            reliefs,
            lead,
        } => DerivedLaw::PerPair {
            stiffness: slice(stiffness),
            reliefs,
            lead,
        },
    }
}

/// The slices pass: a pair whose separation varies across the face width (relief on a helical
/// pair, lead crowning on any pair) is taken as slices (`gear::slices`), as many as
/// `contact.slices` gives or the STE criterion picks under the mesh's nominal force.
fn lead(
    c: &mut Checker,
    (id, m): (&str, &Mesh),
    law: DerivedLaw,
    (eps, static_force_n): (f64, f64),
    warnings: &mut Vec<String>,
) -> DerivedLaw {
    let at = format!("meshes.{id}.contact.slices");
    let DerivedLaw::PerPair {
        stiffness,
        reliefs,
        lead: _,
    } = law
    else {
        if m.contact.slices.is_some() {
            c.fail(&at, "slices need contact.model = \"per_pair\"".into());
        }
        return law;
    };
    let crowning_m = m.lead_crowning.as_ref().map_or(0.0, |l| l.amount_um * 1e-6);
    let helical = matches!(stiffness, PairStiffness::Sliced(_));
    let lead = if crowning_m > 0.0 || (helical && !reliefs.is_empty()) {
        let mesh = PairMesh {
            eps,
            stiffness: stiffness.clone(),
            reliefs: reliefs.clone(),
            // STE is a function of the cycle position: the period does not enter it.
            period_s: 1.0,
            lead: Lead::Whole,
        };
        let count = match m.contact.slices {
            Some(n) if (1..=MAX_SLICES).contains(&n) => n,
            Some(n) => {
                c.fail(&at, format!("must be 1 to {MAX_SLICES}, got {n}"));
                1
            }
            None => slice_count(id, &mesh, crowning_m, static_force_n, warnings),
        };
        Lead::Slices { count, crowning_m }
    } else {
        if m.contact.slices.is_some() {
            c.fail(
                &at,
                "slices apply to a pair whose separation varies across the face (relief on a helical pair, or lead_crowning); this pair has one spring".into(),
            );
        }
        Lead::Whole
    };
    DerivedLaw::PerPair {
        stiffness,
        reliefs,
        lead,
    }
}

/// The criterion's count, with a warning when it did not settle by [`MAX_SLICES`].
fn slice_count(
    id: &str,
    mesh: &PairMesh,
    crowning_m: f64,
    static_force_n: f64,
    warnings: &mut Vec<String>,
) -> usize {
    let choice = choose_slice_count(mesh, crowning_m, static_force_n);
    if !choice.converged {
        warnings.push(format!(
            "meshes.{id}: the STE of the slices still changed by {:.4} um between {} and {MAX_SLICES} slices (criterion {:.0} % + {:.0} nm); {MAX_SLICES} are used: give contact.slices to choose",
            choice.change_m * 1e6,
            MAX_SLICES / 2,
            SLICE_STE_REL * 100.0,
            SLICE_STE_ABS_M * 1e9,
        ));
    }
    choice.count
}

/// What a helical mesh does not have: the eq. (5) modification is defined on the spur zones.
fn check_helical_contact(c: &mut Checker, id: &str, m: &Mesh) {
    if m.modification.rho_um > 0.0 {
        c.fail(
            &format!("meshes.{id}.modification.rho_um"),
            "the eq. (5) modification is defined on the spur zones: a helical pair has none; remove it".into(),
        );
    }
}

/// The contact ratio, and the pair geometry when the mesh uses geometry (a given contact ratio
/// must then agree with it).
fn contact_geometry(
    c: &mut Checker,
    id: &str,
    m: &Mesh,
    gears: &MeshGears,
) -> Option<(f64, Option<PairGeometry>)> {
    let (g1, g2) = gears.derived;
    let at = |f: &str| format!("meshes.{id}.{f}");
    if !needs_geometry(m) {
        let Some(eps) = m.contact_ratio.filter(|e| e.is_finite()) else {
            c.fail(
                &at("contact_ratio"),
                "missing: give it, or the gears' geometry to derive it".into(),
            );
            return None;
        };
        return Some((eps, None));
    }
    let centre = m
        .center_distance_m
        .map_or(CentreDistance::FromShifts, CentreDistance::Given);
    let p = match geometry::pair(&g1.tooth, &g2.tooth, centre, m.tip_shortening) {
        Ok(p) => p,
        Err(e) => {
            let (path, what) = geometry_blame(id, m, &e);
            c.fail(&path, format!("{what}: {e}"));
            return None;
        }
    };
    check_layout(c, id, m, gears.given, &p);
    if let Some(given) = m.contact_ratio
        && (given - p.contact_ratio).abs() > CONTACT_RATIO_AGREEMENT * p.contact_ratio
    {
        c.fail(
            &at("contact_ratio"),
            format!(
                "{given} given, but the geometry of {} and {} gives {:.9}; remove contact_ratio or correct the geometry",
                m.driver, m.driven, p.contact_ratio
            ),
        );
    }
    if !p.contact_ratio.is_finite() {
        c.fail(
            &at("contact_ratio"),
            format!(
                "the geometry of {} and {} gives no contact ratio",
                m.driver, m.driven
            ),
        );
        return None;
    }
    Some((p.contact_ratio, Some(p)))
}

/// The field a geometry refusal blames, and what it is about.
fn geometry_blame(id: &str, m: &Mesh, e: &GeometryError) -> (String, String) {
    use geometry::Side;
    let gear = |side: &Side| match side {
        Side::Driver => &m.driver,
        Side::Driven => &m.driven,
    };
    let other = |side: &Side| match side {
        Side::Driver => &m.driven,
        Side::Driven => &m.driver,
    };
    let field = |g: &str, f: &str| (format!("gears.{g}.{f}"), format!("in mesh {id}"));
    match e {
        GeometryError::RackTipRadius { side, .. } => field(gear(side), "rack_tip_radius_coeff"),
        GeometryError::Undercut { side, .. } | GeometryError::PointedTooth { side, .. } => {
            field(gear(side), "profile_shift")
        }
        GeometryError::TipClearance { side, .. } => {
            let (path, _) = field(other(side), "dedendum_coeff");
            (path, format!("the tip of {} in mesh {id}", gear(side)))
        }
        GeometryError::Bore { .. }
        | GeometryError::Mismatch(_)
        | GeometryError::NoWorkingAngle(_)
        | GeometryError::CentreDistance { .. }
        | GeometryError::NoOverlap { .. }
        | GeometryError::Interference { .. }
        | GeometryError::ContactRatio(_) => (
            format!("meshes.{id}"),
            format!("gears {} and {}", m.driver, m.driven),
        ),
    }
}

/// The layout must be the pair's: centres `center_m` apart by the working centre distance,
/// and the line of action at psi = phi + sigma (90 deg - alpha_w) (MODEL.md section 1), with
/// phi the centre line's angle and sigma -1 for a clockwise driver.
fn check_layout(c: &mut Checker, id: &str, m: &Mesh, (g1, g2): (&Gear, &Gear), p: &PairGeometry) {
    let [dx, dy] = [
        g2.center_m[0] - g1.center_m[0],
        g2.center_m[1] - g1.center_m[1],
    ];
    let distance_m = dx.hypot(dy);
    let off_m = (distance_m - p.centre_distance_m).abs();
    if off_m.is_nan() || off_m > LAYOUT_AGREEMENT * p.centre_distance_m {
        c.fail(
            &format!("gears.{}.center_m", m.driven),
            format!(
                "{} and {} are {distance_m:.9} m apart, but mesh {id} has a working centre distance of {:.12} m: place the centres that far apart",
                m.driver, m.driven, p.centre_distance_m
            ),
        );
        return;
    }
    let sigma = g1.rotation.sign();
    let psi = dy.atan2(dx) + sigma * (std::f64::consts::FRAC_PI_2 - p.working_pressure_angle_rad);
    // The same direction, whatever multiple of 2 pi apart.
    let (sin, cos) = (m.line_of_action_rad - psi).sin_cos();
    let off_rad = sin.atan2(cos).abs();
    if off_rad.is_nan() || off_rad > LAYOUT_AGREEMENT {
        c.fail(
            &format!("meshes.{id}.line_of_action_rad"),
            format!(
                "{} given, but the layout (centre line at {:.9} rad, a {} driver, working pressure angle {:.9} deg) gives psi = {psi:.15}",
                m.line_of_action_rad,
                dy.atan2(dx),
                if sigma < 0.0 { "clockwise" } else { "counter-clockwise" },
                p.working_pressure_angle_rad.to_degrees()
            ),
        );
    }
}

/// Stiffness fields the chosen model does not read: warned, not refused, so that one scenario
/// can be run under every stiffness model (--set).
fn unused_fields(id: &str, m: &Mesh) -> Vec<String> {
    let model = m.stiffness.model;
    let mut out = Vec::new();
    if model != StiffnessModel::Rectangular {
        for (f, v) in [
            ("k_single_N_m", m.k_single_N_m),
            ("k_double_N_m", m.k_double_N_m),
        ] {
            if v.is_some() {
                out.push(format!(
                    "meshes.{id}.{f} is not used: stiffness.model = \"{}\" derives the stiffness",
                    model.name()
                ));
            }
        }
    }
    if model != StiffnessModel::Table {
        let st = &m.stiffness;
        for (f, given) in [
            ("sigma", st.sigma.is_some()),
            ("s_mm", st.s_mm.is_some()),
            ("k_N_m", st.k_N_m.is_some()),
        ] {
            if given {
                out.push(format!(
                    "meshes.{id}.stiffness.{f} is not used: stiffness.model = \"{}\", not \"table\"",
                    model.name()
                ));
            }
        }
    }
    out
}

/// A mesh's stiffness before the contact model is applied: the two levels of a rectangular
/// wave, or a pair stiffness along the path.
#[derive(Debug, Clone, PartialEq)]
enum Stiffness {
    Wave {
        k_single_n_m: f64,
        k_double_n_m: f64,
    },
    Pairs(PairStiffness),
}

/// The stiffness model's pass: the given wave, ISO 6336's, the potential-energy table or a
/// user table, with the notes each makes about its validity.
fn stiffness(
    c: &mut Checker,
    id: &str,
    m: &Mesh,
    (eps, beta_rad): (f64, f64),
    geometry: Option<&PairGeometry>,
    gears: &MeshGears,
    static_force_n: f64,
) -> Option<(Stiffness, Vec<String>)> {
    let (t1, t2) = (&gears.derived.0.tooth, &gears.derived.1.tooth);
    match m.stiffness.model {
        StiffnessModel::Rectangular => rectangular(c, id, m).map(|s| (s, Vec::new())),
        StiffnessModel::Iso6336 => {
            // ISO reads the gears in the normal section (spur: the same teeth).
            let (n1, n2) = (tooth(gears.given.0), tooth(gears.given.1));
            let iso = iso6336::iso6336_helical(geometry?, &n1, &n2, static_force_n, beta_rad);
            let notes = iso
                .warnings
                .iter()
                .map(|w| format!("meshes.{id}: ISO 6336: {w}"));
            let wave = Stiffness::Wave {
                k_single_n_m: iso.k_single_n_m,
                k_double_n_m: iso.k_double_n_m,
            };
            Some((wave, notes.collect()))
        }
        StiffnessModel::PotentialEnergy => {
            let opts = pe_options(c, id, m, gears.given)?;
            let (table, warnings) = pe::table(geometry?, t1, t2, opts);
            let notes = warnings
                .into_iter()
                .map(|w| format!("meshes.{id}: potential energy: {w}"));
            let pairs = Stiffness::Pairs(PairStiffness::Chebyshev(Box::new(table)));
            Some((pairs, notes.collect()))
        }
        StiffnessModel::Table => {
            table(c, id, m, eps, geometry).map(|t| (Stiffness::Pairs(t), Vec::new()))
        }
    }
}

/// The given rectangular wave: both levels are required.
fn rectangular(c: &mut Checker, id: &str, m: &Mesh) -> Option<Stiffness> {
    if let (Some(k_s), Some(k_d)) = (m.k_single_N_m, m.k_double_N_m) {
        return Some(Stiffness::Wave {
            k_single_n_m: k_s,
            k_double_n_m: k_d,
        });
    }
    for (f, v) in [
        ("k_single_N_m", m.k_single_N_m),
        ("k_double_N_m", m.k_double_N_m),
    ] {
        if v.is_none() {
            c.fail(&format!("meshes.{id}.{f}"), "missing: required by stiffness.model = \"rectangular\" (the default); or choose iso6336 or potential_energy with the gears' geometry".into());
        }
    }
    None
}

/// The potential-energy conventions, defaults filled in; the fillet-foundation term needs
/// both gears' bores.
fn pe_options(
    c: &mut Checker,
    id: &str,
    m: &Mesh,
    (s1, s2): (&Gear, &Gear),
) -> Option<pe::PeOptions> {
    let defaults = pe::PeOptions::default();
    let opts = pe::PeOptions {
        root_segment: m.stiffness.root_segment.unwrap_or(defaults.root_segment),
        foundation: m.stiffness.foundation.unwrap_or(defaults.foundation),
        theta_f: m.stiffness.theta_f.unwrap_or(defaults.theta_f),
        load_distance: m.stiffness.load_distance.unwrap_or(defaults.load_distance),
    };
    if !opts.foundation {
        return Some(opts);
    }
    let mut ok = true;
    for (gid, g) in [(&m.driver, s1), (&m.driven, s2)] {
        let at = format!("gears.{gid}.bore_radius_m");
        let Some(bore_m) = g.bore_radius_m else {
            ok = false;
            c.fail(
                &at,
                format!("missing: required by meshes.{id}.stiffness.model = \"potential_energy\" (the fillet-foundation term); or set meshes.{id}.stiffness.foundation = false"),
            );
            continue;
        };
        let h_fi = tooth(g).root_radius_m() / bore_m;
        let thinnest = pe::SAINSOT_H_FI.0;
        if h_fi < thinnest {
            ok = false;
            c.fail(
                &at,
                format!("root / bore radius {h_fi:.3} < {thinnest}: a rim this thin is outside the fillet-foundation model of meshes.{id} (Sainsot 2004, fitted for {thinnest} to {}); give a bore of at most {:.6e} m, or set meshes.{id}.stiffness.foundation = false", pe::SAINSOT_H_FI.1, tooth(g).root_radius_m() / thinnest),
            );
        }
    }
    ok.then_some(opts)
}

/// The contact model's pass: a wave stays a wave for the whole mesh and becomes its stepped
/// pair table (R1) per pair; a pair stiffness is one whole-mesh spring or a spring per pair.
/// Reliefs are added by their own pass.
fn force_law(contact: ContactModel, stiffness: Stiffness) -> DerivedLaw {
    match (contact, stiffness) {
        (
            ContactModel::WholeMesh,
            Stiffness::Wave {
                k_single_n_m,
                k_double_n_m,
            },
        ) => DerivedLaw::Wave {
            k_single_n_m,
            k_double_n_m,
        },
        (
            ContactModel::PerPair,
            Stiffness::Wave {
                k_single_n_m,
                k_double_n_m,
            },
        ) => DerivedLaw::PerPair {
            stiffness: PairStiffness::Stepped {
                k_single_n_m,
                k_double_n_m,
            },
            reliefs: Vec::new(),
            lead: Lead::Whole,
        },
        (ContactModel::WholeMesh, Stiffness::Pairs(s)) => DerivedLaw::WholeMeshTable(s),
        (ContactModel::PerPair, Stiffness::Pairs(stiffness)) => DerivedLaw::PerPair {
            stiffness,
            reliefs: Vec::new(),
            lead: Lead::Whole,
        },
    }
}

/// The contact ratio a law can model: a two-zone wave (also as a stepped pair table, and as
/// the slices of a helical pair) needs 1 < eps_alpha < 2; every law at most [`MAX_PAIRS`]
/// pairs in the zone, eps_gamma < MAX_PAIRS for a helical pair.
fn check_contact_ratio(
    c: &mut Checker,
    id: &str,
    law: &DerivedLaw,
    eps: f64,
    helix: Option<&HelicalMesh>,
) {
    let two_zone = match law {
        DerivedLaw::Wave { .. } => true,
        DerivedLaw::WholeMeshTable(s) | DerivedLaw::PerPair { stiffness: s, .. } => {
            matches!(s, PairStiffness::Stepped { .. })
        }
    };
    let at = format!("meshes.{id}.contact_ratio");
    if two_zone && !(eps > 1.0 && eps < 2.0) {
        c.fail(
            &at,
            format!("contact ratio {eps} outside (1, 2): the rectangular wave has one single- and one double-contact zone; use stiffness.model = \"potential_energy\" or \"table\" for higher contact ratios"),
        );
    }
    if eps >= MAX_PAIRS as f64 {
        c.fail(
            &at,
            format!("contact ratio {eps} >= {MAX_PAIRS}: at most {MAX_PAIRS} pairs are modelled"),
        );
    }
    if let Some(h) = helix
        && eps < MAX_PAIRS as f64
        && h.total_ratio() >= MAX_PAIRS as f64
    {
        c.fail(
            &at,
            format!(
                "total contact ratio eps_alpha + eps_beta = {eps:.4} + {:.4} >= {MAX_PAIRS}: at most {MAX_PAIRS} helical pairs are modelled at once; narrow the face width or reduce the helix angle",
                h.overlap_ratio
            ),
        );
    }
}

/// One physical relief must not be entered twice: eq. (5) only with the whole-mesh model (and
/// only where there is a double-contact zone to put it in), tip and root relief only per pair.
fn check_modification_and_relief(c: &mut Checker, id: &str, m: &Mesh, eps: f64) {
    let per_pair = m.contact.model == ContactModel::PerPair;
    let rho = format!("meshes.{id}.modification.rho_um");
    if per_pair && m.modification.rho_um > 0.0 {
        c.fail(
            &rho,
            "the eq. (5) whole-mesh modification cannot be used with contact.model = \"per_pair\"; give the relief as relief.driver_tip / driven_tip / driver_root / driven_root".into(),
        );
    }
    if !per_pair && m.modification.rho_um > 0.0 && eps >= 2.0 {
        c.fail(
            &rho,
            format!("eq. (5) places the modification in the double-contact zone of a two-zone wave; the contact ratio {eps:.6} >= 2 has none. Use contact.model = \"per_pair\" with relief"),
        );
    }
    if !per_pair && m.contact.pair_forces {
        c.fail(
            &format!("meshes.{id}.contact.pair_forces"),
            "per-pair forces need contact.model = \"per_pair\" (the whole-mesh model has one spring for all pairs)".into(),
        );
    }
    if let Some(crowning) = &m.lead_crowning {
        let at = format!("meshes.{id}.lead_crowning.amount_um");
        if !per_pair {
            c.fail(
                &at,
                "lead crowning needs contact.model = \"per_pair\" (each slice of a pair its own spring)".into(),
            );
        }
        c.range(&at, crowning.amount_um, PLAUSIBLE.modification_um, "um");
    }
    if !per_pair {
        for (name, _) in m.relief.given() {
            c.fail(
                &format!("meshes.{id}.relief.{name}"),
                "tip and root relief needs contact.model = \"per_pair\" (the whole-mesh model takes modification.rho_um, eq. 5)".into(),
            );
        }
    }
}

/// A relief in normalised path units (C1, C2).
fn relief(
    c: &mut Checker,
    id: &str,
    name: &str,
    r: &ReliefSpec,
    eps: f64,
    pair: Option<&PairGeometry>,
) -> Option<Relief> {
    let at = |f: &str| format!("meshes.{id}.relief.{name}.{f}");
    c.range(
        &at("amount_um"),
        r.amount_um,
        PLAUSIBLE.modification_um,
        "um",
    );
    let length = match (r.length_mm, r.length_fraction) {
        (Some(_), Some(_)) => {
            c.fail(
                &at("length_mm"),
                "give length_mm or length_fraction, not both".into(),
            );
            return None;
        }
        (Some(mm), None) => {
            let Some(p_b) = pair.map(|p| p.base_pitch_m) else {
                // Relief needs per_pair, which derives the geometry; kept as an error, not a
                // silently dropped relief, should that ever change.
                c.fail(
                    &at("length_mm"),
                    "a length in mm needs the gears' geometry (for the base pitch): give length_fraction instead".into(),
                );
                return None;
            };
            if !c.finite(&at("length_mm"), mm) {
                return None;
            }
            mm * 1e-3 / p_b
        }
        (None, f) => {
            let f = f.unwrap_or(1.0);
            if c.finite(&at("length_fraction"), f) && !(f > 0.0 && f <= 1.0) {
                c.fail(
                    &at("length_fraction"),
                    format!("fraction of the double-contact length must be in (0, 1], got {f}"),
                );
                return None;
            }
            f * (eps - 1.0)
        }
    };
    if !(length > 0.0 && length < eps) {
        c.fail(
            &at("length_mm"),
            format!("relief length {length:.4} base pitches must be in (0, eps = {eps:.4})"),
        );
        return None;
    }
    let end = match name {
        "driver_tip" | "driven_root" => ReliefEnd::Exit,
        _ => ReliefEnd::Entry,
    };
    Some(Relief {
        end,
        amount_m: r.amount_um * 1e-6,
        length,
        shape: r.shape,
    })
}

/// A user table k(sigma), pass by pass: its positions in base pitches, its values, ascending
/// nodes, a table that covers the path, plausible values.
fn table(
    c: &mut Checker,
    id: &str,
    m: &Mesh,
    eps: f64,
    pair: Option<&PairGeometry>,
) -> Option<PairStiffness> {
    let at = |f: &str| format!("meshes.{id}.stiffness.{f}");
    let st = &m.stiffness;
    let sigma = table_positions(c, &at, st, pair)?;
    let k = table_values(c, &at, st, sigma.len())?;
    check_ascending(c, &at("sigma"), &sigma)?;
    check_covers_path(c, &at, st, &sigma, eps, pair)?;
    for v in k {
        c.range(&at("k_N_m"), *v, PLAUSIBLE.stiffness_n_m, "N/m");
    }
    Some(PairStiffness::Linear {
        sigma,
        k_n_m: k.clone(),
    })
}

/// The table's positions as sigma (base pitches from the start of contact): given as sigma,
/// or as mm along the line of action through the base pitch.
fn table_positions(
    c: &mut Checker,
    at: &dyn Fn(&str) -> String,
    st: &super::schema::Stiffness,
    pair: Option<&PairGeometry>,
) -> Option<Vec<f64>> {
    if st.file.is_some() {
        // Files are read (and inlined) when a scenario file is loaded, not by --set or an axis.
        c.fail(
            &at("file"),
            "a table file is read when the scenario file is loaded; it cannot be set by --set or a campaign axis".into(),
        );
        return None;
    }
    match (&st.sigma, &st.s_mm) {
        (Some(_), Some(_)) => {
            c.fail(&at("s_mm"), "give sigma or s_mm, not both".into());
            None
        }
        (Some(s), None) => Some(s.clone()),
        (None, Some(mm)) => {
            let Some(p) = pair else {
                c.fail(
                    &at("s_mm"),
                    "positions in mm need the gears' geometry (for the base pitch): give sigma in base pitches instead".into(),
                );
                return None;
            };
            Some(mm.iter().map(|x| x * 1e-3 / p.base_pitch_m).collect())
        }
        (None, None) => {
            c.fail(&at("sigma"), "stiffness.model = \"table\" needs sigma = [...] (path positions in base pitches from the start of contact, 0 to eps) or s_mm = [...] (mm along the line of action), and k_N_m = [...]; or file = \"table.csv\"".into());
            None
        }
    }
}

/// The table's stiffness values: as many as positions, at least two.
fn table_values<'a>(
    c: &mut Checker,
    at: &dyn Fn(&str) -> String,
    st: &'a super::schema::Stiffness,
    positions: usize,
) -> Option<&'a Vec<f64>> {
    let Some(k) = &st.k_N_m else {
        c.fail(
            &at("k_N_m"),
            "missing: the pair stiffness at each position [N/m]".into(),
        );
        return None;
    };
    if positions != k.len() || positions < 2 {
        c.fail(
            &at("k_N_m"),
            format!(
                "needs as many values as sigma (at least 2); got {} and {positions}",
                k.len(),
            ),
        );
        return None;
    }
    Some(k)
}

/// Nodes must ascend strictly (NaN never ascends).
fn check_ascending(c: &mut Checker, path: &str, sigma: &[f64]) -> Option<()> {
    if let Some(i) = sigma.iter().position(|x| !x.is_finite()) {
        c.fail(
            path,
            format!("position {i} is {}: positions must be finite", sigma[i]),
        );
        return None;
    }
    let Some(w) = sigma
        .windows(2)
        .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    else {
        return Some(());
    };
    c.fail(
        path,
        format!(
            "positions must ascend strictly: {} then {}",
            sigma[w],
            sigma[w + 1]
        ),
    );
    None
}

/// The table must cover the path [0, eps] (nodes beyond it are allowed and never reached);
/// the error is told in the unit the table was given in.
fn check_covers_path(
    c: &mut Checker,
    at: &dyn Fn(&str) -> String,
    st: &super::schema::Stiffness,
    sigma: &[f64],
    eps: f64,
    pair: Option<&PairGeometry>,
) -> Option<()> {
    // 1e-9 of eps forgives the round-off of a table written from this path.
    let cover = 1e-9 * eps;
    let (first, last) = (*sigma.first()?, *sigma.last()?);
    if first <= cover && last >= eps - cover {
        return Some(());
    }
    let (field, unit, scale) = match pair {
        Some(p) if st.s_mm.is_some() => ("s_mm", "mm", p.base_pitch_m * 1e3),
        _ => ("sigma", "base pitches", 1.0),
    };
    c.fail(
        &at(field),
        format!(
            "must cover the path of contact, 0 to {:.9} {unit} (contact ratio {eps:.9}); the table covers {} to {}",
            eps * scale,
            first * scale,
            last * scale
        ),
    );
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::SourceMap;

    /// A mesh from TOML: the required fields, then `extra`.
    fn mesh(extra: &str) -> Mesh {
        let text = format!(
            "driver = \"g1\"\ndriven = \"g2\"\nline_of_action_rad = 0.3490658503988659\ndamping_Ns_m = 1e3\nhalf_backlash_m = 1e-5\n{extra}"
        );
        toml::from_str(&text).unwrap()
    }

    /// Runs `pass` with a fresh checker; returns its result and the fields it failed.
    fn checked<T>(pass: impl FnOnce(&mut Checker) -> T) -> (T, Vec<String>) {
        let map = SourceMap::new("", "test.toml").unwrap();
        let mut c = Checker::new(&map, &[]);
        let out = pass(&mut c);
        let fields = if c.is_clean() {
            Vec::new()
        } else {
            c.into_errors()
                .0
                .into_iter()
                .map(|e| e.field.unwrap_or_default())
                .collect()
        };
        (out, fields)
    }

    const WAVE: Stiffness = Stiffness::Wave {
        k_single_n_m: 3e8,
        k_double_n_m: 5e8,
    };

    #[test]
    fn force_law_pass_maps_stiffness_and_contact_to_one_law() {
        assert_eq!(
            force_law(ContactModel::WholeMesh, WAVE),
            DerivedLaw::Wave {
                k_single_n_m: 3e8,
                k_double_n_m: 5e8
            }
        );
        // A wave per pair is its stepped pair table (R1).
        assert_eq!(
            force_law(ContactModel::PerPair, WAVE),
            DerivedLaw::PerPair {
                stiffness: PairStiffness::Stepped {
                    k_single_n_m: 3e8,
                    k_double_n_m: 5e8
                },
                reliefs: Vec::new(),
                lead: Lead::Whole,
            }
        );
        let table = PairStiffness::Constant(2e8);
        assert_eq!(
            force_law(ContactModel::WholeMesh, Stiffness::Pairs(table.clone())),
            DerivedLaw::WholeMeshTable(table.clone())
        );
        assert!(matches!(
            force_law(ContactModel::PerPair, Stiffness::Pairs(table)),
            DerivedLaw::PerPair {
                stiffness: PairStiffness::Constant(_),
                ..
            }
        ));
    }

    #[test]
    fn contact_ratio_pass_bounds_each_law() {
        let wave = force_law(ContactModel::WholeMesh, WAVE);
        let stepped = force_law(ContactModel::PerPair, WAVE);
        let table = DerivedLaw::WholeMeshTable(PairStiffness::Constant(2e8));
        let at = ["meshes.m1.contact_ratio".to_string()];
        for (law, eps, fails) in [
            (&wave, 1.6, false),
            (&wave, 2.1, true),
            (&stepped, 2.1, true),
            (&table, 2.1, false),
            (&table, MAX_PAIRS as f64, true),
        ] {
            let ((), fields) = checked(|c| check_contact_ratio(c, "m1", law, eps, None));
            assert_eq!(!fields.is_empty(), fails, "{law:?} at eps {eps}");
            if fails {
                assert_eq!(fields[..1], at[..]);
            }
        }
    }

    #[test]
    fn unused_fields_are_warned_by_name() {
        let m = mesh("k_single_N_m = 3e8\nstiffness = { model = \"iso6336\", sigma = [0.0, 1.0] }");
        let w = unused_fields("m1", &m);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("meshes.m1.k_single_N_m") && w[0].contains("\"iso6336\""));
        assert!(w[1].contains("meshes.m1.stiffness.sigma"));
        assert!(unused_fields("m1", &mesh("k_single_N_m = 3e8")).is_empty());
    }

    #[test]
    fn a_given_contact_ratio_is_used_where_no_geometry_is() {
        let g = gear_of(&toml::from_str(GEAR).unwrap(), false);
        let given = mesh("contact_ratio = 1.6\nk_single_N_m = 3e8");
        let layout = laid_out();
        let (out, fields) = checked(|c| contact_geometry(c, "m1", &given, &pair_of(&g, &layout)));
        assert_eq!((out, fields), (Some((1.6, None)), Vec::<String>::new()));
        // Not a number (validation has said so at the field too): no mesh.
        let nan = mesh("contact_ratio = nan\nk_single_N_m = 3e8");
        let (out, fields) = checked(|c| contact_geometry(c, "m1", &nan, &pair_of(&g, &layout)));
        assert_eq!(
            (out, fields),
            (None, vec!["meshes.m1.contact_ratio".to_string()])
        );
    }

    #[test]
    fn a_given_contact_ratio_must_agree_with_the_geometry() {
        let g = gear_of(&toml::from_str(GEAR).unwrap(), true);
        let m = mesh("contact_ratio = 1.2\nstiffness = { model = \"iso6336\" }");
        let layout = laid_out();
        let (out, fields) = checked(|c| contact_geometry(c, "m1", &m, &pair_of(&g, &layout)));
        let (eps, geometry) = out.expect("the geometry's contact ratio");
        assert!(eps > 1.5 && eps < 1.8 && geometry.is_some(), "{eps}");
        assert_eq!(fields, ["meshes.m1.contact_ratio"]);
    }

    #[test]
    fn rectangular_needs_both_levels() {
        let (out, fields) = checked(|c| rectangular(c, "m1", &mesh("k_single_N_m = 3e8")));
        assert_eq!(out, None);
        assert_eq!(fields, ["meshes.m1.k_double_N_m"]);
    }

    #[test]
    fn the_fillet_foundation_needs_both_bores() {
        let m = mesh("stiffness = { model = \"potential_energy\" }");
        let with_bore: Gear = toml::from_str(&format!("{GEAR}bore_radius_m = 0.01\n")).unwrap();
        let without: Gear = toml::from_str(GEAR).unwrap();
        let (out, fields) = checked(|c| pe_options(c, "m1", &m, (&with_bore, &without)));
        assert!(out.is_none());
        assert_eq!(fields, ["gears.g2.bore_radius_m"]);
        let off = mesh("stiffness = { model = \"potential_energy\", foundation = false }");
        let (out, fields) = checked(|c| pe_options(c, "m1", &off, (&without, &without)));
        assert!(out.is_some() && fields.is_empty());
        // A rim thinner than the fitted range (root 41.25 mm / bore 40 mm = 1.03 < 1.4).
        let rim: Gear = toml::from_str(&format!("{GEAR}bore_radius_m = 0.04\n")).unwrap();
        let (out, fields) = checked(|c| pe_options(c, "m1", &m, (&with_bore, &rim)));
        assert!(out.is_none());
        assert_eq!(fields, ["gears.g2.bore_radius_m"]);
    }

    #[test]
    fn table_passes_name_their_field() {
        let at = |f: &str| format!("meshes.m1.stiffness.{f}");
        let st = |extra: &str| mesh(&format!("[stiffness]\nmodel = \"table\"\n{extra}")).stiffness;
        // Positions: sigma or s_mm, not both, not neither; mm need the geometry.
        for (extra, field) in [
            (
                "sigma = [0.0, 2.0]\ns_mm = [0.0, 1.0]",
                "meshes.m1.stiffness.s_mm",
            ),
            ("k_N_m = [1e8, 1e8]", "meshes.m1.stiffness.sigma"),
            ("s_mm = [0.0, 1.0]", "meshes.m1.stiffness.s_mm"),
            ("file = \"k.csv\"", "meshes.m1.stiffness.file"),
        ] {
            let (out, fields) = checked(|c| table_positions(c, &at, &st(extra), None));
            assert_eq!((out, fields), (None, vec![field.to_string()]), "{extra}");
        }
        // Values: as many as positions, at least two.
        let s = st("k_N_m = [1e8, 2e8, 3e8]");
        let (out, fields) = checked(|c| table_values(c, &at, &s, 2));
        assert_eq!((out, fields), (None, vec![at("k_N_m")]));
        assert!(checked(|c| table_values(c, &at, &s, 3)).0.is_some());
        // Ascending, NaN included.
        for (sigma, ok) in [
            (vec![0.0, 1.0, 2.0], true),
            (vec![0.0, 1.0, 1.0], false),
            (vec![0.0, f64::NAN], false),
        ] {
            let (out, fields) = checked(|c| check_ascending(c, &at("sigma"), &sigma));
            assert_eq!(out.is_some(), ok, "{sigma:?}");
            assert_eq!(fields.is_empty(), ok);
        }
        // Coverage of [0, eps], to 1e-9 of eps.
        let s = st("");
        for (sigma, ok) in [
            (vec![0.0, 1.7], true),
            (vec![0.0, 1.7 - 1e-10], true),
            (vec![0.1, 1.7], false),
            (vec![0.0, 1.6], false),
        ] {
            let (out, fields) = checked(|c| check_covers_path(c, &at, &s, &sigma, 1.7, None));
            assert_eq!(out.is_some(), ok, "{sigma:?}");
            assert_eq!(fields, if ok { vec![] } else { vec![at("sigma")] });
        }
    }

    /// A gear of 30 teeth, module 3 mm, with its mass and inertia given.
    const GEAR: &str = "teeth = 30\nmodule_m = 0.003\nface_width_m = 0.02\nmass_kg = 1.0\npolar_inertia_kgm2 = 1e-3\ncenter_m = [0.0, 0.0]\nrotation = \"cw\"\nsupport = { kx_N_m = 1e8, ky_N_m = 1e8, kz_N_m = 1e8, cx_Ns_m = 0.0, cy_Ns_m = 0.0, cz_Ns_m = 0.0 }\nbase_radius_m = 0.0422862\n";

    fn gear_of(g: &Gear, uses_geometry: bool) -> DerivedGear {
        checked(|c| gear(c, "g1", g, uses_geometry)).0
    }

    /// GEAR and its copy laid out as a pair: the copy at the standard centre distance (90 mm)
    /// straight above, where the test mesh's line of action (20 deg, a clockwise driver) is.
    fn laid_out() -> (Gear, Gear) {
        let g: Gear = toml::from_str(GEAR).unwrap();
        let above = Gear {
            center_m: [0.0, 0.09],
            ..g.clone()
        };
        (g, above)
    }

    fn pair_of<'a>(d: &'a DerivedGear, given: &'a (Gear, Gear)) -> MeshGears<'a> {
        MeshGears {
            derived: (d, d),
            given: (&given.0, &given.1),
        }
    }
}
