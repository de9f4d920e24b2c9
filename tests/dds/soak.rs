//! Soak: 100 modules in two swarm processes under a world at 20 ticks/s for
//! `TELECUBE_SOAK_SECONDS` (default 100; longer by hand), while real rclpy
//! swaps the program every 3 s and, late in the run, floods the world with
//! 20,000 malformed decisions; the test pauses one swarm process, then the
//! world (SIGSTOP, 3 s each), and kills and restarts the world. Every episode
//! clear of those fault windows is in lockstep (no missed decision, no
//! gradient mismatch), every swap is accepted, and the resident memory of
//! each process stays flat. The figures go to `target/tmp/soak/figures.json`
//! (docs/PERFORMANCE.md quotes them).

use crate::common::{rclpy, root, scratch, summaries, KillOnDrop, Proc};
use std::process::Command;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

const WORLD: &str = env!("CARGO_BIN_EXE_lattice_world");
const SWARM: &str = env!("CARGO_BIN_EXE_module_swarm");

/// Resident memory of `pid` in KiB (0 once it is gone).
fn rss_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmRSS:")).map(str::to_string))
        .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

fn unix_now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_secs_f64()
}

/// Memory after warm-up: at most 30% and 24 MiB over its first sample.
fn flat(name: &str, samples: &[u64]) -> (u64, u64) {
    let samples: Vec<u64> = samples.iter().copied().filter(|&k| k > 0).collect();
    assert!(samples.len() >= 5, "{name}: too few memory samples {samples:?}");
    let (first, max) = (samples[0], *samples.iter().max().unwrap());
    assert!(
        max <= first + first * 3 / 10 + 24 * 1024,
        "{name}: memory grew from {first} KiB to {max} KiB: {samples:?}"
    );
    (first, max)
}

