//! Replications of a `budget` study as a grid: several master seeds (`--seeds`) and/or
//! several dropper shares (`--split`), each combination a complete budget study in a
//! folder of its own, and the answer's spread across them (break-even budgets, cost
//! ratios, verdicts per budget).
//!
//! ```text
//! DIR/grid.json                   the grid (seeds, splits, sub-study folders)
//! DIR/seed-<S>/                   with --seeds only: a complete budget study per seed
//! DIR/split-<F>/                  with several --split values only: one per split
//! DIR/split-<F>/seed-<S>/         with both: one per (split, seed)
//! DIR/summary.md, summary.json    the answers side by side and their spread
//! ```
//!
//! It never evolves or evaluates anything itself: each sub-study is
//! [`super::budget::run`] into its folder, resumable on its own; this module names the
//! folders, checks the grid and compares the finished answers.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::budget::BudgetResults;
use super::budget_answer::BreakEvenRow;
use super::StudyError;

/// The grid of a replicated budget study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Master seeds (`--seeds`); empty: the configuration's seed only, no seed folders.
    pub seeds: Vec<u64>,
    /// Dropper shares (`--split`), at least one; folders per split only with several.
    pub splits: Vec<f64>,
}

/// One sub-study of a grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridCell {
    /// The dropper's share.
    pub split: f64,
    /// Master seed (`None`: the configuration's).
    pub seed: Option<u64>,
    /// Folder, relative to the grid's.
    pub folder: PathBuf,
}

/// `grid.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridManifest {
    /// atta version.
    pub atta_version: String,
    /// The grid.
    pub grid: Grid,
    /// Its sub-studies, split-major.
    pub cells: Vec<GridCell>,
}

impl Grid {
    /// Whether this grid is more than a single study (then sub-study folders are used).
    pub fn is_grid(&self) -> bool {
        !self.seeds.is_empty() || self.splits.len() > 1
    }

    /// Checks the grid: seeds distinct, splits distinct and each strictly between 0 and 1.
    pub fn check(&self) -> Result<(), StudyError> {
        let bad = |m: String| Err(StudyError::Invalid(m));
        for (i, s) in self.seeds.iter().enumerate() {
            if self.seeds[..i].contains(s) {
                return bad(format!("--seeds: seed {s} is given twice"));
            }
        }
        if self.splits.is_empty() {
            return bad("--split: give at least one share".into());
        }
        for (i, f) in self.splits.iter().enumerate() {
            if !(*f > 0.0 && *f < 1.0) {
                return bad(format!(
                    "--split must be strictly between 0 and 1 (the dropper's share), got {f}"
                ));
            }
            if self.splits[..i].contains(f) {
                return bad(format!("--split: share {f} is given twice"));
            }
        }
        Ok(())
    }

    /// The sub-studies, split-major, with their folders.
    pub fn cells(&self) -> Vec<GridCell> {
        let seeds: Vec<Option<u64>> = if self.seeds.is_empty() {
            vec![None]
        } else {
            self.seeds.iter().copied().map(Some).collect()
        };
        let mut out = Vec::new();
        for &split in &self.splits {
            for &seed in &seeds {
                let mut folder = PathBuf::new();
                if self.splits.len() > 1 {
                    folder.push(format!("split-{split}"));
                }
                if let Some(s) = seed {
                    folder.push(format!("seed-{s}"));
                }
                out.push(GridCell {
                    split,
                    seed,
                    folder,
                });
            }
        }
        out
    }

    /// `grid.json` of this grid.
    pub fn manifest(&self) -> GridManifest {
        GridManifest {
            atta_version: env!("CARGO_PKG_VERSION").into(),
            grid: self.clone(),
            cells: self.cells(),
        }
    }
}

