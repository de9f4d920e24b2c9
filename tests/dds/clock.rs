//! Simulated time: the world publishes `/clock` (rosgraph_msgs/Clock), one
//! `tick_period` per tick, and a real rclpy node with `use_sim_time` follows
//! it; the other way round, with `use_sim_time` a world stamps its markers in
//! the time an rclpy `/clock` publisher gives (ros2-client patched to read
//! `/clock` as rosgraph_msgs/Clock, patches/README.md).

use crate::common::{rclpy, rclpy_peer, Proc};

#[test]
fn an_rclpy_node_with_sim_time_follows_the_worlds_ticks() {
    let Some(python) = rclpy() else { return };
    let domain = 35;
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=0.0"]);
    let _world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &["-p", "episodes:=0", "-p", "ticks:=100000", "-p", "tick_rate:=20.0", "-p", "tick_period:=0.5"],
    );
    let got = rclpy_peer(&python, domain, "rclpy_clock.py", &["follow"]);
    let clocks: Vec<f64> = got["clocks"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let readings: Vec<f64> =
        got["readings"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(clocks.len() >= 10, "{} /clock samples in 3 s of 20 ticks/s", clocks.len());
    // Whole ticks of 0.5 s, in order.
    assert!(clocks.windows(2).all(|w| w[1] > w[0]), "{clocks:?}");
    assert!(clocks.iter().all(|c| (c * 2.0 - (c * 2.0).round()).abs() < 1e-6), "{clocks:?}");
    // The rclpy node's own clock is the world's: it advances with the ticks, 10 s of sim time per wall second.
    let (first, last) =
        (readings.iter().copied().find(|&t| t > 0.0).unwrap_or(0.0), *readings.last().unwrap());
    assert!(last - first >= 5.0, "sim time went from {first} to {last}");
    assert!((last - clocks.last().unwrap()).abs() <= 1.0, "clock {last} vs /clock {:?}", clocks.last());
}

#[test]
fn with_sim_time_the_world_stamps_in_the_time_clock_gives() {
    let Some(python) = rclpy() else { return };
    let domain = 36;
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=0.0"]);
    let _world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &["-p", "start_paused:=true", "-p", "publish_clock:=false", "-p", "use_sim_time:=true"],
    );
    let got = rclpy_peer(&python, domain, "rclpy_clock.py", &["drive", "/telecube"]);
    assert_eq!(got["stepped"], true, "{got}");
    // Before the first /clock the world's time is rcl's 0, so a reader that
    // matched early may see markers stamped 0 first; after it, every stamp is
    // the clock's, the stepped tick's included.
    let stamps: Vec<f64> = got["stamps"].as_array().unwrap().iter().map(|s| s.as_f64().unwrap()).collect();
    assert!(
        stamps.last().is_some_and(|s| (s - 42.5).abs() < 1e-6),
        "no markers at 42.5 after the step: {got}"
    );
    let first_clocked = stamps.iter().position(|s| (s - 42.5).abs() < 1e-6).unwrap_or(stamps.len());
    assert!(stamps[..first_clocked].iter().all(|s| *s == 0.0), "{got}");
    assert!(stamps[first_clocked..].iter().all(|s| (s - 42.5).abs() < 1e-6), "{got}");
    // A reader that joins once /clock runs gets the latched markers in its time:
    // the paused world stamped them again when the clock moved.
    let latched: Vec<f64> = got["latched"].as_array().unwrap().iter().map(|s| s.as_f64().unwrap()).collect();
    assert!(!latched.is_empty() && latched.iter().all(|s| (s - 42.5).abs() < 1e-6), "{got}");
}
