//! The team-size design: score per robot against team size over one finished study's
//! genomes. For every team size N and every run i it scores the generalist team `GixN`
//! and the in-order specialist team `Dix(N/2)+Cix(N/2)` (and, in a study with coevolution
//! runs, the coevolved team `PixN`: N/2 clones of coevolution run i's dropper and N/2 of
//! its collector) over the study's post-evaluation trials (trial k starts as the study's
//! trial k, as `atta team` does), in one or both arenas:
//!
//! - [`Arena::Fixed`]: the study's arena and `posteval.objects` (density grows with N);
//! - [`Arena::Density`]: the arena widened with the team — `world.width` = W0 · N/2, each
//!   light's y scaled by N/2 (spread over the nest wall the same way) — and
//!   `posteval.objects` · N/2 objects (constant density).
//!
//! Sizes must be even (N/2 droppers and N/2 collectors; the density arena is N/2 pair
//! arenas wide). Nothing evolves: the genomes are the study's.
//!
//! ```text
//! OUT/team_size.json                  atta version, the study, its fingerprint, sizes, arenas, trials
//! OUT/cells/<arena>-n<N>-run<i>.csv   one cell: both teams' trials (the `atta team` CSV columns)
//! OUT/cells/<arena>-n<N>-run<i>.json  the cell's commit: the seal of its CSV
//! OUT/team_size.csv                   one row per team and arena
//! OUT/team_size.md                    the table and the tests
//! OUT/team_size.{svg,png}             score per robot against team size
//! ```
//!
//! A cell is written atomically once both its teams are scored, then its seal (the
//! commit), so a killed run resumes with the missing cells only (a cell whose CSV is not
//! what its seal committed is scored again, and said); the tables and the figure ([`crate::report::team_size`])
//! are rebuilt from the cells. Results do not depend on the thread count: every trial is
//! a function of (study seed, team name, trial).

use std::path::{Path, PathBuf};

use evo::seed;
use serde::{Deserialize, Serialize};

use super::posteval::{self as study_posteval, Genomes};
use super::{Progress, StudyError};
use crate::config::{limits, Setup};
use crate::files::{self, FolderLock};
use crate::post_eval::{self, Team, TrialScore};
use crate::stats::{self, Describe, MannWhitney};
use crate::team::Composition;

/// The folder's manifest (written last when the folder is started: a folder counts once
/// it is in place).
pub const MANIFEST: &str = "team_size.json";
/// Sub-folder of the cells.
pub const CELLS: &str = "cells";
/// Significance level of the per-size verdicts (after Holm).
pub const ALPHA: f64 = 0.05;

/// Where a team is scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Arena {
    /// The study's arena and objects.
    Fixed,
    /// The arena widened with the team and objects in proportion (constant density).
    Density,
}

impl Arena {
    /// `fixed` or `density`.
    pub fn name(self) -> &'static str {
        match self {
            Arena::Fixed => "fixed",
            Arena::Density => "density",
        }
    }
}

/// Team kinds, in table order: the generalist team, the in-order specialist team and (in
/// a study with coevolution runs) the coevolved team.
pub const KINDS: [&str; 3] = ["generalist", "in-order", "coevolved"];

/// The team kinds of a study: the first two [`KINDS`], all three with `coevolved`.
pub fn kinds(coevolved: bool) -> &'static [&'static str] {
    &KINDS[..if coevolved { 3 } else { 2 }]
}

/// The names of run `run`'s teams of `n` robots (normalised: `G1` for `G1x2`, `D1+C1`
/// for `D1x1+C1x1`, `P1` for `P1x2`): generalists, specialists, then with `coevolved` the
/// coevolved pair's robots.
pub fn compositions(n: usize, run: usize, coevolved: bool) -> Vec<Composition> {
    let mut out = vec![
        Composition::generalists(run, n),
        Composition::specialists(run, n / 2, run, n / 2),
    ];
    if coevolved {
        out.push(Composition::coevolved(run, n));
    }
    out
}

/// Checks and sorts a list of team sizes (duplicates dropped): each even, at least 2, at
/// most the team-size limit.
pub fn check_sizes(sizes: &[usize]) -> Result<Vec<usize>, StudyError> {
    let bad = |n: usize, m: String| StudyError::Invalid(format!("--sizes {n}: {m}"));
    if sizes.is_empty() {
        return Err(StudyError::Invalid(
            "--sizes: give at least one team size".into(),
        ));
    }
    let max = limits::TEAM_SIZE.1;
    for &n in sizes {
        if n < 2 {
            return Err(bad(n, "a team needs at least 2 robots (one dropper and one collector in the specialist team)".into()));
        }
        if n % 2 == 1 {
            return Err(bad(n, "team sizes must be even: the specialist team is N/2 droppers and N/2 collectors, and the density arena is N/2 pair arenas wide".into()));
        }
        if n > max {
            return Err(bad(n, format!("must be in 2..={max}")));
        }
    }
    let mut s = sizes.to_vec();
    s.sort_unstable();
    s.dedup();
    Ok(s)
}