/// Checks, writing nothing, that the grid can start in `dir` (a missing or empty folder,
/// or one with only the temporary files of an interrupted start) or, with `resume`,
/// continue there (the folder's `grid.json` has this grid; a folder without one is
/// refused unless it could start there).
pub fn check_folder(grid: &Grid, dir: &Path, resume: bool) -> Result<(), StudyError> {
    grid.check()?;
    let path = dir.join("grid.json");
    if path.is_file() {
        if !resume {
            return Err(StudyError::NotEmpty(dir.into()));
        }
        let found = read(dir)?.expect("grid.json is there");
        if found != *grid {
            return Err(StudyError::Invalid(format!(
                "cannot resume {}: its grid.json has seeds {:?}, splits {:?}, but now seeds {:?}, splits {:?} are given (a resumed grid keeps its --seeds and --split)",
                dir.display(),
                found.seeds,
                found.splits,
                grid.seeds,
                grid.splits
            )));
        }
        return Ok(());
    }
    // A folder holding only what an interrupted start-up left (a temporary grid.json)
    // counts as empty.
    let names = crate::files::entries(dir);
    if !names.iter().all(|n| crate::files::is_temp_name(n)) {
        return Err(if resume {
            StudyError::NotAStudy(dir.into(), "no grid.json".into())
        } else {
            StudyError::NotEmpty(dir.into())
        });
    }
    Ok(())
}

/// Creates the grid folder `dir` with its `grid.json`, or (with `resume`) checks that
/// the folder's grid is this one ([`check_folder`]).
pub fn prepare(grid: &Grid, dir: &Path, resume: bool) -> Result<(), StudyError> {
    check_folder(grid, dir, resume)?;
    let path = dir.join("grid.json");
    if path.is_file() {
        return Ok(());
    }
    for n in crate::files::entries(dir) {
        crate::files::remove_file(&dir.join(n))?;
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| crate::files::FileError::new("cannot create", dir, e))?;
    crate::files::write_atomic(&path, &crate::files::pretty_json(&grid.manifest()))?;
    Ok(())
}

