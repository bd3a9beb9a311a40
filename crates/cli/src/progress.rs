//! Progress bars on stderr (indicatif hides them when stderr is not a terminal).

use evo::GenerationStats;
use indicatif::{ProgressBar, ProgressStyle};

/// A bar over the generations of one run.
pub struct GenerationBar {
    bar: ProgressBar,
}

impl GenerationBar {
    /// A bar labelled `label` (e.g. "dropper run 1").
    pub fn new(label: impl Into<String>) -> Self {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix:>16} [{bar:30.cyan/blue}] gen {pos}/{len} {msg} [{elapsed_precise}, ETA {eta}]",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(label.into());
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
        self.bar.set_position(s.generation as u64 + 1);
    }
}
