//! Program swaps: from the `program` and `program_file` parameters and, with
//! `follow_winners`, from winners on `gp/winner`. A program that parses goes to
//! every module of the process (from the next tick's first view); one that
//! does not is refused with the parse error, and the running one stays. After
//! a swap the parameters read back what runs: `program` (canonical text),
//! `program_file` (the file, or empty) and `program_source`.

use super::settings::{parse_program, parse_program_file};
use ros2_client::{ros2, Node, ParameterValue, Subscription};
use std::sync::Arc;
use std::time::Duration;
use telecube_msgs::Winner;
use telecube_program::{PrimitiveSet, Runnable, DEFAULT_BUDGET};
use telecube_ros::{report, say};
use tokio::sync::{mpsc, watch};

/// A program change from a parameter.
pub enum Swap {
    Text(String),
    File(String),
    Follow(bool),
}

/// Where programs come from, and where they go.
pub struct Programs {
    pub set: Arc<PrimitiveSet>,
    pub swaps: mpsc::UnboundedReceiver<Swap>,
    pub winners: Subscription<Winner>,
    pub to_modules: watch::Sender<Arc<Runnable>>,
    pub follow: bool,
    /// The running program's canonical text.
    pub current: String,
    /// Each program swapped in, as a `"program"` record (`report_file`).
    pub report: telecube_ros::report::Report,
}

/// The `"program"` record: what runs now and where it came from.
#[derive(serde::Serialize)]
struct ProgramRecord<'a> {
    program: &'a str,
    /// `"parameter"`, `"file"` or `"winner"`.
    source: &'static str,
    file: Option<&'a str>,
    generation: Option<u32>,
    cost: Option<f64>,
}

/// Where a program came from.
#[derive(Clone)]
enum Source {
    /// The `program` parameter, set to this text.
    Parameter(String),
    File(String),
    Winner {
        generation: u32,
        cost: f64,
    },
}

impl Source {
    fn record<'a>(&'a self, program: &'a str) -> ProgramRecord<'a> {
        let mut r = ProgramRecord { program, source: "parameter", file: None, generation: None, cost: None };
        match self {
            Source::Parameter(_) => {}
            Source::File(file) => (r.source, r.file) = ("file", Some(file.as_str())),
            Source::Winner { generation, cost } => {
                (r.source, r.generation, r.cost) = ("winner", Some(*generation), Some(*cost))
            }
        }
        r
    }
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Parameter(_) => write!(f, "parameter program"),
            Source::File(file) => write!(f, "program_file {file}"),
            Source::Winner { generation, cost } => {
                write!(f, "winner of generation {generation} (cost {cost:.3})")
            }
        }
    }
}

impl Programs {
    /// Serves swaps until `stop` resolves.
    pub async fn serve(mut self, node: &Node, name: &str, stop: impl std::future::Future<Output = ()>) {
        let mut latest_winner: Option<(String, Source)> = None;
        tokio::pin!(stop);
        loop {
            let (text, source) = tokio::select! {
                _ = &mut stop => break,
                swap = self.swaps.recv() => match swap {
                    Some(Swap::Text(t)) => (t.clone(), Source::Parameter(t)),
                    Some(Swap::File(f)) => match parse_program_file(&f, &self.set) {
                        Ok(p) => (p.to_string(), Source::File(f)),
                        Err(e) => { say(node, ros2::LogLevel::Warn, &format!("{name}: program_file refused: {e}")); continue }
                    },
                    Some(Swap::Follow(on)) => {
                        let was = std::mem::replace(&mut self.follow, on);
                        // Turned on: deploy the winner already published.
                        match latest_winner.clone() {
                            Some(w) if on && !was => w,
                            _ => continue,
                        }
                    }
                    None => break,
                },
                w = self.winners.async_take() => match w {
                    Ok((w, _)) => {
                        let source = Source::Winner { generation: w.generation, cost: w.cost };
                        latest_winner = Some((w.program.clone(), source.clone()));
                        if !self.follow {
                            continue;
                        }
                        (w.program, source)
                    }
                    Err(_) => continue,
                },
            };
            match parse_program(&text, &self.set) {
                Ok(p) => {
                    let canonical = p.to_string();
                    if canonical != self.current {
                        say(node, ros2::LogLevel::Info, &format!("{name}: new program from {source}: {p}"));
                        self.report.write("program", &source.record(&canonical));
                        let _ = self.to_modules.send(Arc::new(Runnable::new(p, DEFAULT_BUDGET)));
                        self.current = canonical;
                    }
                    self.report(node, &source).await;
                }
                Err(e) => {
                    say(node, ros2::LogLevel::Warn, &format!("{name}: program from {source} refused: {e}"))
                }
            }
        }
    }

    /// The parameters say what runs now: `program` its canonical text,
    /// `program_file` the file it came from (empty otherwise),
    /// `program_source` where it came from.
    async fn report(&self, node: &Node, source: &Source) {
        if let Source::Parameter(given) = source {
            // ros2-client stores a set value after its set action ran, on
            // another thread: let it land before it is replaced.
            let given = ParameterValue::String(given.clone());
            for _ in 0..100 {
                if node.get_parameter("program").as_ref() == Some(&given) {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
        }
        let file = match source {
            Source::File(f) => f.clone(),
            _ => String::new(),
        };
        report(node, "program", ParameterValue::String(self.current.clone()));
        report(node, "program_file", ParameterValue::String(file));
        report(node, "program_source", ParameterValue::String(source.to_string()));
    }
}
