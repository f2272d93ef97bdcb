//! `geardyn ste`: the static transmission error of a mesh under its design load over one mesh
//! cycle (CONTACT.md section 5), and the relief amount that minimises its peak-to-peak value.

use super::ScenarioArgs;
use crate::outln;
use geardyn::gear::contact::{PairMesh, PairStiffness, Ste};
use geardyn::gear::slices::{Lead, choose_slice_count};
use geardyn::gear::ste::{ReliefFamily, sweep};
use geardyn::model::{MeshModel, Model};
use geardyn::scenario::pair_table::{self, PairTable, PositionUnit};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Mesh id [default: the first mesh].
    #[arg(long)]
    mesh: Option<String>,
    /// Sweep the relief amount FROM:TO:STEP in um [default: 0 to 2 F / k_mean by 0.1 um]. The
    /// family is the mesh's own reliefs scaled together, or equal linear long relief on both
    /// tips if it has none; a helical pair is taken as slices across the face.
    #[arg(long, value_name = "FROM:TO:STEP")]
    relief_sweep: Option<String>,
    /// Make the mesh's transverse section helical with each overlap ratio eps_beta =
    /// FROM:TO:STEP (0: spur) and print the STE of each (no relief): STE against the overlap
    /// ratio. With --plot, its p2p is drawn against eps_beta instead of the relief amount.
    #[arg(long, value_name = "FROM:TO:STEP")]
    overlap_sweep: Option<String>,
    /// Draw STE over the cycle and p2p against relief (.png or .svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Write the mesh's pair stiffness k(sigma) as CSV, the format `stiffness.file` reads
    /// (edit it, or hand it to `stiffness.model = "table"`). Sampled at equal intervals: the
    /// jumps of a stepped (rectangular) table become ramps one interval wide.
    #[arg(long, value_name = "FILE.csv")]
    pair_table: Option<PathBuf>,
    /// Intervals of the written pair table, equal in sigma.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=9999))]
    pair_table_intervals: u32,
}

/// The mesh's pair stiffness at `n` equal intervals of [0, eps] (the ends included).
fn pair_table(mesh: &PairMesh, n: u32) -> PairTable {
    let position: Vec<f64> = (0..=n)
        .map(|i| mesh.eps * f64::from(i) / f64::from(n))
        .collect();
    let k_n_m = position.iter().map(|&s| mesh.k_at(s)).collect();
    PairTable {
        unit: PositionUnit::Sigma,
        position,
        k_n_m,
    }
}

/// The mesh as tooth pairs: its own, or the stepped table of its rectangular wave (R1).
fn pair_mesh(m: &MeshModel) -> anyhow::Result<PairMesh> {
    let c = &m.common;
    m.law
        .tooth_pairs(c.contact_ratio, c.period_s)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "mesh {}: the rectangular wave needs 1 < contact ratio < 2",
                c.id
            )
        })
}

/// FROM:TO:STEP of option `flag`: three numbers (`what` says their unit).
fn parse_range(s: &str, flag: &str, what: &str) -> anyhow::Result<(f64, f64, f64)> {
    let v: Vec<f64> = s
        .split(':')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow::anyhow!("{flag} `{s}`: {e} (expected FROM:TO:STEP {what})"))?;
    match v.as_slice() {
        [a, b, c] => Ok((*a, *b, *c)),
        _ => anyhow::bail!("{flag} `{s}`: expected FROM:TO:STEP {what}"),
    }
}

fn parse_sweep(s: &str) -> anyhow::Result<(f64, f64, f64)> {
    let (a, b, c) = parse_range(s, "--relief-sweep", "in um")?;
    Ok((a * 1e-6, b * 1e-6, c * 1e-6))
}

fn um(x: f64) -> String {
    format!("{:.4}", x * 1e6)
}

fn describe(s: &Ste) -> String {
    let min = s.u_m.iter().copied().fold(f64::INFINITY, f64::min);
    let max = s.u_m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let h: Vec<String> = s.harmonics_m.iter().map(|h| um(*h)).collect();
    format!(
        "{} to {} um, p2p {} um; mesh harmonics 1-{} [um]: {}",
        um(min),
        um(max),
        um(s.peak_to_peak_m),
        h.len(),
        h.join(" ")
    )
}

