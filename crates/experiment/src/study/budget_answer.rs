//! The answer of a `budget` study as an estimate with its uncertainty: per budget, the
//! exact Mann–Whitney test and a TOST equivalence test of generalist pairs against
//! in-order pairs (Holm across budgets, one family per test), the Hodges–Lehmann shift
//! with its exact interval, a crossed-bootstrap interval for all combinations (no
//! p-value: the K² combinations share K droppers and K collectors), and from the per-run
//! curves the break-even budget and cost ratio for every reference budget.
//!
//! It reads team means of post-evaluated cells ([`crate::study::posteval::TeamSummary`])
//! and never runs anything: a pure function of the cells, the margin and the master seed.

use evo::seed::{self, Purpose};
use serde::Serialize;

use super::posteval::TeamSummary;
use crate::inference::{self, Alternative, BreakEven, Interval, RankTest, Reach, Tost};
use crate::stats::{self, Describe};

/// Default equivalence margin of `--margin`, in objects in the nest (team mean over its
/// trials): half an object, about a tenth of what generalist pairs deliver at the
/// default budgets' top (4.8 of 7 objects).
pub const DEFAULT_MARGIN: f64 = 0.5;
/// Significance level of every test and 1 − the nominal level of the 95 % intervals.
pub const ALPHA: f64 = 0.05;
/// Bootstrap resamples of the crossed and the break-even intervals.
pub const RESAMPLES: usize = 10_000;
/// Seed-derivation tags of the bootstrap streams (the study's own tags: 30, 31).
const CROSSED_TAG: u64 = 32;
const BREAK_EVEN_TAG: u64 = 33;
const BCA_TAG: u64 = 34;
const SELECTION_TAG: u64 = 35;
const COEVOLVED_BCA_TAG: u64 = 36;
const COEVOLVED_BREAK_EVEN_TAG: u64 = 37;

/// Generalist pairs against in-order pairs at one budget (K vs K team means).
#[derive(Clone, Debug, Serialize)]
pub struct MainTest {
    /// Team means of generalist pairs.
    pub generalist: Describe,
    /// Team means of in-order pairs.
    pub in_order: Describe,
    /// mean(G) − mean(Di+Ci).
    pub mean_difference: f64,
    /// BCa bootstrap 95 % interval of the mean difference (approximate: under-covers
    /// at K ≤ 5, see docs/budget.md).
    pub mean_difference_bca95: Interval,
    /// Hodges–Lehmann shift G − Di+Ci (median of pairwise differences).
    pub shift: f64,
    /// Its exact distribution-free interval at ≥ 95 % (the level reached is given).
    pub shift_ci95: Interval,
    /// Its exact interval at ≥ 90 %: the TOST's (inside ±margin ⇔ equivalence).
    pub shift_ci90: Interval,
    /// Two-sided exact Mann–Whitney test (conditional on ties).
    pub mann_whitney: RankTest,
    /// Holm-adjusted p of `mann_whitney` across the budgets.
    pub p_holm: f64,
    /// Vargha–Delaney A12 of G over Di+Ci.
    pub a12: f64,
    /// The smallest p the exact test can reach with K vs K.
    pub min_p: f64,
    /// TOST equivalence within ±margin.
    pub tost: Tost,
    /// Holm-adjusted TOST p across the budgets.
    pub tost_p_holm: f64,
    /// Verdict: `worse`, `better`, `equivalent` or `inconclusive` (in-order pairs
    /// relative to generalist pairs; [`verdict`]).
    pub verdict: &'static str,
}

/// Generalist pairs against coevolved pairs at one budget (K vs K team means): the tests
/// of [`MainTest`], with their own Holm families across the budgets. Written like a
/// [`MainTest`] whose `in_order` is named `coevolved` (the coevolved pairs' team means).
#[derive(Clone, Debug)]
pub struct CoevolvedTest(pub MainTest);

impl Serialize for CoevolvedTest {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut v = serde_json::to_value(&self.0).map_err(serde::ser::Error::custom)?;
        if let Some(m) = v.as_object_mut() {
            if let Some(d) = m.remove("in_order") {
                m.insert("coevolved".into(), d);
            }
        }
        v.serialize(s)
    }
}

