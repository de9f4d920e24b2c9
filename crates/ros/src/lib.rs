//! The ROS 2 base every Telecube participant stands on: the nodes
//! (telecube_nodes), the farm (telecube-farm) and `telecube --evaluators`.
//!
//! - [`ros_args`]: `--ros-args` as rcl reads it (remaps, `-p`, params files).
//! - [`params`]: a node's parameters as one table that drives reading,
//!   declaring (with ROS descriptors) and refusing changes.
//! - [`roots`]: the files parameters name (regular, size-limited, inside
//!   `file_roots`) and the files a node writes.
//! - [`node`]: [`NodeShell`] (a node's names after remapping and its one
//!   participant), typed topics, [`node::start_node`], [`node::run_main`]
//!   (logging, the runtime, exit codes) and signals.
//! - [`conventions`]: `ROS_DOMAIN_ID`, rclpy's QoS profiles, [`say`].
//! - [`security`]: SROS2 from `ROS_SECURITY_*`.
//! - [`throttle`]: lines and samples at most so often.
//! - [`report`]: a node's records for programs, as JSON lines (`report_file`).
//!
//! Invariant: nothing here knows the GP, the world's rules or a node's role;
//! it depends on the world crate for its limits only.

pub mod conventions;
pub mod node;
pub mod params;
pub mod report;
pub mod roots;
pub mod ros_args;
pub mod security;
pub mod throttle;

pub use conventions::{data_qos, domain_id, latched_qos, offered, say};
pub use node::{publisher, report, run_main, shutdown_signal, start_node, subscription, topic, NodeShell};
pub use throttle::{RateLimit, Throttle};
