//! Progress of a campaign: a bar on a terminal (indicatif), plain periodic lines otherwise,
//! nothing with --quiet.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

pub struct Progress {
    bar: Option<ProgressBar>,
    plain: Option<Mutex<Plain>>,
    total: u64,
    /// Runs complete before this invocation (not counted in the rate).
    already: u64,
}

struct Plain {
    started: Instant,
    last: Instant,
    done: u64,
    failed: u64,
}

/// How often the plain (non-terminal) reporter prints.
const PLAIN_EVERY: Duration = Duration::from_secs(5);

impl Progress {
    pub fn new(name: &str, total: u64, already: u64, quiet: bool) -> Self {
        if quiet {
            return Self {
                bar: None,
                plain: None,
                total,
                already,
            };
        }
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} runs, {msg}, ETA {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.set_prefix(name.to_string());
            bar.set_position(already);
            bar.set_message("0 failed");
            return Self {
                bar: Some(bar),
                plain: None,
                total,
                already,
            };
        }
        let now = Instant::now();
        crate::errln!("[{name}] {} of {total} runs to do", total - already);
        Self {
            bar: None,
            plain: Some(Mutex::new(Plain {
                started: now,
                last: now,
                done: already,
                failed: 0,
            })),
            total,
            already,
        }
    }

    pub fn run_done(&self, failed_so_far: u64, failed: bool) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
            let rate = bar.position().saturating_sub(self.already) as f64
                / bar.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("{failed_so_far} failed, {rate:.1} runs/s"));
        }
        if let Some(p) = &self.plain {
            let mut p = p.lock().expect("progress lock");
            p.done += 1;
            p.failed += failed as u64;
            if p.last.elapsed() >= PLAIN_EVERY || p.done == self.total {
                p.last = Instant::now();
                let rate =
                    (p.done - self.already) as f64 / p.started.elapsed().as_secs_f64().max(1e-9);
                let eta = (self.total - p.done) as f64 / rate.max(1e-9);
                crate::errln!(
                    "{}/{} runs done, {} failed, {rate:.1} runs/s, ETA {eta:.0} s",
                    p.done,
                    self.total,
                    p.failed
                );
            }
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}