/// The coevolved pairs' answer (a study with coevolution runs): where they catch up with
/// generalist pairs, and their break-even budgets and cost ratios, computed as the
/// in-order pairs' are.
#[derive(Clone, Debug, Serialize)]
pub struct CoevolvedAnswer {
    /// The smallest budget from which on coevolved pairs are shown equivalent within
    /// ±margin or better; None if there is none.
    pub catches_up_from: Option<u64>,
    /// Per reference budget.
    pub break_even: Vec<BreakEvenRow>,
}

/// All dropper–collector combinations at one budget.
#[derive(Clone, Debug, Serialize)]
pub struct Combinations {
    /// Dropper runs × collector runs.
    pub droppers: usize,
    /// Collector runs.
    pub collectors: usize,
    /// Mean of the K_d·K_c team means.
    pub mean: f64,
    /// mean(G) − mean(all Di+Cj).
    pub mean_difference: f64,
    /// Crossed-bootstrap 95 % interval of the difference (resampling generalist,
    /// dropper and collector runs).
    pub ci95: Interval,
}

/// The best pair of one budget: picked by single-robot selection trials, or (with
/// candidates) by re-evaluating the pairs of the top runs as teams.
#[derive(Clone, Debug, Serialize)]
pub struct BestPair {
    /// Team name.
    pub team: String,
    /// Its mean over its trials.
    pub mean: f64,
    /// Its rank among all K_d·K_c combinations by team mean (1 = best).
    pub rank: usize,
    /// Number of combinations.
    pub of: usize,
    /// 95 % percentile bootstrap interval of the picked pair's score over its selection
    /// and its trials ([`inference::selected_pair_ci`]; with a re-evaluation also over
    /// it, [`inference::reevaluated_pair_ci`]); absent without the selection fitness.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ci95_with_selection: Option<Interval>,
    /// Candidate dropper and collector runs re-evaluated as pairs (absent: picked by
    /// single-robot fitness alone).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub candidates: Option<[usize; 2]>,
    /// The picked pair's mean over its re-evaluation (selection) trials.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub selection_mean: Option<f64>,
}

/// Everything tested at one budget.
#[derive(Clone, Debug, Serialize)]
pub struct CellTests {
    /// Budget.
    pub budget: u64,
    /// Generalist pairs vs in-order pairs.
    pub main: MainTest,
    /// Generalist pairs vs all combinations.
    pub combinations: Combinations,
    /// The pick of the best pair, and how it ranks.
    pub best_pair: Option<BestPair>,
    /// Generalist pairs vs coevolved pairs (a study with coevolution runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coevolved: Option<CoevolvedTest>,
}

/// The break-even of one reference budget: the budget at which in-order pairs reach the
/// generalist pairs' score at the reference budget, and the cost ratio.
#[derive(Clone, Debug, Serialize)]
pub struct BreakEvenRow {
    /// Reference budget (the generalists').
    pub reference: u64,
    /// Break-even budget (the specialists', both together), with its bootstrap interval.
    pub break_even: BreakEven,
    /// Cost ratio: break-even budget / reference budget (None when not reached).
    pub cost_ratio: Option<f64>,
    /// Its interval bounds (None: reached at or below the smallest budget for `lo`,
    /// not reached for `hi`).
    pub cost_ratio_ci95: [Option<f64>; 2],
}

/// The answer of a budget study.
#[derive(Clone, Debug, Serialize)]
pub struct Answer {
    /// Equivalence margin (objects).
    pub margin: f64,
    /// Per budget.
    pub cells: Vec<CellTests>,
    /// Per reference budget.
    pub break_even: Vec<BreakEvenRow>,
    /// The smallest budget from which on (at it and every larger budget) in-order pairs
    /// are shown equivalent within ±margin or better; None if there is none.
    pub catches_up_from: Option<u64>,
    /// Whether the exact test can reach p < 0.05 at all with K vs K runs.
    pub test_can_reach_significance: bool,
    /// The coevolved pairs' catch-up and break-even (a study with coevolution runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coevolved: Option<CoevolvedAnswer>,
}

/// The verdict of a budget from its Holm-adjusted tests: `equivalent` when the TOST
/// shows the shift within ±margin (even if it is also significant: a small difference),
/// else `worse` / `better` when the exact test is significant, else `inconclusive`.
pub fn verdict(p_holm: f64, shift: f64, tost_p_holm: f64) -> &'static str {
    if tost_p_holm < ALPHA {
        "equivalent"
    } else if p_holm < ALPHA && shift > 0.0 {
        "worse"
    } else if p_holm < ALPHA && shift < 0.0 {
        "better"
    } else {
        "inconclusive"
    }
}

