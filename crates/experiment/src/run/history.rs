//! A run's per-generation statistics in their two forms: `history.bin` (exact, binary,
//! append-only) and `generations.csv` (its readable rendering, which the checkpoint
//! seals), with the `level` column of runs that reach the dynamic level.
//!
//! Pure formatting and parsing of bytes (the one file read is [`read_generations`]'s
//! unchecked read for progress displays): it never decides which copy is trusted (that
//! is `commit.rs`) and never writes a file.

use std::path::Path;

use evo::GenerationStats;

use super::RunError;
use crate::config::Setup;

/// Header of `generations.csv` at the kinematic level.
pub const GENERATIONS_HEADER: &str = "generation,best,mean,median,worst,evaluations\n";

/// Header of `generations.csv` of a run with the dynamic level in it
/// (`model.fidelity = "dynamic"`, with or without `evolution.fidelity_switch`): the
/// kinematic header and the level each generation was evaluated at.
pub const GENERATIONS_HEADER_LEVEL: &str = "generation,best,mean,median,worst,evaluations,level\n";

/// The levels of a run's generations, as `generations.csv` records them: a run wholly at
/// the kinematic level has no `level` column (its files are those of a kinematic run),
/// any other run a `level` column naming each generation's level ([`Setup::level_at`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Levels {
    /// Whether `generations.csv` has the `level` column.
    column: bool,
    /// `evolution.fidelity_switch`.
    switch: Option<usize>,
}

impl Levels {
    /// The levels of `setup`'s runs.
    pub fn of(setup: &Setup) -> Self {
        Levels {
            column: setup.config.model.fidelity != crate::level::Fidelity::Kinematic,
            switch: setup.config.evolution.fidelity_switch,
        }
    }

    /// A run wholly at the kinematic level (no `level` column).
    pub fn kinematic() -> Self {
        Levels {
            column: false,
            switch: None,
        }
    }

    /// The header of `generations.csv`.
    pub fn header(self) -> &'static str {
        if self.column {
            GENERATIONS_HEADER_LEVEL
        } else {
            GENERATIONS_HEADER
        }
    }

    /// The level generation `generation` is evaluated at (without a column: kinematic).
    pub fn at(self, generation: usize) -> crate::level::Fidelity {
        match self.switch {
            _ if !self.column => crate::level::Fidelity::Kinematic,
            Some(g) if generation < g => crate::level::Fidelity::Kinematic,
            _ => crate::level::Fidelity::Dynamic,
        }
    }
}

/// The `generations.csv` row of one generation.
pub fn generations_row(h: &GenerationStats, levels: Levels) -> String {
    let level = if levels.column {
        format!(",{}", levels.at(h.generation))
    } else {
        String::new()
    };
    format!(
        "{},{},{},{},{},{}{level}\n",
        h.generation, h.best, h.mean, h.median, h.worst, h.evaluations
    )
}

/// `generations.csv` for a history.
pub fn generations_csv(history: &[GenerationStats], levels: Levels) -> String {
    let mut s = String::from(levels.header());
    for h in history {
        s.push_str(&generations_row(h, levels));
    }
    s
}

/// File name of a run's binary history.
pub const HISTORY: &str = "history.bin";

/// First bytes of `history.bin`. Then one record of [`HISTORY_RECORD`] bytes per
/// generation, little-endian: generation (u64), best, mean, median, worst (f64 bits),
/// evaluations (u64). `generations.csv` is this history rendered as text
/// ([`generations_csv`]), so the checkpoint's one seal of `generations.csv` covers both.
pub const HISTORY_MAGIC: &[u8; 16] = b"atta history v1\n";

/// Bytes of one generation's record in `history.bin`.
pub const HISTORY_RECORD: usize = 48;

/// The `history.bin` record of one generation.
pub fn history_record(h: &GenerationStats) -> [u8; HISTORY_RECORD] {
    let mut r = [0u8; HISTORY_RECORD];
    let words = [
        h.generation as u64,
        h.best.to_bits(),
        h.mean.to_bits(),
        h.median.to_bits(),
        h.worst.to_bits(),
        h.evaluations as u64,
    ];
    for (chunk, w) in r.chunks_exact_mut(8).zip(words) {
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    r
}

/// `history.bin` for a history.
pub fn history_bin(history: &[GenerationStats]) -> Vec<u8> {
    let mut out = HISTORY_MAGIC.to_vec();
    for h in history {
        out.extend_from_slice(&history_record(h));
    }
    out
}

/// The first `n` records of `history.bin` bytes (`None` if the magic is wrong, there are
/// fewer, or a record is not generation `g` at position `g`). Bytes after them are
/// ignored (written after the commit).
pub fn parse_history(bytes: &[u8], n: usize) -> Option<Vec<GenerationStats>> {
    let body = bytes.strip_prefix(HISTORY_MAGIC.as_slice())?;
    if body.len() / HISTORY_RECORD < n {
        return None;
    }
    let word =
        |r: &[u8], i: usize| u64::from_le_bytes(r[8 * i..8 * i + 8].try_into().expect("8 bytes"));
    let out: Vec<GenerationStats> = body
        .chunks_exact(HISTORY_RECORD)
        .take(n)
        .map(|r| GenerationStats {
            generation: word(r, 0) as usize,
            best: f64::from_bits(word(r, 1)),
            mean: f64::from_bits(word(r, 2)),
            median: f64::from_bits(word(r, 3)),
            worst: f64::from_bits(word(r, 4)),
            evaluations: word(r, 5) as usize,
        })
        .collect();
    out.iter()
        .enumerate()
        .all(|(g, h)| h.generation == g)
        .then_some(out)
}

pub(super) fn parse_generations(
    path: &Path,
    bytes: &[u8],
) -> Result<Vec<GenerationStats>, RunError> {
    let bad = |why: String| RunError::BadCheckpoint {
        path: path.to_path_buf(),
        why,
    };
    let mut r = csv::Reader::from_reader(bytes);
    let mut out = Vec::new();
    for rec in r.deserialize() {
        out.push(rec.map_err(|e: csv::Error| bad(e.to_string()))?);
    }
    Ok(out)
}

/// Reads a run folder's `generations.csv` as it is (unchecked; for progress displays —
/// results come from [`verify`]).
pub fn read_generations(dir: &Path) -> Result<Vec<GenerationStats>, RunError> {
    let path = dir.join("generations.csv");
    let bytes = std::fs::read(&path).map_err(|e| RunError::BadCheckpoint {
        path: path.clone(),
        why: e.to_string(),
    })?;
    parse_generations(&path, &bytes)
}