/// The evaluation setup and the objects of `n`-robot teams in `arena`, from the study's
/// setup (the density arena: `world.width` and each light's y times N/2, objects times
/// N/2).
pub fn arena_setup(study: &Setup, arena: Arena, n: usize) -> Result<(Setup, usize), StudyError> {
    let objects = study.config.posteval.objects;
    match arena {
        Arena::Fixed => Ok((study.clone(), objects)),
        Arena::Density => {
            let scale = n as f64 / 2.0;
            let mut cfg = study.config.clone();
            cfg.world.width *= scale;
            for l in &mut cfg.world.lights {
                l[1] *= scale;
            }
            let objects = (objects as f64 * scale).round() as usize;
            let (lo, hi) = limits::OBJECTS;
            if !(lo..=hi).contains(&objects) {
                return Err(StudyError::Invalid(format!(
                    "--sizes {n}: the density arena would hold {objects} objects (at most {hi})"
                )));
            }
            let origin = format!("the density arena of {n} robots");
            Ok((cfg.validate(&origin, None)?, objects))
        }
    }
}

/// The manifest `team_size.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// atta version.
    pub atta_version: String,
    /// The study folder, as given when the folder was started.
    pub study: String,
    /// FNV-1a (16 hex digits) of the study's `config.toml` and its final genomes: what the
    /// scores depend on.
    pub study_fingerprint: String,
    /// The study's master seed.
    pub seed: u64,
    /// Runs per behaviour of the study.
    pub runs: usize,
    /// Trials per team.
    pub trials: usize,
    /// Team sizes, increasing.
    pub sizes: Vec<usize>,
    /// Arenas, in table order.
    pub arenas: Vec<Arena>,
}

impl Manifest {
    /// Reads `dir`'s manifest; `None` when there is none.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, StudyError> {
        let path = dir.join(MANIFEST);
        if !path.is_file() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| files::FileError::new("cannot read", &path, e))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| StudyError::BadResult(path, e.to_string()))
    }

    /// What in `self` (the current settings) contradicts `found` (a folder's manifest),
    /// each naming both values.
    pub fn conflicts(&self, found: &Manifest) -> Vec<String> {
        let list = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
        let arenas = |v: &[Arena]| v.iter().map(|a| a.name()).collect::<Vec<_>>().join(",");
        let mut c = Vec::new();
        if self.study_fingerprint != found.study_fingerprint {
            c.push(format!(
                "--study {} (fingerprint {}) is not the study the folder was made from ({}, fingerprint {})",
                self.study, self.study_fingerprint, found.study, found.study_fingerprint
            ));
        }
        if self.sizes != found.sizes {
            c.push(format!(
                "--sizes {} but the folder has sizes {}",
                list(&self.sizes),
                list(&found.sizes)
            ));
        }
        if self.arenas != found.arenas {
            c.push(format!(
                "--arena {} but the folder has arenas {}",
                arenas(&self.arenas),
                arenas(&found.arenas)
            ));
        }
        if self.trials != found.trials {
            c.push(format!(
                "--trials {} but the folder has {} trials",
                self.trials, found.trials
            ));
        }
        if self.atta_version != found.atta_version {
            c.push(format!(
                "this is atta {} but the folder was made by atta {}",
                self.atta_version, found.atta_version
            ));
        }
        c
    }
}

/// The fingerprint of a study: FNV-1a of its configuration and final genomes (the
/// coevolved pairs' after the others).
pub fn fingerprint(setup: &Setup, genomes: &Genomes) -> String {
    let mut h = seed::fnv1a(setup.config.to_toml().bytes());
    for g in genomes
        .generalist
        .iter()
        .chain(&genomes.dropper)
        .chain(&genomes.collector)
        .chain(genomes.coevolved.iter().flatten())
    {
        h = seed::fnv1a_extend(h, post_eval::genome_hash(g).to_le_bytes());
    }
    format!("{h:016x}")
}

/// One (arena, size) of the plan: its setup, objects and, per run, the two teams.
pub struct SizeCell {
    /// The arena.
    pub arena: Arena,
    /// Robots per team.
    pub size: usize,
    /// The evaluation setup.
    pub setup: Setup,
    /// Objects in the source at the start.
    pub objects: usize,
    /// Per run (in run order): the generalist team, the in-order specialist team and (in
    /// a study with coevolution runs) the coevolved team, in [`KINDS`] order.
    pub teams: Vec<Vec<Team>>,
}

/// What a team-size study scores, checked before anything is written.
pub struct Plan {
    /// The manifest.
    pub manifest: Manifest,
    /// The (arena, size) cells, arenas outer, sizes inner.
    pub cells: Vec<SizeCell>,
    /// The study's seed (every trial's master seed).
    pub seed: u64,
    /// Simulated seconds per trial.
    pub time: f64,
}

