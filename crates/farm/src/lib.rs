//! Fitness evaluation over the ROS 2 graph: a GP's batches split over this
//! host's cores and every `evaluator` node (telecube_msgs/action/Evaluate) on
//! the domain.
//!
//! - [`schedule`]: every decision of the farm (pieces, deadlines, give-ups,
//!   late answers), with no DDS; its tuning numbers are named and explained there.
//! - [`farm`]: [`Farm`], a [`telecube_evolve::Evaluator`]: the DDS shell
//!   around the schedule (discovery, clients, goals, answers).
//! - [`ros`]: the ROS 2 conventions it shares with the nodes: the domain
//!   from `ROS_DOMAIN_ID`, rclpy's QoS profiles, [`ros::say`], the action type,
//!   [`ros::context`] (a participant, secured as [`security`] says: SROS2).
//!
//! Used by `gp_node` (telecube_nodes) and by `telecube evolve/experiment
//! --evaluators` (the CLI's `evaluators` feature), so no application depends
//! on another.

pub mod farm;
pub mod ros;
pub mod schedule;
pub mod security;

pub use farm::{Farm, FarmSettings};
