//! `lattice_world`: the Telecube world as a ROS 2 node (telecube_nodes::world).

fn main() -> std::process::ExitCode {
    telecube_nodes::run_main(telecube_nodes::world::NODE, telecube_nodes::world::run)
}
