//! Experiments split over a cluster's scheduler, as real processes: shards run
//! apart (one killed and resumed), the Slurm job-array script of docs/cluster
//! run by a stand-in `sbatch`/`srun` that executes its array's tasks, the GNU
//! parallel line run by GNU parallel; each merged result equals the unsharded
//! run but for its wall-clock fields.

use super::world::tempdir;
use super::{root, stderr, telecube};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A small Figure 4: 3 conditions x 3 runs.
const SMALL: [&str; 7] =
    ["params/experiments/fig4-tunnel.yaml", "--runs", "3", "--generations", "6", "--population", "24"];

fn run_ok(args: &[&str]) {
    let o = telecube(args, "");
    assert!(o.status.success(), "telecube {args:?}: {}", stderr(&o));
}

fn experiment(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v = vec!["experiment".to_string()];
    v.extend(SMALL.iter().map(|s| s.to_string()));
    v.extend(["--out".to_string(), out.display().to_string()]);
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(|s| s.as_str()).collect()
}

/// summary.json without its wall-clock fields, and curves.csv.
fn result(dir: &Path) -> (serde_json::Value, String) {
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let fields = summary.as_object_mut().unwrap();
    assert!(fields.remove("seconds").is_some());
    fields.remove("throughput");
    (summary, std::fs::read_to_string(dir.join("curves.csv")).unwrap())
}

fn unsharded(dir: &Path) -> (serde_json::Value, String) {
    let whole = dir.join("whole");
    let o = telecube(&refs(&experiment(&whole, &[])), "");
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("throughput: ") && err.contains("evaluations/s") && err.contains("cache hits"),
        "{err}"
    );
    let summary = std::fs::read_to_string(whole.join("summary.json")).unwrap();
    assert!(summary.contains("\"evaluations_per_second\""), "{summary}");
    result(&whole)
}

