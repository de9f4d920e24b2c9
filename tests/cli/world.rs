//! `run` and `render` on the shipped tasks and reference programs.

use super::{root, stderr, stdout, telecube};

fn mean_cost(task: &str, program: &str) -> f64 {
    let o = telecube(&["run", "--task", task, "--program", program, "--trials", "8", "--json"], "");
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    v["mean"].as_f64().unwrap()
}

#[test]
fn reference_programs_beat_doing_nothing() {
    for (task, program) in [
        ("params/tasks/tunnel.yaml", "params/programs/tunnel-gradient.sexp"),
        ("params/tasks/filter.yaml", "params/programs/filter-shouldpass.sexp"),
        ("params/tasks/sort.yaml", "params/programs/sort-push.sexp"),
    ] {
        let ours = mean_cost(task, program);
        let idle = mean_cost(task, "params/programs/nothing.sexp");
        assert!(ours < 0.8 * idle, "{program}: {ours} vs {idle}");
    }
}

#[test]
fn run_prints_each_trial_and_the_mean() {
    let o = telecube(
        &[
            "run",
            "--task",
            "params/tasks/tunnel.yaml",
            "--program",
            "params/programs/nothing.sexp",
            "--trials",
            "3",
        ],
        "",
    );
    let out = stdout(&o);
    assert_eq!(out.lines().filter(|l| l.starts_with("trial ")).count(), 3, "{out}");
    assert!(out.contains("mean cost"), "{out}");
    // Trials past the goal limit are refused, not run for days.
    let args = ["run", "--task", "params/tasks/tunnel.yaml", "--program", "params/programs/nothing.sexp"];
    let o = telecube(&[&args[..], &["--trials", "4294967295"]].concat(), "");
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--trials must be 1 to 10000"), "{}", stderr(&o));
}

