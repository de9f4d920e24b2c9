//! The ROS 2 conventions every Telecube participant keeps: the DDS domain from
//! `ROS_DOMAIN_ID`, a participant secured as SROS2 says, rclpy's QoS profiles,
//! and [`say`].

use anyhow::{Context as _, Result};
use ros2_client::{
    qos::{Durability, History, WhenFull},
    ros2, rosout, QosProfile, RosoutRaw,
};
pub use telecube_msgs::recording::OfferedQos;

/// The DDS domain from `ROS_DOMAIN_ID` (0 when unset), checked as ROS does.
pub fn domain_id() -> Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if !v.trim().is_empty() => {
            let id: u16 = v.trim().parse().with_context(|| format!("ROS_DOMAIN_ID={v} is not a number"))?;
            anyhow::ensure!(id <= 232, "ROS_DOMAIN_ID={id} is out of range (0..=232)");
            Ok(id)
        }
        _ => Ok(0),
    }
}

/// A participant on the domain `ROS_DOMAIN_ID` names, secured as `security` says.
pub fn context(security: &crate::security::Security) -> Result<ros2_client::Context> {
    let options = security.options(ros2_client::ContextOptions::new().domain_id(domain_id()?))?;
    ros2_client::Context::with_options(options).map_err(|e| match security.describe() {
        Some(how) => anyhow::anyhow!("joining the DDS domain {how}: {e:?}"),
        None => anyhow::anyhow!("joining the DDS domain: {e:?}"),
    })
}

/// The DDS profile of what a writer offers ([`OfferedQos`], which a
/// recording writes down too): reliable, transient local or volatile, keep-last.
pub fn offered(qos: OfferedQos) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(if qos.transient_local { Durability::TransientLocal } else { Durability::Volatile })
        .history(History::KeepLast { depth: qos.depth as usize })
}

/// For data that flows (per-tick topics, statistics): reliable, volatile, keep-last `depth`.
pub fn data_qos(depth: usize) -> QosProfile {
    offered(OfferedQos::volatile(u32::try_from(depth).unwrap_or(u32::MAX)))
}

/// For what a late subscriber must still get (winners, the world's state):
/// reliable, transient-local, keep-last 1.
pub fn latched_qos() -> QosProfile {
    offered(OfferedQos::LATCHED)
}

/// Says `text` on the console and on /rosout at `level`: info on stdout (the
/// lines scripts and tests read), warnings and errors on stderr, debug in the
/// log only.
pub fn say(node: &impl RosoutRaw, level: ros2::LogLevel, text: &str) {
    match level {
        ros2::LogLevel::Debug => log::debug!("{text}"),
        ros2::LogLevel::Info => println!("{text}"),
        _ => eprintln!("{text}"),
    }
    rosout!(*node, level, "{text}");
}
