//! The repository's Markdown (README, ARCHITECTURE, docs/) links only to files that exist
//! and to headings that exist (GitHub's anchors), and its code fences are closed.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn markdown_files() -> Vec<PathBuf> {
    let root = repo();
    let mut files = vec![root.join("README.md"), root.join("ARCHITECTURE.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// The text outside code fences and inline code (links there are not links).
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            let mut code = false;
            for c in line.chars() {
                if c == '`' {
                    code = !code;
                } else if !code {
                    out.push(c);
                }
            }
            out.push('\n');
        }
    }
    out
}

/// GitHub's anchor of a heading: lower case, punctuation dropped (but `-` and `_`),
/// spaces as `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// Every anchor of a Markdown file (repeated headings get `-1`, `-2`, …).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let s = slug(line.trim_start_matches('#'));
        let mut a = s.clone();
        let mut k = 1;
        while seen.contains(&a) {
            a = format!("{s}-{k}");
            k += 1;
        }
        seen.insert(a);
    }
    seen
}

/// Every `[text](target)` link target of the prose.
fn links(text: &str) -> Vec<String> {
    let p = prose(text);
    let mut out = Vec::new();
    let mut rest = p.as_str();
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        if let Some(j) = after.find(')') {
            out.push(after[..j].trim().to_string());
        }
        rest = after;
    }
    out
}

#[test]
fn every_markdown_link_and_anchor_resolves() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        for target in links(&text) {
            if target.starts_with("http://")
                || target.starts_with("https://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            checked += 1;
            let (path, anchor) = match target.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (target.as_str(), None),
            };
            let dest = if path.is_empty() {
                file.clone()
            } else {
                file.parent().unwrap().join(path)
            };
            if !dest.exists() {
                broken.push(format!("{}: {target}: no such file", file.display()));
                continue;
            }
            if let Some(a) = anchor {
                let t = std::fs::read_to_string(&dest).unwrap_or_default();
                if !anchors(&t).contains(a) {
                    broken.push(format!("{}: {target}: no such heading", file.display()));
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
    assert!(
        checked > 30,
        "only {checked} links found: is the parser broken?"
    );
}

#[test]
fn every_code_fence_is_closed() {
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        let fences = text
            .lines()
            .filter(|l| l.trim_start().starts_with("```"))
            .count();
        assert!(
            fences % 2 == 0,
            "{}: a code fence is not closed",
            file.display()
        );
        // A fence opens or closes on a line of its own (text after a closing fence
        // would be swallowed by the next block).
        let mut open = false;
        for (n, line) in text.lines().enumerate() {
            let l = line.trim_start();
            if l.starts_with("```") {
                if open {
                    assert_eq!(
                        l.trim_end(),
                        "```",
                        "{}:{}: text after a fence",
                        file.display(),
                        n + 1
                    );
                }
                open = !open;
            }
        }
    }
}

#[test]
fn the_checker_catches_what_it_should() {
    assert_eq!(
        slug(" Sensors (21 inputs, in the order of the table above)"),
        "sensors-21-inputs-in-the-order-of-the-table-above"
    );
    assert_eq!(slug(" `atta team-size`"), "atta-team-size");
    let a = anchors("# A\n## A\n```\n# not a heading\n```\n");
    assert_eq!(a.into_iter().collect::<Vec<_>>(), ["a", "a-1"]);
    assert_eq!(links("see [x](a.md#b) and `[y](no.md)`"), ["a.md#b"]);
}

#[test]
fn docs_name_no_commits_branches_or_rounds() {
    // Docs are for readers: no history. A hash-like word in backticks next to "commit"
    // or "branch", or "this round"/"this session", is a changelog line.
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap().to_lowercase();
        for bad in ["this round", "this session", "(branch `", "as of commit"] {
            assert!(!text.contains(bad), "{}: says \"{bad}\"", file.display());
        }
    }
}

/// The value of `key = "…"` in a TOML table, or `key: …` in CITATION.cff (first match).
fn first_value<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.lines().find_map(|line| {
        let line = line.trim();
        let rest = line.strip_prefix(key)?.trim_start();
        let rest = rest.strip_prefix('=').or_else(|| rest.strip_prefix(':'))?;
        Some(
            rest.trim()
                .trim_matches(|c| c == '"' || c == ',' || c == '{' || c == '}'),
        )
    })
}

#[test]
fn citation_files_agree_with_the_package() {
    let root = repo();
    let cargo = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let version = first_value(&cargo, "version").expect("workspace version in Cargo.toml");
    let license = first_value(&cargo, "license").expect("workspace licence in Cargo.toml");
    let cff = std::fs::read_to_string(root.join("CITATION.cff")).unwrap();
    assert!(
        cff.starts_with("cff-version: 1.2.0\n"),
        "CITATION.cff: not CFF 1.2.0"
    );
    assert_eq!(
        first_value(&cff, "version"),
        Some(version),
        "CITATION.cff version"
    );
    for id in license.split(" OR ") {
        assert!(
            cff.contains(&format!("  - {id}\n")),
            "CITATION.cff lacks licence {id}"
        );
        assert!(root
            .join(format!(
                "LICENSE-{}",
                id.split('-').next().unwrap().to_uppercase()
            ))
            .exists());
    }
    for key in ["title:", "authors:", "references:"] {
        assert!(cff.contains(key), "CITATION.cff lacks {key}");
    }
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let bib = readme
        .split("@software{atta,")
        .nth(1)
        .expect("README: BibTeX @software entry");
    let bib = &bib[..bib.find("\n}").expect("README: BibTeX entry closed")];
    assert_eq!(
        first_value(bib, "version"),
        Some(version),
        "README BibTeX version"
    );
    assert_eq!(
        first_value(bib, "license"),
        Some(license),
        "README BibTeX licence"
    );
    for field in ["author", "title", "year"] {
        assert!(
            first_value(bib, field).is_some(),
            "README BibTeX lacks {field}"
        );
    }
    // The task's reference carries the same DOI in both files.
    let doi = "10.1371/journal.pcbi.1004273";
    assert!(
        cff.contains(&format!("doi: {doi}")) && readme.contains(doi),
        "Ferrante DOI"
    );
}