impl Plan {
    /// The plan over study `study` (its setup and final genomes, `study_dir` as given):
    /// checks the sizes, builds every arena and team, and checks that every team fits its
    /// start areas (the capacity error names the size, the team and the arena).
    pub fn new(
        study: &Setup,
        study_dir: &Path,
        genomes: &Genomes,
        sizes: &[usize],
        arenas: &[Arena],
        trials: usize,
    ) -> Result<Plan, StudyError> {
        let sizes = check_sizes(sizes)?;
        let (lo, hi) = limits::TRIALS;
        if !(lo..=hi).contains(&trials) {
            return Err(StudyError::Invalid(format!(
                "--trials {trials}: must be in {lo}..={hi}"
            )));
        }
        if arenas.is_empty() {
            return Err(StudyError::Invalid("--arena: give an arena".into()));
        }
        let runs = study.config.study.runs;
        let coevolved = !genomes.coevolved.is_empty();
        let mut cells = Vec::new();
        for &arena in arenas {
            for &n in &sizes {
                let (setup, objects) = arena_setup(study, arena, n)?;
                let mut teams = Vec::with_capacity(runs);
                for run in 1..=runs {
                    let team = |c: &Composition| {
                        study_posteval::team(genomes, c).map_err(|e| {
                            StudyError::Invalid(format!("--study {}: {e}", study_dir.display()))
                        })
                    };
                    let comps = compositions(n, run, coevolved);
                    teams.push(comps.iter().map(team).collect::<Result<Vec<_>, _>>()?);
                }
                // Every run's teams start alike: checking run 1's checks them all.
                for team in teams.first().into_iter().flatten() {
                    post_eval::check_capacity(&setup.world, objects, &team.starts(), trials)
                        .map_err(|e| {
                            StudyError::Invalid(format!(
                                "--sizes {n}: the team {} does not fit in the {} arena: {e}",
                                team.name,
                                arena.name()
                            ))
                        })?;
                }
                cells.push(SizeCell {
                    arena,
                    size: n,
                    setup,
                    objects,
                    teams,
                });
            }
        }
        Ok(Plan {
            manifest: Manifest {
                atta_version: env!("CARGO_PKG_VERSION").into(),
                study: study_dir.display().to_string(),
                study_fingerprint: fingerprint(study, genomes),
                seed: study.config.study.seed,
                runs,
                trials,
                sizes,
                arenas: arenas.to_vec(),
            },
            cells,
            seed: study.config.study.seed,
            time: study.config.posteval.time,
        })
    }

    /// Work units (simulated robot-seconds) of every team trial.
    pub fn units(&self) -> u64 {
        self.cells.iter().map(|c| self.cell_units(c)).sum()
    }

    fn trial_weight(&self, c: &SizeCell) -> u64 {
        (c.size as f64 * self.time).max(1.0) as u64
    }

    fn cell_units(&self, c: &SizeCell) -> u64 {
        (c.teams.len() * self.kinds() * self.manifest.trials) as u64 * self.trial_weight(c)
    }

    /// Teams per run and size: 2, or 3 in a study with coevolution runs.
    pub fn kinds(&self) -> usize {
        self.cells
            .first()
            .and_then(|c| c.teams.first())
            .map_or(2, Vec::len)
    }
}

/// The file of run `run`'s cell of (`arena`, `size`) below `dir`.
pub fn cell_path(dir: &Path, arena: Arena, size: usize, run: usize) -> PathBuf {
    dir.join(CELLS)
        .join(format!("{}-n{size}-run{run}.csv", arena.name()))
}

/// The seal file of a cell (`cell_path` with `.json`): the cell's commit, written after
/// its CSV. A cell counts as scored only while the seal matches its CSV.
pub fn cell_seal_path(dir: &Path, arena: Arena, size: usize, run: usize) -> PathBuf {
    cell_path(dir, arena, size, run).with_extension("json")
}

/// A cell's seal file: the length and hash of its CSV ([`files::Seal`], as a budget
/// cell's `posteval.json` seals its files).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSeal {
    /// The cell's CSV.
    pub scores_csv: files::Seal,
}

/// Whether the cell's CSV is there and is what its seal committed (`None`: no CSV;
/// `Some(false)`: a CSV its seal does not cover).
pub fn cell_committed(dir: &Path, arena: Arena, size: usize, run: usize) -> Option<bool> {
    let csv = std::fs::read(cell_path(dir, arena, size, run)).ok()?;
    let seal = std::fs::read(cell_seal_path(dir, arena, size, run))
        .ok()
        .and_then(|b| serde_json::from_slice::<CellSeal>(&b).ok());
    Some(seal.is_some_and(|s| s.scores_csv == files::Seal::of(&csv)))
}

/// One team's score in one arena.
#[derive(Clone, Debug, Serialize)]
pub struct TeamScore {
    /// `fixed` or `density`.
    pub arena: Arena,
    /// Robots.
    pub size: usize,
    /// `generalist`, `in-order` or `coevolved`.
    pub kind: &'static str,
    /// Evolutionary run (1-based).
    pub run: usize,
    /// Normalised team name.
    pub team: String,
    /// Objects in the source at the start.
    pub objects: usize,
    /// Trials.
    pub trials: usize,
    /// Mean objects in the nest over the trials (the team's value).
    pub score: f64,
    /// `score` / `size`.
    pub score_per_robot: f64,
}

