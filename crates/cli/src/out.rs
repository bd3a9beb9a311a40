//! Standard output that ends cleanly when it cannot be written: a closed pipe (`atta config
//! | head -1`, after the reader exits) ends the process quietly with exit code 141 (what a
//! Unix tool killed by SIGPIPE reports), a full disk or another write error is one error
//! line on stderr and exit code 1. Never a panic. Every line the commands print goes
//! through [`out!`] and [`outln!`]; nothing here is written to files.

use std::io::Write;

/// Exit code after a closed pipe (128 + SIGPIPE).
pub const BROKEN_PIPE_EXIT: i32 = 141;

/// Writes `args` to standard output and flushes it, ending the process as the module
/// says when that fails.
pub fn write(args: std::fmt::Arguments<'_>) {
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_fmt(args).and_then(|()| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(BROKEN_PIPE_EXIT);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

/// `print!` through [`write`].
macro_rules! out {
    ($($t:tt)*) => { $crate::out::write(format_args!($($t)*)) };
}

/// `println!` through [`write`].
macro_rules! outln {
    ($($t:tt)*) => { $crate::out::write(format_args!("{}\n", format_args!($($t)*))) };
}
