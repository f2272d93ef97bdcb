//! The helical passes of validation (issue 23): each gear's tooth trace from its fields, and
//! each mesh's helical quantities from its pair, refused naming the fields when the gears of a
//! pair cannot mesh (unequal helix angles, equal hands, one half of a herringbone missing).

use super::check::{Checker, PLAUSIBLE};
use super::derive::DerivedGear;
use super::schema::{Gear, Mesh, Scenario};
use crate::gear::helical::{self, HelicalMesh, Trace};

/// Helix angles at or above this are refused [deg]: the transverse section degenerates as
/// beta -> 90 deg, and gears above 45 deg are crossed-axis or worm designs, not this model.
pub const MAX_HELIX_ANGLE_DEG: f64 = 45.0;
/// Two helix angles are equal to this relative tolerance: round-off of a typed value.
const HELIX_AGREEMENT: f64 = 1e-12;

/// The trace a gear's fields give (checked; Spur where they are in error, the checker says why).
pub(super) fn trace(c: &mut Checker, id: &str, g: &Gear) -> Trace {
    let at = |f: &str| format!("gears.{id}.{f}");
    let beta_deg = g.helix_angle_deg;
    if !c.finite(&at("helix_angle_deg"), beta_deg) {
        return Trace::Spur;
    }
    if !(0.0..MAX_HELIX_ANGLE_DEG).contains(&beta_deg) {
        c.fail(
            &at("helix_angle_deg"),
            format!("must be in [0, {MAX_HELIX_ANGLE_DEG}) deg, got {beta_deg}"),
        );
        return Trace::Spur;
    }
    if beta_deg == 0.0 {
        for (f, given) in [
            ("hand", g.hand.is_some()),
            ("double_helical", g.double_helical),
            ("gap_m", g.gap_m.is_some()),
        ] {
            if given {
                c.fail(
                    &at(f),
                    "given for a spur gear: set helix_angle_deg (> 0) as well, or remove it".into(),
                );
            }
        }
        return Trace::Spur;
    }
    let Some(hand) = g.hand else {
        c.fail(
            &at("hand"),
            format!("missing: a helical gear (helix_angle_deg = {beta_deg}) needs hand = \"left\" or \"right\""),
        );
        return Trace::Spur;
    };
    let beta_rad = beta_deg.to_radians();
    if !g.double_helical {
        if g.gap_m.is_some() {
            c.fail(
                &at("gap_m"),
                "the gap between the halves needs double_helical = true".into(),
            );
        }
        return Trace::Helical { beta_rad, hand };
    }
    let gap_m = g.gap_m.unwrap_or(0.0);
    if g.gap_m.is_some() {
        c.range(&at("gap_m"), gap_m, (0.0, PLAUSIBLE.size_m.1), "m");
    }
    Trace::DoubleHelical {
        beta_rad,
        hand,
        gap_m,
    }
}

/// The helical quantities of a mesh of transverse contact ratio `eps_alpha`, or None for a
/// spur pair; refused (Err) when its gears cannot mesh. `alpha_t_rad` is the transverse
/// pressure angle of the pair's gears.
pub(super) fn mesh(
    c: &mut Checker,
    m: &Mesh,
    (t1, t2): (Trace, Trace),
    (g1, g2): (&Gear, &Gear),
    eps_alpha: f64,
    alpha_t_rad: f64,
) -> Result<Option<HelicalMesh>, ()> {
    let field = |g: &str, f: &str| format!("gears.{g}.{f}");
    let (i, j) = (&m.driver, &m.driven);
    let (double, beta, hand) = match (t1, t2) {
        (Trace::Spur, Trace::Spur) => return Ok(None),
        (Trace::Helical { beta_rad: b1, .. }, Trace::Helical { beta_rad, hand })
        | (
            Trace::DoubleHelical { beta_rad: b1, .. },
            Trace::DoubleHelical { beta_rad, hand, .. },
        ) => {
            if (b1 - beta_rad).abs() > HELIX_AGREEMENT * beta_rad.abs() {
                c.fail(
                    &field(j, "helix_angle_deg"),
                    format!(
                        "{} deg, but gears.{i}.helix_angle_deg is {} deg: gears that mesh need equal helix angles",
                        g2.helix_angle_deg, g1.helix_angle_deg
                    ),
                );
                return Err(());
            }
            (matches!(t2, Trace::DoubleHelical { .. }), beta_rad, hand)
        }
        _ => {
            let kind = |t: Trace| match t {
                Trace::Spur => "spur",
                Trace::Helical { .. } => "single helical",
                Trace::DoubleHelical { .. } => "double helical",
            };
            c.fail(
                &field(j, "helix_angle_deg"),
                format!(
                    "gear {j} is {}, but gear {i} is {}: the gears of a mesh need the same trace (both spur, both helical or both double_helical)",
                    kind(t2),
                    kind(t1)
                ),
            );
            return Err(());
        }
    };
    if g1.hand == Some(hand) {
        c.fail(
            &field(j, "hand"),
            format!(
                "\"{}\", and gears.{i}.hand is \"{}\" too: external gears mesh with opposite hands",
                hand.name(),
                hand.name()
            ),
        );
        return Err(());
    }
    let width_m = g1.face_width_m.min(g2.face_width_m);
    let helix_width_m = t2.helix_width_m(width_m);
    Ok(Some(HelicalMesh {
        beta_rad: beta,
        base_helix_rad: helical::base_helix_angle_rad(beta, alpha_t_rad),
        transverse_ratio: eps_alpha,
        overlap_ratio: helical::overlap_ratio(helix_width_m, beta, g1.module_m),
        driven_hand: hand,
        double,
    }))
}

/// Every mesh's pair of traces, before the topology: a pair of unequal helix angles also has
/// unequal base-radius and teeth ratios, which the topology would report without the cause.
pub(super) fn check_pairs(c: &mut Checker, sc: &Scenario, gears: &[DerivedGear]) {
    for m in sc.meshes.values() {
        let (Some(i), Some(j)) = (
            sc.gears.get_index_of(&m.driver),
            sc.gears.get_index_of(&m.driven),
        ) else {
            continue;
        };
        let traces = (gears[i].trace, gears[j].trace);
        let _ = mesh(
            c,
            m,
            traces,
            (&sc.gears[i], &sc.gears[j]),
            f64::NAN,
            f64::NAN,
        );
    }
}