/// One (arena, size): generalist teams against in-order specialist teams on team means.
#[derive(Clone, Debug, Serialize)]
pub struct SizeComparison {
    /// The arena.
    pub arena: Arena,
    /// Robots per team.
    pub size: usize,
    /// Objects at the start.
    pub objects: usize,
    /// Team scores of the generalist teams (one per run).
    pub generalist: Describe,
    /// Team scores of the in-order specialist teams (one per run).
    pub specialist: Describe,
    /// Two-sided Mann–Whitney U test of the generalist against the specialist team scores.
    pub mann_whitney: MannWhitney,
    /// Holm-adjusted p across the sizes of this arena.
    pub p_holm: f64,
    /// Vargha–Delaney A12 of generalist over specialist teams.
    pub a12: f64,
    /// The smallest p the test can reach with these group sizes.
    pub min_p: f64,
    /// In a study with coevolution runs: the generalist teams against the coevolved teams.
    pub coevolved: Option<CoevolvedComparison>,
}

/// One (arena, size) of a study with coevolution runs: generalist teams against coevolved
/// teams on team means (Holm across the arena's sizes, a family of its own).
#[derive(Clone, Debug, Serialize)]
pub struct CoevolvedComparison {
    /// Team scores of the coevolved teams (one per coevolution run).
    pub coevolved: Describe,
    /// Two-sided Mann–Whitney U test of the generalist against the coevolved team scores.
    pub mann_whitney: MannWhitney,
    /// Holm-adjusted p across the sizes of this arena.
    pub p_holm: f64,
    /// Vargha–Delaney A12 of generalist over coevolved teams.
    pub a12: f64,
}

/// The size × kind interaction in one arena: does the score per robot of specialist
/// teams change with the team size differently from that of generalist teams? Tested on
/// runs: each run's slope of score per robot against log2 N (objects per robot per
/// doubling of the team, least squares over the sizes of the study), generalist runs'
/// slopes against specialist runs' slopes by the exact Mann–Whitney test.
#[derive(Clone, Debug, Serialize)]
pub struct Interaction {
    /// The arena.
    pub arena: Arena,
    /// The specialist kind compared with the generalist teams: `in-order` or `coevolved`.
    pub kind: &'static str,
    /// Per-run slopes of the generalist teams.
    pub generalist_slopes: Vec<f64>,
    /// Per-run slopes of the specialist teams (of `kind`).
    pub specialist_slopes: Vec<f64>,
    /// Hodges–Lehmann shift of the specialist slopes over the generalist ones (positive:
    /// specialists lose less per robot as teams grow).
    pub shift: f64,
    /// Its exact interval at ≥ 95 % (the level reached is given).
    pub shift_ci95: crate::inference::Interval,
    /// Two-sided exact Mann–Whitney test of the slopes.
    pub mann_whitney: crate::inference::RankTest,
    /// Holm-adjusted p in the family of the kind's [`INTERACTION_FAMILY`] tests (one per
    /// arena kind, whatever `--sizes` and `--arena` are; an arena not studied counts as a
    /// test with p = 1). The coevolved teams' tests are a family of their own.
    pub p_holm: f64,
}

/// The Holm family of the interaction tests of one specialist kind: one per arena kind
/// (fixed, density).
pub const INTERACTION_FAMILY: usize = 2;

/// The interaction tests of `rows`, one per arena of `arenas` that has at least two
/// sizes, for in-order teams and (when `rows` has them) for coevolved teams; Holm over a
/// family of [`INTERACTION_FAMILY`] per specialist kind.
pub fn interactions(rows: &[TeamScore], arenas: &[Arena]) -> Vec<Interaction> {
    let mut out = interactions_of(rows, arenas, KINDS[1]);
    if rows.iter().any(|t| t.kind == KINDS[2]) {
        out.extend(interactions_of(rows, arenas, KINDS[2]));
    }
    out
}

fn interactions_of(rows: &[TeamScore], arenas: &[Arena], kind: &'static str) -> Vec<Interaction> {
    use crate::inference::{self, Alternative};
    let mut out: Vec<Interaction> = Vec::new();
    for &arena in arenas {
        let of = |kind: &str| -> Vec<f64> {
            let mut runs: Vec<usize> = rows
                .iter()
                .filter(|t| t.arena == arena && t.kind == kind)
                .map(|t| t.run)
                .collect();
            runs.sort_unstable();
            runs.dedup();
            runs.iter()
                .map(|&r| {
                    let pts: Vec<&TeamScore> = rows
                        .iter()
                        .filter(|t| t.arena == arena && t.kind == kind && t.run == r)
                        .collect();
                    let x: Vec<f64> = pts.iter().map(|t| (t.size as f64).log2()).collect();
                    let y: Vec<f64> = pts.iter().map(|t| t.score_per_robot).collect();
                    inference::slope(&x, &y)
                })
                .collect()
        };
        let (g, d) = (of(KINDS[0]), of(kind));
        if g.is_empty() || g.iter().chain(&d).any(|v| v.is_nan()) {
            continue;
        }
        let mw = inference::mann_whitney(&d, &g, Alternative::TwoSided);
        out.push(Interaction {
            arena,
            kind,
            shift: inference::hodges_lehmann(&d, &g),
            shift_ci95: inference::hodges_lehmann_ci(&d, &g, 1.0 - ALPHA),
            p_holm: mw.p_value,
            mann_whitney: mw,
            generalist_slopes: g,
            specialist_slopes: d,
        });
    }
    let mut p: Vec<f64> = out.iter().map(|i| i.mann_whitney.p_value).collect();
    p.resize(INTERACTION_FAMILY.max(p.len()), 1.0);
    for (i, h) in out.iter_mut().zip(stats::holm(&p)) {
        i.p_holm = h;
    }
    out
}

