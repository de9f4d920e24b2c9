//! Program swaps: from the `program` and `program_file` parameters and, with
//! `follow_winners`, from winners on `gp/winner`. A program that parses goes to
//! every module of the process (from the next tick's first view); one that
//! does not is refused with the parse error, and the running one stays.

use super::settings::parse_program;
use crate::shell::say;
use ros2_client::{ros2, Node, Subscription};
use std::sync::Arc;
use telecube_msgs::Winner;
use telecube_program::{PrimitiveSet, Program};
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
    pub to_modules: watch::Sender<Arc<Program>>,
    pub follow: bool,
    /// The running program's text.
    pub current: String,
}

impl Programs {
    /// Serves swaps until `stop` resolves.
    pub async fn serve(mut self, node: &Node, name: &str, stop: impl std::future::Future<Output = ()>) {
        let mut latest_winner: Option<(String, String)> = None;
        tokio::pin!(stop);
        loop {
            let (text, source) = tokio::select! {
                _ = &mut stop => break,
                swap = self.swaps.recv() => match swap {
                    Some(Swap::Text(t)) => (t, "parameter program".to_string()),
                    Some(Swap::File(f)) => match crate::shell::read_file(&f) {
                        Ok(t) => (t, format!("program_file {f}")),
                        Err(e) => { say(node, ros2::LogLevel::Warn, &format!("cannot read {f}: {e:#}")); continue }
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
                        let source = format!("winner of generation {} (cost {:.3})", w.generation, w.cost);
                        latest_winner = Some((w.program.clone(), source.clone()));
                        if !self.follow {
                            continue;
                        }
                        (w.program, source)
                    }
                    Err(_) => continue,
                },
            };
            if text == self.current {
                continue;
            }
            match parse_program(&text, &self.set) {
                Ok(p) => {
                    say(node, ros2::LogLevel::Info, &format!("{name}: new program from {source}: {p}"));
                    let _ = self.to_modules.send(Arc::new(p));
                    self.current = text;
                }
                Err(e) => {
                    say(node, ros2::LogLevel::Warn, &format!("{name}: program from {source} refused: {e}"))
                }
            }
        }
    }
}
