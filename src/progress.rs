//! Progress on a terminal (indicatif): a campaign's bar (plain periodic lines off a terminal,
//! nothing with --quiet), and a single run's ([`RunBar`]), shown once the run has lasted
//! [`RUN_BAR_AFTER`] and never off a terminal. Every line fits [`BAR_COLUMNS`] columns and has
//! no empty field.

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
            let bar = stderr_bar(total, CAMPAIGN_TEMPLATE);
            bar.set_prefix(fit_name(name, CAMPAIGN_NAME_COLUMNS));
            bar.set_position(already);
            bar.set_message(campaign_message(0, None));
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
            let left = self.total.saturating_sub(bar.position()) as f64;
            let eta = (rate > 0.0).then(|| (rate, left / rate));
            bar.set_message(campaign_message(failed_so_far, eta));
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
            // The report that follows says how it ended; a bar left behind would share its line.
            bar.finish_and_clear();
        }
    }
}

/// A single run's bar: nothing for the run's first [`RUN_BAR_AFTER`] (a short run stays
/// quiet), then the share done and the time left, cleared when the run ends.
pub struct RunBar {
    name: String,
    started: Instant,
    after: Duration,
    bar: Option<ProgressBar>,
}

/// A run shorter than this shows no bar.
pub const RUN_BAR_AFTER: Duration = Duration::from_secs(1);
/// The bar's resolution: tenths of a percent.
const RUN_BAR_STEPS: u64 = 1000;
/// Lines of progress are at most this wide (a terminal's classic width).
pub const BAR_COLUMNS: usize = 80;
/// `GEARDYN_PROGRESS_AFTER_S` overrides [`RUN_BAR_AFTER`] (scripts and tests that want the bar
/// of a short run).
pub const RUN_BAR_AFTER_ENV: &str = "GEARDYN_PROGRESS_AFTER_S";

impl RunBar {
    /// The bar of a run named `name` if stderr is a terminal; None off one.
    pub fn on_terminal(name: &str) -> Option<Self> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        let after = std::env::var(RUN_BAR_AFTER_ENV)
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .map_or(RUN_BAR_AFTER, Duration::from_secs_f64);
        Some(Self {
            name: fit_name(name, RUN_NAME_COLUMNS),
            started: Instant::now(),
            after,
            bar: None,
        })
    }

    /// The share of the run done, 0 to 1.
    pub fn update(&mut self, share: f64) {
        if self.bar.is_none() && self.started.elapsed() >= self.after {
            let bar = stderr_bar(RUN_BAR_STEPS, RUN_TEMPLATE)
                .with_prefix(self.name.clone())
                .with_finish(indicatif::ProgressFinish::AndClear);
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position((share.clamp(0.0, 1.0) * RUN_BAR_STEPS as f64) as u64);
        }
    }
}

/// A bar of `len` steps on stderr, drawn by `template` (one of the two below).
fn stderr_bar(len: u64, template: &str) -> ProgressBar {
    ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr()).with_style(
        ProgressStyle::with_template(template)
            .expect("valid template")
            .progress_chars("=> "),
    )
}

/// A run's line: `name [=====>     ]  42% ETA 3s`.
const RUN_TEMPLATE: &str = "{prefix} [{bar:30}] {percent:>3}% ETA {eta}";
/// A campaign's line: `name [===>    ] 120/289 3 failed, 41.0/s, ETA 4 s`; the
/// message is [`campaign_message`], never empty.
const CAMPAIGN_TEMPLATE: &str = "{prefix} [{bar:12}] {pos}/{len} {msg}";

/// The campaign bar's message: failures, and once a run has finished the rate and the time
/// left (none before: a rate of nothing is no estimate).
pub fn campaign_message(failed: u64, rate_and_eta_s: Option<(f64, f64)>) -> String {
    match rate_and_eta_s {
        None => format!("{failed} failed"),
        Some((rate, eta_s)) => format!(
            "{failed} failed, {}/s, ETA {}",
            crate::scale::significant(rate, 3),
            duration_text(eta_s)
        ),
    }
}

/// A time left, short: `42 s`, `13 min`, `5 h`.
fn duration_text(s: f64) -> String {
    match s {
        s if !s.is_finite() => "?".to_string(),
        s if s < 100.0 => format!("{s:.0} s"),
        s if s < 6000.0 => format!("{:.0} min", s / 60.0),
        s => format!("{:.0} h", s / 3600.0),
    }
}
/// A run's name is cut to this many columns on its bar.
const RUN_NAME_COLUMNS: usize = 24;
/// A campaign's name is cut to this many columns on its bar.
const CAMPAIGN_NAME_COLUMNS: usize = 12;

/// `name`, cut to `columns` characters (with an ellipsis) so the line keeps room for its bar.
fn fit_name(name: &str, columns: usize) -> String {
    if name.chars().count() <= columns {
        return name.to_string();
    }
    let cut: String = name.chars().take(columns.saturating_sub(1)).collect();
    format!("{cut}…")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The widest line each template can make, its fields at their widest: a name cut to its
    /// columns, 10^6 runs, a million failures, a rate and a time left of their longest text.
    #[test]
    fn every_line_fits_80_columns_and_has_no_empty_field() {
        let bar_of = |t: &str| -> usize {
            let after = t.split("{bar:").nth(1).expect("a fixed-width bar");
            after.split('}').next().unwrap().parse().unwrap()
        };
        let widest_message = campaign_message(999_999, Some((12345.6, 5.0e6)));
        let campaign = CAMPAIGN_NAME_COLUMNS
            + " [".len()
            + bar_of(CAMPAIGN_TEMPLATE)
            + "] ".len()
            + "1000000/1000000 ".len()
            + widest_message.chars().count();
        assert!(campaign <= BAR_COLUMNS, "campaign line {campaign} columns");
        let run = RUN_NAME_COLUMNS
            + " [".len()
            + bar_of(RUN_TEMPLATE)
            + "] ".len()
            + "100% ETA ".len()
            + "59m 59s".len();
        assert!(run <= BAR_COLUMNS, "run line {run} columns");
        // No empty field: before any run finished, and after.
        for m in [
            campaign_message(0, None),
            campaign_message(3, Some((41.0, 4.2))),
        ] {
            assert!(
                !m.contains(", ,") && !m.ends_with(", ") && !m.is_empty(),
                "{m}"
            );
        }
        assert_eq!(
            campaign_message(3, Some((41.0, 4.2))),
            "3 failed, 41.0/s, ETA 4 s"
        );
        assert_eq!(
            fit_name("a_very_long_campaign_name_indeed", 12)
                .chars()
                .count(),
            12
        );
        assert_eq!(fit_name("smoke", 12), "smoke");
    }
}