/// A finished team-size study.
#[derive(Clone, Debug)]
pub struct Results {
    /// The manifest.
    pub manifest: Manifest,
    /// Every team, in (arena, size, run, kind) order.
    pub rows: Vec<TeamScore>,
    /// One per (arena, size), in plan order.
    pub comparisons: Vec<SizeComparison>,
    /// The size × kind interaction per arena (the study's test of "specialists degrade
    /// less as teams grow").
    pub interactions: Vec<Interaction>,
}

/// Holm's correction of the per-size tests across the sizes of each arena: one family
/// for generalist vs in-order teams and one for generalist vs coevolved teams.
fn holm_per_arena(comparisons: &mut [SizeComparison], arenas: &[Arena]) {
    for arena in arenas {
        let idx: Vec<usize> = (0..comparisons.len())
            .filter(|&i| comparisons[i].arena == *arena)
            .collect();
        let p: Vec<f64> = idx
            .iter()
            .map(|&i| comparisons[i].mann_whitney.p_value)
            .collect();
        for (&i, h) in idx.iter().zip(stats::holm(&p)) {
            comparisons[i].p_holm = h;
        }
        let p: Vec<f64> = idx
            .iter()
            .filter_map(|&i| comparisons[i].coevolved.as_ref())
            .map(|c| c.mann_whitney.p_value)
            .collect();
        let mut holm = stats::holm(&p).into_iter();
        for &i in &idx {
            if let Some(c) = comparisons[i].coevolved.as_mut() {
                c.p_holm = holm.next().unwrap_or(c.p_holm);
            }
        }
    }
}

/// The team scores (mean over trials) of a cell's rows, checked against its teams and
/// `trials`; an error says what is wrong.
fn cell_scores(rows: &[TrialScore], teams: &[Team], trials: usize) -> Result<Vec<f64>, String> {
    let mut out = vec![0.0; teams.len()];
    for (k, team) in teams.iter().enumerate() {
        let mine: Vec<&TrialScore> = rows.iter().filter(|r| r.team == team.name).collect();
        let ok = mine.len() == trials && mine.iter().enumerate().all(|(i, r)| r.trial == i);
        if !ok {
            return Err(format!(
                "it should hold trials 0-{} of team {}",
                trials - 1,
                team.name
            ));
        }
        out[k] = mine.iter().map(|r| r.score).sum::<f64>() / trials as f64;
    }
    if rows.len() != teams.len() * trials {
        return Err(format!(
            "it holds {} rows, not {}",
            rows.len(),
            teams.len() * trials
        ));
    }
    Ok(out)
}

/// Reads a cell file back: the (team, trial, score) of each row.
fn read_cell(path: &Path) -> Result<Vec<TrialScore>, String> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| e.to_string())?;
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    if header.iter().take(3).collect::<Vec<_>>() != ["team", "trial", "score"] {
        return Err("its header is not team,trial,score,…".into());
    }
    let mut rows = Vec::new();
    for (line, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| e.to_string())?;
        let bad = || format!("row {} is not team,trial,score,…", line + 1);
        rows.push(TrialScore {
            team: rec.get(0).ok_or_else(bad)?.to_string(),
            trial: rec.get(1).and_then(|v| v.parse().ok()).ok_or_else(bad)?,
            score: rec.get(2).and_then(|v| v.parse().ok()).ok_or_else(bad)?,
            starts: Vec::new(),
        });
    }
    Ok(rows)
}

/// Locks `dir`, creates it (or checks it, on resume: the manifest must agree) and writes
/// the manifest. A folder holding only temporary files counts as empty.
fn prepare(plan: &Plan, dir: &Path, resume: bool) -> Result<FolderLock, StudyError> {
    let lock = FolderLock::acquire(dir)?;
    match Manifest::read(dir)? {
        Some(found) => {
            if !resume {
                return Err(StudyError::Invalid(format!(
                    "{} exists and holds a team-size study; pass --resume to continue it or --force to replace it",
                    dir.display()
                )));
            }
            let c = plan.manifest.conflicts(&found);
            if !c.is_empty() {
                return Err(StudyError::Invalid(format!(
                    "cannot resume {}: a resumed folder keeps its settings ({}); these contradict it: {}",
                    dir.display(),
                    dir.join(MANIFEST).display(),
                    c.join("; ")
                )));
            }
            files::remove_temp_files(dir)?;
            files::remove_temp_files(&dir.join(CELLS))?;
        }
        None => {
            let names = files::entries(dir);
            if names.iter().any(|n| !files::is_temp_name(n)) {
                return Err(StudyError::Invalid(format!(
                    "{} exists and is not empty (and is not a team-size folder); give a new --out folder",
                    dir.display()
                )));
            }
            for n in &names {
                files::remove_file(&dir.join(n))?;
            }
            files::write_atomic(&dir.join(MANIFEST), &files::pretty_json(&plan.manifest))?;
        }
    }
    Ok(lock)
}

