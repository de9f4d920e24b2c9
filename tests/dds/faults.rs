//! Faults of peers a node must survive (both fixed in the vendored rustdds,
//! patches/README.md):
//!
//! - A pause: a process stopped (SIGSTOP: a debugger, a container freeze, a
//!   laptop suspend) and continued (SIGCONT). epoll_wait fails with EINTR
//!   after a stop even with no signal handler (signal(7)); rustdds ended its
//!   event loop and its discovery loop on that error, and the participant
//!   went deaf for good. The first test shows the fault with ros2-client
//!   alone; the second, the nodes coming back.
//! - A restart: a world killed (SIGKILL) stays matched until its
//!   participant's lease expires (50 s); its readers never acknowledge, so
//!   the swarm's reliable writers filled their send windows and blocked on
//!   every write, and a new world starved until the lease ran out.

use crate::common::{in_netns, scratch, summaries, Proc};
use std::process::Command;
use std::time::{Duration, Instant};

/// Stops this process for `for_how_long`: a helper continues it.
fn stop_self(for_how_long: Duration) {
    let pid = std::process::id().to_string();
    let script = format!("sleep {}; kill -CONT {pid}", for_how_long.as_secs_f64());
    let mut continuer = Command::new("sh").args(["-c", &script]).spawn().unwrap();
    let status = Command::new("kill").args(["-STOP", &pid]).status().unwrap();
    assert!(status.success());
    assert!(continuer.wait().unwrap().success());
}

#[test]
fn a_participant_stopped_and_continued_still_delivers() {
    if !in_netns() {
        return;
    }
    // The test stops its own process: it runs in a process of its own.
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["faults::stopped_participant", "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .env("TELECUBE_STOPPED_PARTICIPANT", "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && text.contains("1 passed"), "{text}");
}

#[test]
#[ignore = "run in its own process by a_participant_stopped_and_continued_still_delivers"]
fn stopped_participant() {
    if std::env::var_os("TELECUBE_STOPPED_PARTICIPANT").is_none() {
        return;
    }
    use ros2_client::{Context, ContextOptions, MessageTypeName, Name, NodeName, NodeOptions};
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    rt.block_on(async {
        let context = || Context::with_options(ContextOptions::new().domain_id(41)).unwrap();
        let (ca, cb) = (context(), context());
        let mut a = ca.new_node(NodeName::new("/repro", "writer").unwrap(), NodeOptions::new()).unwrap();
        let mut b = cb.new_node(NodeName::new("/repro", "reader").unwrap(), NodeOptions::new()).unwrap();
        let ty = MessageTypeName::new("std_msgs", "Float64");
        let qos = telecube_ros::data_qos(10);
        let name = Name::new("/repro", "value").unwrap();
        let ta = a.create_topic(&name, ty.clone(), &qos).unwrap();
        let tb = b.create_topic(&name, ty, &qos).unwrap();
        let writer = a.create_publisher::<telecube_msgs::Float64>(&ta, None).unwrap();
        let reader = b.create_subscription::<telecube_msgs::Float64>(&tb, None).unwrap();
        // Delivered within 5 s (re-sent every 100 ms: the first may precede the match).
        let delivered = |value: f64| {
            let (writer, reader) = (&writer, &reader);
            async move {
                let end = Instant::now() + Duration::from_secs(5);
                while Instant::now() < end {
                    writer.async_publish(telecube_msgs::Float64 { data: value }).await.unwrap();
                    if let Ok(Ok((got, _))) =
                        tokio::time::timeout(Duration::from_millis(100), reader.async_take()).await
                    {
                        if got.data == value {
                            return true;
                        }
                    }
                }
                false
            }
        };
        assert!(delivered(0.0).await, "no delivery before any pause");
        // Each stop lands the idle loops in epoll_wait; three make the fault all but certain.
        for pause in 1..=3 {
            stop_self(Duration::from_millis(700));
            assert!(
                delivered(pause as f64).await,
                "no delivery after pause {pause}: the DDS threads are gone"
            );
        }
    });
}

#[test]
fn the_nodes_come_back_from_a_pause_of_the_swarm_and_of_the_world() {
    if !in_netns() {
        return;
    }
    let domain = 42;
    let swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=(Move 0.5)"]);
    let world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &["-p", "episodes:=1", "-p", "ticks:=250", "-p", "tick_rate:=50.0", "-p", "tick_deadline:=0.2"],
    );
    std::thread::sleep(Duration::from_secs(2));
    // The swarm, stopped: its modules miss deadlines, then answer again.
    swarm.signal("STOP");
    world.expect_line("missed the deadline", Duration::from_secs(5));
    std::thread::sleep(Duration::from_secs(2));
    swarm.signal("CONT");
    let resumed = Instant::now();
    world.expect_line("answers again", Duration::from_secs(10));
    let back = resumed.elapsed();
    // The world, stopped: the swarm waits, and the world goes on when continued.
    world.signal("STOP");
    std::thread::sleep(Duration::from_secs(2));
    world.signal("CONT");
    // Without the fix every tick of the rest waits out its deadline (0.2 s x ~150).
    let (out, status) = world.finish(Duration::from_secs(20));
    assert!(status.success(), "lattice_world: {status}");
    let summary = summaries(&out).pop().unwrap_or_else(|| panic!("no episode summary: {out:#?}"));
    assert_eq!(summary.ticks, 250, "{summary}");
    assert!(back < Duration::from_millis(1500), "lockstep took {back:?} to return");
}

