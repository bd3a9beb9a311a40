//! Progress bars on stderr (indicatif hides them when stderr is not a terminal): one bar
//! per run for `atta evolve`, and for studies an overall bar (ETA over the whole study)
//! above one bar per phase (a run's generations, selection trials, team trials, figures);
//! a replay's bar over its frames.

use std::sync::Mutex;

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

/// A bar over the generations of one run.
pub struct GenerationBar {
    bar: ProgressBar,
}

impl GenerationBar {
    /// A bar labelled `label` (e.g. "dropper run 1") over `generations` generations.
    pub fn new(label: impl Into<String>, generations: usize) -> Self {
        let bar = ProgressBar::new(generations as u64);
        bar.set_style(phase_style("gen"));
        bar.set_prefix(label.into());
        register(&bar);
        GenerationBar { bar }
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
        self.bar
            .set_message(format!("best {} mean {:.2}", s.best, s.mean));
        self.bar.inc(1);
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
        "{{prefix:>22}} [{{bar:30.cyan/blue}}] {step_name} {{pos}}/{{len}} {{msg}} [{{elapsed_precise}}, ETA {{eta}}]"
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
}

impl StudyBars {
    /// The bars of a study called `name` (e.g. "study", "budget").
    pub fn new(name: &str) -> Self {
        let multi = MultiProgress::new();
        let overall = multi.add(ProgressBar::new(1));
        overall.set_style(
            ProgressStyle::with_template(
                "{prefix:>22} [{bar:30.green/white}] {percent:>3}% {msg} [{elapsed_precise}, ETA {eta}]",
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
