//! Progress bars on stderr (indicatif hides them when stderr is not a terminal): one bar
//! per run for `atta evolve`, and for studies an overall bar (ETA over the whole study)
//! above one bar per phase (a run's generations, selection trials, team trials, figures);
//! a replay's bar over its frames. When stderr is not a terminal (a Slurm log, a pipe)
//! the bars are hidden and a [`LogLines`] prints one plain line of progress every so often
//! instead (every 60 s; `ATTA_PROGRESS_SECS` sets the interval).

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use evo::GenerationStats;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Every bar made, so an interrupted process can clear them ([`clear_all`]).
static BARS: Mutex<Vec<ProgressBar>> = Mutex::new(Vec::new());

fn register(bar: &ProgressBar) {
    if let Ok(mut bars) = BARS.lock() {
        bars.push(bar.clone());
    }
}

/// Clears every bar from the terminal (on SIGINT/SIGTERM, before the last message).
pub fn clear_all() {
    if let Ok(bars) = BARS.lock() {
        for b in bars.iter() {
            b.finish_and_clear();
        }
    }
}

/// Plain progress lines on stderr for when the bars are hidden (stderr not a terminal):
/// at most one per interval, `progress: LABEL 40/100 (40 %), 0:01:02 elapsed, ETA 0:01:33`.
pub struct LogLines {
    every: Option<Duration>,
    start: Instant,
    last: Mutex<Instant>,
}

impl LogLines {
    /// Lines every `ATTA_PROGRESS_SECS` seconds (default 60) when stderr is not a
    /// terminal; none on a terminal (the bars show progress there).
    pub fn new() -> Self {
        let every = (!std::io::stderr().is_terminal()).then(|| {
            let secs = std::env::var("ATTA_PROGRESS_SECS")
                .ok()
                .and_then(|s| s.trim().parse::<u64>().ok())
                .unwrap_or(60);
            Duration::from_secs(secs)
        });
        let now = Instant::now();
        LogLines {
            every,
            start: now,
            last: Mutex::new(now),
        }
    }

    /// Prints a line for `label` at `pos` of `len` if the interval has passed since the
    /// last one.
    pub fn maybe(&self, label: &str, pos: u64, len: u64, msg: &str) {
        let Some(every) = self.every else {
            return;
        };
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        let now = Instant::now();
        if now.duration_since(*last) < every {
            return;
        }
        *last = now;
        eprintln!(
            "{}",
            log_line(label, pos, len, now.duration_since(self.start), msg)
        );
    }
}

impl Default for LogLines {
    fn default() -> Self {
        Self::new()
    }
}

