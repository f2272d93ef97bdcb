//! Slurm job arrays: one shard per array task, then a merge job that depends on all of them.
//! geardyn writes plain sbatch scripts (inspectable, re-submittable) and, if asked, submits them.
//! Every value in a script is single-quoted, and a value with a control character (a newline
//! would start a command of its own) is refused.

use super::definition::Campaign;
use crate::archive::names::{MANIFEST_FILE, SLURM_DIR};
use crate::error::{Error, OutputError};
use crate::names::shell_quote;
use crate::scenario::{InputError, InputErrors};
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

fn absolute(p: &Path) -> std::io::Result<PathBuf> {
    if p.is_absolute() {
        return Ok(p.to_path_buf());
    }
    Ok(std::env::current_dir()?.join(p))
}

/// A command-line value for a script, quoted; the option name is blamed if it is refused.
fn quoted(option: &str, value: &str) -> Result<String, Error> {
    shell_quote(value)
        .map_err(|e| InputErrors::from(InputError::whole(option, e.to_string())).into())
}

/// A `#SBATCH --flag=value` line: sbatch reads these itself, so the value must be one plain
/// token (no quotes, spaces or control characters).
fn directive(flag: &str, value: &str) -> Result<String, Error> {
    if value.is_empty()
        || !value
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_:.,+@".contains(c))
    {
        return Err(InputErrors::from(InputError::whole(
            format!("--{flag}"),
            format!(
                "`{}` is not a plain Slurm value (letters, digits and -_:.,+@ only)",
                value.escape_debug()
            ),
        ))
        .into());
    }
    Ok(format!("#SBATCH --{flag}={value}\n"))
}

/// The largest array Slurm can be configured for (`MaxArraySize` at most 4000001).
pub const MAX_TASKS: usize = 4_000_000;
/// CPUs per task: more than any node has.
pub const MAX_CPUS: usize = 4096;

fn refuse(option: &str, message: String) -> Error {
    InputErrors::from(InputError::whole(option, message)).into()
}

/// sbatch's time formats: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`; every field after
/// the first below its unit's bound (hours < 24 after days, minutes and seconds < 60).
pub fn check_slurm_time(t: &str) -> Result<(), String> {
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    let fields: Vec<&str> = rest.split(':').collect();
    let number = |f: &str| {
        (!f.is_empty() && f.len() <= 9 && f.bytes().all(|b| b.is_ascii_digit()))
            .then(|| f.parse::<u64>().ok())
            .flatten()
    };
    let bad = || {
        format!(
            "`{}` is not a Slurm time (M, M:S, H:M:S, D-H, D-H:M or D-H:M:S)",
            t.escape_debug()
        )
    };
    if days.is_some_and(|d| number(d).is_none()) || fields.len() > 3 {
        return Err(bad());
    }
    let values: Option<Vec<u64>> = fields.iter().map(|f| number(f)).collect();
    let values = values.ok_or_else(bad)?;
    // The bound of each field, by its position: after days the first field is hours.
    let bounds: &[u64] = match (days.is_some(), values.len()) {
        (true, n) => &[24, 60, 60][..n],
        (false, 1) => &[u64::MAX],
        (false, 2) => &[u64::MAX, 60],
        (false, _) => &[u64::MAX, 60, 60],
    };
    if values.iter().zip(bounds).any(|(v, b)| v >= b) {
        return Err(format!(
            "`{t}`: a field is out of range (hours < 24 after days, minutes and seconds < 60)"
        ));
    }
    Ok(())
}

/// Everything the scripts take, checked before anything is created.
fn check_options(c: &Campaign, opts: &SlurmOptions) -> Result<(), Error> {
    if opts.tasks == 0 || opts.tasks > MAX_TASKS.min(c.points.len()) {
        return Err(refuse(
            "--tasks",
            format!(
                "--tasks must be in 1..={} (at most one task per run, {} runs, and Slurm's largest array), got {}",
                MAX_TASKS.min(c.points.len()),
                c.points.len(),
                opts.tasks
            ),
        ));
    }
    if opts.cpus == 0 || opts.cpus > MAX_CPUS {
        return Err(refuse(
            "--cpus",
            format!("--cpus must be in 1..={MAX_CPUS}, got {}", opts.cpus),
        ));
    }
    if let Some(t) = &opts.time {
        directive("time", t)?;
        check_slurm_time(t).map_err(|m| refuse("--time", m))?;
    }
    if let Some(p) = &opts.partition {
        directive("partition", p)?;
    }
    Ok(())
}

