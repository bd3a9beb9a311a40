//! The figure of `atta transfer` (`transfer.png`): every item's mean score at both
//! levels, by group. The tables are the study's ([`crate::study::transfer`]).

use std::path::Path;

use super::ReportError;
use crate::figures::{self, TransferGroup};
use crate::stats::mean;
use crate::study::transfer::{Plan, Transfer};

/// Draws `transfer.png` (and its SVG and PDF) into `out`.
pub fn write(out: &Path, plan: &Plan, t: &Transfer) -> Result<(), ReportError> {
    let groups: Vec<TransferGroup> = t
        .summary
        .groups
        .iter()
        .map(|g| TransferGroup {
            name: g.group.clone(),
            items: t
                .cells
                .iter()
                .filter(|c| c.kind.name() == g.group)
                .map(|c| [mean(&c.from), mean(&c.to)])
                .collect(),
        })
        .collect();
    figures::transfer(out, &groups, &[plan.from.name(), plan.to.name()])?;
    Ok(())
}
