//! The node shell every Telecube node runs in: `--ros-args` and `--name value`
//! shorthands, the node's name, namespace and topic names after remapping, the
//! DDS domain, logging, signals, the runtime and the exit code; QoS profiles;
//! file parameters; and [`say`], which tells a thing once on the console and on
//! /rosout at the same level.
//!
//! Invariant: a node's console lines come from [`say`] (and its episode
//! summaries), never from a `println!` beside a `rosout!` with another text.

use crate::params::{ParamTable, Values};
use crate::ros_args::{RosArgs, Value};
use crate::security::Security;
use anyhow::{Context as _, Result};
use ros2_client::{
    ros2, Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher, QosProfile,
    Subscription,
};
use std::collections::BTreeMap;
use std::future::Future;
use std::process::ExitCode;
use telecube_msgs::Interface;

/// The installed share directory, `<prefix>/share/telecube_nodes/`, beside
/// `<prefix>/lib/telecube_nodes/` where the executables live.
pub fn share_dir() -> Option<std::path::PathBuf> {
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.parent()?.parent()?.join("share/telecube_nodes"))
}

/// Reads a file parameter ([`crate::files::read`]: a regular file, size-limited,
/// inside `file_roots`).
pub fn read_file(path: &str) -> Result<String> {
    Ok(crate::roots::read(path)?)
}

/// A node's identity after `--ros-args`, and its process's one DDS participant.
pub struct NodeShell {
    pub args: RosArgs,
    pub namespace: String,
    pub name: String,
    /// One participant a process (as rclcpp's one context): the node and
    /// anything beside it (gp_node's farm) share it, so a process
    /// authenticates once and its peers match one participant.
    context: std::sync::OnceLock<Context>,
}

impl NodeShell {
    pub fn new(args: RosArgs, default_name: &str) -> NodeShell {
        let namespace =
            args.namespace.clone().unwrap_or_else(|| crate::ros_args::DEFAULT_NAMESPACE.to_string());
        let name = args.node_name.clone().unwrap_or_else(|| default_name.to_string());
        NodeShell { args, namespace, name, context: std::sync::OnceLock::new() }
    }

    pub fn node_name(&self) -> Result<NodeName> {
        NodeName::new(&self.namespace, &self.name)
            .map_err(|e| anyhow::anyhow!("node name {}/{}: {e:?}", self.namespace, self.name))
    }

    /// The full name of a topic given relative to the node's namespace
    /// (`world/views` -> `/telecube/world/views`), after `-r from:=to` remaps
    /// (matched against the relative or the full name).
    pub fn topic(&self, relative: &str) -> Result<Name> {
        let ns = self.namespace.trim_end_matches('/');
        // An absolute name (`/clock`) is not in the namespace.
        let full = if relative.starts_with('/') { relative.to_string() } else { format!("{ns}/{relative}") };
        let mapped = self
            .args
            .remaps
            .iter()
            .find(|(from, _)| from == relative || *from == full)
            .map(|(_, to)| if to.starts_with('/') { to.clone() } else { format!("{ns}/{to}") })
            .unwrap_or(full);
        let (parent, base) = mapped.rsplit_once('/').context("topic names have a /")?;
        let parent = if parent.is_empty() { "/" } else { parent };
        Name::new(parent, base).map_err(|e| anyhow::anyhow!("topic name {mapped}: {e:?}"))
    }

    /// A service of this node (`~/reset` -> `/telecube/lattice_world/reset`).
    pub fn private(&self, service: &str) -> Result<Name> {
        let ns = self.namespace.trim_end_matches('/');
        Name::new(&format!("{ns}/{}", self.name), service)
            .map_err(|e| anyhow::anyhow!("service name {ns}/{}/{service}: {e:?}", self.name))
    }

    /// How the node joins the domain: SROS2 from `ROS_SECURITY_*` and `--enclave`.
    pub fn security(&self) -> Result<Security> {
        Security::from_env(self.args.enclave.as_deref())
    }