#[test]
fn a_hundred_modules_through_swaps_pauses_a_restart_and_a_flood() {
    let Some(python) = rclpy() else { return };
    let seconds: f64 =
        std::env::var("TELECUBE_SOAK_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(100.0);
    let domain = 151;
    let dir = scratch("soak");
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("soak.yaml");
    std::fs::write(
        &task,
        "name: soak\nticks: 200\ntrials: 4\nscene: {size: [30, 12, 2], bodies: [{block: {at: [0, 0, 0], size: [10, 10, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n",
    )
    .unwrap();
    let task_arg = format!("task:={}", task.display());
    let swarm = |name: &str, modules: &str| {
        let (node, modules) = (format!("__node:={name}"), format!("modules:={modules}"));
        Proc::node(
            SWARM,
            domain,
            &["-r", &node, "-p", &task_arg, "-p", &modules, "-p", "program:=(Move 0.5)"],
        )
    };
    let world = || {
        Proc::node(
            WORLD,
            domain,
            &["-p", &task_arg, "-p", "episodes:=0", "-p", "tick_rate:=20.0", "-p", "tick_deadline:=0.5"],
        )
    };
    let (swarm_a, swarm_b) = (swarm("swarm_a", "0-49"), swarm("swarm_b", "50-99"));
    let mut current_world = world();
    let operator_out = dir.join("operator.json");
    let operator = Command::new(&python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .arg("tests/interop/rclpy_soak.py")
        .args(["/telecube", "swarm_a,swarm_b", &seconds.to_string(), &(0.8 * seconds).to_string()])
        .arg(&operator_out)
        .spawn()
        .unwrap();
    let mut operator = KillOnDrop(operator);

    let started = Instant::now();
    let unix_start = unix_now();
    let at = |f: f64| Duration::from_secs_f64(f * seconds);
    // (start, end) of each fault, in seconds since the start.
    let mut windows: Vec<(f64, f64)> = Vec::new();
    let mut world_lines: Vec<(f64, String)> = Vec::new();
    let (mut mem_a, mut mem_b, mut mem_world) = (Vec::new(), Vec::new(), Vec::new());
    let mut next_sample = started + Duration::from_secs(10);
    let mut done = [false; 3];
    while started.elapsed() < at(1.0) {
        std::thread::sleep(Duration::from_millis(200));
        let now = started.elapsed().as_secs_f64();
        while let Ok(l) = current_world.lines.try_recv() {
            world_lines.push((now, l));
        }
        if Instant::now() >= next_sample {
            next_sample += Duration::from_secs(2);
            mem_a.push(rss_kib(swarm_a.child.id()));
            mem_b.push(rss_kib(swarm_b.child.id()));
            mem_world.push(rss_kib(current_world.child.id()));
        }
        if !done[0] && started.elapsed() >= at(0.25) {
            done[0] = true;
            swarm_a.signal("STOP");
            std::thread::sleep(Duration::from_secs(3));
            swarm_a.signal("CONT");
            windows.push((now, started.elapsed().as_secs_f64()));
        }
        if !done[1] && started.elapsed() >= at(0.45) {
            done[1] = true;
            current_world.signal("STOP");
            std::thread::sleep(Duration::from_secs(3));
            current_world.signal("CONT");
            windows.push((now, started.elapsed().as_secs_f64()));
        }
        if !done[2] && started.elapsed() >= at(0.6) {
            done[2] = true;
            current_world.signal("KILL");
            while let Ok(l) = current_world.lines.recv_timeout(Duration::from_millis(200)) {
                world_lines.push((now, l));
            }
            current_world = world();
            windows.push((now, started.elapsed().as_secs_f64()));
            mem_world.clear(); // a new process: a new baseline
            next_sample = Instant::now() + Duration::from_secs(10);
        }
    }
    assert!(operator.0.wait().unwrap().success(), "the rclpy operator failed");
    let op: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&operator_out).unwrap()).unwrap();
    let flood = &op["flood"];
    assert_eq!(flood["sent"], 20_000, "{op}");
    windows
        .push((flood["began"].as_f64().unwrap() - unix_start, flood["ended"].as_f64().unwrap() - unix_start));
    current_world.signal("INT");
    let (rest, _) = current_world.finish(Duration::from_secs(20));
    let end = started.elapsed().as_secs_f64();
    world_lines.extend(rest.into_iter().map(|l| (end, l)));

    // Episodes clear of every fault window (a tick's deadline and a second of
    // slack either side) are exact.
    let episode_seconds = 200.0 / 20.0;
    let mut clean = Vec::new();
    let mut in_faults = Vec::new();
    for (t, line) in &world_lines {
        let Some(s) = summaries(std::slice::from_ref(line)).pop() else { continue };
        let (from, to) = (t - episode_seconds - 1.0, *t);
        if windows.iter().any(|&(a, b)| from < b + 1.5 && a - 1.0 < to) {
            in_faults.push(s);
        } else {
            clean.push(s);
        }
    }
    assert!(clean.len() >= 2, "only {} clean episodes: {world_lines:#?}", clean.len());
    for s in &clean {
        assert_eq!((s.ticks, s.missed, s.mismatches), (200, 0, 0), "an episode clear of faults: {s}");
    }
    let swaps = op["swaps"].as_array().unwrap();
    assert!(swaps.len() as f64 >= 2.0 * (seconds / 3.0 - 3.0), "{} swaps", swaps.len());
    let refused: Vec<&serde_json::Value> = swaps.iter().filter(|s| s["accepted"] != true).collect();
    assert!(refused.is_empty(), "swaps refused: {refused:?}");
    let (a, b, w) = (flat("swarm_a", &mem_a), flat("swarm_b", &mem_b), flat("lattice_world", &mem_world));
    let rates: Vec<f64> = clean.iter().map(|s| s.ticks_per_second).collect();
    let figures = serde_json::json!({
        "seconds": seconds,
        "episodes_clean": clean.len(),
        "episodes_in_fault_windows": in_faults.len(),
        "missed_in_fault_windows": in_faults.iter().map(|s| s.missed).sum::<u64>(),
        "swaps": swaps.len(),
        "ticks_per_second_clean": rates,
        "rss_kib": { "swarm_a": [a.0, a.1], "swarm_b": [b.0, b.1], "lattice_world_after_restart": [w.0, w.1] },
        "fault_windows_s": windows,
        "rss_series_kib_every_2_s": { "swarm_a": mem_a, "lattice_world_after_restart": mem_world },
    });
    std::fs::write(dir.join("figures.json"), serde_json::to_string_pretty(&figures).unwrap()).unwrap();
    eprintln!("soak figures: {figures}");
}