fn stream(master: u64, tag: u64, index: u64) -> u64 {
    seed::derive(master, Purpose::Conditions, &[tag, index])
}

/// The teams of one budget cell, in study order.
pub struct CellTeams<'a> {
    /// Budget.
    pub budget: u64,
    /// Teams (G1..GK, then Di+Cj dropper-major).
    pub teams: &'a [TeamSummary],
    /// Single-robot selection fitness of the dropper runs and the collector runs (run
    /// order), which picked the best pair; `None` when not known.
    pub selection: Option<(&'a [f64], &'a [f64])>,
    /// The re-evaluation of the best pair's candidates, which picked it; `None`: picked by
    /// the single-robot selection fitness alone.
    pub reevaluation: Option<&'a super::posteval::Reevaluation>,
}

fn means(teams: &[TeamSummary], kind: &str) -> Vec<f64> {
    teams
        .iter()
        .filter(|t| t.kind == kind)
        .map(|t| t.stats.mean)
        .collect()
}

/// The answer from the cells (increasing budgets), with equivalence margin `margin`.
/// `independent`: the cells have their own runs (the break-even bootstrap then resamples
/// each budget's runs on their own instead of whole per-run curves).
pub fn answer(cells: &[CellTeams<'_>], margin: f64, independent: bool, master: u64) -> Answer {
    let mut tests: Vec<CellTests> = cells
        .iter()
        .enumerate()
        .map(|(ci, c)| cell_tests(c, margin, master, ci as u64))
        .collect();
    let budgets: Vec<u64> = cells.iter().map(|c| c.budget).collect();
    let catches_up_from = holm_and_catch_up(
        &mut tests.iter_mut().map(|t| &mut t.main).collect::<Vec<_>>(),
        &budgets,
    );
    let break_even = break_even_rows(cells, "in-order", independent, master, BREAK_EVEN_TAG);
    let coevolved = if tests.iter().all(|t| t.coevolved.is_some()) && !tests.is_empty() {
        let mut main: Vec<&mut MainTest> = tests
            .iter_mut()
            .filter_map(|t| t.coevolved.as_mut().map(|c| &mut c.0))
            .collect();
        Some(CoevolvedAnswer {
            catches_up_from: holm_and_catch_up(&mut main, &budgets),
            break_even: break_even_rows(
                cells,
                "coevolved",
                independent,
                master,
                COEVOLVED_BREAK_EVEN_TAG,
            ),
        })
    } else {
        None
    };
    Answer {
        margin,
        test_can_reach_significance: tests.iter().all(|t| t.main.min_p < ALPHA),
        cells: tests,
        break_even,
        catches_up_from,
        coevolved,
    }
}

/// Holm's correction of `tests` (one per budget, increasing) across the budgets, one
/// family for the difference test and one for the TOST, their verdicts, and the smallest
/// budget from which on every verdict is `equivalent` or `better`.
fn holm_and_catch_up(tests: &mut [&mut MainTest], budgets: &[u64]) -> Option<u64> {
    let p: Vec<f64> = tests.iter().map(|t| t.mann_whitney.p_value).collect();
    let q: Vec<f64> = tests.iter().map(|t| t.tost.p_value).collect();
    for ((t, ph), qh) in tests.iter_mut().zip(stats::holm(&p)).zip(stats::holm(&q)) {
        t.p_holm = ph;
        t.tost_p_holm = qh;
        t.verdict = verdict(ph, t.shift, qh);
    }
    let ok: Vec<bool> = tests
        .iter()
        .map(|t| matches!(t.verdict, "equivalent" | "better"))
        .collect();
    let from = ok.iter().rposition(|&o| !o).map_or(0, |i| i + 1);
    budgets.get(from).copied()
}

/// The break-even of every reference budget for the teams of `kind` (`in-order` or
/// `coevolved`): run k's curve is its team's mean at every budget.
fn break_even_rows(
    cells: &[CellTeams<'_>],
    kind: &str,
    independent: bool,
    master: u64,
    tag: u64,
) -> Vec<BreakEvenRow> {
    let budgets: Vec<f64> = cells.iter().map(|c| c.budget as f64).collect();
    let k = cells.first().map_or(0, |c| means(c.teams, kind).len());
    // Per-run curves: run k's team at every budget.
    let runs: Vec<Vec<f64>> = (0..k)
        .map(|r| {
            cells
                .iter()
                .map(|c| means(c.teams, kind).get(r).copied().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    cells
        .iter()
        .enumerate()
        .map(|(ci, c)| {
            let reference = means(c.teams, "generalist");
            let be = inference::break_even(
                &budgets,
                &runs,
                &reference,
                independent,
                RESAMPLES,
                1.0 - ALPHA,
                stream(master, tag, ci as u64),
            );
            let ratio = |r: Reach| match r {
                Reach::At(b) | Reach::AtOrBelow(b) => Some(b / c.budget as f64),
                Reach::NotReached => None,
            };
            BreakEvenRow {
                reference: c.budget,
                cost_ratio: ratio(be.estimate),
                cost_ratio_ci95: [
                    match be.lo {
                        Reach::At(b) => Some(b / c.budget as f64),
                        _ => None,
                    },
                    ratio(be.hi),
                ],
                break_even: be,
            }
        })
        .collect()
}

/// The tests of generalist pairs `g` against the team means `d` of a specialist kind at
/// cell `ci` (before Holm: `p_holm` and `tost_p_holm` are the unadjusted p).
fn main_test(g: &[f64], d: &[f64], margin: f64, master: u64, ci: u64, bca_tag: u64) -> MainTest {
    let mw = inference::mann_whitney(g, d, Alternative::TwoSided);
    let tost = inference::tost(g, d, margin);
    let shift = inference::hodges_lehmann(g, d);
    let (dg, dd) = (Describe::of(g), Describe::of(d));
    MainTest {
        mean_difference: dg.mean - dd.mean,
        mean_difference_bca95: inference::bca_mean_difference(
            g,
            d,
            RESAMPLES,
            1.0 - ALPHA,
            stream(master, bca_tag, ci),
        ),
        shift,
        shift_ci95: inference::hodges_lehmann_ci(g, d, 1.0 - ALPHA),
        shift_ci90: inference::hodges_lehmann_ci(g, d, 1.0 - 2.0 * ALPHA),
        p_holm: mw.p_value,
        min_p: inference::min_exact_p(g.len(), d.len()),
        a12: stats::a12(g, d),
        verdict: verdict(mw.p_value, shift, tost.p_value),
        mann_whitney: mw,
        tost_p_holm: tost.p_value,
        tost,
        generalist: dg,
        in_order: dd,
    }
}

fn cell_tests(c: &CellTeams<'_>, margin: f64, master: u64, ci: u64) -> CellTests {
    let g = means(c.teams, "generalist");
    let d = means(c.teams, "in-order");
    let main = main_test(&g, &d, margin, master, ci, BCA_TAG);
    let p = means(c.teams, "coevolved");
    let coevolved = (!p.is_empty())
        .then(|| CoevolvedTest(main_test(&g, &p, margin, master, ci, COEVOLVED_BCA_TAG)));
    let dg = main.generalist.clone();
    // The combination table: row = dropper run, column = collector run.
    let specialists: Vec<&TeamSummary> = c
        .teams
        .iter()
        .filter(|t| t.kind == "in-order" || t.kind == "combination")
        .collect();
    let kd = d.len();
    let kc = specialists.len().checked_div(kd).unwrap_or(0);
    let table: Vec<Vec<f64>> = specialists
        .chunks(kc.max(1))
        .map(|row| row.iter().map(|t| t.stats.mean).collect())
        .collect();
    let all: Vec<f64> = specialists.iter().map(|t| t.stats.mean).collect();
    let mean_all = Describe::of(&all).mean;
    let combinations = Combinations {
        droppers: kd,
        collectors: kc,
        mean: mean_all,
        mean_difference: dg.mean - mean_all,
        ci95: inference::crossed_bootstrap_ci(
            &g,
            &table,
            RESAMPLES,
            1.0 - ALPHA,
            stream(master, CROSSED_TAG, ci),
        ),
    };
    let best_pair = specialists.iter().find(|t| t.best_pair).map(|b| BestPair {
        team: b.team.clone(),
        mean: b.stats.mean,
        rank: 1 + all.iter().filter(|&&v| v > b.stats.mean).count(),
        of: all.len(),
        ci95_with_selection: c.selection.map(|(sd, sc)| {
            let trials: Vec<Vec<Vec<f64>>> = specialists
                .chunks(kc.max(1))
                .map(|row| row.iter().map(|t| t.scores.clone()).collect())
                .collect();
            match c.reevaluation {
                Some(r) => inference::reevaluated_pair_ci(
                    &inference::TwoStagePick {
                        dropper_selection: sd,
                        collector_selection: sc,
                        droppers: &r.droppers,
                        collectors: &r.collectors,
                        reevaluation: &r.scores,
                    },
                    &trials,
                    RESAMPLES,
                    1.0 - ALPHA,
                    stream(master, SELECTION_TAG, ci),
                ),
                None => inference::selected_pair_ci(
                    sd,
                    sc,
                    &trials,
                    RESAMPLES,
                    1.0 - ALPHA,
                    stream(master, SELECTION_TAG, ci),
                ),
            }
        }),
        candidates: c
            .reevaluation
            .map(|r| [r.droppers.len(), r.collectors.len()]),
        selection_mean: c.reevaluation.and_then(|r| {
            let m = r.means();
            let (a, b) = inference::best_reevaluated(&m)?;
            Some(m[a][b])
        }),
    });
    CellTests {
        budget: c.budget,
        main,
        combinations,
        best_pair,
        coevolved,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn team(name: String, mean: f64) -> TeamSummary {
        TeamSummary {
            kind: super::super::posteval::team_kind(&name).into(),
            best_pair: name == "D1+C2",
            team: name,
            stats: Describe::of(&[mean]),
            scores: vec![mean],
        }
    }

    /// K generalist pairs with means g, and Di+Cj = d_i + c_j.
    fn cell(g: &[f64], d: &[f64], c: &[f64]) -> Vec<TeamSummary> {
        let mut t: Vec<TeamSummary> = g
            .iter()
            .enumerate()
            .map(|(i, &m)| team(format!("G{}", i + 1), m))
            .collect();
        for (i, a) in d.iter().enumerate() {
            for (j, b) in c.iter().enumerate() {
                t.push(team(format!("D{}+C{}", i + 1, j + 1), a + b));
            }
        }
        t
    }

    #[test]
    fn worse_then_equivalent_gives_the_catch_up_budget_and_a_crossing() {
        let g = [3.0, 3.1, 3.2, 3.3, 3.4, 3.5, 3.6, 3.7];
        // In-order pairs: far below, then level with G (3.35 on average).
        let low: Vec<f64> = (0..8).map(|i| 0.5 + 0.01 * f64::from(i)).collect();
        let level: Vec<f64> = (0..8).map(|i| 1.65 + 0.02 * f64::from(i)).collect();
        let c = [1.6; 8];
        let cells = [cell(&g, &low, &[0.0; 8]), cell(&g, &level, &c)];
        let teams = [
            CellTeams {
                budget: 1000,
                teams: &cells[0],
                selection: None,
                reevaluation: None,
            },
            CellTeams {
                budget: 10000,
                teams: &cells[1],
                selection: None,
                reevaluation: None,
            },
        ];
        let a = answer(&teams, 0.5, false, 1);
        assert_eq!(a.cells[0].main.verdict, "worse");
        assert_eq!(a.cells[1].main.verdict, "equivalent");
        assert_eq!(a.catches_up_from, Some(10000));
        // Exact: 8 vs 8 complete separation, 2 / C(16, 8); Holm over two budgets.
        assert!((a.cells[0].main.mann_whitney.p_value - 2.0 / 12870.0).abs() < 1e-15);
        assert_eq!(a.cells[0].main.p_holm, 2.0 * 2.0 / 12870.0);
        // The in-order mean goes from 0.535 to 3.32 and G is at 3.35: never reached.
        assert_eq!(a.break_even[0].break_even.estimate, Reach::NotReached);
        assert_eq!(a.break_even[0].cost_ratio, None);
        // Combinations: every Di+Cj = d_i + c_j; at 10000 their mean is 3.32.
        let comb = &a.cells[1].combinations;
        assert_eq!((comb.droppers, comb.collectors), (8, 8));
        assert!((comb.mean - 3.32).abs() < 1e-12);
        assert!(comb.ci95.lo <= comb.mean_difference && comb.mean_difference <= comb.ci95.hi);
        // The best pair (D1+C2 = 1.65 + 1.6) ranks last but ties: 7 dropper runs are
        // higher, each with 8 collectors.
        let b = a.cells[1].best_pair.as_ref().unwrap();
        assert_eq!((b.rank, b.of), (57, 64));
        assert!(a.coevolved.is_none() && a.cells[0].coevolved.is_none());

        // With coevolved pairs: level with G at 1000 already, far below at 10000 — their
        // own tests and Holm families, the in-order answer unchanged, and neither the
        // combinations nor the best pair see them.
        let mut with = cells.clone();
        let coevolved = [&level, &low];
        for (t, p) in with.iter_mut().zip(coevolved) {
            for (k, v) in p.iter().enumerate() {
                t.push(team(format!("P{}", k + 1), v + 1.6));
            }
        }
        let teams: Vec<CellTeams> = [1000, 10000]
            .iter()
            .zip(&with)
            .map(|(&budget, t)| CellTeams {
                budget,
                teams: t,
                selection: None,
                reevaluation: None,
            })
            .collect();
        let b = answer(&teams, 0.5, false, 1);
        let p: Vec<&MainTest> = b
            .cells
            .iter()
            .map(|c| &c.coevolved.as_ref().unwrap().0)
            .collect();
        assert_eq!((p[0].verdict, p[1].verdict), ("equivalent", "worse"));
        assert_eq!(p[1].p_holm, 2.0 * 2.0 / 12870.0);
        assert_eq!(p[1].in_order.n, 8);
        assert!((p[0].in_order.mean - 3.32).abs() < 1e-12);
        assert_eq!(b.coevolved.as_ref().unwrap().catches_up_from, None);
        assert_eq!(b.coevolved.as_ref().unwrap().break_even.len(), 2);
        assert_eq!(b.catches_up_from, a.catches_up_from);
        assert_eq!(b.cells[1].main.p_holm, a.cells[1].main.p_holm);
        assert_eq!(b.cells[1].combinations.mean, a.cells[1].combinations.mean);
        assert_eq!(b.cells[1].best_pair.as_ref().unwrap().of, 64);
        // Written with the coevolved pairs' statistics under `coevolved`.
        let json = serde_json::to_value(&b.cells[0]).unwrap();
        let c = &json["coevolved"];
        assert_eq!(c["coevolved"]["n"], 8);
        assert!(
            c.get("in_order").is_none() && c["verdict"] == "equivalent",
            "{c}"
        );
    }

    #[test]
    fn a_known_crossing_gives_its_break_even_budget_and_cost_ratio() {
        // G = 3 at every budget; in-order pairs 1, 2, 4 at 1000, 2000, 8000: they reach 3
        // halfway between 2000 and 8000 in log budget = 4000, a cost ratio of 4 at
        // reference 1000 (and 2 at 2000, 0.5 at 8000).
        let g = [2.9, 3.0, 3.1, 2.95, 3.05];
        let at = |v: f64| -> Vec<f64> { (0..5).map(|i| v + 0.01 * (f64::from(i) - 2.0)).collect() };
        let cells = [
            cell(&g, &at(1.0), &[0.0; 5]),
            cell(&g, &at(2.0), &[0.0; 5]),
            cell(&g, &at(4.0), &[0.0; 5]),
        ];
        let teams: Vec<CellTeams> = [1000, 2000, 8000]
            .iter()
            .zip(&cells)
            .map(|(&budget, t)| CellTeams {
                budget,
                teams: t,
                selection: None,
                reevaluation: None,
            })
            .collect();
        let a = answer(&teams, 0.5, false, 3);
        let r = &a.break_even[0];
        match r.break_even.estimate {
            Reach::At(b) => assert!((b - 4000.0).abs() < 1e-6, "{b}"),
            e => panic!("{e:?}"),
        }
        assert!((r.cost_ratio.unwrap() - 4.0).abs() < 1e-9);
        let [lo, hi] = r.cost_ratio_ci95;
        assert!(lo.unwrap() < 4.0 && 4.0 < hi.unwrap(), "{lo:?} {hi:?}");
        assert!((a.break_even[1].cost_ratio.unwrap() - 2.0).abs() < 1e-9);
        assert!((a.break_even[2].cost_ratio.unwrap() - 0.5).abs() < 1e-9);
        // A target below the whole curve is reached at or below the smallest budget.
        let low = [cell(&[0.5; 5], &at(1.0), &[0.0; 5])];
        let one = [CellTeams {
            budget: 1000,
            teams: &low[0],
            selection: None,
            reevaluation: None,
        }];
        let b = answer(&one, 0.5, false, 3);
        assert_eq!(
            b.break_even[0].break_even.estimate,
            Reach::AtOrBelow(1000.0)
        );
        assert_eq!(b.break_even[0].cost_ratio_ci95[0], None);
        assert_eq!(a.cells[2].main.verdict, "better");
        assert_eq!(a.catches_up_from, Some(8000));
    }
}