    /// The process's DDS context on the domain `ROS_DOMAIN_ID` names (default
    /// 0), secured as [`NodeShell::security`] says; made once.
    pub fn context(&self) -> Result<Context> {
        if let Some(c) = self.context.get() {
            return Ok(c.clone());
        }
        let made = crate::conventions::context(&self.security()?)?;
        Ok(self.context.get_or_init(|| made).clone())
    }
}

// Shared with the evaluation farm (the CLI uses it without the nodes).
use crate::conventions::say;
use crate::throttle::Throttle;

/// A topic of message type `M`, named relative to the node's namespace (after
/// remaps): its ROS type comes from `M` itself.
pub fn topic<M: Interface>(
    node: &Node,
    shell: &NodeShell,
    relative: &str,
    qos: &QosProfile,
) -> Result<ros2_client::dds::rustdds::Topic> {
    let name = shell.topic(relative)?;
    node.create_topic(&name, MessageTypeName::new(M::PACKAGE, M::TYPE), qos)
        .map_err(|e| anyhow::anyhow!("topic {name}: {e:?}"))
}

/// A writer of `M` on a topic relative to the node's namespace.
pub fn publisher<M>(
    node: &mut Node,
    shell: &NodeShell,
    relative: &str,
    qos: QosProfile,
) -> Result<Publisher<M>>
where
    M: Interface + ros2_client::Message,
{
    let t = topic::<M>(node, shell, relative, &qos)?;
    node.create_publisher(&t, None).map_err(|e| anyhow::anyhow!("writer on {relative}: {e:?}"))
}

/// A reader of `M` on a topic relative to the node's namespace.
pub fn subscription<M>(
    node: &mut Node,
    shell: &NodeShell,
    relative: &str,
    qos: QosProfile,
) -> Result<Subscription<M>>
where
    M: Interface + ros2_client::Message + 'static,
{
    let t = topic::<M>(node, shell, relative, &qos)?;
    node.create_subscription(&t, None).map_err(|e| anyhow::anyhow!("reader on {relative}: {e:?}"))
}

/// A check or action on one parameter set: `Err` refuses it with the reason.
pub type ParamHook = Box<dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync>;

/// Starts the node: every parameter of `table` declared with `values` and its
/// descriptor, rosout on, the spinner running. A set is checked by the table
/// (type, range, start-up only), then by `validate`; `on_set` then acts on it.
/// A refused set is said (stderr and /rosout at WARN) with its reason, as well
/// as answered to the caller.
/// Says once, on stderr and /rosout, each participant DDS Security refused
/// (ros2-client patch 0008): the first thing to know when secured nodes do
/// not see each other.
#[cfg(feature = "security")]
fn say_refused_participants(node: &Node, name: &str) {
    let Some(events) = node.status_receiver() else { return };
    let (log, name) = (node.logging_handle(), name.to_string());
    tokio::spawn(async move {
        let mut said = std::collections::BTreeSet::new();
        while let Ok(event) = events.recv().await {
            if let ros2_client::NodeEvent::ParticipantRefused(participant) = event {
                if said.insert(participant.clone()) {
                    let text = format!(
                        "{name}: DDS Security refused participant {participant}: its authentication failed \
                         (a certificate of another CA or outside its validity, or its handshake failed); \
                         it gets nothing of this node"
                    );
                    say(&log, ros2::LogLevel::Warn, &text);
                }
            }
        }
    });
}

