use super::ScenarioArgs;
use crate::outln;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let compiled = a.scenario.load()?;
    let modes = geardyn::model::modes::modes(&compiled.model)?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&modes)?)?;
        return Ok(ExitCode::SUCCESS);
    }
    outln!(
        "{:>4} {:>10}  {:<10} {:>5} {:>5} {:>5}  {:<12} {:>7} {:>5}  {:<12}",
        "mode",
        "f [Hz]",
        "family",
        "tor",
        "lat",
        "ax",
        "gears",
        "zeta",
        "mesh",
        "meshes"
    )?;
    for m in &modes {
        let zeta = m
            .damping_ratio
            .map_or("-".to_string(), |z| format!("{z:.4}"));
        outln!(
            "{:>4} {:>10.2}  {:<10} {:>5.2} {:>5.2} {:>5.2}  {:<12} {:>7} {:>5.2}  {:<12}",
            m.index,
            m.frequency_hz,
            m.family.name(),
            m.torsional_fraction,
            m.lateral_fraction,
            m.axial_fraction,
            m.gears.join(","),
            zeta,
            m.mesh_strain_fraction,
            m.meshes.join(",")
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
