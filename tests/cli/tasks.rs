//! `telecube task check` and `task show` on the real task files and on bad
//! ones: every task of params/tasks/ is valid, a bad file is refused with its
//! line, column and what would be valid, and a scene is drawn.

use super::{stderr, stdout, telecube, world::tempdir};

#[test]
fn every_task_file_checks_and_says_what_doing_nothing_costs() {
    let files: Vec<String> = std::fs::read_dir(super::root().join("params/tasks"))
        .unwrap()
        .map(|e| format!("params/tasks/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    assert!(files.len() >= 5, "{files:?}");
    let mut args = vec!["task", "check", "--trials", "4"];
    args.extend(files.iter().map(String::as_str));
    let o = telecube(&args, "");
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.lines().filter(|l| l.contains(": ok: task")).count(), files.len(), "{text}");
    assert!(text.contains("cost = object_outside + object_in_region + extra_pieces"), "{text}");
    assert!(text.contains("doing nothing costs 29.000"), "{text}");
}

#[test]
fn a_bad_task_file_is_refused_with_where_and_what_would_do() {
    let dir = tempdir("task-check");
    let bad = dir.join("bad.yaml");
    std::fs::write(
        &bad,
        "name: x\nticks: 5\ntrials: 1\nscene:\n  size: [4, 4, 2]\n  bodies:\n    - block: {at: [0, 0, 0], size: [1, 1, 1]}\ncost:\n  - term: distance\n",
    )
    .unwrap();
    let overlapping = dir.join("overlap.yaml");
    std::fs::write(
        &overlapping,
        "name: y\nticks: 5\ntrials: 1\nscene:\n  size: [4, 4, 2]\n  bodies:\n    - block: {at: [0, 0, 0], size: [2, 1, 1]}\n    - cells: [[1, 0, 0]]\ncost: [{term: extra_pieces}]\n",
    )
    .unwrap();
    let o = telecube(
        &["task", "check", "params/tasks/tunnel.yaml", bad.to_str().unwrap(), overlapping.to_str().unwrap()],
        "",
    );
    assert_eq!(o.status.code(), Some(1));
    let text = stdout(&o);
    assert!(text.contains("tunnel.yaml: ok"), "{text}");
    let line = text.lines().find(|l| l.contains("bad.yaml")).unwrap();
    assert!(line.contains("unknown variant `distance`") && line.contains("at line 9 column 11"), "{line}");
    assert!(line.contains("`module_distance_to_object`") && line.contains("`centroid_short_of`"), "{line}");
    assert_eq!(line.matches("unknown variant").count(), 1, "said once: {line}");
    let line = text.lines().find(|l| l.contains("overlap.yaml")).unwrap();
    assert!(line.contains("task \"y\": body 1: cell [1, 0, 0] overlaps body 0"), "{line}");
}

#[test]
fn a_file_nested_deep_is_refused_before_it_is_parsed() {
    // 100,000 brackets took the YAML scanner 13 s; every reader now counts first.
    let dir = tempdir("deep-yaml");
    let deep = "[".repeat(100_000);
    for (args, name) in [
        (vec!["task", "check"], "task.yaml"),
        (vec!["check", "--primitives"], "set.yaml"),
        (vec!["experiment"], "experiment.yaml"),
    ] {
        let file = dir.join(name);
        std::fs::write(&file, format!("name: {deep}\n")).unwrap();
        let mut args = args.clone();
        args.push(file.to_str().unwrap());
        if args[0] == "check" {
            args.push("-");
        }
        let o = telecube(&args, "0.0");
        let said = format!("{}{}", stdout(&o), stderr(&o));
        assert_eq!(o.status.code(), Some(1), "{name}: {said}");
        assert!(said.contains("100000 brackets deep; the limit is 128"), "{name}: {said}");
    }
}

#[test]
fn show_draws_the_start_of_a_trial() {
    let dir = tempdir("task-show");
    let png = dir.join("start.png");
    let o = telecube(&["task", "show", "params/tasks/tower.yaml", "--out", png.to_str().unwrap()], "");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("(6 modules, 0 objects)"), "{}", stdout(&o));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    // A named output is not replaced without --force.
    let o = telecube(&["task", "show", "params/tasks/tower.yaml", "--out", png.to_str().unwrap()], "");
    assert_eq!(o.status.code(), Some(1));
}