/// The grid of the folder `dir` (its `grid.json`), if it is a grid folder.
pub fn read(dir: &Path) -> Result<Option<Grid>, StudyError> {
    let path = dir.join("grid.json");
    if !path.is_file() {
        return Ok(None);
    }
    let m: GridManifest = std::fs::read(&path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .ok_or_else(|| StudyError::BadResult(path, "not a grid manifest".into()))?;
    Ok(Some(m.grid))
}

/// The answer of one accounting of one sub-study, as the grid summary compares it.
#[derive(Clone, Debug, Serialize)]
pub struct AccountingAnswer {
    /// What a budget counts.
    pub unit: String,
    /// Budgets.
    pub budgets: Vec<u64>,
    /// Verdict per budget (Holm-adjusted exact test and TOST).
    pub verdicts: Vec<&'static str>,
    /// Holm-adjusted TOST p per budget.
    pub tost_p_holm: Vec<f64>,
    /// Break-even budget and cost ratio per reference budget.
    pub break_even: Vec<BreakEvenRow>,
    /// The smallest budget from which on in-order pairs catch up.
    pub catches_up_from: Option<u64>,
}

/// One sub-study's answers.
#[derive(Clone, Debug, Serialize)]
pub struct GridRow {
    /// The sub-study.
    #[serde(flatten)]
    pub cell: GridCell,
    /// Its master seed (the configuration's when the grid has no seeds).
    pub master_seed: u64,
    /// Per accounting.
    pub accountings: Vec<AccountingAnswer>,
}

/// The spread of the cost ratio of one reference budget across a group of sub-studies.
#[derive(Clone, Debug, Serialize)]
pub struct Spread {
    /// The group: the sub-studies of this split (with several seeds), or every
    /// sub-study (`None`: one seed, the spread is across splits).
    pub split: Option<f64>,
    /// What a budget counts.
    pub unit: String,
    /// Reference budget.
    pub reference: u64,
    /// Smallest and largest cost-ratio estimate among the sub-studies that reach it.
    pub cost_ratio_min: Option<f64>,
    /// Largest.
    pub cost_ratio_max: Option<f64>,
    /// Sub-studies whose in-order pairs do not reach the target in the range.
    pub not_reached: usize,
    /// Sub-studies in the group.
    pub of: usize,
    /// Per budget of the accounting (same order): how many sub-studies gave each verdict,
    /// as "equivalent 2, inconclusive 1".
    pub verdicts: Vec<String>,
}

/// `summary.json` of a grid.
#[derive(Clone, Debug, Serialize)]
pub struct GridSummary {
    /// The grid.
    pub grid: Grid,
    /// Equivalence margin (objects).
    pub margin: f64,
    /// Per sub-study.
    pub studies: Vec<GridRow>,
    /// Per group, accounting and reference budget.
    pub spread: Vec<Spread>,
}

/// The grid's summary from its sub-studies' results (`results[i]` of `grid.cells()[i]`).
pub fn summarise(grid: &Grid, margin: f64, results: &[BudgetResults]) -> GridSummary {
    let studies: Vec<GridRow> = grid
        .cells()
        .into_iter()
        .zip(results)
        .map(|(cell, r)| GridRow {
            cell,
            master_seed: r.seed,
            accountings: r
                .accountings()
                .iter()
                .map(|a| AccountingAnswer {
                    unit: a.plan.unit.name().into(),
                    budgets: a.plan.budgets.clone(),
                    verdicts: a.answer.cells.iter().map(|c| c.main.verdict).collect(),
                    tost_p_holm: a.answer.cells.iter().map(|c| c.main.tost_p_holm).collect(),
                    break_even: a.answer.break_even.clone(),
                    catches_up_from: a.answer.catches_up_from,
                })
                .collect(),
        })
        .collect();
    let groups: Vec<Option<f64>> = if grid.seeds.len() > 1 {
        grid.splits.iter().copied().map(Some).collect()
    } else {
        vec![None]
    };
    let mut spread = Vec::new();
    for g in groups {
        let members: Vec<&GridRow> = studies
            .iter()
            .filter(|s| g.is_none_or(|f| s.cell.split == f))
            .collect();
        let Some(first) = members.first() else {
            continue;
        };
        for (ai, acc) in first.accountings.iter().enumerate() {
            let verdicts: Vec<String> = (0..acc.budgets.len())
                .map(|bi| {
                    let mut counts: Vec<(&str, usize)> = Vec::new();
                    for m in &members {
                        let v = m.accountings[ai].verdicts[bi];
                        match counts.iter_mut().find(|c| c.0 == v) {
                            Some(c) => c.1 += 1,
                            None => counts.push((v, 1)),
                        }
                    }
                    counts
                        .iter()
                        .map(|(v, n)| format!("{v} {n}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                })
                .collect();
            for (ri, row) in acc.break_even.iter().enumerate() {
                let ratios: Vec<Option<f64>> = members
                    .iter()
                    .map(|m| m.accountings[ai].break_even[ri].cost_ratio)
                    .collect();
                let reached: Vec<f64> = ratios.iter().flatten().copied().collect();
                spread.push(Spread {
                    split: g,
                    unit: acc.unit.clone(),
                    reference: row.reference,
                    cost_ratio_min: reached.iter().copied().reduce(f64::min),
                    cost_ratio_max: reached.iter().copied().reduce(f64::max),
                    not_reached: ratios.len() - reached.len(),
                    of: members.len(),
                    verdicts: verdicts.clone(),
                });
            }
        }
    }
    GridSummary {
        grid: grid.clone(),
        margin,
        studies,
        spread,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_folders_and_bad_grids() {
        let g = Grid {
            seeds: vec![1, 2],
            splits: vec![0.3, 0.5],
        };
        let f: Vec<PathBuf> = g.cells().into_iter().map(|c| c.folder).collect();
        assert_eq!(
            f,
            [
                "split-0.3/seed-1",
                "split-0.3/seed-2",
                "split-0.5/seed-1",
                "split-0.5/seed-2"
            ]
            .map(PathBuf::from)
        );
        let only_seeds = Grid {
            seeds: vec![7],
            splits: vec![0.5],
        };
        assert!(only_seeds.is_grid());
        assert_eq!(only_seeds.cells()[0].folder, PathBuf::from("seed-7"));
        let only_splits = Grid {
            seeds: vec![],
            splits: vec![0.25, 0.75],
        };
        assert_eq!(only_splits.cells()[1].folder, PathBuf::from("split-0.75"));
        assert_eq!(only_splits.cells()[1].seed, None);
        assert!(!Grid {
            seeds: vec![],
            splits: vec![0.5]
        }
        .is_grid());
        let err = |g: Grid| g.check().unwrap_err().to_string();
        let e = err(Grid {
            seeds: vec![1, 2, 1],
            splits: vec![0.5],
        });
        assert!(
            e.contains("--seeds") && e.contains("seed 1 is given twice"),
            "{e}"
        );
        let e = err(Grid {
            seeds: vec![],
            splits: vec![0.3, 1.2],
        });
        assert!(e.contains("--split") && e.contains("1.2"), "{e}");
        let e = err(Grid {
            seeds: vec![],
            splits: vec![0.3, 0.3],
        });
        assert!(
            e.contains("--split") && e.contains("0.3 is given twice"),
            "{e}"
        );
    }
}
