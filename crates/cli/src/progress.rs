//! Progress bars on stderr (indicatif hides them when stderr is not a terminal).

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
    overall: Option<(ProgressBar, u64)>,
}

impl GenerationBar {
    /// A bar labelled `label` (e.g. "dropper run 1").
    pub fn new(label: impl Into<String>) -> Self {
        Self::with_bar(label, ProgressBar::new(0))
    }

    /// A bar shown in `multi`, below the bars already there, advancing `overall` by
    /// `per_generation` after each generation.
    pub fn in_multi(
        label: impl Into<String>,
        multi: &MultiProgress,
        overall: &StudyBar,
        per_generation: u64,
    ) -> Self {
        let mut b = Self::with_bar(label, multi.add(ProgressBar::new(0)));
        b.overall = Some((overall.bar.clone(), per_generation));
        b
    }

    fn with_bar(label: impl Into<String>, bar: ProgressBar) -> Self {
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix:>16} [{bar:30.cyan/blue}] gen {pos}/{len} {msg} [{elapsed_precise}, ETA {eta}]",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(label.into());
        register(&bar);
        GenerationBar { bar, overall: None }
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
        self.bar.set_position(s.generation as u64 + 1);
        if let Some((o, step)) = &self.overall {
            o.inc(*step);
        }
    }
}

/// Overall progress of a study, weighted by simulated time so the ETA is meaningful.
pub struct StudyBar {
    bar: ProgressBar,
}

impl StudyBar {
    /// A bar of `total` work units in `multi`.
    pub fn new(multi: &MultiProgress, total: u64) -> Self {
        let bar = multi.add(ProgressBar::new(total));
        bar.set_style(
            ProgressStyle::with_template("{prefix:>16} [{bar:30.green/white}] {percent:>3}% {msg} [{elapsed_precise}, ETA {eta}]")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_prefix("study");
        register(&bar);
        StudyBar { bar }
    }

    /// Shows `msg` (e.g. "runs 3/9").
    pub fn message(&self, msg: String) {
        self.bar.set_message(msg);
    }

    /// Advances by `n` units (work skipped because it was already done).
    pub fn skip(&self, n: u64) {
        self.bar.inc(n);
        self.bar.reset_eta();
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
