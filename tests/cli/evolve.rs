//! `evolve`, `experiment`, `analyse` and `simplify` as real processes: a run
//! killed at any moment and resumed ends exactly like an uninterrupted one.

use super::world::tempdir;
use super::{stderr, stdout, telecube};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SMALL: [&str; 8] = ["--generations", "40", "--population", "40", "--trials", "2", "--seed", "9"];

/// The timing-free columns of stats.csv (generation, best, mean, median, worst, sizes, diversity).
fn costs(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("stats.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split(',').take(9).collect::<Vec<_>>().join(","))
        .collect()
}

fn evolve_args(out: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> =
        ["evolve", "--no-gif", "--out", out.to_str().unwrap()].iter().map(|s| s.to_string()).collect();
    v.extend(SMALL.iter().map(|s| s.to_string()));
    v
}

#[test]
fn a_killed_run_resumes_to_exactly_the_same_result() {
    let dir = tempdir("resume");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let args: Vec<String> = evolve_args(&whole);
    let o = telecube(&args.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "");
    assert!(o.status.success(), "{}", stderr(&o));

    // Start the same run, kill -9 it once a few generations are checkpointed.
    let args = evolve_args(&killed);
    let mut child = Command::new(env!("CARGO_BIN_EXE_telecube"))
        .args(&args)
        .current_dir(super::root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let gens = std::fs::read_to_string(killed.join("stats.csv")).map(|s| s.lines().count()).unwrap_or(0);
        if gens >= 5 || Instant::now() > deadline {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // Header plus finished generations: the kill must land mid-run.
    let done = std::fs::read_to_string(killed.join("stats.csv")).map(|s| s.lines().count()).unwrap_or(0);
    assert!((5..41).contains(&done), "killed after {} generations: not mid-run", done.saturating_sub(1));

    let mut resume = evolve_args(&killed);
    resume.push("--resume".into());
    let o = telecube(&resume.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(costs(&killed), costs(&whole));
    assert_eq!(
        std::fs::read_to_string(killed.join("best.sexp")).unwrap(),
        std::fs::read_to_string(whole.join("best.sexp")).unwrap()
    );
}

#[test]
fn evolve_refuses_to_overwrite_a_run_and_writes_its_files() {
    let dir = tempdir("files");
    let out = dir.join("run");
    let args = evolve_args(&out);
    let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let o = telecube(&args, "");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("winner: "));
    for f in [
        "run.json",
        "checkpoint.json",
        "stats.csv",
        "stats.jsonl",
        "best.sexp",
        "outcome.json",
        "fitness.png",
        "fitness.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    assert_eq!(costs(&out).len(), 41, "header and 40 generations");
    // best.sexp is a valid program for its primitive set.
    let o = telecube(
        &[
            "check",
            "--primitives",
            "params/primitives/tunnel-gradient.yaml",
            out.join("best.sexp").to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = telecube(&args, "");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
}

#[test]
fn an_experiment_writes_plot_and_table_and_analyse_and_simplify_read_it() {
    let dir = tempdir("experiment");
    let out = dir.join("fig4");
    let o = telecube(
        &[
            "experiment",
            "params/experiments/fig4-tunnel.yaml",
            "--runs",
            "2",
            "--generations",
            "4",
            "--population",
            "20",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for cond in ["no communication", "messaging", "positive gradients"] {
        assert!(md.contains(&format!("| {cond} |")), "{md}");
    }
    assert!(md.contains("Mann-Whitney"));
    assert_eq!(&std::fs::read(out.join("fig4-tunnel.png")).unwrap()[1..4], b"PNG");
    assert!(std::fs::read_to_string(out.join("fig4-tunnel.svg")).unwrap().contains("<svg"));
    assert_eq!(std::fs::read_to_string(out.join("curves.csv")).unwrap().lines().count(), 1 + 3 * 4);

    let o = telecube(&["analyse", out.join("positive-gradients").to_str().unwrap()], "");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("primitive set \"tunnel-gradient\": 2 winners"), "{}", stdout(&o));

    let best = out.join("positive-gradients/run-00/best.sexp");
    let o = telecube(
        &[
            "simplify",
            best.to_str().unwrap(),
            "--task",
            "params/tasks/tunnel.yaml",
            "--primitives",
            "params/primitives/tunnel-gradient.yaml",
            "--trials",
            "2",
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let last = stdout(&o).lines().last().unwrap().to_string();
    // "cost A -> B": simplification never changes the cost.
    let costs: Vec<&str> =
        last.split("cost ").nth(1).unwrap().split(" on ").next().unwrap().split(" -> ").collect();
    assert_eq!(costs[0], costs[1], "{last}");
}

#[test]
fn promote_writes_a_macro_into_a_primitive_set() {
    let dir = tempdir("promote");
    let runs = dir.join("runs");
    for (i, prog) in
        ["(If (HandleGradient) 1.0 (Move (RandDir)))", "(ProgN (SetReg 0.0 1.0) (Move (RandDir)))"]
            .iter()
            .enumerate()
    {
        let run = runs.join(format!("run-{i}"));
        std::fs::create_dir_all(&run).unwrap();
        // A finished run as evolve writes it, minus the files analyse does not read.
        let info = serde_json::json!({
            "task_file": "t", "primitives_file": "p", "seed": 1,
            "task": serde_yaml_ng::from_str::<serde_json::Value>(&std::fs::read_to_string(super::root().join("params/tasks/tunnel.yaml")).unwrap()).unwrap(),
            "gp": serde_yaml_ng::from_str::<serde_json::Value>(&std::fs::read_to_string(super::root().join("params/gp/default.yaml")).unwrap()).unwrap(),
            "primitives": serde_yaml_ng::from_str::<serde_json::Value>(&std::fs::read_to_string(super::root().join("params/primitives/tunnel-gradient.yaml")).unwrap()).unwrap(),
        });
        std::fs::write(run.join("run.json"), info.to_string()).unwrap();
        std::fs::write(
            run.join("outcome.json"),
            serde_json::json!({"program": prog, "cost": 1.0, "validation": 1.0, "generations": 1})
                .to_string(),
        )
        .unwrap();
    }
    let set = dir.join("with-macro.yaml");
    let o = telecube(
        &[
            "analyse",
            runs.to_str().unwrap(),
            "--min-size",
            "2",
            "--promote",
            "1",
            "--name",
            "Wander",
            "--out",
            set.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = telecube(&["check", "--primitives", set.to_str().unwrap(), "-"], "(If (Wander) 0.0 (Move 0.2))");
    assert!(o.status.success(), "{}", stderr(&o));
    let o = telecube(&["primitives", "--set", set.to_str().unwrap()], "");
    assert!(stdout(&o).contains("Wander") && stdout(&o).contains("(Move (RandDir))"), "{}", stdout(&o));
}

#[test]
fn a_run_cannot_be_resumed_shorter_than_it_is() {
    let dir = tempdir("shorter");
    let out = dir.join("run");
    let args = |generations: &str| {
        let o = out.to_str().unwrap().to_string();
        telecube(
            &[
                "evolve",
                "--no-gif",
                "--out",
                &o,
                "--generations",
                generations,
                "--population",
                "12",
                "--trials",
                "1",
                "--resume",
            ],
            "",
        )
    };
    let o = args("3");
    assert!(o.status.success(), "{}", stderr(&o));
    let o = args("2");
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(stderr(&o).contains("holds a run of 3 generations, more than the 2 asked for"), "{}", stderr(&o));
    // The same or more still resume (a finished run, extended).
    assert!(args("3").status.success());
    assert!(args("4").status.success());
}

#[test]
fn resuming_a_run_whose_checkpoint_is_gone_is_refused() {
    let dir = tempdir("resume-gone").join("run");
    let args = evolve_args(&dir);
    let o = telecube(&args.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "");
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_file(dir.join("checkpoint.json")).unwrap();
    let before = std::fs::read_to_string(dir.join("stats.csv")).unwrap();
    let mut resume = args.clone();
    resume.push("--resume".into());
    let o = telecube(&resume.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("no checkpoint.json to resume it from"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("stats.csv")).unwrap(),
        before,
        "the old results were overwritten"
    );
}

#[test]
fn a_checkpoint_that_lies_about_its_generation_is_refused() {
    let dir = tempdir("resume-lie").join("run");
    let args = evolve_args(&dir);
    let o = telecube(&args.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "");
    assert!(o.status.success(), "{}", stderr(&o));
    let path = dir.join("checkpoint.json");
    let mut cp: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    cp["generation"] = serde_json::json!(4_000_000_000u32);
    std::fs::write(&path, cp.to_string()).unwrap();
    let mut resume = args.clone();
    resume.push("--resume".into());
    let o = telecube(&resume.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("claims generation 4000000000 but holds the statistics of"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn simplify_refuses_zero_trials_and_primitives_tells_both_progn_arities() {
    let o = telecube(
        &["simplify", "params/programs/nothing.sexp", "--task", "params/tasks/tunnel.yaml", "--trials", "0"],
        "",
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("--trials must be at least 1"), "{}", stderr(&o));
    let o = telecube(&["primitives"], "");
    let out = stdout(&o);
    let progn = out.lines().find(|l| l.starts_with("ProgN ")).unwrap();
    assert!(progn.contains(" 2-64 "), "{progn}");
    assert!(
        out.contains("ProgN takes 2-64 arguments in program text; the GP generates it with 2-4"),
        "{out}"
    );
}

/// Two runs on one output folder: the second is refused by name while the
/// first writes it, and the first's run is whole and its own.
#[test]
fn a_second_run_on_a_folder_in_use_is_refused() {
    let dir = tempdir("locked");
    let out = dir.join("run");
    let mut args = evolve_args(&out);
    let generations = args.iter().position(|a| a == "40").unwrap();
    args[generations] = "400".into(); // long enough to overlap
    let mut first = Command::new(env!("CARGO_BIN_EXE_telecube"))
        .args(&args)
        .current_dir(super::root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !out.join("run.json").exists() && started.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut other = evolve_args(&out);
    let seed = other.iter().position(|a| a == "9").unwrap();
    other[seed] = "10".into(); // another seed
    let o = telecube(&other.iter().map(|s| s.as_str()).collect::<Vec<_>>(), "");
    let _ = first.kill();
    let _ = first.wait();
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("is being written by another run (pid"), "{e}");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["seed"], 9, "the folder holds the first run only");
}

/// A file the user names is not replaced unless --force says so; a refused
/// or failed write leaves it as it was.
#[test]
fn named_outputs_are_not_replaced_without_force() {
    let dir = tempdir("force");
    let trace = dir.join("t.jsonl");
    std::fs::write(&trace, "mine\n").unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "--task",
            "params/tasks/tunnel.yaml",
            "--program",
            "params/programs/tunnel-gradient.sexp",
            "--trials",
            "1",
            "--trace",
            trace.to_str().unwrap(),
        ];
        args.extend(extra);
        telecube(&args, "")
    };
    let o = run(&[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("exists; pass --force to replace it"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&trace).unwrap(), "mine\n");
    let o = run(&["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&trace).unwrap().lines().count(), 151);
    let fifo = dir.join("fifo.png");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let o = telecube(&["render", trace.to_str().unwrap(), "--out", fifo.to_str().unwrap()], "");
    assert!(!o.status.success(), "a FIFO is refused, not opened");
    assert!(stderr(&o).contains("is a FIFO, not a regular file"), "{}", stderr(&o));
}

/// `evolve` and `experiment` each write their own folder: one refuses the
/// other's, before writing anything into it.
#[test]
fn evolve_and_experiment_refuse_each_others_folders() {
    let dir = tempdir("kinds");
    let (single, exp) = (dir.join("single"), dir.join("exp"));
    let small = ["--generations", "1", "--population", "10"];
    let o = telecube(&[&["evolve", "--no-gif", "--out", single.to_str().unwrap()][..], &small].concat(), "");
    assert!(o.status.success(), "{}", stderr(&o));
    let experiment = |out: &std::path::Path| {
        let args = [
            &["experiment", "params/experiments/fig4-tunnel.yaml", "--runs", "1", "--out"][..],
            &[out.to_str().unwrap()],
            &small,
        ]
        .concat();
        telecube(&args, "")
    };
    let before: Vec<_> = std::fs::read_dir(&single).unwrap().flatten().map(|e| e.file_name()).collect();
    let o = experiment(&single);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds a `telecube evolve` run (checkpoint.json)"), "{}", stderr(&o));
    let after: Vec<_> = std::fs::read_dir(&single).unwrap().flatten().map(|e| e.file_name()).collect();
    assert_eq!(before.len(), after.len(), "the experiment wrote into the run's folder");

    let o = experiment(&exp);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = telecube(&[&["evolve", "--no-gif", "--out", exp.to_str().unwrap()][..], &small].concat(), "");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds an experiment (summary.json)"), "{}", stderr(&o));
}
