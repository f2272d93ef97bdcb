//! What the gear geometry determines, derived once during validation (CONTACT.md section 6):
//! base radii, masses and inertias of gears given by geometry, and per mesh the pair geometry,
//! the contact ratio and the stiffness model resolved to a wave or a per-pair table with its
//! reliefs. Given values that contradict the geometry are refused naming both.
//!
//! A mesh uses geometry when its stiffness model is not `rectangular`, its contact model is
//! `per_pair`, its contact ratio is omitted, or it gives a centre distance; a gear uses it when
//! it gives any tooth-geometry field or one of its meshes uses geometry. Everything else is the
//! scenario as before, value for value (existing scenarios give bit-identical results).

use super::schema::{ContactModel, Gear, Mesh, ReliefSpec, Scenario, StiffnessModel};
use super::validate::{Checker, PLAUSIBLE};
use crate::gear::contact::{PairStiffness, Relief, ReliefEnd};
use crate::gear::geometry::{
    self, CentreDistance, MAX_PAIRS, Material, PairGeometry, ToothGeometry,
};
use crate::gear::{iso6336, pe};
use crate::topology::Topology;

/// A given base radius must equal the geometry's to this relative tolerance (the contract's
/// 1e-9: a value typed with 10 digits passes, a different pressure angle does not).
pub const BASE_RADIUS_AGREEMENT: f64 = 1e-9;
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
    pub tooth: ToothGeometry,
}

#[derive(Debug, Clone, PartialEq)]
pub struct DerivedMesh {
    pub contact_ratio: f64,
    /// The pair geometry, when the mesh uses geometry.
    pub geometry: Option<PairGeometry>,
    pub stiffness: MeshStiffness,
    /// ISO 6336 values, for reports.
    pub iso: Option<iso6336::Iso6336>,
    /// Validity notes (warned at run start and stored in the run summary).
    pub warnings: Vec<String>,
}

