//! End-to-end tests of the `telecube` binary: real processes, real files from `params/`.

mod cluster;
mod evolve;
mod paper;
mod program;
mod tasks;
mod world;

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// The repository root (tests run from the CLI crate's directory).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

/// Runs `telecube ARGS` from the repository root, feeding `stdin`.
pub fn telecube(args: &[&str], stdin: &str) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_telecube"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("telecube starts");
    match child.stdin.take().expect("stdin").write_all(stdin.as_bytes()) {
        Ok(()) => {}
        // A command may end (refusing its arguments) before it reads its
        // input: on a busy machine it often does (a CI run failed on it).
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        Err(e) => panic!("write stdin: {e}"),
    }
    child.wait_with_output().expect("telecube finishes")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
