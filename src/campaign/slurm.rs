//! Slurm job arrays: one shard per array task, then a merge job that depends on all of them.
//! geardyn writes plain sbatch scripts (inspectable, re-submittable) and, if asked, submits them.

use super::definition::Campaign;
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};

pub struct SlurmOptions {
    pub out: PathBuf,
    pub tasks: usize,
    pub partition: Option<String>,
    pub time: Option<String>,
    pub cpus: usize,
}

pub struct Scripts {
    pub array: PathBuf,
    pub merge: PathBuf,
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    if p.is_absolute() {
        return Ok(p.to_path_buf());
    }
    Ok(std::env::current_dir()?.join(p))
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', "'\\''"))
}

/// Write DIR/slurm/array.sbatch and DIR/slurm/merge.sbatch.
pub fn write_scripts(
    c: &Campaign,
    campaign_file: &Path,
    opts: &SlurmOptions,
) -> anyhow::Result<Scripts> {
    if opts.tasks == 0 || opts.cpus == 0 {
        bail!("--tasks and --cpus must be >= 1");
    }
    let exe = std::env::current_exe().context("cannot locate the geardyn binary")?;
    let out = absolute(&opts.out)?;
    let file = absolute(campaign_file)?;
    let dir = out.join("slurm");
    std::fs::create_dir_all(dir.join("logs"))
        .with_context(|| format!("cannot create {}", dir.display()))?;
    let mut head = String::from("#!/bin/bash\n");
    if let Some(p) = &opts.partition {
        head += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &opts.time {
        head += &format!("#SBATCH --time={t}\n");
    }
    let n = opts.tasks;
    let array = format!(
        "{head}#SBATCH --job-name=geardyn-{name}\n#SBATCH --array=0-{last}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --output={logs}/array-%A_%a.out\n\
         # One shard of campaign `{name}` ({runs} runs in {n} shards). Re-submit failed shards alone with\n\
         #   sbatch --array=K[,K...] {this}\n\
         # (the array index is the shard; complete runs are skipped).\n\
         set -euo pipefail\n\
         exec {exe} campaign run {file} --out {out} --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --quiet\n",
        name = c.name,
        last = n - 1,
        cpus = opts.cpus,
        logs = dir.join("logs").display(),
        runs = c.points.len(),
        this = dir.join("array.sbatch").display(),
        exe = quote(&exe),
        file = quote(&file),
        out = quote(&out),
    );
    let merge = format!(
        "{head}#SBATCH --job-name=geardyn-{name}-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --output={logs}/merge-%j.out\n\
         # Builds summary.parquet and manifest.json once every shard is done; lists missing runs.\n\
         set -euo pipefail\n\
         exec {exe} campaign merge {out}\n",
        name = c.name,
        logs = dir.join("logs").display(),
        exe = quote(&exe),
        out = quote(&out),
    );
    let scripts = Scripts {
        array: dir.join("array.sbatch"),
        merge: dir.join("merge.sbatch"),
    };
    crate::sinks::atomic::write(&scripts.array, array.as_bytes())?;
    crate::sinks::atomic::write(&scripts.merge, merge.as_bytes())?;
    Ok(scripts)
}

/// `sbatch --parsable` and the job id it prints.
fn sbatch(args: &[&str]) -> anyhow::Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .context("cannot run sbatch (is Slurm installed and on PATH?)")?;
    if !out.status.success() {
        bail!(
            "sbatch {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let id = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    if id.is_empty() {
        bail!("sbatch printed no job id");
    }
    Ok(id)
}

/// Submit the array and the merge job that waits for all of it (afterok).
pub fn submit(s: &Scripts) -> anyhow::Result<(String, String)> {
    let array = sbatch(&[s.array.to_str().context("non-UTF-8 path")?])?;
    let dep = format!("--dependency=afterok:{array}");
    let merge = sbatch(&[&dep, s.merge.to_str().context("non-UTF-8 path")?])?;
    Ok((array, merge))
}
