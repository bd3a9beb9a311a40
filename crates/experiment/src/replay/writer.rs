//! Writing a replay's page and trajectory: whole ([`write`]) or frame by frame while it is
//! recorded ([`ReplayWriter`]), into temporary files renamed into place at the end, and
//! the size limit of a page a browser can read.
//!
//! It never leaves a half-written target: a failed or dropped writer leaves the targets
//! as they were.

use std::path::{Path, PathBuf};

use super::page::{PageOptions, PageWriter};
use super::recording::{Frame, Recording};
use super::trajectory::{trajectory_paths, ObjectRows, RobotRows};
use super::ReplayError;
use crate::files;

/// Writes the page and, next to it, the trajectory ([`trajectory_paths`]); returns the
/// trajectory's paths.
pub fn write(rec: &Recording, html_path: &Path) -> Result<[PathBuf; 2], ReplayError> {
    write_with(rec, html_path, PageOptions::default())
}

/// As [`write`], with page options: the files of [`ReplayWriter`], from a whole recording.
pub fn write_with(
    rec: &Recording,
    html_path: &Path,
    opts: PageOptions,
) -> Result<[PathBuf; 2], ReplayError> {
    write_ticking(rec, html_path, opts, &mut || {})
}

/// As [`write_with`], calling `tick` after each frame written.
pub fn write_ticking(
    rec: &Recording,
    html_path: &Path,
    opts: PageOptions,
    tick: &mut dyn FnMut(),
) -> Result<[PathBuf; 2], ReplayError> {
    let mut out = ReplayWriter::create(html_path, opts)?;
    for f in &rec.frames {
        out.frame(rec, f);
        tick();
    }
    out.finish(rec)
}

/// A replay's page and trajectory files written frame by frame, while the replay is
/// recorded ([`FrameSink`] with `keep: false`) or from a whole recording: temporary files
/// next to the targets, renamed into place by [`ReplayWriter::finish`] (dropped before, it
/// leaves the targets as they were). Only one frame is in memory at a time; the files are
/// the same bytes either way.
pub struct ReplayWriter {
    opts: PageOptions,
    files: [(files::AtomicFile, PathBuf); 3],
    writers: Option<(
        RobotRows<files::FileWriter>,
        ObjectRows<files::FileWriter>,
        PageWriter<files::FileWriter>,
    )>,
    /// Writers before the first frame.
    unstarted: Option<[files::FileWriter; 3]>,
    /// The first write error, with the index of its file.
    error: Option<(usize, std::io::Error)>,
    frames: usize,
}

impl ReplayWriter {
    /// Creates the temporary files of page `html_path` and its trajectory.
    pub fn create(html_path: &Path, opts: PageOptions) -> Result<ReplayWriter, ReplayError> {
        let [robots, objects] = trajectory_paths(html_path);
        let (fr, wr) = files::AtomicFile::create(&robots)?;
        let (fo, wo) = files::AtomicFile::create(&objects)?;
        let (fp, wp) = files::AtomicFile::create(html_path)?;
        Ok(ReplayWriter {
            opts,
            files: [(fr, robots), (fo, objects), (fp, html_path.to_path_buf())],
            writers: None,
            unstarted: Some([wr, wo, wp]),
            error: None,
            frames: 0,
        })
    }

    fn start(&mut self, rec: &Recording) {
        let Some([wr, wo, wp]) = self.unstarted.take() else {
            return;
        };
        let started = (|| {
            let r = RobotRows::start(wr).map_err(|e| (0, e.into()))?;
            let o = ObjectRows::start(wo).map_err(|e| (1, e.into()))?;
            let p = PageWriter::start(rec, self.opts, wp).map_err(|e| (2, e))?;
            Ok::<_, (usize, std::io::Error)>((r, o, p))
        })();
        match started {
            Ok(w) => self.writers = Some(w),
            Err(e) => self.error = Some(e),
        }
    }

    /// Writes frame `f` of `rec` to the three files (a write error is kept for
    /// [`ReplayWriter::finish`], and nothing more is written).
    pub fn frame(&mut self, rec: &Recording, f: &Frame) {
        self.start(rec);
        if self.error.is_some() {
            return;
        }
        let Some((r, o, p)) = self.writers.as_mut() else {
            return;
        };
        let written = r
            .frame(&rec.roles, f)
            .map_err(|e| (0, e.into()))
            .and_then(|()| o.frame(f).map_err(|e| (1, e.into())))
            .and_then(|()| p.frame(f).map_err(|e| (2, e)));
        match written {
            Ok(()) => self.frames += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Finishes the files (`rec`: the finished recording, for the page's roles, score and
    /// title) and renames them into place; returns the trajectory's paths, or the first
    /// write error (the targets left as they were).
    pub fn finish(mut self, rec: &Recording) -> Result<[PathBuf; 2], ReplayError> {
        self.start(rec);
        let [(fr, robots), (fo, objects), (fp, _)] = self.files;
        let files = [fr, fo, fp];
        let fail = |files: [files::AtomicFile; 3], (k, e): (usize, std::io::Error)| {
            let f = files.into_iter().nth(k).expect("three files");
            ReplayError::from(f.fail(e))
        };
        if let Some(e) = self.error {
            return Err(fail(files, e));
        }
        let (r, o, p) = self.writers.expect("started above");
        let finished = (|| {
            Ok::<_, (usize, std::io::Error)>([
                r.finish().map_err(|e| (0, e))?,
                o.finish().map_err(|e| (1, e))?,
                p.finish(rec).map_err(|e| (2, e))?,
            ])
        })();
        let writers = match finished {
            Ok(w) => w,
            Err(e) => return Err(fail(files, e)),
        };
        for (f, w) in files.into_iter().zip(writers) {
            f.commit(w)?;
        }
        Ok([robots, objects])
    }
}

/// The largest page a browser reads: V8 (Chromium) strings hold at most 2²⁹ − 24
/// characters, and the page's data is one string (a 512 MB page of 1000 robots × 230 s
/// plays in headless Chromium, a 669 MB one of 300 s does not load).
pub const PAGE_LIMIT_BYTES: u64 = (1 << 29) - 24;

/// A warning for a page of `bytes` bytes at `path` too big for a browser to open, if it is.
pub fn page_size_warning(path: &Path, bytes: u64) -> Option<String> {
    (bytes > PAGE_LIMIT_BYTES).then(|| {
        format!(
            "{} is {:.0} MB, more than a browser can read (about {:.0} MB): it will not play. \
             The trajectory CSVs hold the whole replay; for a page, replay a shorter trial \
             (--set posteval.time=SECONDS) or fewer robots",
            path.display(),
            bytes as f64 / 1e6,
            PAGE_LIMIT_BYTES as f64 / 1e6
        )
    })
}
