//! The report of a replicated budget study ([`crate::study::budget_grid`]): `summary.md`
//! and `summary.json` at the grid's top, with every sub-study's break-even budgets, cost
//! ratios and verdicts side by side and their spread. Each sub-study's own report is
//! [`super::budget`]'s, in its folder. Writes files only; computes nothing new.

use std::path::Path;

use crate::files;
use crate::study::budget_grid::GridSummary;
use crate::study::StudyError;

/// Writes `summary.json` and `summary.md` of the grid into `dir` (each atomically).
pub fn write(dir: &Path, s: &GridSummary) -> Result<(), StudyError> {
    files::write_atomic(&dir.join("summary.json"), &files::pretty_json(s))?;
    files::write_atomic(&dir.join("summary.md"), markdown(s).as_bytes())?;
    Ok(())
}

fn f2(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.2}"))
}

/// `summary.md` of the grid (also what `atta budget` prints at its end).
pub fn markdown(s: &GridSummary) -> String {
    let seeds = if s.grid.seeds.is_empty() {
        "the configuration's seed".to_string()
    } else {
        format!(
            "seeds {}",
            s.grid
                .seeds
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let splits = s
        .grid
        .splits
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    let mut md = format!(
        "# Budget study: {} sub-studies ({seeds}; dropper's share {splits})\n\nEach sub-study is a complete budget study in its own folder (its summary.md has every test); here their answers side by side. Equivalence margin ±{} objects.\n",
        s.studies.len(),
        s.margin
    );
    let Some(first) = s.studies.first() else {
        return md;
    };
    for (ai, acc) in first.accountings.iter().enumerate() {
        let unit = &acc.unit;
        md.push_str(&format!(
            "\n## Counted in {unit}\n\n### Break-even budget and cost ratio (95 % bootstrap intervals over runs)\n\n| split | seed | reference ({unit}) | break-even ({unit}) [95 % CI] | cost ratio [95 % CI] |\n|---|---|---|---|---|\n"
        ));
        for st in &s.studies {
            for row in &st.accountings[ai].break_even {
                let (b, r) = super::budget::break_even_cells(row);
                md.push_str(&format!(
                    "| {} | {} | {} | {b} | {r} |\n",
                    st.cell.split, st.master_seed, row.reference
                ));
            }
        }
        md.push_str(&format!(
            "\n### Verdict per budget (in-order pairs against generalist pairs: Holm-adjusted exact test and TOST)\n\n| split | seed | {} | catches up from |\n|---|---|{}---|\n",
            acc.budgets
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(acc.budgets.len())
        ));
        for st in &s.studies {
            let a = &st.accountings[ai];
            md.push_str(&format!(
                "| {} | {} | {} | {} |\n",
                st.cell.split,
                st.master_seed,
                a.verdicts
                    .iter()
                    .zip(&a.tost_p_holm)
                    .map(|(v, p)| format!("{v} (TOST p {p:.3})"))
                    .collect::<Vec<_>>()
                    .join(" | "),
                a.catches_up_from
                    .map_or("never in the range".into(), |b| b.to_string())
            ));
        }
        let across = if s.grid.seeds.len() > 1 {
            "seeds (per split)"
        } else {
            "splits"
        };
        md.push_str(&format!(
            "\n### Spread across {across}\n\n| split | reference ({unit}) | cost ratio min | max | not reached | verdicts per budget |\n|---|---|---|---|---|---|\n"
        ));
        for sp in s.spread.iter().filter(|sp| &sp.unit == unit) {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} of {} | {} |\n",
                sp.split.map_or("all".into(), |f| f.to_string()),
                sp.reference,
                f2(sp.cost_ratio_min),
                f2(sp.cost_ratio_max),
                sp.not_reached,
                sp.of,
                acc.budgets
                    .iter()
                    .zip(&sp.verdicts)
                    .map(|(b, v)| format!("{b}: {v}"))
                    .collect::<Vec<_>>()
                    .join("; ")
            ));
        }
    }
    md
}
