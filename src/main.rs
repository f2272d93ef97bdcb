//! The `geardyn` command line.

mod cli;

use clap::Parser;

/// Keep freed memory for reuse instead of handing it back to the kernel: the output sinks
/// allocate and free buffers of several MB per chunk, and glibc's defaults (large blocks
/// mmapped, heaps trimmed) made every run fault them in again, page by page (13,000 page faults
/// and a third of the writing cost of a standard run).
fn keep_freed_memory() {
    // SAFETY: mallopt only sets allocator parameters; called once before any thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 256 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}

fn main() -> std::process::ExitCode {
    keep_freed_memory();
    let args = cli::Cli::parse();
    match cli::dispatch(args) {
        Ok(code) => code,
        // A closed pipe (`geardyn ... | head`) is a clean end, as in ripgrep.
        Err(e) if cli::is_broken_pipe(&e) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "error: {}", cli::error_text(&e));
            std::process::ExitCode::from(2)
        }
    }
}
