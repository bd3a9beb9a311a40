//! Build script: the commit and the build features `atta --version` and every study
//! folder's `provenance.jsonl` name. Without git (a source archive) the commit is
//! "unknown", or what the `ATTA_COMMIT` environment variable says.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).output().ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=ATTA_COMMIT");
    let commit = std::env::var("ATTA_COMMIT")
        .ok()
        .filter(|c| !c.is_empty())
        .or_else(|| git(&["rev-parse", "HEAD"]))
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=ATTA_COMMIT={commit}");
    // Rebuild when HEAD moves: the HEAD file and the branch it points to.
    for path in [
        Some("HEAD".to_string()),
        git(&["symbolic-ref", "-q", "HEAD"]),
    ]
    .into_iter()
    .flatten()
    {
        if let Some(p) = git(&["rev-parse", "--git-path", &path]) {
            println!("cargo:rerun-if-changed={p}");
        }
    }
    let mut features: Vec<&str> = Vec::new();
    if std::env::var_os("CARGO_FEATURE_MPI").is_some() {
        features.push("mpi");
    }
    let features = if features.is_empty() {
        "none".to_string()
    } else {
        features.join(",")
    };
    println!("cargo:rustc-env=ATTA_FEATURES={features}");
}
