use super::{SetArgs, load_model};
use geardyn::run::{RunOptions, default_out_dir, run_to_dir};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: PathBuf,
    #[command(flatten)]
    set: SetArgs,
    /// Output folder [default: geardyn-out/<scenario name>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Keep every K-th recorded step in the trajectory (metrics use every step).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Trajectory formats, comma-separated: parquet, mcap, rrd, or none.
    #[arg(long, value_delimiter = ',', default_value = "parquet,mcap,rrd")]
    formats: Vec<String>,
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let formats = super::parse_formats(&a.formats)?;
    let model = load_model(&a.scenario, &a.set.set)?;
    let out = a.out.unwrap_or_else(|| default_out_dir(&a.scenario));
    let opts = RunOptions {
        every: a.every,
        formats: formats.clone(),
        ..Default::default()
    };
    let existed = out.exists();
    let metrics = match run_to_dir(&model, &out, &opts) {
        Ok(m) => m,
        Err(e) => {
            // A failed run leaves nothing behind, not even the folder it created.
            if !existed {
                let _ = std::fs::remove_dir(&out);
            }
            return Err(e);
        }
    };
    println!(
        "{}: {} steps, {} rhs evaluations, {:.1} ms",
        model.scenario.meta.name,
        metrics.steps,
        metrics.rhs_evals,
        metrics.wall_time_s * 1e3
    );
    println!(
        "{:<6} {:>5} {:>9} {:>9} {:>9} {:>11} {:>11}",
        "mesh", "stage", "peak Kv", "min Kv", "mean Kv", "separated", "back side"
    );
    for m in &metrics.meshes {
        println!(
            "{:<6} {:>5} {:>9.4} {:>9.4} {:>9.4} {:>10.2}% {:>10.2}%",
            m.id,
            m.stage,
            m.peak_kv,
            m.min_kv,
            m.mean_kv,
            100.0 * m.separation_fraction,
            100.0 * m.back_contact_fraction
        );
    }
    let mut files: Vec<&str> = formats.iter().map(|f| f.file_name()).collect();
    files.push("summary.json");
    println!("wrote {} in {}", files.join(", "), out.display());
    Ok(ExitCode::SUCCESS)
}