#[test]
fn shards_run_apart_one_killed_and_resumed_merge_to_the_unsharded_result() {
    let dir = tempdir("shards");
    let whole = unsharded(&dir);
    let shard = |k: u32| dir.join(format!("s{k}"));
    for k in [0, 2] {
        run_ok(&refs(&experiment(&shard(k), &["--shard", &format!("{k}/3")])));
    }
    // Shard 1: killed once a generation of one of its runs is checkpointed, then resumed.
    let args = experiment(&shard(1), &["--shard", "1/3"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_telecube"))
        .args(&args)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let first = shard(1).join("no-communication/run-01/stats.csv");
    let deadline = Instant::now() + Duration::from_secs(120);
    while std::fs::read_to_string(&first).map(|s| s.lines().count()).unwrap_or(0) < 2
        && Instant::now() < deadline
    {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let all = [shard(0), shard(1), shard(2)];
    let names: Vec<String> = all.iter().map(|d| d.display().to_string()).collect();
    let merged = dir.join("merged");
    let merge = |dirs: &[String]| {
        let mut v = vec!["experiment".to_string(), "merge".into()];
        v.extend(dirs.iter().cloned());
        v.extend(["--out".to_string(), merged.display().to_string()]);
        telecube(&refs(&v), "")
    };
    let o = merge(&names);
    assert!(!o.status.success() && stderr(&o).contains("shard 1/3 in"), "{}", stderr(&o));
    assert!(stderr(&o).contains("has not finished"), "{}", stderr(&o));
    // Without --resume the killed shard's folder is not started over.
    let o = telecube(&refs(&args), "");
    assert!(!o.status.success() && stderr(&o).contains("--resume"), "{}", stderr(&o));
    let mut resume = args.clone();
    resume.push("--resume".into());
    run_ok(&refs(&resume));

    let o = merge(&names);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(result(&merged), whole, "the merged shards differ from the unsharded run");

    // A missing and a duplicated shard are refused by name; so is a shard of other settings.
    let o = merge(&names[..2]);
    assert!(stderr(&o).contains("shard 2/3 missing"), "{}", stderr(&o));
    let o = merge(&[names[0].clone(), names[1].clone(), names[1].clone(), names[2].clone()]);
    assert!(stderr(&o).contains("shard 1/3 is given twice"), "{}", stderr(&o));
    let other = dir.join("other");
    let mut v = experiment(&other, &["--shard", "2/3"]);
    v[3] = "2".into(); // --runs 2
    run_ok(&refs(&v));
    let o = merge(&[names[0].clone(), names[1].clone(), other.display().to_string()]);
    assert!(stderr(&o).contains("shards of different experiments or settings"), "{}", stderr(&o));
    // A hand-edited outcome.json (its winner's validation cost) and a
    // shard.json whose experiment was edited (its fingerprint kept) are
    // refused: the winner is evaluated again, the fingerprint made again.
    let copy = |from: &Path, to: &Path| {
        assert!(Command::new("cp").arg("-r").arg(from).arg(to).status().unwrap().success());
    };
    let edited = dir.join("edited-outcome");
    copy(&shard(2), &edited);
    let outcome = std::fs::read_dir(edited.join("positive-gradients"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("outcome.json"))
        .find(|p| p.exists())
        .expect("shard 2 holds a run of positive-gradients");
    let mut o: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&outcome).unwrap()).unwrap();
    let v = o["validation"].as_f64().unwrap();
    o["validation"] = (v * 0.5).into();
    std::fs::write(&outcome, o.to_string()).unwrap();
    let o = merge(&[names[0].clone(), names[1].clone(), edited.display().to_string()]);
    assert!(
        !o.status.success() && stderr(&o).contains("outcome.json says its winner costs"),
        "{}",
        stderr(&o)
    );
    let edited = dir.join("edited-manifest");
    copy(&shard(0), &edited);
    let manifest = edited.join("shard.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    m["experiment"]["conditions"][1]["primitives"] = "../primitives/tunnel-messaging-edited.yaml".into();
    std::fs::write(&manifest, m.to_string()).unwrap();
    for first in [true, false] {
        let mut dirs = vec![names[1].clone(), names[2].clone()];
        dirs.insert(if first { 0 } else { 2 }, edited.display().to_string());
        let o = merge(&dirs);
        assert!(
            !o.status.success() && stderr(&o).contains("a shard was edited"),
            "edited shard given first: {first}: {}",
            stderr(&o)
        );
    }
    // A shard's folder is not taken by another shard.
    let o = telecube(&refs(&experiment(&shard(0), &["--shard", "1/3", "--resume"])), "");
    assert!(stderr(&o).contains("holds shard 0/3"), "{}", stderr(&o));
    let o = telecube(&refs(&experiment(&dir.join("x"), &["--shard", "3/3"])), "");
    assert!(!o.status.success() && stderr(&o).contains("0 <= K < N"), "{}", stderr(&o));
}

/// A folder of stand-ins for Slurm's `sbatch` and `srun`: `sbatch SCRIPT`
/// reads the script's `#SBATCH --array=A-B` and runs the script once per task
/// in the submitting directory, with SLURM_ARRAY_TASK_ID set, as Slurm would
/// (here one after the other); `--wrap CMD` runs CMD; `--parsable` prints the
/// job id; `--dependency` is accepted (the jobs run in order anyway). `srun`
/// runs its command.
fn slurm_stand_ins(dir: &Path) -> PathBuf {
    let bin = dir.join("slurm-bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = r#"#!/bin/bash
set -euo pipefail
parsable=0; wrap=""; script=""
while [ $# -gt 0 ]; do
  case "$1" in
    --parsable) parsable=1 ;;
    --dependency=*) ;;
    --wrap) wrap=$2; shift ;;
    --*) echo "stand-in sbatch: unknown option $1" >&2; exit 2 ;;
    *) script=$1 ;;
  esac
  shift
done
job=$((RANDOM + 100))
if [ -n "$wrap" ]; then
  SLURM_JOB_ID=$job bash -c "$wrap" >"slurm-$job.out" 2>&1
elif [ -n "$script" ]; then
  range=$(sed -n 's/^#SBATCH --array=\([0-9]*-[0-9]*\).*/\1/p' "$script")
  [ -n "$range" ] || { echo "stand-in sbatch: $script has no #SBATCH --array" >&2; exit 2; }
  for id in $(seq "${range%-*}" "${range#*-}"); do
    SLURM_JOB_ID=$job SLURM_ARRAY_JOB_ID=$job SLURM_ARRAY_TASK_ID=$id bash "$script" >"slurm-${job}_$id.out" 2>&1 \
      || { echo "stand-in sbatch: array task $id failed:" >&2; cat "slurm-${job}_$id.out" >&2; exit 1; }
  done
else
  echo "stand-in sbatch: nothing to run" >&2; exit 2
fi
if [ $parsable = 1 ]; then echo "$job"; else echo "Submitted batch job $job"; fi
"#;
    let srun = "#!/bin/bash\nexec \"$@\"\n";
    for (name, text) in [("sbatch", sbatch), ("srun", srun)] {
        let p = bin.join(name);
        std::fs::write(&p, text).unwrap();
        std::fs::set_permissions(&p, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    }
    bin
}

/// The cluster scripts of docs/cluster, shown verbatim in docs/EVOLUTION.md.
fn documented(script: &str) -> String {
    let text = std::fs::read_to_string(root().join("docs/cluster").join(script)).unwrap();
    let docs = std::fs::read_to_string(root().join("docs/EVOLUTION.md")).unwrap();
    assert!(docs.contains(&text), "docs/EVOLUTION.md does not show docs/cluster/{script} as it is");
    text
}

/// Runs `command` in a checkout-like folder of `dir` (`params` and `docs`
/// linked from the repository: the scripts' paths are relative to its root),
/// with the small settings as EXTRA_ARGS and `path` first on PATH.
fn in_checkout(dir: &Path, command: &str, path: &Path) -> std::process::Output {
    let checkout = dir.join("checkout");
    std::fs::create_dir_all(&checkout).unwrap();
    for part in ["params", "docs"] {
        let link = checkout.join(part);
        if !link.exists() {
            std::os::unix::fs::symlink(root().join(part), link).unwrap();
        }
    }
    Command::new("bash")
        .args(["-c", command])
        .current_dir(&checkout)
        .env("PATH", format!("{}:{}", path.display(), std::env::var("PATH").unwrap_or_default()))
        .env("TELECUBE", env!("CARGO_BIN_EXE_telecube"))
        .env("OUT", dir.join("cluster"))
        .env("EXTRA_ARGS", SMALL[1..].join(" "))
        .output()
        .unwrap()
}

#[test]
fn the_documented_slurm_array_runs_figure_4_in_shards_that_merge_to_the_unsharded_result() {
    let dir = tempdir("slurm");
    let whole = unsharded(&dir);
    let script = documented("fig4.sbatch");
    assert!(script.contains("#SBATCH --array=0-7") && script.contains("SHARDS=8"), "{script}");
    let bin = slurm_stand_ins(&dir);
    // The two lines the script's header tells a user to type, from the checkout's root.
    let submit = "set -euo pipefail; job=$(sbatch --parsable docs/cluster/fig4.sbatch); \
         sbatch --dependency=afterok:$job --wrap \"$TELECUBE experiment merge $OUT/shard-*-of-8 --out $OUT\"";
    let o = in_checkout(&dir, submit, &bin);
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let cluster = dir.join("cluster");
    for k in 0..8 {
        assert!(cluster.join(format!("shard-{k}-of-8/shard.json")).exists(), "shard {k}");
    }
    assert_eq!(result(&cluster), whole, "the Slurm shards merged differ from the unsharded run");
}

#[test]
fn the_documented_gnu_parallel_line_runs_figure_4_in_shards_that_merge_to_the_unsharded_result() {
    let dir = tempdir("parallel");
    let whole = unsharded(&dir);
    documented("fig4-parallel.sh");
    if Command::new("parallel").arg("--version").output().is_err() {
        assert!(
            std::env::var_os("TELECUBE_REQUIRE_INTEROP").is_none(),
            "GNU parallel is not installed (.ci/test installs it with apt-get)"
        );
        eprintln!("skipped: GNU parallel is not installed");
        return;
    }
    let o = in_checkout(&dir, "bash docs/cluster/fig4-parallel.sh", Path::new("/nonexistent"));
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        result(&dir.join("cluster")),
        whole,
        "the parallel shards merged differ from the unsharded run"
    );
}
