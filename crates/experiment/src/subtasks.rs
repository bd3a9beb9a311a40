//! The subtask controllers of `controller.kind = "arbitrated"` (`evo::network`): the
//! dropper's and the collector's genome files named by `controller.dropper` and
//! `controller.collector`, read once when a configuration is validated.
//!
//! A subtask genome file's layout is read from its header (the `Layout::describe` line
//! atta writes into every genome file); a file without one is taken as a 21-h-2
//! feed-forward genome if its number of values fits one. Relative paths are resolved
//! against the configuration file's folder (or, for `--set` values and configurations
//! not read from a file, the working folder), and the resolved configuration — the one
//! run folders store — holds the absolute paths. The genome hash of each file
//! ([`Loaded::note`]) goes into the arbitrator's genome headers, so a genome is never
//! replayed with other subtask controllers than it was evolved with.
//!
//! This module only reads files; it never writes any.

use std::path::Path;
use std::sync::Arc;

use evo::network::Kind;
use evo::{Genome, Layout, Network, Subtasks};

/// Loaded subtask controllers.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The networks (dropper, collector), shared by every controller built from them.
    pub nets: Arc<Subtasks>,
    /// One line naming both files and their genome hashes, written into the headers of
    /// the arbitrator's genome files and checked when one is loaded.
    pub note: String,
}

/// The header line prefix of [`Loaded::note`].
pub const NOTE_PREFIX: &str = "subtask controllers: ";

/// Makes the subtask paths (`controller.dropper`, `controller.collector`) absolute:
/// relative ones are taken relative to `base` (the configuration file's folder), or to the
/// working folder when `base` is `None`.
pub fn resolve_paths(paths: [&mut String; 2], base: Option<&Path>) {
    for p in paths {
        if p.is_empty() || Path::new(p.as_str()).is_absolute() {
            continue;
        }
        let joined = match base {
            Some(b) => b.join(p.as_str()),
            None => Path::new(p.as_str()).to_path_buf(),
        };
        if let Ok(abs) = std::path::absolute(&joined) {
            *p = abs.display().to_string();
        }
    }
}

/// The subtask controllers in files `dropper_path` and `collector_path`
/// (`controller.dropper`, `controller.collector`) if `kind` (`controller.kind`) is
/// `arbitrated` (`None` for other kinds, which ignore both keys); errors name the key.
pub fn load(
    kind: Kind,
    dropper_path: &str,
    collector_path: &str,
) -> Result<Option<Loaded>, (&'static str, String)> {
    if kind != Kind::Arbitrated {
        return Ok(None);
    }
    let dropper = read_subtask("controller.dropper", dropper_path)?;
    let collector = read_subtask("controller.collector", collector_path)?;
    let note = format!(
        "{NOTE_PREFIX}dropper {dropper_path} (genome hash {:016x}), collector {collector_path} (genome hash {:016x})",
        dropper.1, collector.1
    );
    let nets = Subtasks::new(dropper.0, collector.0)
        .map_err(|e| ("controller.collector", e.to_string()))?;
    Ok(Some(Loaded {
        nets: Arc::new(nets),
        note,
    }))
}

/// The genome hash of a [`Loaded::note`]: FNV-1a of the genes' bits.
pub fn genome_hash(g: &Genome) -> u64 {
    evo::seed::fnv1a(g.0.iter().flat_map(|v| v.to_bits().to_le_bytes()))
}

/// One subtask genome file as a network, with its genome hash.
fn read_subtask(key: &'static str, path: &str) -> Result<(Network, u64), (&'static str, String)> {
    let fail = |m: String| (key, m);
    if path.is_empty() {
        return Err(fail(
            "must name a genome file when controller.kind = \"arbitrated\"".into(),
        ));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| fail(format!("cannot read genome file {path}: {e}")))?;
    let layout = subtask_layout(&text).map_err(|m| fail(format!("genome file {path}: {m}")))?;
    let genome = Genome::parse(&text, layout.genome_len())
        .map_err(|e| fail(format!("genome file {path}: {e}")))?;
    let net =
        Network::new(layout, &genome).map_err(|e| fail(format!("genome file {path}: {e}")))?;
    Ok((net, genome_hash(&genome)))
}

/// The layout of a subtask genome text: its header's, or a 21-h-2 feed-forward network
/// if the text has no header and its number of values fits one.
fn subtask_layout(text: &str) -> Result<Layout, String> {
    let header = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix('#'))
        .find_map(Layout::from_description);
    let layout = match header {
        Some(l) => l,
        None => {
            let n = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .count();
            let per_hidden = sim::N_INPUTS + 1 + 2;
            if n < 2 || (n - 2) % per_hidden != 0 || n == 2 {
                return Err(format!(
                    "has no layout header and its {n} values are not a {}-h-2 feed-forward genome",
                    sim::N_INPUTS
                ));
            }
            Layout::ffnn(sim::N_INPUTS, (n - 2) / per_hidden, 2)
        }
    };
    if layout.kind == Kind::Arbitrated {
        return Err(
            "is an arbitrator's genome; a subtask controller must be a plain network".into(),
        );
    }
    if (layout.inputs, layout.outputs) != (sim::N_INPUTS, 2) {
        return Err(format!(
            "is a {}-{}-{} network; a subtask controller reads the {} sensor inputs and drives 2 motor outputs",
            layout.inputs,
            layout.hidden,
            layout.outputs,
            sim::N_INPUTS
        ));
    }
    Ok(layout)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subtask_layouts_come_from_the_header_or_the_length() {
        let elman = Layout {
            kind: Kind::Elman,
            ..Layout::SPEC
        };
        let g = Genome(vec![0.1; elman.genome_len()]);
        let text = g.to_text(&format!("atta genome\n{}", elman.describe()));
        assert_eq!(subtask_layout(&text), Ok(elman));
        // No header: 194 values are the 21-8-2 network, 21·4 + 4 + 8 + 2 = 98 a 21-4-2.
        assert_eq!(
            subtask_layout(&Genome(vec![0.0; 194]).to_text("")),
            Ok(Layout::SPEC)
        );
        assert_eq!(
            subtask_layout(&Genome(vec![0.0; 98]).to_text("")),
            Ok(Layout::ffnn(21, 4, 2))
        );
        assert!(subtask_layout(&Genome(vec![0.0; 195]).to_text(""))
            .unwrap_err()
            .contains("195 values"));
        let arb = Layout {
            kind: Kind::Arbitrated,
            ..Layout::SPEC
        };
        assert!(subtask_layout(&g.to_text(&arb.describe()))
            .unwrap_err()
            .contains("arbitrator"));
        let small = Layout::ffnn(3, 2, 2);
        assert!(subtask_layout(&g.to_text(&small.describe()))
            .unwrap_err()
            .contains("3-2-2"));
    }
}
