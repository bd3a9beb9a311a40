//! `atta transfer` end to end on a tiny study: the study's own level reproduces the
//! study's scores, the other level is written beside it, threads do not change a byte,
//! a stopped transfer resumes to the same bytes, bad input is refused.

use crate::common::*;

#[test]
fn transfer_of_a_tiny_study_end_to_end() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(2, 20.0));
    let study = d.path().join("study");
    reproduce_tiny(&cfg, &study, "5", &[]);
    let one = d.path().join("one");
    let two = d.path().join("two");
    let args = |out: &std::path::Path, threads: &str| {
        vec![
            "transfer".to_string(),
            "--study".into(),
            s(&study).into(),
            "--trials".into(),
            "2".into(),
            "--threads".into(),
            threads.into(),
            "--out".into(),
            s(out).into(),
        ]
    };
    let run = |a: Vec<String>| ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let printed = run(args(&one, "1"));
    assert!(
        printed.contains("Transfer from the kinematic to the dynamic level"),
        "{printed}"
    );
    run(args(&two, "2"));
    assert_same_tree(&one, &two, &[".atta.lock"]);
    for f in [
        "transfer.json",
        "transfer.csv",
        "summary.json",
        "summary.md",
        "transfer.png",
        "transfer.svg",
    ] {
        assert!(one.join(f).is_file(), "{f}");
    }
    // The kinematic column of every team is the study's own post-evaluation score of
    // that trial; the dynamic column is another simulation of the same trials.
    let study_scores = std::fs::read_to_string(study.join("posteval/scores.csv")).unwrap();
    let mut want = std::collections::BTreeMap::new();
    for line in study_scores.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        want.insert((f[0].to_string(), f[1].to_string()), f[2].to_string());
    }
    let csv = std::fs::read_to_string(one.join("transfer.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "item,group,run,trial,kinematic_score,dynamic_score"
    );
    let (mut teams, mut champions) = (0, 0);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 6, "{line}");
        if f[1].ends_with("champions") {
            champions += 1;
            continue;
        }
        teams += 1;
        let key = (f[0].to_string(), f[3].to_string());
        assert_eq!(Some(&f[4].to_string()), want.get(&key), "{line}");
        let v: f64 = f[5].parse().unwrap();
        assert!((0.0..=7.0).contains(&v));
    }
    // 2 runs per behaviour: 6 champions, G1, G2 and the 4 dropper-collector teams.
    assert_eq!((champions, teams), (6 * 2, 6 * 2));
    // Stopped after some items: resuming gives the same bytes.
    let three = d.path().join("three");
    run(args(&three, "2"));
    std::fs::remove_file(three.join("cells/G2.json")).unwrap();
    std::fs::remove_file(three.join("transfer.csv")).unwrap();
    std::fs::remove_file(three.join("summary.md")).unwrap();
    let again = fails(
        &args(&three, "2")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(again.contains("--resume"), "{again}");
    let mut resume = args(&three, "2");
    resume.push("--resume".into());
    run(resume);
    assert_same_tree(&one, &three, &[".atta.lock"]);
    // Another trial count does not resume this folder.
    let mut other = args(&three, "2");
    other[4] = "3".into();
    other.push("--resume".into());
    let e = fails(&other.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(e.contains("transfer.json"), "{e}");
    // Bad input.
    let e = fails(&["transfer", "--study", s(&study), "--to", "kinematic"]);
    assert!(e.contains("already runs at the kinematic level"), "{e}");
    let e = fails(&["transfer", "--study", s(d.path())]);
    assert!(e.contains("not a study folder"), "{e}");
}
