//! Shared by the DDS tests: where things are, whether DDS may run, processes
//! that die with the test.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;
pub use telecube_nodes::world::EpisodeSummary;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap()
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// True inside the test namespace; otherwise the test skips (or fails, when
/// TELECUBE_REQUIRE_INTEROP=1 says it must run).
pub fn in_netns() -> bool {
    let ok = std::env::var("TELECUBE_IN_NETNS").is_ok_and(|v| v == "1");
    if !ok {
        let required = std::env::var("TELECUBE_REQUIRE_INTEROP").is_ok_and(|v| v == "1");
        assert!(!required, "DDS tests need TELECUBE_IN_NETNS=1 (run ./.ci/test)");
        eprintln!("skipped: DDS tests run only inside ./.ci/test's private network namespace");
    }
    ok
}

/// The rclpy Python, when this is a namespaced interop run.
pub fn rclpy() -> Option<String> {
    if !in_netns() {
        return None;
    }
    let python =
        std::env::var("TELECUBE_PYTHON").ok().filter(|_| std::env::var("TELECUBE_ROS_PREFIX").is_ok());
    if python.is_none() {
        let required = std::env::var("TELECUBE_REQUIRE_INTEROP").is_ok_and(|v| v == "1");
        assert!(!required, "TELECUBE_PYTHON/TELECUBE_ROS_PREFIX missing: run tests/interop/setup.sh");
        eprintln!("skipped: no rclpy peer (tests/interop/setup.sh)");
    }
    python
}

/// A child process killed when dropped (so a failing test leaves nothing behind).
pub struct KillOnDrop(pub Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A node process, killed when dropped; its stdout and stderr lines arrive on
/// one channel (nodes say warnings on stderr), stderr's also echoed to the
/// test's own stderr so a failing test shows the node's log.
pub struct Proc {
    pub child: Child,
    pub lines: mpsc::Receiver<String>,
}

impl Proc {
    /// Starts `exe --ros-args ARGS` on DDS domain `domain` (one per test, so
    /// tests running at once never see each other).
    pub fn node(exe: &str, domain: u16, args: &[&str]) -> Proc {
        Proc::node_in(exe, domain, &root(), args)
    }

    /// Like [`Proc::node`], in working directory `dir`.
    pub fn node_in(exe: &str, domain: u16, dir: &std::path::Path, args: &[&str]) -> Proc {
        Proc::node_with(exe, domain, dir, &[], args)
    }

    /// Like [`Proc::node_in`], with `env` set too.
    pub fn node_with(
        exe: &str,
        domain: u16,
        dir: &std::path::Path,
        env: &[(String, String)],
        args: &[&str],
    ) -> Proc {
        let child = Command::new(exe)
            .current_dir(dir)
            .envs(env.iter().map(|(k, v)| (k, v)))
            .env("ROS_DOMAIN_ID", domain.to_string())
            .arg("--ros-args")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{exe} starts: {e}"));
        Proc::from_child(child)
    }

    /// Wraps a process started with a piped stdout (and, optionally, stderr).
    pub fn from_child(mut child: Child) -> Proc {
        let (tx, lines) = mpsc::channel();
        forward(child.stdout.take().expect("stdout is piped"), tx.clone(), false);
        if let Some(err) = child.stderr.take() {
            forward(err, tx, true);
        }
        Proc { child, lines }
    }

    /// What each thread of the process is doing, for a test that gave up on
    /// it (gdb's backtraces, when gdb is there; .ci/packages installs it): a
    /// node that hangs says where. gdb gets 30 s, so a failing test never
    /// waits on it for longer.
    fn threads(&self) -> String {
        let pid = self.child.id().to_string();
        let gdb = ["30", "gdb", "-batch", "-ex", "thread apply all bt 40", "-p", &pid];
        match Command::new("timeout").args(gdb).stdin(Stdio::null()).output() {
            Ok(out) if out.status.success() => {
                format!("\nits threads (gdb):\n{}", String::from_utf8_lossy(&out.stdout))
            }
            _ => String::new(),
        }
    }

    /// The first line containing `needle` within `timeout` (panics otherwise).
    pub fn expect_line(&self, needle: &str, timeout: Duration) -> String {
        self.expect_matching(|l| l.contains(needle), needle, timeout)
    }

    /// The first line for which `wanted` holds within `timeout`.
    pub fn expect_matching(&self, wanted: impl Fn(&str) -> bool, what: &str, timeout: Duration) -> String {
        let end = std::time::Instant::now() + timeout;
        loop {
            let left = end.saturating_duration_since(std::time::Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(l) if wanted(&l) => return l,
                Ok(_) => continue,
                Err(_) => panic!("no line with {what:?} within {timeout:?}{}", self.threads()),
            }
        }
    }

    /// Every line until the process exits; its exit status.
    pub fn finish(mut self, timeout: Duration) -> (Vec<String>, std::process::ExitStatus) {
        let end = std::time::Instant::now() + timeout;
        let mut out = Vec::new();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                out.extend(self.lines.try_iter());
                return (out, status);
            }
            if std::time::Instant::now() >= end {
                panic!("still running after {timeout:?}; output: {out:?}{}", self.threads());
            }
            out.extend(self.lines.recv_timeout(Duration::from_millis(50)).ok());
        }
    }

    pub fn signal(&self, sig: &str) {
        Command::new("kill").arg(format!("-{sig}")).arg(self.child.id().to_string()).status().unwrap();
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn forward(out: impl std::io::Read + Send + 'static, tx: mpsc::Sender<String>, echo: bool) {
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if echo {
                eprintln!("{line}");
            }
            if tx.send(line).is_err() && !echo {
                break;
            }
        }
    });
}

/// Runs a peer script of tests/interop/ on `domain` with `args` and the path of
/// the JSON file it writes; returns what it wrote.
pub fn rclpy_peer(python: &str, domain: u16, script: &str, args: &[&str]) -> serde_json::Value {
    // One file per script and domain: tests running side by side use the same script.
    let out = scratch("rclpy_peers").join(format!("{}-{domain}.json", script.trim_end_matches(".py")));
    let status = std::process::Command::new(python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .arg(format!("tests/interop/{script}"))
        .args(args)
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success(), "{script} failed");
    serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
}

/// The JSON a peer script wrote.
pub fn read_json(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The episode summaries among a world node's output lines.
pub fn summaries(out: &[String]) -> Vec<EpisodeSummary> {
    out.iter().filter_map(|l| l.parse().ok()).collect()
}
