//! `module_swarm`: Telecube modules as ROS 2 tasks, one per module (telecube_nodes::swarm).

fn main() -> std::process::ExitCode {
    telecube_nodes::run_main(telecube_nodes::swarm::NODE, telecube_nodes::swarm::run)
}
