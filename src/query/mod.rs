//! Answers from the archive: peak Kv per run, stage and axis values (with the optimum), and
//! spectra of trajectory columns, a campaign's columns as curves over one axis, and the
//! distribution of a metric over random axes. Works on any campaign or run directory, wherever it ran.

pub mod bifurcation;
pub mod load_sharing;
pub mod output;
pub mod peak_kv;
pub mod quantiles;
pub mod spectrum;
pub mod sweep;

/// A campaign's summary.parquet, or why there is none yet.
pub(crate) fn finished_summary(dir: &std::path::Path) -> Result<std::path::PathBuf, crate::Error> {
    let summary = dir.join(crate::archive::names::SUMMARY_PARQUET);
    if !summary.exists() {
        return Err(crate::error::ArchiveError::not_found(
            dir,
            "no summary.parquet yet (is the campaign finished? `geardyn campaign status`)",
        )
        .into());
    }
    Ok(summary)
}