/// A mesh's stiffness as the model consumes it.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshStiffness {
    /// MODEL.md's rectangular wave (given, or ISO 6336's I6).
    Wave {
        k_single_n_m: f64,
        k_double_n_m: f64,
    },
    /// Per tooth pair along the path, with reliefs (per-pair contact only).
    Pairs {
        stiffness: PairStiffness,
        reliefs: Vec<Relief>,
        per_pair: bool,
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
    let t = tooth(g);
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

/// Contact ratio, geometry and stiffness of every mesh.
pub(super) fn meshes(
    c: &mut Checker,
    sc: &Scenario,
    gears: &[DerivedGear],
    topo: &Topology,
) -> Vec<DerivedMesh> {
    let forces = topo.static_forces_n(sc.operating.input_torque_Nm);
    sc.meshes
        .iter()
        .enumerate()
        .map(|(s, (id, m))| {
            let (i, j) = topo.mesh_gears[s];
            mesh(
                c,
                id,
                m,
                (&gears[i], &gears[j]),
                forces[s],
                (&sc.gears[i], &sc.gears[j]),
            )
        })
        .collect()
}

fn mesh(
    c: &mut Checker,
    id: &str,
    m: &Mesh,
    (g1, g2): (&DerivedGear, &DerivedGear),
    static_force_n: f64,
    (s1, s2): (&Gear, &Gear),
) -> DerivedMesh {
    let at = |f: &str| format!("meshes.{id}.{f}");
    let mut out = DerivedMesh {
        contact_ratio: m.contact_ratio.unwrap_or(f64::NAN),
        geometry: None,
        stiffness: MeshStiffness::Wave {
            k_single_n_m: f64::NAN,
            k_double_n_m: f64::NAN,
        },
        iso: None,
        warnings: Vec::new(),
    };
    if needs_geometry(m) {
        let centre = m
            .center_distance_m
            .map_or(CentreDistance::FromShifts, CentreDistance::Given);
        match geometry::pair(&g1.tooth, &g2.tooth, centre, m.tip_shortening) {
            Ok(p) => {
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
                out.contact_ratio = p.contact_ratio;
                out.geometry = Some(p);
            }
            Err(e) => {
                c.fail(
                    &format!("meshes.{id}"),
                    format!("gears {} and {}: {e}", m.driver, m.driven),
                );
                return out;
            }
        }
    }
    let eps = out.contact_ratio;
    if !eps.is_finite() {
        c.fail(
            &at("contact_ratio"),
            "missing: give it, or the gears' geometry to derive it".into(),
        );
        return out;
    }
    let per_pair = m.contact.model == ContactModel::PerPair;
    check_modification_and_relief(c, id, m, per_pair);
    let model = m.stiffness.model;
    if model != StiffnessModel::Rectangular {
        // Not an error: one scenario can then be run under every stiffness model (--set).
        for (f, v) in [
            ("k_single_N_m", m.k_single_N_m),
            ("k_double_N_m", m.k_double_N_m),
        ] {
            if v.is_some() {
                out.warnings.push(format!(
                    "meshes.{id}.{f} is not used: stiffness.model = \"{}\" derives the stiffness",
                    model_name(model)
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
                out.warnings.push(format!(
                    "meshes.{id}.stiffness.{f} is not used: stiffness.model = \"{}\", not \"table\"",
                    model_name(model)
                ));
            }
        }
    }
    if !per_pair && m.modification.rho_um > 0.0 && (eps.is_nan() || eps >= 2.0) {
        c.fail(
            &format!("meshes.{id}.modification.rho_um"),
            format!("eq. (5) places the modification in the double-contact zone of a two-zone wave; the contact ratio {eps:.6} >= 2 has none. Use contact.model = \"per_pair\" with relief"),
        );
    }
    let wave = |k_s: f64, k_d: f64| {
        if per_pair {
            MeshStiffness::Pairs {
                stiffness: PairStiffness::Stepped {
                    k_single_n_m: k_s,
                    k_double_n_m: k_d,
                },
                reliefs: Vec::new(),
                per_pair,
            }
        } else {
            MeshStiffness::Wave {
                k_single_n_m: k_s,
                k_double_n_m: k_d,
            }
        }
    };
    out.stiffness = match model {
        StiffnessModel::Rectangular => {
            let (Some(k_s), Some(k_d)) = (m.k_single_N_m, m.k_double_N_m) else {
                for (f, v) in [
                    ("k_single_N_m", m.k_single_N_m),
                    ("k_double_N_m", m.k_double_N_m),
                ] {
                    if v.is_none() {
                        c.fail(&at(f), "missing: required by stiffness.model = \"rectangular\" (the default); or choose iso6336 or potential_energy with the gears' geometry".into());
                    }
                }
                return out;
            };
            wave(k_s, k_d)
        }
        StiffnessModel::Iso6336 => {
            let p = out.geometry.expect("iso6336 needs geometry");
            let iso = iso6336::iso6336(&p, &g1.tooth, &g2.tooth, static_force_n);
            out.warnings.extend(
                iso.warnings
                    .iter()
                    .map(|w| format!("meshes.{id}: ISO 6336: {w}")),
            );
            let s = wave(iso.k_single_n_m, iso.k_double_n_m);
            out.iso = Some(iso);
            s
        }
        StiffnessModel::PotentialEnergy => {
            let p = out.geometry.expect("potential_energy needs geometry");
            let defaults = pe::PeOptions::default();
            let opts = pe::PeOptions {
                root_segment: m.stiffness.root_segment.unwrap_or(defaults.root_segment),
                foundation: m.stiffness.foundation.unwrap_or(defaults.foundation),
                theta_f: m.stiffness.theta_f.unwrap_or(defaults.theta_f),
                load_distance: m.stiffness.load_distance.unwrap_or(defaults.load_distance),
            };
            if opts.foundation {
                for (gid, g) in [(&m.driver, s1), (&m.driven, s2)] {
                    if g.bore_radius_m.is_none() {
                        c.fail(
                            &format!("gears.{gid}.bore_radius_m"),
                            format!("missing: required by meshes.{id}.stiffness.model = \"potential_energy\" (the fillet-foundation term); or set meshes.{id}.stiffness.foundation = false"),
                        );
                    }
                }
                if s1.bore_radius_m.is_none() || s2.bore_radius_m.is_none() {
                    return out;
                }
            }
            let (table, warnings) = pe::table(&p, &g1.tooth, &g2.tooth, opts);
            out.warnings.extend(
                warnings
                    .into_iter()
                    .map(|w| format!("meshes.{id}: potential energy: {w}")),
            );
            MeshStiffness::Pairs {
                stiffness: PairStiffness::Chebyshev(Box::new(table)),
                reliefs: Vec::new(),
                per_pair,
            }
        }
        StiffnessModel::Table => match table(c, id, m, eps, out.geometry.as_ref()) {
            Some(t) => MeshStiffness::Pairs {
                stiffness: t,
                reliefs: Vec::new(),
                per_pair,
            },
            None => return out,
        },
    };
    // The rectangular wave has two zones: 1 < eps < 2.
    let two_zone = matches!(
        out.stiffness,
        MeshStiffness::Wave { .. }
            | MeshStiffness::Pairs {
                stiffness: PairStiffness::Stepped { .. },
                ..
            }
    );
    if two_zone && !(eps > 1.0 && eps < 2.0) {
        c.fail(
            &at("contact_ratio"),
            format!("contact ratio {eps} outside (1, 2): the rectangular wave has one single- and one double-contact zone; use stiffness.model = \"potential_energy\" or \"table\" for higher contact ratios"),
        );
    }
    if eps.is_nan() || eps >= MAX_PAIRS as f64 {
        c.fail(
            &at("contact_ratio"),
            format!("contact ratio {eps} >= {MAX_PAIRS}: at most {MAX_PAIRS} pairs are modelled"),
        );
    }
    if let MeshStiffness::Pairs { reliefs, .. } = &mut out.stiffness {
        *reliefs = m
            .relief
            .given()
            .into_iter()
            .filter_map(|(name, r)| relief(c, id, name, r, eps, out.geometry.as_ref()))
            .collect();
    }
    out
}

fn model_name(m: StiffnessModel) -> &'static str {
    match m {
        StiffnessModel::Rectangular => "rectangular",
        StiffnessModel::Iso6336 => "iso6336",
        StiffnessModel::PotentialEnergy => "potential_energy",
        StiffnessModel::Table => "table",
    }
}

/// One physical relief must not be entered twice: eq. (5) only with the whole-mesh model,
/// tip and root relief only per pair.
fn check_modification_and_relief(c: &mut Checker, id: &str, m: &Mesh, per_pair: bool) {
    if per_pair && m.modification.rho_um > 0.0 {
        c.fail(
            &format!("meshes.{id}.modification.rho_um"),
            "the eq. (5) whole-mesh modification cannot be used with contact.model = \"per_pair\"; give the relief as relief.driver_tip / driven_tip / driver_root / driven_root".into(),
        );
    }
    if !per_pair && m.contact.pair_forces {
        c.fail(
            &format!("meshes.{id}.contact.pair_forces"),
            "per-pair forces need contact.model = \"per_pair\" (the whole-mesh model has one spring for all pairs)".into(),
        );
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

/// A user table k(sigma): nodes ascending, covering the path, values plausible. Positions in
/// mm along the line of action (`s_mm`) become sigma through the base pitch.
fn table(
    c: &mut Checker,
    id: &str,
    m: &Mesh,
    eps: f64,
    pair: Option<&PairGeometry>,
) -> Option<PairStiffness> {
    let at = |f: &str| format!("meshes.{id}.stiffness.{f}");
    let st = &m.stiffness;
    if st.file.is_some() {
        // Files are read (and inlined) when a scenario file is loaded, not by --set or an axis.
        c.fail(
            &at("file"),
            "a table file is read when the scenario file is loaded; it cannot be set by --set or a campaign axis".into(),
        );
        return None;
    }
    let from_mm;
    let sigma = match (&st.sigma, &st.s_mm) {
        (Some(_), Some(_)) => {
            c.fail(&at("s_mm"), "give sigma or s_mm, not both".into());
            return None;
        }
        (Some(s), None) => s,
        (None, Some(mm)) => {
            let Some(p) = pair else {
                c.fail(
                    &at("s_mm"),
                    "positions in mm need the gears' geometry (for the base pitch): give sigma in base pitches instead".into(),
                );
                return None;
            };
            from_mm = mm
                .iter()
                .map(|x| x * 1e-3 / p.base_pitch_m)
                .collect::<Vec<_>>();
            &from_mm
        }
        (None, None) => {
            c.fail(&at("sigma"), "stiffness.model = \"table\" needs sigma = [...] (path positions in base pitches from the start of contact, 0 to eps) or s_mm = [...] (mm along the line of action), and k_N_m = [...]; or file = \"table.csv\"".into());
            return None;
        }
    };
    let Some(k) = &st.k_N_m else {
        c.fail(
            &at("k_N_m"),
            "missing: the pair stiffness at each position [N/m]".into(),
        );
        return None;
    };
    if sigma.len() != k.len() || sigma.len() < 2 {
        c.fail(
            &at("k_N_m"),
            format!(
                "needs as many values as sigma (at least 2); got {} and {}",
                k.len(),
                sigma.len()
            ),
        );
        return None;
    }
    if let Some(w) = sigma
        .windows(2)
        .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        c.fail(
            &at("sigma"),
            format!(
                "positions must ascend strictly: {} then {}",
                sigma[w],
                sigma[w + 1]
            ),
        );
        return None;
    }
    // The table must cover the path [0, eps] (nodes beyond it are allowed and never reached);
    // 1e-9 of eps forgives the round-off of a table written from this path.
    let cover = 1e-9 * eps;
    let (first, last) = (sigma[0], *sigma.last()?);
    if first > cover || last < eps - cover {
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
        return None;
    }
    for v in k {
        c.range(&at("k_N_m"), *v, PLAUSIBLE.stiffness_n_m, "N/m");
    }
    Some(PairStiffness::Linear {
        sigma: sigma.clone(),
        k_n_m: k.clone(),
    })
}
