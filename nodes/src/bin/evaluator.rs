//! `evaluator`: fitness evaluation as a ROS 2 action (telecube_nodes::evaluator).

fn main() -> std::process::ExitCode {
    telecube_nodes::run_main(&telecube_nodes::evaluator::default_name(), telecube_nodes::evaluator::run)
}
