//! End-to-end runs of the node suite over real DDS: real processes talking
//! through rustdds on loopback, with real ROS 2 Jazzy rclpy as the second node
//! where one is needed. They run only inside a private network namespace with
//! loopback only (`./.ci/test` makes one; DDS discovery must never leave the
//! machine), and skip elsewhere unless TELECUBE_REQUIRE_INTEROP=1.

mod clock;
mod common;
mod evaluators;
mod faults;
mod gp_node;
mod hosts;
mod launch;
mod live_view;
mod params;
mod recording;
mod refusals;
mod replies;
mod ros_user;
#[cfg(feature = "security")]
mod security;
mod soak;
mod swarm;
mod vendors;
