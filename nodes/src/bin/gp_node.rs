//! `gp_node`: the GP engine as a ROS 2 node (telecube_nodes::gp).

fn main() -> std::process::ExitCode {
    telecube_nodes::lifecycle::main::<telecube_nodes::gp::GpNode>()
}