/// "0:01:02" of `d`.
fn hms(d: Duration) -> String {
    let s = d.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// One progress line: position, share, elapsed time and (from the rate so far) the time
/// left.
fn log_line(label: &str, pos: u64, len: u64, elapsed: Duration, msg: &str) -> String {
    let len = len.max(1);
    let pos = pos.min(len);
    let eta = if pos > 0 {
        hms(elapsed.mul_f64((len - pos) as f64 / pos as f64))
    } else {
        "?".into()
    };
    let msg = if msg.is_empty() {
        String::new()
    } else {
        format!(", {msg}")
    };
    format!(
        "progress: {label} {pos}/{len} ({} %), {} elapsed, ETA {eta}{msg}",
        100 * pos / len,
        hms(elapsed)
    )
}

/// A bar over the generations of one run.
pub struct GenerationBar {
    bar: ProgressBar,
    log: LogLines,
    label: String,
}

impl GenerationBar {
    /// A bar labelled `label` (e.g. "dropper run 1") over `generations` generations.
    pub fn new(label: impl Into<String>, generations: usize) -> Self {
        let label = label.into();
        let bar = ProgressBar::new(generations as u64);
        bar.set_style(phase_style("gen"));
        bar.set_prefix(label.clone());
        register(&bar);
        GenerationBar {
            bar,
            log: LogLines::new(),
            label,
        }
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl experiment::run::Progress for GenerationBar {
    fn start(&mut self, first: usize, total: usize) {
        self.bar.set_length(total as u64);
        self.bar.set_position(first as u64);
        self.bar.reset_eta();
    }

    fn generation(&mut self, s: &GenerationStats) {
        let msg = format!("best {} mean {:.2}", s.best, s.mean);
        self.bar.set_message(msg.clone());
        self.bar.inc(1);
        let len = self.bar.length().unwrap_or(0);
        self.log.maybe(
            &self.label,
            self.bar.position(),
            len,
            &format!("generation {msg}"),
        );
    }

    fn note(&mut self, msg: &str) {
        self.bar.suspend(|| eprintln!("note: {msg}"));
    }
}

/// A bar labelled `label` over `steps` steps called `step_name` (a replay's frames).
pub fn steps_bar(label: &str, step_name: &str, steps: u64) -> ProgressBar {
    let bar = ProgressBar::new(steps);
    bar.set_style(phase_style(step_name));
    bar.set_prefix(label.to_string());
    register(&bar);
    bar
}

fn phase_style(step_name: &str) -> ProgressStyle {
    ProgressStyle::with_template(&format!(
        "{{prefix:>16}} [{{bar:20.cyan/blue}}] {step_name} {{pos}}/{{len}} {{wide_msg}} {{elapsed_precise}} ETA {{eta}}"
    ))
    .expect("valid template")
    .progress_chars("=> ")
}

/// The bars of a study: the overall bar (work in simulated robot-seconds, so its ETA is
/// meaningful across phases) and the current phase's bar.
pub struct StudyBars {
    multi: MultiProgress,
    overall: ProgressBar,
    phase: Mutex<(ProgressBar, u64)>,
    log: LogLines,
    name: String,
}

impl StudyBars {
    /// The bars of a study called `name` (e.g. "study", "budget").
    pub fn new(name: &str) -> Self {
        let multi = MultiProgress::new();
        let overall = multi.add(ProgressBar::new(1));
        overall.set_style(
            ProgressStyle::with_template(
                "{prefix:>16} [{bar:20.green/white}] {percent:>3}% {wide_msg} {elapsed_precise} ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        overall.set_prefix(name.to_string());
        register(&overall);
        StudyBars {
            multi,
            overall,
            phase: Mutex::new((ProgressBar::hidden(), 0)),
            log: LogLines::new(),
            name: name.to_string(),
        }
    }

    /// Removes the bars.
    pub fn finish(&self) {
        if let Ok(p) = self.phase.lock() {
            p.0.finish_and_clear();
        }
        self.overall.finish_and_clear();
    }
}

impl experiment::study::Progress for StudyBars {
    fn total(&self, units: u64) {
        self.overall.set_length(units.max(1));
        self.overall.reset_eta();
    }

    fn phase(&self, label: &str, step_name: &str, steps: u64, weight: u64, done: u64) {
        let Ok(mut p) = self.phase.lock() else {
            return;
        };
        p.0.finish_and_clear();
        self.multi.remove(&p.0);
        let bar = self.multi.add(ProgressBar::new(steps));
        bar.set_style(phase_style(step_name));
        bar.set_prefix(label.to_string());
        bar.set_position(done);
        bar.reset_eta();
        register(&bar);
        *p = (bar, weight);
    }

    fn advance(&self, n: u64) {
        if let Ok(p) = self.phase.lock() {
            p.0.inc(n);
            self.overall.inc(n * p.1);
            let phase = format!(
                "{} {}/{}",
                p.0.prefix(),
                p.0.position(),
                p.0.length().unwrap_or(0)
            );
            self.log.maybe(
                &self.name,
                self.overall.position(),
                self.overall.length().unwrap_or(0),
                &phase,
            );
        }
    }

    fn detail(&self, msg: &str) {
        if let Ok(p) = self.phase.lock() {
            p.0.set_message(msg.to_string());
        }
    }

    fn message(&self, msg: &str) {
        self.overall.set_message(msg.to_string());
    }

    fn skip(&self, units: u64) {
        self.overall.inc(units);
        self.overall.reset_eta();
    }

    fn note(&self, msg: &str) {
        self.multi.suspend(|| eprintln!("note: {msg}"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_line_says_how_far_how_long_and_how_much_longer() {
        let l = log_line(
            "study",
            25,
            100,
            Duration::from_secs(62),
            "dropper run 1 3/10",
        );
        assert_eq!(
            l,
            "progress: study 25/100 (25 %), 0:01:02 elapsed, ETA 0:03:06, dropper run 1 3/10"
        );
        assert!(log_line("x", 0, 0, Duration::ZERO, "").ends_with("ETA ?"));
    }
}