/// Write DIR/slurm/array.sbatch and DIR/slurm/merge.sbatch, and prepare DIR as the campaign's
/// directory (so the shards and `campaign run` recognise it). Every option and path is
/// checked first: a refusal creates nothing.
pub fn write_scripts(
    c: &Campaign,
    campaign_file: &Path,
    opts: &SlurmOptions,
) -> Result<Scripts, Error> {
    check_options(c, opts)?;
    let exe = std::env::current_exe().map_err(|e| OutputError::Binary(e.to_string()))?;
    let out = absolute(&opts.out).map_err(|e| OutputError::io(&opts.out, "cannot resolve", e))?;
    let file =
        absolute(campaign_file).map_err(|e| OutputError::io(campaign_file, "cannot resolve", e))?;
    let dir = out.join(SLURM_DIR);
    let logs = dir.join("logs");
    let mut head = String::from("#!/bin/bash\n");
    if let Some(p) = &opts.partition {
        head += &directive("partition", p)?;
    }
    if let Some(t) = &opts.time {
        head += &directive("time", t)?;
    }
    let logs_text = logs.display().to_string();
    // Log paths go on #SBATCH lines, which sbatch splits itself: refuse what it cannot take.
    if logs_text
        .chars()
        .any(|c| c.is_whitespace() || c.is_control() || "'\"\\$`".contains(c))
    {
        return Err(InputErrors::from(InputError::whole(
            "--out",
            format!(
                "`{}`: Slurm log paths cannot hold spaces, quotes or control characters",
                logs_text.escape_debug()
            ),
        ))
        .into());
    }
    let n = opts.tasks;
    let (exe, file, out_q) = (
        quoted("geardyn binary path", &exe.display().to_string())?,
        quoted("campaign file path", &file.display().to_string())?,
        quoted("--out", &out.display().to_string())?,
    );
    std::fs::create_dir_all(&logs).map_err(|e| OutputError::io(&logs, "cannot create", e))?;
    if !out.join(MANIFEST_FILE).exists() {
        super::write_definition(c, &out)?;
    }
    let this = dir.join("array.sbatch").display().to_string();
    let array = format!(
        "{head}#SBATCH --job-name=geardyn-{name}\n#SBATCH --array=0-{last}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --output={logs_text}/array-%A_%a.out\n\
         # One shard of campaign {name} ({runs} runs in {n} shards). Re-submit failed shards alone with\n\
         #   sbatch --array=K[,K...] {this}\n\
         # (the array index is the shard; complete runs are skipped).\n\
         set -euo pipefail\n\
         exec {exe} campaign run {file} --out {out_q} --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --quiet\n",
        name = c.name,
        last = n - 1,
        cpus = opts.cpus,
        runs = c.points.len(),
    );
    let merge = format!(
        "{head}#SBATCH --job-name=geardyn-{name}-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --output={logs_text}/merge-%j.out\n\
         # Builds summary.parquet and manifest.json once every shard is done; lists missing runs.\n\
         set -euo pipefail\n\
         exec {exe} campaign merge {out_q}\n",
        name = c.name,
    );
    let scripts = Scripts {
        array: dir.join("array.sbatch"),
        merge: dir.join("merge.sbatch"),
    };
    crate::archive::atomic::write(&scripts.array, array.as_bytes())?;
    crate::archive::atomic::write(&scripts.merge, merge.as_bytes())?;
    Ok(scripts)
}

/// Why a job could not be submitted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SubmitError {
    #[error("cannot run sbatch (is Slurm installed and on PATH?): {0}")]
    NoSbatch(String),
    #[error("sbatch {args} failed: {stderr}")]
    Refused { args: String, stderr: String },
    #[error("sbatch printed no job id (got `{}`)", .0.escape_debug())]
    NoJobId(String),
    #[error("{}: a script path sbatch cannot take (not UTF-8)", .0.display())]
    NonUtf8Path(std::path::PathBuf),
}

/// `sbatch --parsable` and the job id it prints.
fn sbatch(args: &[&str]) -> Result<String, SubmitError> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| SubmitError::NoSbatch(e.to_string()))?;
    if !out.status.success() {
        return Err(SubmitError::Refused {
            args: args.join(" "),
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    let id = String::from_utf8_lossy(&out.stdout)
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit() || b == b'_') {
        return Err(SubmitError::NoJobId(id));
    }
    Ok(id)
}

/// Submit the array and the merge job that waits for all of it (afterok).
pub fn submit(s: &Scripts) -> Result<(String, String), SubmitError> {
    let path = |p: &Path| {
        p.to_str()
            .map(String::from)
            .ok_or_else(|| SubmitError::NonUtf8Path(p.to_path_buf()))
    };
    let array = sbatch(&[&path(&s.array)?])?;
    let dep = format!("--dependency=afterok:{array}");
    let merge = sbatch(&[&dep, &path(&s.merge)?])?;
    Ok((array, merge))
}

#[cfg(test)]
mod tests {
    use super::check_slurm_time;

    #[test]
    fn slurm_times_are_sbatch_formats_with_fields_in_range() {
        for ok in [
            "30",
            "30:00",
            "02:00:00",
            "48:00:00",
            "1-0",
            "1-12:30",
            "2-23:59:59",
        ] {
            assert_eq!(check_slurm_time(ok), Ok(()), "{ok}");
        }
        for bad in [
            "99:99:99",
            "1:60",
            "1-24",
            "1-1:60:00",
            "",
            "-1",
            "1:2:3:4",
            "a",
            "1--2",
            "1e3",
        ] {
            assert!(check_slurm_time(bad).is_err(), "{bad}");
        }
    }
}