#[test]
fn a_trace_renders_to_png_gif_and_frames() {
    let dir = tempdir("render");
    let trace = dir.join("t.jsonl");
    let o = telecube(
        &[
            "run",
            "--task",
            "params/tasks/filter.yaml",
            "--program",
            "params/programs/filter-shouldpass.sexp",
            "--trials",
            "1",
            "--ticks",
            "12",
            "--trace",
            trace.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lines = std::fs::read_to_string(&trace).unwrap().lines().count();
    assert_eq!(lines, 13, "tick 0 and 12 ticks");
    let png = dir.join("t.png");
    let gif = dir.join("t.gif");
    let frames = dir.join("frames");
    for args in [
        vec!["render", trace.to_str().unwrap(), "--out", png.to_str().unwrap()],
        vec![
            "render",
            trace.to_str().unwrap(),
            "--out",
            gif.to_str().unwrap(),
            "--frames",
            frames.to_str().unwrap(),
        ],
    ] {
        let o = telecube(&args, "");
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    assert_eq!(&std::fs::read(&gif).unwrap()[..3], b"GIF");
    assert_eq!(std::fs::read_dir(&frames).unwrap().count(), 13);
}

#[test]
fn a_recording_holds_the_trace_and_renders_as_it() {
    let dir = tempdir("mcap");
    let (trace, mcap) = (dir.join("t.jsonl"), dir.join("t.mcap"));
    let o = telecube(
        &[
            "run",
            "--task",
            "params/tasks/tunnel.yaml",
            "--program",
            "params/programs/tunnel-gradient.sexp",
            "--trials",
            "2",
            "--ticks",
            "10",
            "--trace",
            trace.to_str().unwrap(),
            "--mcap",
            mcap.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Per trial: its start and 10 ticks of markers, state, cost and the cost's one term
    // (world/cost/module_distance_to_object); /clock at 0 and after each tick.
    assert!(stderr(&o).contains(&format!("recorded {} messages", 2 * 11 * 4 + 1 + 20)), "{}", stderr(&o));
    let bytes = std::fs::read(&mcap).unwrap();
    let states = telecube_msgs::recording::world_states(&bytes).unwrap();
    let traced: Vec<telecube_world::TraceLine> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(|l| telecube_world::TraceLine::parse(l).unwrap())
        .collect();
    assert_eq!(states.len(), traced.len());
    for ((topic, state), line) in states.iter().zip(&traced) {
        assert_eq!(topic, "/telecube/world/state");
        // A WorldState carries the cost; its terms have their own topics (world/cost/<term>).
        let without_terms = telecube_world::Snapshot { terms: Vec::new(), ..line.state.clone() };
        assert_eq!(telecube_msgs::protocol::snapshot_from_world_state(state), without_terms);
        assert_eq!(line.state.terms.len(), 1);
    }
    let channel = b"/telecube/world/cost/module_distance_to_object";
    assert!(bytes.windows(channel.len()).any(|w| w == channel), "the term's channel is recorded");
    // Episode 1 of the recording is trial 1 of the trace: the same picture.
    let mut pictures = Vec::new();
    for input in [&trace, &mcap] {
        let png = dir.join(format!("{}.png", input.extension().unwrap().to_str().unwrap()));
        let o = telecube(
            &[
                "render",
                input.to_str().unwrap(),
                "--trial",
                "1",
                "--tick",
                "7",
                "--out",
                png.to_str().unwrap(),
            ],
            "",
        );
        assert!(o.status.success(), "{}", stderr(&o));
        pictures.push(std::fs::read(&png).unwrap());
    }
    assert_eq!(pictures[0], pictures[1], "trace and recording draw the same");
    let o = telecube(&["render", mcap.to_str().unwrap(), "--trial", "2", "--out", "x.png"], "");
    assert!(stderr(&o).contains("no world state of episode 2 (2 episodes)"), "{}", stderr(&o));
}

#[test]
fn bad_task_files_are_refused_with_their_name() {
    let dir = tempdir("badtask");
    let bad = dir.join("bad.yaml");
    std::fs::write(
        &bad,
        "name: x\nticks: 5\ntrials: 1\nscene: {size: [4, 4, 1], bodies: [{block: {at: [0, 0, 0], size: [5, 1, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n",
    )
    .unwrap();
    let o =
        telecube(&["run", "--task", bad.to_str().unwrap(), "--program", "params/programs/nothing.sexp"], "");
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("bad.yaml")
            && stderr(&o).contains("body 0: cell [4, 0, 0] is outside the world [4, 4, 1]"),
        "{}",
        stderr(&o)
    );
    // A gradient that grows as it spreads is not physics.
    std::fs::write(
        &bad,
        "name: x\nticks: 5\ntrials: 1\nphysics: {registers: 4, message_types: 2, sensor_range: 2, gradient_decay: -1}\nscene: {size: [4, 4, 1], bodies: [{block: {at: [0, 0, 0], size: [1, 1, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n",
    )
    .unwrap();
    let o =
        telecube(&["run", "--task", bad.to_str().unwrap(), "--program", "params/programs/nothing.sexp"], "");
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("bad.yaml") && stderr(&o).contains("gradient_decay of at least 0"),
        "{}",
        stderr(&o)
    );
}

/// A fresh directory under the target dir for one test.
pub fn tempdir(name: &str) -> std::path::PathBuf {
    let d = root().join("target").join("test-tmp").join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn inputs_past_the_limits_are_refused_without_reading_them_whole() {
    let dir = tempdir("limits");
    let big = dir.join("big.sexp");
    std::fs::write(&big, vec![b' '; (1 << 20) + 1]).unwrap();
    let nothing = "params/programs/nothing.sexp";
    for (args, wanted) in [
        (
            vec!["run", "--task", "/dev/zero", "--program", nothing],
            "/dev/zero is larger than the limit of 1048576 bytes",
        ),
        (
            vec!["run", "--task", "params/tasks/tunnel.yaml", "--program", big.to_str().unwrap()],
            "is larger than the limit",
        ),
        (vec!["check", "/dev/zero"], "larger than the limit"),
        (vec!["evolve", "--threads", "100000", "--generations", "1"], "100000 is not in 1..=1024"),
        (vec!["evolve", "--threads", "0", "--generations", "1"], "0 is not in 1..=1024"),
    ] {
        let o = telecube(&args, "");
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr(&o).contains(wanted), "{args:?}: {}", stderr(&o));
    }
    // A task too big to lay out is refused from its sizes (it once took 23 GB).
    let huge = dir.join("huge.yaml");
    std::fs::write(
        &huge,
        "name: huge\nticks: 5\ntrials: 1\nscene: {size: [65536, 1024, 1], bodies: [{block: {at: [0, 0, 0], size: [65536, 1024, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n",
    )
    .unwrap();
    let o = telecube(&["run", "--task", huge.to_str().unwrap(), "--program", nothing], "");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("larger than the limit of 16777216"), "{}", stderr(&o));
}
