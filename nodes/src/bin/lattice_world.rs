//! `lattice_world`: the Telecube world as a ROS 2 node (telecube_nodes::world).

fn main() -> std::process::ExitCode {
    telecube_nodes::lifecycle::main::<telecube_nodes::world::World>()
}
