//! The one lifecycle every node runs: its role says what it needs, this says
//! when.
//!
//! 1. `--ros-args` parsed, logging and the runtime started ([`telecube_ros::run_main`]);
//! 2. the parameters read against the role's table, `file_roots` set, the
//!    role's settings built from them ([`Role::settings`]): any error here
//!    stops the node before it joins the domain;
//! 3. the node started with its parameters declared ([`Role::declare`]: what
//!    it reports and how it treats later sets), rosout on, the spinner running;
//! 4. the role's endpoints made ([`Role::start`]), its loop run until it is
//!    done or SIGINT/SIGTERM sets [`Stop`] ([`Role::run`]);
//! 5. whatever ended the loop, [`Role::finish`] flushes and says what it did.

use anyhow::Result;
use ros2_client::Node;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use telecube_ros::node::ParamHook;
use telecube_ros::params::{ParamTable, Values};
use telecube_ros::{shutdown_signal, start_node, NodeShell};
use tokio::sync::Notify;

/// Set once the node is to stop (SIGINT, SIGTERM, or its loop ended): loops
/// look at it between steps, tasks wait on it.
#[derive(Clone, Default)]
pub struct Stop {
    flag: Arc<AtomicBool>,
    notify: Arc<Notify>,
}

impl Stop {
    /// A stop that SIGINT or SIGTERM sets.
    fn on_signals() -> Stop {
        let stop = Stop::default();
        let set = stop.clone();
        tokio::spawn(async move {
            shutdown_signal().await;
            set.set();
        });
        stop
    }

    pub fn set(&self) {
        self.flag.store(true, Ordering::Relaxed);
        self.notify.notify_waiters();
    }

    pub fn is_set(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// Resolves once the stop is set.
    pub async fn wait(&self) {
        loop {
            let notified = self.notify.notified();
            if self.is_set() {
                return;
            }
            notified.await;
        }
    }
}

/// What a node declares at start, and how it treats later sets: beyond its
/// table's checks (type, range, start-up only), `validate` may refuse a set
/// and `on_set` acts on an accepted one.
pub struct Declared {
    pub values: Values,
    pub validate: Option<ParamHook>,
    pub on_set: Option<ParamHook>,
}

impl Declared {
    /// The values as read, checked by the table only.
    pub fn plain(values: Values) -> Declared {
        Declared { values, validate: None, on_set: None }
    }
}

/// One role of the suite (world, swarm, GP, evaluator): its table, its
/// settings, its endpoints and loop. [`main`] runs it.
// The futures run on the node's own runtime (`block_on`): no `Send` bound is needed.
#[allow(async_fn_in_trait)]
pub trait Role: Sized {
    /// What the role needs from its parameters, checked.
    type Settings;
    /// Its parameters, each declared once (`file_roots` among them: the
    /// lifecycle sets the roots before the settings are read).
    const PARAMS: ParamTable;
    /// The node's name unless `__node:=` says another.
    const NAME: &'static str;
    /// The name it starts with (the evaluator's is unique per process).
    fn default_name() -> String {
        Self::NAME.to_string()
    }
    /// Its settings from the parameters as read against [`Role::PARAMS`].
    fn settings(values: &Values, shell: &NodeShell) -> Result<Self::Settings>;
    /// What the node declares and how it treats later sets.
    fn declare(_settings: &mut Self::Settings, values: Values) -> Declared {
        Declared::plain(values)
    }
    /// Its endpoints made and what it does said: ready to run.
    async fn start(node: &mut Node, shell: &NodeShell, settings: Self::Settings) -> Result<Self>;
    /// Its loop, until it is done or `stop` is set.
    async fn run(&mut self, node: &mut Node, shell: &NodeShell, stop: &Stop) -> Result<()>;
    /// Flushes what it writes and says what it did, however the loop ended.
    async fn finish(self, node: &Node, shell: &NodeShell) -> Result<()>;
}

/// The executable's `main`: runs role `R` through the lifecycle.
pub fn main<R: Role>() -> ExitCode {
    telecube_ros::run_main(&R::default_name(), lifecycle::<R>)
}

async fn lifecycle<R: Role>(shell: NodeShell) -> Result<()> {
    let values = R::PARAMS.read(&shell.args.params)?;
    telecube_ros::roots::set_roots(&values.text(telecube_ros::roots::FILE_ROOTS)?)?;
    let mut settings = R::settings(&values, &shell)?;
    let declared = R::declare(&mut settings, values);
    let mut node = start_node(&shell, R::PARAMS, &declared.values, declared.validate, declared.on_set)?;
    let stop = Stop::on_signals();
    let mut role = R::start(&mut node, &shell, settings).await?;
    let ran = role.run(&mut node, &shell, &stop).await;
    stop.set(); // the role's tasks end with its loop
    let finished = role.finish(&node, &shell).await;
    ran.and(finished)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_stop_wakes_every_waiter_set_before_or_after_it_waits() {
        let stop = Stop::default();
        let early = stop.clone();
        let waiter = tokio::spawn(async move { early.wait().await });
        tokio::task::yield_now().await;
        assert!(!stop.is_set());
        stop.set();
        tokio::time::timeout(std::time::Duration::from_secs(5), waiter).await.unwrap().unwrap();
        // Once set, waiting returns at once.
        tokio::time::timeout(std::time::Duration::from_secs(5), stop.wait()).await.unwrap();
    }
}
