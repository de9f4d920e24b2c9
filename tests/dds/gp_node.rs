//! gp_node over real DDS, with real ROS 2 Jazzy rclpy as the peer: a subscriber
//! present from the start gets statistics and the final winner; one that joins
//! after the run still gets the winner (transient-local); SIGTERM ends the node
//! cleanly.

use crate::common::{rclpy, read_json, root, scratch, KillOnDrop};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn gp_node(extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_gp_node"))
        .current_dir(root())
        .args([
            "--ros-args",
            "--params-file",
            "params/nodes/gp_node.yaml",
            "-r",
            "__ns:=/lab",
            "-p",
            "population:=40",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("gp_node starts")
}

fn listener(python: &str, out: &PathBuf, timeout_s: u32) -> Child {
    Command::new(python)
        .current_dir(root())
        .arg("tests/interop/rclpy_gp_listener.py")
        .arg("/lab")
        .arg(timeout_s.to_string())
        // Keep-last 10: two winners back to back (the last generation's and
        // the final one) both stay until read.
        .args(["10", "0"])
        .arg(out)
        .stdout(Stdio::null())
        .spawn()
        .expect("the rclpy listener starts")
}

fn final_winner(got: &serde_json::Value) -> serde_json::Value {
    got["winners"]
        .as_array()
        .unwrap()
        .iter()
        .rev()
        .find(|w| !w["validation_cost"].is_null())
        .cloned()
        .unwrap_or_default()
}

#[test]
fn rclpy_receives_statistics_and_winners_early_and_late() {
    let Some(python) = rclpy() else { return };
    let dir = scratch("gp_node");
    let (early, late) = (dir.join("early.json"), dir.join("late.json"));

    // 1. A listener from the start; a run long enough for discovery to settle.
    let mut l = KillOnDrop(listener(&python, &early, 60));
    std::thread::sleep(Duration::from_secs(2));
    let mut node =
        KillOnDrop(gp_node(&["-p", "generations:=30", "-p", "seed:=4", "-p", "wait_for_subscribers:=20.0"]));
    let mut lines = BufReader::new(node.0.stdout.take().unwrap()).lines();
    let finished = lines
        .by_ref()
        .map_while(Result::ok)
        .find(|l| l.starts_with("finished: winner "))
        .expect("the run ends");
    assert!(l.0.wait().unwrap().success());
    let got = read_json(&early);
    let winner = final_winner(&got);
    assert!(finished.contains(winner["program"].as_str().unwrap()), "{finished} vs {winner}");
    assert_eq!(winner["generation"], 29);
    assert_eq!(winner["primitive_set"], "tunnel-gradient");
    assert_eq!(winner["seed"], 4);
    let stats = got["stats"].as_array().unwrap();
    assert!(!stats.is_empty(), "no statistics arrived");
    assert!(stats.windows(2).all(|w| w[0].as_u64() < w[1].as_u64()), "statistics out of order: {stats:?}");
    assert!(got["nodes"].as_array().unwrap().iter().any(|n| n == "/lab/gp_node"), "{:?}", got["nodes"]);
    // A follower gets every winner, in order: each generation whose best beat
    // every earlier one (from the statistics, at full precision), then the final.
    let mut record = f64::INFINITY;
    let mut expected = Vec::new();
    for c in got["costs"].as_array().unwrap() {
        let best = c[1].as_f64().unwrap_or(f64::NAN);
        if best < record {
            record = best;
            expected.push(c[0].as_u64().unwrap());
        }
    }
    expected.push(29);
    let followed: Vec<u64> =
        got["winners"].as_array().unwrap().iter().map(|w| w["generation"].as_u64().unwrap()).collect();
    assert_eq!(stats.len(), 30, "every generation's statistics arrived");
    assert_eq!(followed, expected, "a follower gets every winner in order");
    assert_eq!(got["winner_publishers"], 1, "one winner publisher on the graph");

    // 2. The node lingers; a listener that joins now still gets the winner.
    let mut l = KillOnDrop(listener(&python, &late, 30));
    assert!(l.0.wait().unwrap().success());
    assert_eq!(final_winner(&read_json(&late))["program"], winner["program"]);

    // 3. SIGTERM ends it cleanly.
    let started = Instant::now();
    Command::new("kill").arg("-TERM").arg(node.0.id().to_string()).status().unwrap();
    let status = node.0.wait().unwrap();
    assert!(status.success(), "gp_node exited with {status}");
    assert!(started.elapsed() < Duration::from_secs(10));
}

#[test]
fn bad_parameters_are_refused_with_a_reason() {
    let out = Command::new(env!("CARGO_BIN_EXE_gp_node"))
        .current_dir(root())
        .args(["--ros-args", "-p", "task:=no/such/task.yaml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read no/such/task.yaml"));
    let out = Command::new(env!("CARGO_BIN_EXE_gp_node")).args(["--ros-args", "-p"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn waiting_for_a_subscriber_logs_no_library_error() {
    if !crate::common::in_netns() {
        return;
    }
    // Nobody subscribes: gp_node polls the subscription count for 1.5 s, then breeds.
    let args = "-p generations:=1 -p population:=4 -p linger:=false -p wait_for_subscribers:=1.5";
    let args: Vec<&str> = args.split(' ').collect();
    let node = crate::common::Proc::node(env!("CARGO_BIN_EXE_gp_node"), 31, &args);
    let (out, status) = node.finish(Duration::from_secs(60));
    assert!(status.success(), "{status}: {out:?}");
    assert!(out.iter().any(|l| l.starts_with("finished: winner")), "{out:?}");
    let errors: Vec<&String> = out.iter().filter(|l| l.contains("[ERROR")).collect();
    assert!(errors.is_empty(), "{} library error lines, the first: {:?}", errors.len(), errors.first());
}

/// A late rclpy listener on `domain` with keep-last `depth`, spinning `settle` s after the winner.
fn late_listener(python: &str, domain: u16, out: &PathBuf, depth: u32, settle: f64) -> serde_json::Value {
    let status = Command::new(python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .arg("tests/interop/rclpy_gp_listener.py")
        .args(["/lab", "30", &depth.to_string(), &settle.to_string()])
        .arg(out)
        .stdout(Stdio::null())
        .status()
        .expect("the rclpy listener runs");
    assert!(status.success());
    read_json(out)
}

#[test]
fn a_late_subscriber_gets_the_latest_winner_and_nothing_older() {
    let Some(python) = rclpy() else { return };
    let domain = 32;
    let dir = scratch("gp_node_late");
    // A run nobody listens to, publishing a new winner whenever a generation beats all before it.
    let mut node = KillOnDrop(
        Command::new(env!("CARGO_BIN_EXE_gp_node"))
            .current_dir(root())
            .env("ROS_DOMAIN_ID", domain.to_string())
            .args(["--ros-args", "--params-file", "params/nodes/gp_node.yaml", "-r", "__ns:=/lab"])
            .args(["-p", "population:=30", "-p", "generations:=12", "-p", "seed:=2"])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("gp_node starts"),
    );
    let lines: Vec<String> = BufReader::new(node.0.stdout.take().unwrap())
        .lines()
        .map_while(Result::ok)
        .take_while(|l| !l.starts_with("finished: winner "))
        .collect();
    // How many winners went out: every generation whose best beats every earlier one.
    let bests: Vec<f64> = lines
        .iter()
        .filter_map(|l| {
            l.strip_prefix("generation ")?.split(" best ").nth(1)?.split(' ').next()?.parse().ok()
        })
        .collect();
    let records = bests.iter().enumerate().filter(|(i, b)| bests[..*i].iter().all(|e| *b < e)).count();
    assert!(records >= 2, "the run published {records} winners before the final one: the test proves little");
    for depth in [1, 10] {
        let got = late_listener(&python, domain, &dir.join(format!("late-{depth}.json")), depth, 3.0);
        let winners = got["winners"].as_array().unwrap();
        assert_eq!(winners.len(), 1, "keep-last {depth}: {winners:?}");
        assert!(winners[0]["validation_cost"].is_number(), "not the final winner: {winners:?}");
        assert_eq!(winners[0]["generation"], 11);
    }
}

/// A reliable, transient-local, keep-last 1 writer as gp_node's winners use
/// it: a reader matched all along gets every sample in order; one that joins
/// late gets the latest and nothing older, though a reader that lags behind
/// has not acknowledged the older ones (rustdds patch 0005: before it, an
/// unacknowledged writer kept every sample and handed them all to a late reader).
#[test]
fn a_keep_last_1_writer_hands_a_follower_everything_and_a_late_reader_the_latest() {
    if !crate::common::in_netns() {
        return;
    }
    use ros2_client::{Context, ContextOptions, MessageTypeName, Name, NodeName, NodeOptions};
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    rt.block_on(async {
        let context = || Context::with_options(ContextOptions::new().domain_id(33)).unwrap();
        let (ca, cb, cc) = (context(), context(), context());
        let mut a = ca.new_node(NodeName::new("/repro", "writer").unwrap(), NodeOptions::new()).unwrap();
        let mut b = cb.new_node(NodeName::new("/repro", "follower").unwrap(), NodeOptions::new()).unwrap();
        let mut c = cc.new_node(NodeName::new("/repro", "late").unwrap(), NodeOptions::new()).unwrap();
        let ty = MessageTypeName::new("telecube_msgs", "Winner");
        let qos = telecube_ros::latched_qos();
        let name = Name::new("/repro", "winner").unwrap();
        let ta = a.create_topic(&name, ty.clone(), &qos).unwrap();
        let writer = a.create_publisher::<telecube_msgs::Winner>(&ta, None).unwrap();
        // Written with no reader: nobody acknowledges them.
        for generation in 0..3 {
            writer.async_publish(telecube_msgs::Winner { generation, ..Default::default() }).await.unwrap();
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
        // Readers with a deep history, to see everything they are handed.
        let deep = qos.history(ros2_client::qos::History::KeepLast { depth: 10 });
        let tb = b.create_topic(&name, ty.clone(), &deep).unwrap();
        let follower = b.create_subscription::<telecube_msgs::Winner>(&tb, Some(deep.clone())).unwrap();
        assert_eq!(take(&follower, 1).await, vec![2], "a reader that joins late gets the latest only");
        for generation in 3..6 {
            writer.async_publish(telecube_msgs::Winner { generation, ..Default::default() }).await.unwrap();
        }
        assert_eq!(take(&follower, 3).await, vec![3, 4, 5], "a follower gets every sample in order");
        let tc = c.create_topic(&name, ty, &deep).unwrap();
        let late = c.create_subscription::<telecube_msgs::Winner>(&tc, Some(deep)).unwrap();
        assert_eq!(take(&late, 1).await, vec![5], "so does a second late one");
    });
}

/// What `reader` is handed: one more than `wanted` within 4 s, or what came
/// (anything beyond `wanted` is wrong too).
async fn take(reader: &ros2_client::Subscription<telecube_msgs::Winner>, wanted: usize) -> Vec<u32> {
    let mut got = Vec::new();
    let end = Instant::now() + Duration::from_secs(4);
    while Instant::now() < end && got.len() <= wanted {
        if let Ok(Ok((w, _))) = tokio::time::timeout(Duration::from_millis(200), reader.async_take()).await {
            got.push(w.generation);
        }
    }
    got
}