pub fn start_node(
    shell: &NodeShell,
    table: ParamTable,
    values: &Values,
    validate: Option<ParamHook>,
    on_set: Option<ParamHook>,
) -> Result<Node> {
    let started = values.clone();
    let (refused_tx, mut refused) = tokio::sync::mpsc::unbounded_channel::<(&'static str, String)>();
    let validator = move |name: &str, value: &ParameterValue| {
        if REPORTING.get() {
            return Ok(()); // the node saying what it does: not a request
        }
        let verdict = table.check(&started, name, value);
        let verdict = verdict.and_then(|()| validate.as_ref().map_or(Ok(()), |v| v(name, value)));
        if let Err(reason) = &verdict {
            // Said per parameter of the table (others together), so one flood hides no other refusal.
            let key = table.spec(name).map_or("", |p| p.name);
            let _ = refused_tx.send((key, format!("parameter {name} refused: {reason}")));
        }
        verdict
    };
    let mut options = table
        .declare(values, NodeOptions::new().enable_rosout(true))
        // ros2-client refuses an undeclared name or a change of type itself,
        // silently; allowed there, every set reaches the table's check, which
        // refuses both and says so.
        .allow_undeclared_parameters(true)
        .parameter_validator(Box::new(validator));
    if let Some(on_set) = on_set {
        options = options.parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
            if REPORTING.get() {
                return Ok(());
            }
            on_set(name, value)
        }));
    }
    // The node keeps its context alive.
    // ros2-client checks the declared values with the validator: they are
    // the node's own, already read against the table.
    REPORTING.set(true);
    let node = shell.context().and_then(|c| Ok(c.new_node(shell.node_name()?, options)?));
    REPORTING.set(false);
    let mut node = node?;
    tokio::spawn(node.spinner()?.spin());
    let security = shell.security()?;
    if let Some(how) = security.describe() {
        let level = if security.warning().is_some() { ros2::LogLevel::Warn } else { ros2::LogLevel::Info };
        say(&node, level, &format!("{}: {how}", shell.name));
    }
    #[cfg(feature = "security")]
    if matches!(security, Security::Enclave { .. }) {
        say_refused_participants(&node, &shell.name);
    }
    let log = node.logging_handle();
    tokio::spawn(async move {
        // One line a second at most for each parameter (with the count of
        // the unsaid): a peer setting parameters in a loop cannot flood the log.
        let mut throttles: BTreeMap<&'static str, Throttle> = BTreeMap::new();
        while let Some((key, text)) = refused.recv().await {
            if let Some(more) = throttles.entry(key).or_default().may_say() {
                say(&log, ros2::LogLevel::Warn, &format!("{text}{more}"));
            }
        }
    });
    Ok(node)
}