#[test]
fn a_world_killed_and_started_again_is_served_at_once() {
    if !in_netns() {
        return;
    }
    let domain = 43;
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=(Move 0.5)"]);
    let world = |episodes: &str| {
        let episodes = format!("episodes:={episodes}");
        Proc::node(
            env!("CARGO_BIN_EXE_lattice_world"),
            domain,
            &["-p", &episodes, "-p", "ticks:=1500", "-p", "tick_rate:=300.0", "-p", "tick_deadline:=0.2"],
        )
    };
    let first = world("0");
    std::thread::sleep(Duration::from_secs(3));
    first.signal("KILL");
    drop(first);
    // 1,500 ticks: the swarm's writers fill their windows (4,096 samples a
    // topic, 9 modules) well within them. Without the fix the run stalls
    // there until the dead world's lease expires (50 s).
    let started = Instant::now();
    let (out, status) = world("1").finish(Duration::from_secs(30));
    assert!(status.success(), "lattice_world: {status}: {out:#?}");
    let summary = summaries(&out).pop().unwrap_or_else(|| panic!("no episode summary: {out:#?}"));
    assert_eq!((summary.ticks, summary.missed), (1500, 0), "{summary}");
    assert!(started.elapsed() < Duration::from_secs(20), "1,500 ticks at 300/s took {:?}", started.elapsed());
}

#[test]
fn a_second_world_on_a_namespace_refuses_to_run() {
    if !in_netns() {
        return;
    }
    let domain = 45;
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=(Move 0.5)"]);
    // Both name the same trace and recording; the second may even replace
    // them: refused, it must leave the first world's files as they are.
    let dir = scratch("second_world");
    let (trace, mcap) = (dir.join("trace.jsonl"), dir.join("run.mcap"));
    let _ = (std::fs::remove_file(&trace), std::fs::remove_file(&mcap));
    let (trace_arg, record_arg) =
        (format!("trace:={}", trace.display()), format!("record:={}", mcap.display()));
    let args = [
        "-p",
        "episodes:=1",
        "-p",
        "ticks:=300",
        "-p",
        "tick_rate:=60.0",
        "-p",
        &trace_arg,
        "-p",
        &record_arg,
    ];
    let first = Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &args);
    std::thread::sleep(Duration::from_secs(2));
    let second_args = [&args[..], &["-p", "overwrite:=true"]].concat();
    let (out, status) =
        Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &second_args).finish(Duration::from_secs(10));
    assert_eq!(status.code(), Some(1), "{out:#?}");
    assert!(
        out.iter().any(|l| l.contains("another lattice_world already publishes /telecube/world/bodies")),
        "{out:#?}"
    );
    // The first world's episode went on in lockstep, untouched.
    let (out, status) = first.finish(Duration::from_secs(30));
    assert!(status.success());
    let summary = summaries(&out).pop().unwrap_or_else(|| panic!("{out:#?}"));
    assert_eq!((summary.ticks, summary.missed, summary.mismatches), (300, 0, 0), "{summary}");
    // Its trace holds every state of its episode, its recording what it says.
    let text = std::fs::read(&trace).unwrap();
    assert!(!text.contains(&0), "NUL bytes in the trace");
    assert_eq!(String::from_utf8(text).unwrap().lines().count(), 301);
    let said = out.iter().find_map(|l| l.strip_prefix("recorded ")).unwrap_or_else(|| panic!("{out:#?}"));
    let said: u64 = said.split(' ').next().unwrap().parse().unwrap();
    let held = telecube_msgs::recording::message_count(&std::fs::read(&mcap).unwrap()).unwrap();
    assert_eq!(held, said);
    // Nothing else is left in the folder (no temporary files).
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 2, "{left:?}");
}

/// What the world writes (`record`, `trace`) is refused when it exists
/// (unless `overwrite`), is a FIFO or device, or lies outside `file_roots`:
/// at once, by name, before anything runs, and the file is left as it was.
#[test]
fn the_world_writes_only_new_regular_files_inside_its_roots() {
    if !in_netns() {
        return;
    }
    let domain = 46;
    let dir = scratch("world_outputs");
    let existing = dir.join("existing.txt");
    std::fs::write(&existing, "keep me").unwrap();
    let fifo = dir.join("fifo.mcap");
    let _ = std::fs::remove_file(&fifo);
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let refused = |param: &str, value: &str, wanted: &str| {
        let arg = format!("{param}:={value}");
        let started = Instant::now();
        let (out, status) =
            Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &["-p", &arg, "-p", "episodes:=1"])
                .finish(Duration::from_secs(20));
        assert_eq!(status.code(), Some(1), "{arg}: {out:#?}");
        assert!(out.iter().any(|l| l.contains(wanted)), "{arg}: wanted {wanted:?} in {out:#?}");
        assert!(started.elapsed() < Duration::from_secs(10), "{arg}: took {:?}", started.elapsed());
    };
    let existing = existing.display().to_string();
    refused("record", &existing, "exists; set overwrite:=true to replace it");
    refused("trace", &existing, "exists; set overwrite:=true to replace it");
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "keep me");
    refused("record", &fifo.display().to_string(), "is a FIFO, not a regular file");
    let link = dir.join("null.jsonl");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    refused("trace", &link.display().to_string(), "is a symbolic link, not a regular file");
    refused("trace", "/dev/null", "is outside file_roots");
    refused("record", "/var/tmp/x.mcap", "is outside file_roots");
    refused("record", "../../x.mcap", "is outside file_roots");
    // Told to replace, it does, once the run is done.
    let (out, status) = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &[
            "-p",
            &format!("trace:={existing}"),
            "-p",
            "overwrite:=true",
            "-p",
            "episodes:=1",
            "-p",
            "ticks:=5",
            "-p",
            "wait_for_swarm:=0.5",
            "-p",
            "tick_deadline:=0.1",
        ],
    )
    .finish(Duration::from_secs(30));
    assert!(status.success(), "{out:#?}");
    assert_eq!(std::fs::read_to_string(&existing).unwrap().lines().count(), 6);
}
