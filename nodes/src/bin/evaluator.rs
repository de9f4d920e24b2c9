//! `evaluator`: fitness evaluation as a ROS 2 action (telecube_nodes::evaluator).

fn main() -> std::process::ExitCode {
    telecube_nodes::lifecycle::main::<telecube_nodes::evaluator::Evaluator>()
}
