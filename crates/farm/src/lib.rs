//! Fitness evaluation over the ROS 2 graph: a GP's batches split over this
//! host's cores and every `evaluator` node (telecube_msgs/action/Evaluate) on
//! the domain.
//!
//! - [`schedule`]: every decision of the farm (pieces, deadlines, give-ups,
//!   late answers), with no DDS; its tuning numbers are named and explained there.
//! - [`settings`]: how a farm works, each setting defined once (gp_node's
//!   parameters and the CLI's `--evaluators` flags).
//! - [`farm`]: [`Farm`], a [`telecube_evolve::Evaluator`]: the DDS shell
//!   around the schedule (discovery, clients, goals, answers).
//!
//! It stands on `telecube_ros` (participant, QoS, SROS2, [`telecube_ros::say`])
//! like the nodes.
//!
//! Used by `gp_node` (telecube_nodes) and by `telecube evolve/experiment
//! --evaluators` (the CLI's `evaluators` feature), so no application depends
//! on another.

pub mod farm;
pub mod schedule;
pub mod settings;

pub use farm::{Farm, FarmSettings};