/// The mesh `--mesh` names, or the first.
fn select_mesh<'a>(model: &'a Model, id: Option<&str>) -> anyhow::Result<&'a MeshModel> {
    let Some(id) = id else {
        return Ok(&model.meshes[0]);
    };
    model
        .meshes
        .iter()
        .find(|m| m.common.id == id)
        .ok_or_else(|| {
            let known: Vec<&str> = model.meshes.iter().map(|m| m.common.id.as_str()).collect();
            anyhow::anyhow!("--mesh {id}: no such mesh (known: {})", known.join(", "))
        })
}

/// The default relief sweep's points: 0 to twice the static deflection by 0.1 um, or by a
/// thousandth of that where it is longer (high loads), so it stays far inside the bound.
const DEFAULT_SWEEP_POINTS: f64 = 1000.0;

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    // A bad --relief-sweep is refused before the scenario is compiled or any STE computed.
    let given = a.relief_sweep.as_deref().map(parse_sweep).transpose()?;
    if let Some(r) = given {
        geardyn::gear::ste::sweep_points(r).map_err(|e| anyhow::anyhow!("--relief-sweep: {e}"))?;
    }
    let overlap = a
        .overlap_sweep
        .as_deref()
        .map(|s| parse_range(s, "--overlap-sweep", "overlap ratios"))
        .transpose()?;
    let compiled = a.scenario.load()?;
    super::print_warnings(&compiled.model.warnings);
    let m = select_mesh(&compiled.model, a.mesh.as_deref())?;
    let mesh = pair_mesh(m)?;
    if let Some(range) = overlap {
        return overlap_main(&compiled.model, m, &mesh, range, a.plot.as_deref());
    }
    let f = m.common.static_force_n;
    let k_mean = mesh.k_mean_n_m();
    let sweep_mesh = header(m, &mesh)?;
    if m.law.modification().is_some_and(|md| md.rho_m > 0.0) {
        outln!("(the eq. (5) whole-mesh modification is not a tooth relief and is left out here)")?;
    }
    let own = mesh.ste(f);
    let bare = PairMesh {
        reliefs: Vec::new(),
        ..mesh.clone()
    };
    let none = bare.ste(f);
    outln!("STE without relief:      {}", describe(&none))?;
    if !mesh.reliefs.is_empty() {
        outln!("STE with the scenario's: {}", describe(&own))?;
    }
    let (_, eps_alpha) = transverse(&mesh);
    let family = ReliefFamily::of_mesh(&mesh).unwrap_or_else(|| ReliefFamily::long_tips(eps_alpha));
    let range = given.unwrap_or_else(|| {
        let to_m = 2.0 * f / k_mean;
        (0.0, to_m, (to_m / DEFAULT_SWEEP_POINTS).max(0.1e-6))
    });
    let swept = PairMesh {
        reliefs: Vec::new(),
        ..sweep_mesh
    };
    let s = sweep(&swept, &family, f, range)?;
    outln!(
        "relief sweep: {}, {} to {} um by {} um ({} points)",
        family.description,
        um(range.0),
        um(range.1),
        um(range.2),
        s.amounts_m.len()
    )?;
    outln!(
        "optimum: amount {} um: STE {}",
        um(s.optimum_amount_m),
        describe(&s.optimum)
    )?;
    if let Some(out) = &a.pair_table {
        let what = format!("mesh {} of {}", m.common.id, compiled.provenance.name);
        write_pair_table(out, &bare, a.pair_table_intervals, &what)?;
    }
    if let Some(out) = &a.plot {
        let scenario = (!mesh.reliefs.is_empty()).then_some(&own);
        draw(out, &m.common.id, f, [&none, &s.optimum], scenario, &s)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The spur pair stiffness of a mesh and its transverse contact ratio: a helical mesh's slices,
/// or the mesh itself.
fn transverse(mesh: &PairMesh) -> (PairStiffness, f64) {
    match &mesh.stiffness {
        PairStiffness::Sliced(h) => (h.spur.clone(), h.eps_alpha),
        other => (other.clone(), mesh.eps),
    }
}

/// The mesh's first lines: its ratios, load and stiffness, and for a helical pair or a crowned
/// one how its contact line is taken. Returns the mesh the relief sweep varies: a helical pair
/// always as slices (relief acts on each slice's profile), with the criterion's count when the
/// scenario's pair has none.
fn header(m: &MeshModel, mesh: &PairMesh) -> anyhow::Result<PairMesh> {
    let f = m.common.static_force_n;
    let id = &m.common.id;
    let k_mean = mesh.k_mean_n_m();
    let PairStiffness::Sliced(h) = &mesh.stiffness else {
        outln!(
            "mesh {id}: contact ratio {:.6}, design load {f:.1} N (nominal static force), mean stiffness {k_mean:.4e} N/m",
            mesh.eps
        )?;
        describe_lead(mesh)?;
        return Ok(mesh.clone());
    };
    outln!(
        "mesh {id}: helical, eps_alpha {:.6} + eps_beta {:.6} = eps_gamma {:.6}, design load {f:.1} N, mean stiffness {k_mean:.4e} N/m",
        h.eps_alpha,
        h.eps_beta,
        h.path()
    )?;
    describe_lead(mesh)?;
    if let Lead::Slices { .. } = mesh.lead {
        return Ok(mesh.clone());
    }
    // The sweep's slices: the criterion's count for the default family at the static
    // deflection's amount, a relief of the size the sweep centres on.
    let probe = PairMesh {
        reliefs: ReliefFamily::long_tips(h.eps_alpha)
            .apply(mesh, f / k_mean)
            .reliefs,
        ..mesh.clone()
    };
    let choice = choose_slice_count(&probe, 0.0, f);
    outln!(
        "(the relief sweep takes the pair as {} slices: the STE criterion's count with long tip relief of {} um)",
        choice.count,
        um(f / k_mean)
    )?;
    Ok(PairMesh {
        lead: Lead::Slices {
            count: choice.count,
            crowning_m: 0.0,
        },
        ..mesh.clone()
    })
}

/// How the pair's contact line is taken across the face width.
fn describe_lead(mesh: &PairMesh) -> anyhow::Result<()> {
    match mesh.lead {
        Lead::Whole if matches!(mesh.stiffness, PairStiffness::Sliced(_)) => outln!(
            "contact line: one spring per pair, the exact face-width integral (no relief, no crowning)"
        )?,
        Lead::Whole => {}
        Lead::Slices { count, crowning_m } => outln!(
            "contact line: {count} slices across the face, each its own spring with the relief at its profile position; lead crowning {} um",
            um(crowning_m)
        )?,
    }
    Ok(())
}

/// `--overlap-sweep`: the mesh's transverse section with each overlap ratio.
fn overlap_main(
    model: &Model,
    m: &MeshModel,
    mesh: &PairMesh,
    range: (f64, f64, f64),
    plot: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    let f = m.common.static_force_n;
    let (spur, eps_alpha) = transverse(mesh);
    let sweep =
        geardyn::gear::helical::overlap_sweep(&spur, eps_alpha, m.common.period_s, f, range)
            .map_err(|e| anyhow::anyhow!("--overlap-sweep: {e}"))?;
    // At this transverse section and face width, eps_beta = b tan(beta) / (pi m_t) (H3 with
    // m_n = m_t cos beta): each overlap ratio is one helix angle.
    let (g, h) = (&model.gears[m.common.driver], &model.gears[m.common.driven]);
    let m_t = 2.0 * g.pitch_radius_m / f64::from(g.teeth);
    let width = g.trace.helix_width_m(g.face_width_m.min(h.face_width_m));
    let beta_deg = |e: f64| (e * std::f64::consts::PI * m_t / width).atan().to_degrees();
    outln!(
        "mesh {}: its transverse section (eps_alpha {eps_alpha:.6}, m_t {:.6} mm, b {:.4} mm, no relief) at {f:.1} N, made helical with each overlap ratio (beta: the helix angle that gives it)",
        m.common.id,
        m_t * 1e3,
        width * 1e3
    )?;
    outln!(
        "{:>9} {:>9} {:>10} {:>12} {:>12}",
        "eps_beta",
        "beta_deg",
        "eps_gamma",
        "p2p_um",
        "harm1_um"
    )?;
    for (eps_beta, s) in &sweep {
        outln!(
            "{eps_beta:>9.4} {:>9.4} {:>10.4} {:>12} {:>12}",
            beta_deg(*eps_beta),
            eps_alpha + eps_beta,
            um(s.peak_to_peak_m),
            um(s.harmonics_m[0])
        )?;
    }
    if let Some(out) = plot {
        draw_overlap(out, &m.common.id, f, &sweep)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `--plot` of an overlap sweep: STE over the cycle at its first and last ratio and at the
/// multiples of 0.5 up to 1.5 it holds (2, 3, ... would lie on 1's constant line), and p2p
/// against eps_beta.
fn draw_overlap(out: &Path, mesh: &str, force_n: f64, sweep: &[(f64, Ste)]) -> anyhow::Result<()> {
    let shown = |k: usize, e: f64| {
        k == 0
            || k + 1 == sweep.len()
            || (e <= 1.5 + 1e-9 && (2.0 * e - (2.0 * e).round()).abs() < 1e-9)
    };
    let curves = sweep
        .iter()
        .enumerate()
        .filter(|(k, (e, _))| shown(*k, *e))
        .map(|(_, (e, s))| (format!("eps_beta = {e:.2}"), s.tt.clone(), s.u_m.clone()))
        .collect();
    let plot = geardyn::plot::ste::StePlot {
        title: format!(
            "{mesh}: static transmission error at {force_n:.0} N against the overlap ratio"
        ),
        curves,
        sweep: Some(geardyn::plot::ste::SweepPanel {
            x_desc: "overlap ratio eps_beta [-]".into(),
            x: sweep.iter().map(|(e, _)| *e).collect(),
            x_scale: 1.0,
            peak_to_peak_m: sweep.iter().map(|(_, s)| s.peak_to_peak_m).collect(),
            marker: None,
        }),
    };
    geardyn::plot::render(out, (1400, 600), &plot)?;
    outln!("wrote {}", out.display())?;
    Ok(())
}

/// `--pair-table`: the pair stiffness as the CSV `stiffness.file` reads.
fn write_pair_table(out: &Path, bare: &PairMesh, intervals: u32, what: &str) -> anyhow::Result<()> {
    let t = pair_table(bare, intervals);
    let comment = [
        format!(
            "pair stiffness of {what} at {intervals} equal intervals of the path (contact ratio {})",
            bare.eps
        ),
        "sigma: base pitches from the start of contact A; k_N_m: one tooth pair [N/m]".into(),
        format!("written by geardyn {}", geardyn::VERSION),
    ];
    geardyn::archive::atomic::write(out, pair_table::to_csv(&t, &comment).as_bytes())?;
    outln!("wrote {} ({} rows)", out.display(), t.position.len())?;
    Ok(())
}

/// `--plot`: STE over the cycle without relief, with the scenario's and at the optimum, and
/// p2p over the swept amount.
fn draw(
    out: &Path,
    mesh: &str,
    force_n: f64,
    [none, optimum]: [&Ste; 2],
    scenario: Option<&Ste>,
    s: &geardyn::gear::ste::ReliefSweep,
) -> anyhow::Result<()> {
    let mut curves = vec![("no relief".to_string(), none.tt.clone(), none.u_m.clone())];
    if let Some(own) = scenario {
        curves.push(("scenario's relief".into(), own.tt.clone(), own.u_m.clone()));
    }
    curves.push((
        format!("optimum, {} um", um(s.optimum_amount_m)),
        optimum.tt.clone(),
        optimum.u_m.clone(),
    ));
    let plot = geardyn::plot::ste::StePlot {
        title: format!(
            "{mesh}: static transmission error at {force_n:.0} N, and its p2p over the relief"
        ),
        curves,
        sweep: Some(geardyn::plot::ste::SweepPanel {
            x_desc: "relief amount [um]".into(),
            x: s.amounts_m.clone(),
            x_scale: 1e6,
            peak_to_peak_m: s.peak_to_peak_m.clone(),
            marker: Some((
                (s.optimum_amount_m, optimum.peak_to_peak_m),
                format!(
                    "optimum {:.2} um: {:.3} um",
                    s.optimum_amount_m * 1e6,
                    optimum.peak_to_peak_m * 1e6
                ),
            )),
        }),
    };
    geardyn::plot::render(out, (1400, 600), &plot)?;
    outln!("wrote {}", out.display())?;
    Ok(())
}
