//! `check`, `show`, `eval` and `primitives` on shipped and broken programs.

use super::{stderr, stdout, telecube};

#[test]
fn paper_programs_pass_check() {
    let o = telecube(
        &["check", "params/programs/paper-filter.sexp", "params/programs/paper-disconnect.sexp"],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("paper-filter.sexp: ok (25 nodes, depth 7"));
    let o = telecube(
        &[
            "check",
            "--primitives",
            "params/primitives/membrane-shouldpass.yaml",
            "params/programs/paper-filter.sexp",
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn broken_programs_get_every_error_with_line_and_column() {
    let o = telecube(&["check", "-"], "(ProgN\n  (Move 0.2) (Mvoe 1.0)\n  (If 1 2))");
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "<stdin>:2:15: unknown primitive \"Mvoe\" (did you mean \"Move\"?)\n<stdin>:3:4: If takes 3 arguments, got 2\n"
    );
    let o = telecube(&["check", "-"], "(Not (Not 1.0)");
    assert_eq!(stderr(&o), "<stdin>:1:1: unbalanced parentheses: '(' at 1:1 is never closed\n");
}

#[test]
fn a_primitive_outside_the_set_is_refused() {
    let o = telecube(
        &["check", "--primitives", "params/primitives/tunnel-nocomm.yaml", "-"],
        "(If 1 (HandleGradient) 0)",
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("1:8: HandleGradient is not in primitive set \"tunnel-nocomm\""),
        "{}",
        stderr(&o)
    );
}

#[test]
fn eval_follows_the_value_rules() {
    // Registers decode over their count; SetReg returns its value; memory persists.
    let prog = "(ProgN (SetReg 0.6 (Add (ReadReg 0.6) (OppDir 0.4))) (And (LT (GetZ) 3) (ReadReg 0.9)))";
    let o =
        telecube(&["eval", "-", "--regs", "0.1,0.5,0.0", "--pos", "1,2,3", "--ticks", "2", "--json"], prog);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<serde_json::Value> =
        stdout(&o).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2);
    // OppDir 0.4 (index 2, +Y) is index 3 (-Y), the value 0.6; reg 0.6*3 -> index 1.
    assert_eq!(lines[0]["registers"], serde_json::json!([0.1, 1.1, 0.0]));
    // GetZ = 3 is not < 3, so And is false without reading the register.
    assert_eq!(lines[0]["value"], 0.0);
    assert_eq!(lines[1]["registers"][1].as_f64().unwrap(), 1.1 + 0.6);
}

#[test]
fn eval_random_directions_depend_only_on_the_seed() {
    let run = |seed: &str| {
        stdout(&telecube(&["eval", "-", "--seed", seed, "--ticks", "20", "--json"], "(RandDir)"))
    };
    assert_eq!(run("5"), run("5"));
    assert_ne!(run("5"), run("6"));
    for line in run("5").lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let x = v["value"].as_f64().unwrap();
        assert!([0.0, 0.2, 0.4, 0.6, 0.8, 1.0].contains(&x), "{x}");
    }
}

#[test]
fn show_and_primitives() {
    let o = telecube(&["show", "params/programs/paper-disconnect.sexp"], "");
    assert!(stdout(&o).contains("size 21 nodes, depth 4"), "{}", stdout(&o));
    let o = telecube(&["show", "--dot", "-"], "(Add 1 2)");
    assert!(stdout(&o).starts_with("digraph program {"));
    let o = telecube(&["primitives"], "");
    assert!(o.status.success());
    assert_eq!(stdout(&o).lines().filter(|l| l.contains("Gradient")).count(), 3);
    let o = telecube(&["primitives", "--set", "params/primitives/membrane-drop-macro.yaml"], "");
    assert!(stdout(&o).contains("PassThrough"), "{}", stdout(&o));
    let o = telecube(&["primitives", "--set", "Cargo.toml"], "");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("Cargo.toml"), "{}", stderr(&o));
}

#[test]
fn output_into_a_closed_pipe_ends_quietly() {
    // `telecube primitives | head -1`, with the reader gone before the first line.
    for args in [
        &["primitives"][..],
        &["run", "--task", "params/tasks/tunnel.yaml", "--program", "params/programs/nothing.sexp"],
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_telecube"))
            .args(args)
            .current_dir(crate::root())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "telecube {args:?}: {err}");
        assert_ne!(out.status.code(), Some(101), "telecube {args:?} panicked: {err}");
    }
}