thread_local! {
    /// Set while [`report`] sets a parameter on this thread (the validator and
    /// set action run on the caller's thread), so the node's own sets pass
    /// the checks and trigger no action.
    static REPORTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Sets parameter `name` to what the node is doing now (a read-only one
/// included): `ros2 param get` then reads it back, and `/parameter_events`
/// tells whoever follows. Not checked, not acted on.
pub fn report(node: &Node, name: &str, value: ParameterValue) {
    REPORTING.set(true);
    let result = node.set_parameter(name, value);
    REPORTING.set(false);
    if let Err(e) = result {
        log::warn!("cannot report parameter {name}: {e}");
    }
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let mut term = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
        Ok(t) => t,
        Err(_) => return std::future::pending().await,
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term.recv() => {}
    }
}

/// Parses `--ros-args` (and `--name value` shorthands), runs `node` on a tokio runtime
/// and turns its error into a message and exit code 1 (2 for bad arguments).
pub fn run_main<F, Fut>(default_name: &str, node: F) -> ExitCode
where
    F: FnOnce(NodeShell) -> Fut,
    Fut: Future<Output = Result<()>>,
{
    let (args, rest) = match RosArgs::parse(std::env::args(), default_name) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{default_name}: {e:#}");
            return ExitCode::from(2);
        }
    };
    let mut args = args;
    if let Err(e) = init_logging(args.log_level.as_deref()) {
        eprintln!("{default_name}: {e}");
        return ExitCode::from(2);
    }
    if let Err(e) = shorthand_params(&rest[1.min(rest.len())..], &mut args.params) {
        eprintln!("{default_name}: {e}; settings are ROS parameters (--ros-args -p name:=value)");
        return ExitCode::from(2);
    }
    let runtime = match tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{default_name}: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match runtime.block_on(node(NodeShell::new(args, default_name))) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{default_name}: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Logs to stderr at `--log-level` (default info) for the node's own code and
/// errors only from its libraries (tracing's span records none); rustdds is silent unless asked for
/// (`RUST_LOG=rustdds=warn`): it warns of every failed send to a locator and
/// reports errors at every ordinary shutdown. `RUST_LOG` refines all of it.
fn init_logging(level: Option<&str>) -> Result<(), String> {
    let level = match level.unwrap_or("info").to_ascii_lowercase().as_str() {
        "debug" => log::LevelFilter::Debug,
        "info" => log::LevelFilter::Info,
        "warn" => log::LevelFilter::Warn,
        "error" | "fatal" => log::LevelFilter::Error,
        "unset" | "trace" => log::LevelFilter::Trace,
        other => return Err(format!("--log-level {other}: expected debug, info, warn, error or fatal")),
    };
    let mut builder = env_logger::Builder::new();
    builder.filter_level(log::LevelFilter::Error).filter_module("rustdds", log::LevelFilter::Off);
    // tracing's `log` feature (the foxglove crate turns it on) would say every
    // span entered at its level: ros2-client enters an ERROR-level span per
    // /rosout record. Spans are not messages.
    builder.filter_module("tracing::span", log::LevelFilter::Off);
    builder.format_timestamp_millis();
    for own in [
        "lattice_world",
        "module_swarm",
        "gp_node",
        "evaluator",
        "telecube_nodes",
        "telecube_ros",
        "telecube_farm",
    ] {
        builder.filter_module(own, level);
    }
    builder.parse_default_env();
    // A second initialisation (tests calling run_main twice) keeps the first.
    let _ = builder.try_init();
    Ok(())
}

/// `--name value` or `--name=value` outside `--ros-args`: the same as
/// `-p name:=value` (`module_swarm --modules 0-4`), so it wins over params files.
fn shorthand_params(rest: &[String], params: &mut BTreeMap<String, Value>) -> Result<(), String> {
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        let Some(flag) = a.strip_prefix("--").filter(|f| !f.is_empty()) else {
            return Err(format!("unexpected argument {a:?}"));
        };
        let (name, value) = match flag.split_once('=') {
            Some((n, v)) => (n.to_string(), v.to_string()),
            None => (flag.to_string(), it.next().ok_or_else(|| format!("--{flag} needs a value"))?.clone()),
        };
        params.insert(name.replace('-', "_"), Value::parse(&value));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_are_namespaced_and_remapped() {
        let (args, _) = RosArgs::parse(
            [
                "n",
                "--ros-args",
                "-r",
                "__ns:=/lab",
                "-r",
                "world/state:=/other/state",
                "-r",
                "gp/winner:=best",
            ]
            .map(String::from),
            "n",
        )
        .unwrap();
        let shell = NodeShell::new(args, "n");
        assert_eq!(format!("{}", shell.topic("world/views").unwrap()), "/lab/world/views");
        assert_eq!(format!("{}", shell.topic("world/state").unwrap()), "/other/state");
        assert_eq!(format!("{}", shell.topic("gp/winner").unwrap()), "/lab/best");
        assert_eq!(format!("{}", shell.private("reset").unwrap()), "/lab/n/reset");
    }

    #[test]
    fn long_options_are_parameter_shorthands() {
        let mut params = BTreeMap::new();
        params.insert("seed".to_string(), Value::Integer(1));
        let rest: Vec<String> =
            ["--modules", "0-4", "--seed=9", "--wait-timeout=0.5"].map(String::from).into();
        shorthand_params(&rest, &mut params).unwrap();
        assert_eq!(params["modules"], Value::String("0-4".into()));
        assert_eq!(params["seed"], Value::Integer(9), "as -p does, over params files");
        assert_eq!(params["wait_timeout"], Value::Double(0.5));
        assert!(shorthand_params(&["stray".to_string()], &mut params).is_err());
        assert!(shorthand_params(&["--modules".to_string()], &mut params).is_err());
    }
}
