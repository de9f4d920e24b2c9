//! The swarm split over two hosts: two network namespaces joined by a veth
//! pair with their own addresses and multicast routes, as two machines on one
//! LAN would be. Host A runs the world and modules 0-4, host B modules 5-8; the trace must still be
//! the simulation's, line for line. Needs the rights to make namespaces and
//! links (root, or a user namespace): without them the test says so and skips,
//! unless TELECUBE_REQUIRE_INTEROP=1.

use crate::common::{in_netns, root, scratch, summaries, KillOnDrop, Proc};
use crate::swarm::simulated_trace;
use std::process::{Command, Stdio};
use std::time::Duration;

/// A host: a process holding a fresh network namespace (killed, and the
/// namespace and its veth end with it, when dropped).
pub struct Host(KillOnDrop);

impl Host {
    fn new() -> Result<Host, String> {
        let child = Command::new("unshare")
            .args(["--net", "sleep", "600"])
            .spawn()
            .map_err(|e| format!("unshare: {e}"))?;
        let host = Host(KillOnDrop(child));
        // unshare needs a moment to move into its namespace.
        for _ in 0..50 {
            if std::fs::read_link(host.netns()).ok() != std::fs::read_link("/proc/self/ns/net").ok() {
                return Ok(host);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Err("unshare did not make a namespace".into())
    }

    pub fn netns(&self) -> String {
        format!("/proc/{}/ns/net", self.0 .0.id())
    }

    /// `nsenter --net=... PROGRAM`: a command run on this host.
    pub fn command(&self, program: &str) -> Command {
        let mut c = Command::new("nsenter");
        c.arg(format!("--net={}", self.netns())).arg(program);
        c
    }

    /// Brings up loopback and `dev` with `address`, multicast routed to `dev`.
    fn configure(&self, dev: &str, address: &str) -> Result<(), String> {
        let script = format!(
            "ip link set lo up && ip addr add {address}/24 dev {dev} && ip link set {dev} up multicast on && \
             ip route add 224.0.0.0/4 dev {dev}"
        );
        let ok = self.command("sh").args(["-c", &script]).status().is_ok_and(|s| s.success());
        ok.then_some(()).ok_or_else(|| format!("cannot configure {dev} on a host"))
    }
}

fn run(cmd: &str, args: &[&str]) -> bool {
    Command::new(cmd)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Two hosts joined by a veth pair, like two machines on one LAN; the test's
/// own namespace is left as it was (other tests run in it meanwhile).
pub fn two_hosts() -> Result<(Host, Host), String> {
    let (a, b) = (Host::new()?, Host::new()?);
    let (pa, pb) = (a.0 .0.id().to_string(), b.0 .0.id().to_string());
    for args in [vec![
        "link",
        "add",
        "tc-veth-a",
        "netns",
        &pa,
        "type",
        "veth",
        "peer",
        "name",
        "tc-veth-b",
        "netns",
        &pb,
    ]] {
        if !run("ip", &args) {
            return Err(format!("cannot run ip {}", args.join(" ")));
        }
    }
    a.configure("tc-veth-a", "10.77.0.1")?;
    b.configure("tc-veth-b", "10.77.0.2")?;
    Ok((a, b))
}

/// Two hosts, or why not said (then the test skips, unless interop is required).
pub fn two_hosts_or_skip() -> Option<(Host, Host)> {
    match two_hosts() {
        Ok(h) => Some(h),
        Err(why) => {
            let required = std::env::var("TELECUBE_REQUIRE_INTEROP").is_ok_and(|v| v == "1");
            assert!(!required, "cannot make two hosts: {why}");
            eprintln!("skipped: cannot make two hosts: {why}");
            None
        }
    }
}

#[test]
fn lockstep_with_the_swarm_on_two_hosts() {
    if !in_netns() {
        return;
    }
    let Some((host_a, host_b)) = two_hosts_or_skip() else { return };
    let domain = 18;
    let (task, program, set) = (
        "params/tasks/tunnel.yaml",
        "params/programs/tunnel-gradient.sexp",
        "params/primitives/tunnel-gradient.yaml",
    );
    let swarm_args = |name: &str| {
        vec![
            "-r".to_string(),
            format!("__node:={name}"),
            "-p".into(),
            format!("program_file:={program}"),
            "-p".into(),
            format!("primitives:={set}"),
            "-p".into(),
            "wait_timeout:=30.0".into(),
        ]
    };
    let spawn = |host: &Host, exe: &str, args: &[String]| {
        let child = host
            .command(exe)
            .args(args)
            .current_dir(root())
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdout(Stdio::piped())
            .spawn()
            .expect("nsenter starts");
        Proc::from_child(child)
    };
    let swarm = env!("CARGO_BIN_EXE_module_swarm");
    let with = |modules: &str, name: &str| {
        let mut args = vec!["--modules".to_string(), modules.to_string(), "--ros-args".into()];
        args.extend(swarm_args(name));
        args
    };
    let _b = spawn(&host_b, swarm, &with("5-8", "swarm_b"));
    let _a = spawn(&host_a, swarm, &with("0-4", "swarm_a"));
    let trace = scratch("hosts").join("trace.jsonl");
    // The world refuses to replace an existing trace (unless overwrite:=true).
    let _ = std::fs::remove_file(&trace);
    let world_args: Vec<String> = ["seed:=5", "episodes:=1", "tick_deadline:=60.0"]
        .iter()
        .map(|p| p.to_string())
        .chain([format!("trace:={}", trace.display())])
        .flat_map(|p| ["-p".to_string(), p])
        .collect();
    let mut args = vec!["--ros-args".to_string()];
    args.extend(world_args);
    let world = spawn(&host_a, env!("CARGO_BIN_EXE_lattice_world"), &args);
    let (out, status) = world.finish(Duration::from_secs(120));
    assert!(status.success(), "lattice_world: {status}: {out:?}");
    assert!(summaries(&out).iter().any(|s| (s.missed, s.mismatches) == (0, 0)), "{out:?}");
    let got: Vec<String> = std::fs::read_to_string(&trace).unwrap().lines().map(String::from).collect();
    assert_eq!(got, simulated_trace(task, program, set, 5, 1));
}
