//! The paper's method as experiment files (`params/experiments/`): claims
//! decided and printed, a stage whose primitive set is promoted from another
//! stage's winners, and the refusals that go with them. Real processes on the
//! real files, at a small size.

use super::{stderr, stdout, telecube, world::tempdir};

fn quick(file: &str, out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "experiment",
        file,
        "--runs",
        "2",
        "--generations",
        "2",
        "--population",
        "12",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    telecube(&args, "")
}

#[test]
fn the_chain_promotes_a_filter_subtree_and_decides_its_claims() {
    let dir = tempdir("chain");
    let out = dir.join("chain");
    // The chain's file, but any subtree may be promoted (min_size 1): winners
    // of two generations of 12 often simplify to a few nodes.
    let chain = std::fs::read_to_string(super::root().join("params/experiments/chain-filter-to-sort.yaml"))
        .unwrap()
        .replace("min_size: 3", "min_size: 1")
        .replace("../", "../../../../params/");
    assert!(chain.contains("min_size: 1"));
    let file = dir.join("exp/chain.yaml");
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    std::fs::write(&file, chain).unwrap();
    let o = quick(file.to_str().unwrap(), &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // One line per claim of the file, at the end, each with its verdict.
    let printed = stdout(&o);
    let claims: Vec<&str> = printed.lines().filter(|l| l.starts_with("claim: ")).collect();
    assert_eq!(claims.len(), 3, "{printed}");
    assert!(claims.iter().all(|l| l.ends_with(", holds") || l.ends_with(", does not hold")), "{claims:?}");
    assert!(claims[0].starts_with("claim: sort with the promoted primitive better than sort with neither"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["claims"].as_array().unwrap().len(), 3);
    assert!(summary["claims"][0]["p"].is_number(), "{}", summary["claims"][0]);
    // The filter and the sorts are not compared: their costs are of different tasks.
    for t in summary["tests"].as_array().unwrap() {
        assert!(t["a"].as_str().unwrap().starts_with("sort") && t["b"].as_str().unwrap().starts_with("sort"));
    }
    // The promoted set is a primitive-set file the tools accept, with the macro in it.
    let promoted = out.join("sort-with-the-promoted-primitive/promoted.yaml");
    let text = std::fs::read_to_string(&promoted).unwrap();
    assert!(text.contains("name: Promoted"), "{text}");
    let o = telecube(&["check", "--primitives", promoted.to_str().unwrap(), "-"], "(Promoted)");
    assert!(o.status.success(), "{}", stderr(&o));
    // Its runs ran with it: their run.json names the promoted set.
    let run = std::fs::read_to_string(out.join("sort-with-the-promoted-primitive/run-00/run.json")).unwrap();
    assert!(run.contains("\"Promoted\"") && run.contains("promoted.yaml"), "{run}");
    let md = std::fs::read_to_string(out.join("sort-with-the-promoted-primitive/promotion.md")).unwrap();
    assert!(md.contains("| 1 | `"), "{md}");

    // The same experiment cannot be split into shards: its stages depend on each other.
    let o = quick(file.to_str().unwrap(), &dir.join("s"), &["--shard", "0/2"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--shard cannot split"), "{}", stderr(&o));
}

#[test]
fn count_claims_are_decided_from_what_winners_do() {
    let dir = tempdir("movement");
    let out = dir.join("movement");
    let o = quick("params/experiments/movement.yaml", &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("claim: no winner of hardware only is moving a module"), "{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for c in summary["conditions"].as_array().unwrap() {
        let moving = c["moving"].as_u64().unwrap();
        assert!(moving <= 2, "{c}");
    }
    // A count claim's verdict is its count: the "none" claim holds exactly when no winner moves.
    let hardware = &summary["conditions"][0];
    let none = &summary["claims"][1];
    assert_eq!(none["holds"].as_bool().unwrap(), hardware["moving"].as_u64() == Some(0), "{none}");
}

#[test]
fn bad_claims_and_promotions_are_refused_before_anything_runs() {
    let dir = tempdir("bad-claims");
    let base = "name: bad\ntask: ../../../params/tasks/filter.yaml\nruns: 1\nseed: 1\nconditions:\n  - {name: a, primitives: ../../../params/primitives/membrane-shouldpass.yaml}\n";
    for (extra, says) in [
        (
            "claims: [{better: a, than: b}]\n",
            "\"b\", which is not a condition of this experiment (conditions: \"a\")",
        ),
        ("claims: [{better: a}]\n", "`than` goes with"),
        ("claims: [{some: a}]\n", "`on` is `perfect` or `moving`"),
        ("  - {name: c, primitives: x.yaml, promote: {from: d}}\n", "\"d\", which is not a condition"),
    ] {
        let file = dir.join("bad.yaml");
        std::fs::write(&file, format!("{base}{extra}")).unwrap();
        let o =
            telecube(&["experiment", file.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()], "");
        assert_eq!(o.status.code(), Some(1), "{extra}");
        assert!(stderr(&o).contains(says), "{extra}: {}", stderr(&o));
        assert!(!dir.join("o").join("a").exists(), "nothing ran");
    }
    // No run count that makes nothing, or a billion.
    for runs in ["0", "1000000000"] {
        let o = telecube(
            &[
                "experiment",
                "params/experiments/movement.yaml",
                "--runs",
                runs,
                "--out",
                dir.join("r").to_str().unwrap(),
            ],
            "",
        );
        assert_eq!(o.status.code(), Some(1), "--runs {runs}");
        assert!(stderr(&o).contains("--runs must be 1 to 10000"), "{}", stderr(&o));
    }
}
