//! Whole-file CRC-32 of a run's trajectory files, stored in its summary and verified by every
//! reader: a damaged file is an error naming it, not garbage. (Parquet's own page CRCs are
//! verified too when a file has them, but parquet-rs 58 does not write them.)

use super::names::SUMMARY_FILE;
use crate::error::ArchiveError;
use std::io::Read;
use std::path::Path;

/// Read in chunks of this size: a trajectory may be gigabytes.
const CHUNK_BYTES: usize = 1 << 20;

/// The CRC-32 (IEEE) of a file, as 8 hex digits.
pub fn crc32_of(path: &Path) -> std::io::Result<String> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = crc32fast::Hasher::new();
    // No bigger than the file: a summary-only run's section is a few kilobytes, and zeroing a
    // whole chunk for it was a sixth of such a run's instructions.
    let len = file.metadata()?.len();
    let mut buf = vec![
        0u8;
        usize::try_from(len)
            .unwrap_or(CHUNK_BYTES)
            .clamp(1, CHUNK_BYTES)
    ];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            return Ok(format!("{:08x}", hasher.finalize()));
        }
        hasher.update(&buf[..n]);
    }
}

/// `path` has the CRC-32 its run's summary (beside it) recorded, if it recorded one: files of
/// older versions and files outside a run folder are read as they are.
pub fn verify(path: &Path) -> Result<(), ArchiveError> {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
        return Ok(());
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    if !dir.join(SUMMARY_FILE).is_file() {
        return Ok(());
    }
    let recorded = super::read_run_summary(dir)?
        .and_then(|s| s.output)
        .and_then(|o| o.crc32.get(name.to_string_lossy().as_ref()).cloned());
    let Some(recorded) = recorded else {
        return Ok(());
    };
    let found = crc32_of(path).map_err(|e| ArchiveError::io(path, &e))?;
    if found != recorded {
        return Err(ArchiveError::invalid(
            path,
            format!("damaged: its CRC-32 is {found}, the run recorded {recorded} when it wrote it"),
        ));
    }
    Ok(())
}
