//! `module_swarm`: Telecube modules as ROS 2 tasks, one per module (telecube_nodes::swarm).

fn main() -> std::process::ExitCode {
    telecube_nodes::lifecycle::main::<telecube_nodes::swarm::Swarm>()
}