/// Whether `dir` is a team-size folder (for `--force`): its manifest reads, or it holds
/// only temporary files.
pub fn is_team_size_folder(dir: &Path) -> Result<(), String> {
    match Manifest::read(dir) {
        Ok(Some(_)) => Ok(()),
        Ok(None) if files::entries(dir).iter().all(|n| files::is_temp_name(n)) => Ok(()),
        Ok(None) => Err(format!("it has no {MANIFEST}")),
        Err(e) => Err(e.to_string()),
    }
}

/// Scores every cell of `plan` into `dir` (computing only missing cells on resume) and
/// returns the results. Trials run on the global rayon pool.
pub fn run(
    plan: &Plan,
    dir: &Path,
    resume: bool,
    progress: &dyn Progress,
) -> Result<Results, StudyError> {
    use rayon::prelude::*;
    let _lock = prepare(plan, dir, resume)?;
    files::ensure_dir(&dir.join(CELLS))?;
    progress.total(plan.units());
    let trials = plan.manifest.trials;
    let kinds = plan.kinds();
    let per_run = (kinds * trials) as u64;
    let mut rows = Vec::new();
    let mut comparisons = Vec::new();
    for (i, c) in plan.cells.iter().enumerate() {
        progress.message(&format!("{}/{}", i + 1, plan.cells.len()));
        let done: Vec<bool> = (1..=c.teams.len())
            .map(|run| match cell_committed(dir, c.arena, c.size, run) {
                Some(true) => true,
                Some(false) => {
                    progress.note(&format!(
                        "{} is not what its seal ({}) committed; scoring the cell again",
                        cell_path(dir, c.arena, c.size, run).display(),
                        cell_seal_path(dir, c.arena, c.size, run)
                            .file_name()
                            .map(|n| n.to_string_lossy().into_owned())
                            .unwrap_or_default()
                    ));
                    false
                }
                None => false,
            })
            .collect();
        let n_done = done.iter().filter(|&&d| d).count() as u64;
        let weight = plan.trial_weight(c);
        progress.skip(n_done * per_run * weight);
        progress.phase(
            &format!("{} arena, {} robots", c.arena.name(), c.size),
            "trials",
            c.teams.len() as u64 * per_run,
            weight,
            n_done * per_run,
        );
        let mut means: Vec<Vec<f64>> = vec![Vec::new(); kinds];
        for (r, teams) in c.teams.iter().enumerate() {
            let run = r + 1;
            let path = cell_path(dir, c.arena, c.size, run);
            let scores = if done[r] {
                let found = read_cell(&path).and_then(|rows| cell_scores(&rows, teams, trials));
                found.map_err(|why| {
                    StudyError::BadResult(
                        path.clone(),
                        format!("{why}; delete it to score the cell again"),
                    )
                })?
            } else {
                let tick = || progress.advance(1);
                let scored: Vec<Result<Vec<TrialScore>, sim::PlacementError>> = teams
                    .par_iter()
                    .map(|t| {
                        post_eval::evaluate_team(&c.setup, t, c.objects, trials, plan.seed, &tick)
                    })
                    .collect();
                let mut all = Vec::with_capacity(kinds * trials);
                for s in scored {
                    all.extend(s?);
                }
                let csv = study_posteval::scores_csv(&all);
                files::write_atomic(&path, csv.as_bytes())?;
                let seal = CellSeal {
                    scores_csv: files::Seal::of(csv.as_bytes()),
                };
                files::write_atomic(
                    &cell_seal_path(dir, c.arena, c.size, run),
                    &files::pretty_json(&seal),
                )?;
                cell_scores(&all, teams, trials).map_err(|e| StudyError::BadResult(path, e))?
            };
            for (k, team) in teams.iter().enumerate() {
                means[k].push(scores[k]);
                rows.push(TeamScore {
                    arena: c.arena,
                    size: c.size,
                    kind: KINDS[k],
                    run,
                    team: team.name.clone(),
                    objects: c.objects,
                    trials,
                    score: scores[k],
                    score_per_robot: scores[k] / c.size as f64,
                });
            }
        }
        let mw = stats::mann_whitney(&means[0], &means[1]);
        let coevolved = means.get(2).map(|p| {
            let mw = stats::mann_whitney(&means[0], p);
            CoevolvedComparison {
                coevolved: Describe::of(p),
                p_holm: mw.p_value,
                mann_whitney: mw,
                a12: stats::a12(&means[0], p),
            }
        });
        comparisons.push(SizeComparison {
            arena: c.arena,
            size: c.size,
            objects: c.objects,
            generalist: Describe::of(&means[0]),
            specialist: Describe::of(&means[1]),
            p_holm: mw.p_value,
            mann_whitney: mw,
            a12: stats::a12(&means[0], &means[1]),
            min_p: stats::min_mann_whitney_p(means[0].len(), means[1].len()),
            coevolved,
        });
    }
    holm_per_arena(&mut comparisons, &plan.manifest.arenas);
    let interactions = interactions(&rows, &plan.manifest.arenas);
    Ok(Results {
        manifest: plan.manifest.clone(),
        rows,
        comparisons,
        interactions,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_size_by_kind_interaction_is_tested_on_per_run_slopes() {
        // Per robot: generalists lose 0.4 per doubling, specialists 0.1 (run noise ±0.03):
        // every specialist slope is above every generalist slope, 6 vs 6 runs.
        let mut rows = Vec::new();
        for run in 1..=6 {
            for (k, kind) in kinds(false).iter().enumerate() {
                for &size in &[2usize, 4, 8] {
                    let slope = if k == 0 { -0.4 } else { -0.1 };
                    let noise = 0.01 * (run as f64 - 3.5);
                    let per_robot = 1.5 + (slope + noise) * (size as f64).log2();
                    rows.push(TeamScore {
                        arena: Arena::Fixed,
                        size,
                        kind,
                        run,
                        team: String::new(),
                        objects: 7,
                        trials: 1,
                        score: per_robot * size as f64,
                        score_per_robot: per_robot,
                    });
                }
            }
        }
        let i = interactions(&rows, &[Arena::Fixed]);
        assert_eq!(i.len(), 1);
        assert_eq!(i[0].kind, "in-order");
        assert!((i[0].generalist_slopes[0] - (-0.4 - 0.025)).abs() < 1e-12);
        assert!((i[0].shift - 0.3).abs() < 1e-12, "{}", i[0].shift);
        // Exact: complete separation of 6 vs 6 = 2 / C(12, 6); Holm over the two arena
        // kinds even though only one was studied.
        assert!((i[0].mann_whitney.p_value - 2.0 / 924.0).abs() < 1e-15);
        assert!((i[0].p_holm - 4.0 / 924.0).abs() < 1e-15);
        // No interaction: equal slopes give a large p.
        for r in rows.iter_mut().filter(|r| r.kind == KINDS[1]) {
            r.score_per_robot = 1.5 + (-0.4 + 0.01 * (r.run as f64 - 3.2)) * (r.size as f64).log2();
        }
        let j = interactions(&rows, &[Arena::Fixed]);
        assert!(j[0].mann_whitney.p_value > 0.5, "{:?}", j[0].mann_whitney);
        // Coevolved teams that lose 0.2 per doubling: a test of their own, in a Holm
        // family of their own (the in-order test's p does not enter it).
        let coevolved: Vec<TeamScore> = rows
            .iter()
            .filter(|r| r.kind == KINDS[0])
            .map(|r| {
                let per_robot = 1.5 + (-0.2 + 0.01 * (r.run as f64 - 3.5)) * (r.size as f64).log2();
                TeamScore {
                    kind: KINDS[2],
                    score_per_robot: per_robot,
                    score: per_robot * r.size as f64,
                    ..r.clone()
                }
            })
            .collect();
        rows.extend(coevolved);
        let k = interactions(&rows, &[Arena::Fixed]);
        assert_eq!(k.len(), 2);
        assert_eq!((k[0].kind, k[1].kind), ("in-order", "coevolved"));
        assert_eq!(k[0].p_holm, j[0].p_holm);
        assert!((k[1].shift - 0.2).abs() < 1e-12, "{}", k[1].shift);
        assert!((k[1].p_holm - 4.0 / 924.0).abs() < 1e-15, "{}", k[1].p_holm);
    }

    #[test]
    fn each_arena_corrects_its_sizes_in_one_family_per_specialist_kind() {
        let g = [1.0, 2.0, 3.0, 4.0];
        let comparison = |arena, size, d: &[f64], p: &[f64]| {
            let mw = stats::mann_whitney(&g, d);
            let pw = stats::mann_whitney(&g, p);
            SizeComparison {
                arena,
                size,
                objects: 7,
                generalist: Describe::of(&g),
                specialist: Describe::of(d),
                p_holm: mw.p_value,
                mann_whitney: mw,
                a12: 0.5,
                min_p: 0.03,
                coevolved: Some(CoevolvedComparison {
                    coevolved: Describe::of(p),
                    p_holm: pw.p_value,
                    mann_whitney: pw,
                    a12: 0.5,
                }),
            }
        };
        let (low, same) = ([-4.0, -3.0, -2.0, -1.0], [1.5, 2.5, 3.5, 4.5]);
        let mut c = vec![
            comparison(Arena::Fixed, 2, &low, &same),
            comparison(Arena::Fixed, 4, &same, &low),
            comparison(Arena::Density, 4, &low, &low),
        ];
        let raw: Vec<(f64, f64)> = c
            .iter()
            .map(|c| {
                let p = c.coevolved.as_ref().unwrap().mann_whitney.p_value;
                (c.mann_whitney.p_value, p)
            })
            .collect();
        holm_per_arena(&mut c, &[Arena::Fixed, Arena::Density]);
        let holm = |v: &[f64]| stats::holm(v);
        let fixed = holm(&[raw[0].0, raw[1].0]);
        let fixed_p = holm(&[raw[0].1, raw[1].1]);
        assert_eq!((c[0].p_holm, c[1].p_holm), (fixed[0], fixed[1]));
        let got: Vec<f64> = c
            .iter()
            .map(|c| c.coevolved.as_ref().unwrap().p_holm)
            .collect();
        assert_eq!(got, [fixed_p[0], fixed_p[1], raw[2].1]);
        assert_eq!(c[2].p_holm, raw[2].0);
        // The two families differ: the in-order and coevolved p-values are not pooled.
        assert!(c[0].p_holm < fixed_p[0] && got[1] < c[1].p_holm, "{c:?}");
    }

    #[test]
    fn the_fingerprint_covers_the_coevolved_pairs() {
        let setup = crate::Config::default().validate("test", None).unwrap();
        let g = |v: f64| evo::Genome(vec![v; 3]);
        let mut genomes = Genomes {
            generalist: vec![g(1.0)],
            dropper: vec![g(2.0)],
            collector: vec![g(3.0)],
            coevolved: Vec::new(),
        };
        let alone = fingerprint(&setup, &genomes);
        genomes.coevolved.push([g(4.0), g(5.0)]);
        let with = fingerprint(&setup, &genomes);
        genomes.coevolved[0][1] = g(6.0);
        assert!(alone != with && with != fingerprint(&setup, &genomes));
    }

    #[test]
    fn sizes_are_even_at_least_two_sorted_and_without_repeats() {
        assert_eq!(check_sizes(&[8, 2, 4, 2]).unwrap(), [2, 4, 8]);
        let e = |v: &[usize]| check_sizes(v).unwrap_err().to_string();
        assert!(e(&[2, 3]).contains("--sizes 3: team sizes must be even"));
        assert!(e(&[0]).contains("--sizes 0: a team needs at least 2 robots"));
        assert!(e(&[1002]).contains("--sizes 1002: must be in 2..=1000"));
        assert!(e(&[]).contains("at least one team size"));
    }

    #[test]
    fn the_density_arena_widens_the_arena_lights_and_objects_with_the_team() {
        let study = crate::Config::default().validate("test", None).unwrap();
        let (fixed, m) = arena_setup(&study, Arena::Fixed, 8).unwrap();
        assert_eq!((fixed.config.world.width, m), (4.0, 7));
        let (wide, m) = arena_setup(&study, Arena::Density, 8).unwrap();
        assert_eq!((wide.config.world.width, m), (16.0, 28));
        let ys: Vec<f64> = wide.config.world.lights.iter().map(|l| l[1]).collect();
        assert_eq!(ys, [2.0, 8.0, 14.0]);
        let xs: Vec<f64> = wide.config.world.lights.iter().map(|l| l[0]).collect();
        assert_eq!(xs, [-0.1, -0.1, -0.1]);
        // Two robots: the study's own arena.
        let (pair, m) = arena_setup(&study, Arena::Density, 2).unwrap();
        assert_eq!((pair.config, m), (study.config.clone(), 7));
    }

    #[test]
    fn team_names_are_the_normalised_ones_of_the_study() {
        let names = |n, r, p| {
            compositions(n, r, p)
                .into_iter()
                .map(|c| c.name())
                .collect::<Vec<_>>()
        };
        assert_eq!(names(2, 1, false), ["G1", "D1+C1"]);
        assert_eq!(names(8, 3, false), ["G3x8", "D3x4+C3x4"]);
        assert_eq!(names(2, 1, true), ["G1", "D1+C1", "P1"]);
        assert_eq!(names(8, 3, true), ["G3x8", "D3x4+C3x4", "P3x8"]);
        assert_eq!(kinds(false), ["generalist", "in-order"]);
        assert_eq!(kinds(true), ["generalist", "in-order", "coevolved"]);
    }

    #[test]
    fn a_resume_names_every_contradicting_setting_with_both_values() {
        let m = Manifest {
            atta_version: "1".into(),
            study: "s".into(),
            study_fingerprint: "00".into(),
            seed: 1,
            runs: 2,
            trials: 3,
            sizes: vec![2, 4],
            arenas: vec![Arena::Fixed],
        };
        assert!(m.conflicts(&m.clone()).is_empty());
        let mut other = m.clone();
        other.study = "elsewhere".into();
        assert!(
            m.conflicts(&other).is_empty(),
            "same study content, other path"
        );
        other.sizes = vec![2, 4, 8];
        other.arenas = vec![Arena::Fixed, Arena::Density];
        other.study_fingerprint = "11".into();
        let c = m.conflicts(&other).join("; ");
        assert!(
            c.contains("--sizes 2,4 but the folder has sizes 2,4,8"),
            "{c}"
        );
        assert!(
            c.contains("--arena fixed but the folder has arenas fixed,density"),
            "{c}"
        );
        assert!(c.contains("--study s (fingerprint 00) is not the study the folder was made from (elsewhere, fingerprint 11)"), "{c}");
    }
}
