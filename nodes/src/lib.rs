//! The Telecube ROS 2 nodes: each role is a folder here, a [`lifecycle::Role`],
//! and each executable in `src/bin/` runs one through [`lifecycle::main`],
//! as `crates/cli/src/commands/` does for the `telecube` command.
//!
//! - [`lifecycle`]: the one order every node keeps: parameters, settings,
//!   start, loop, finish.
//! - [`world`]: `lattice_world`, the tick loop around the pure world.
//! - [`swarm`]: `module_swarm`, one task per module.
//! - [`gp`]: `gp_node`, the GP engine publishing statistics and winners; the
//!   only role that uses the farm (`telecube_farm`, which `telecube
//!   --evaluators` uses too).
//! - [`evaluator`]: `evaluator`, fitness evaluation as a ROS 2 action.
//! - [`stamp`]: (episode, tick). The world as RViz2 markers is `telecube_msgs::markers`.
//!
//! What every node stands on (`--ros-args`, parameter tables, file roots, the
//! participant, QoS, logging, SROS2) is the crate `telecube_ros`. The pure
//! crates (program, world, evolve) know nothing of DDS; conversions between
//! their types and messages live in `telecube_msgs::protocol`.

pub mod evaluator;
pub mod gp;
pub mod lifecycle;
pub mod stamp;
pub mod swarm;
pub mod world;

#[cfg(test)]
mod tables_tests {
    //! Each node's parameter table against the params files that set them and
    //! the docs that list them: neither can drift from the table.

    use ros2_client::ParameterValue;
    use telecube_ros::params::ParamTable;

    const TABLES: [(&str, ParamTable); 4] = [
        ("lattice_world", crate::world::PARAMS),
        ("swarm", crate::swarm::PARAMS),
        ("gp_node", crate::gp::PARAMS),
        ("evaluator", crate::evaluator::PARAMS),
    ];

    fn read(rel: &str) -> String {
        std::fs::read_to_string(format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))).unwrap()
    }

    /// A params file's section for `node`: exactly the table's parameters, each a value of its type.
    fn check_section(file: &str, yaml: &serde_yaml_ng::Value, node: &str, table: ParamTable) {
        let params =
            yaml[node]["ros__parameters"].as_mapping().unwrap_or_else(|| panic!("{file}: no {node}:"));
        let mut names: Vec<&str> = params.keys().filter_map(|k| k.as_str()).collect();
        names.sort_unstable();
        let mut expected: Vec<&str> = table
            .params
            .iter()
            .filter(|p| p.acts != telecube_ros::params::Acts::Reported)
            .map(|p| p.name)
            .collect();
        expected.sort_unstable();
        assert_eq!(names, expected, "{file}: {node}'s parameters");
        for (k, v) in params {
            let spec = table.spec(k.as_str().unwrap()).unwrap();
            let value = match v {
                serde_yaml_ng::Value::Bool(b) => ParameterValue::Boolean(*b),
                serde_yaml_ng::Value::Number(n) if n.is_i64() => ParameterValue::Integer(n.as_i64().unwrap()),
                serde_yaml_ng::Value::Number(n) => ParameterValue::Double(n.as_f64().unwrap()),
                serde_yaml_ng::Value::String(s) => ParameterValue::String(s.clone()),
                other => panic!("{file}: {node}.{}: {other:?}", spec.name),
            };
            spec.accept(&value).unwrap_or_else(|e| panic!("{file}: {node}: {e}"));
        }
    }

    #[test]
    fn every_params_file_sets_every_parameter_with_a_value_of_its_type() {
        for task in ["tunnel", "filter", "sort"] {
            let file = format!("params/nodes/{task}.yaml");
            let yaml: serde_yaml_ng::Value = serde_yaml_ng::from_str(&read(&file)).unwrap();
            // Sections as rcl matches them: each node in any namespace.
            for (node, table) in &TABLES[..3] {
                check_section(&file, &yaml, &format!("/**/{node}"), *table);
            }
        }
        // The GP node's own file (its tests use it) holds only its section.
        let file = "params/nodes/gp_node.yaml";
        let yaml: serde_yaml_ng::Value = serde_yaml_ng::from_str(&read(file)).unwrap();
        check_section(file, &yaml, "/**/gp_node", crate::gp::PARAMS);
        // The evaluator's names are unique per process: its file sets every node (`/**`).
        let file = "params/nodes/evaluator.yaml";
        let yaml: serde_yaml_ng::Value = serde_yaml_ng::from_str(&read(file)).unwrap();
        check_section(file, &yaml, "/**", crate::evaluator::PARAMS);
    }

    /// Regenerates the tables for docs/NODES.md:
    /// `cargo test -p telecube_nodes print_parameter_tables -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn print_parameter_tables() {
        for (node, table) in TABLES {
            println!("<!-- table {node} -->\n{}", table.markdown());
        }
    }

    #[test]
    fn the_docs_show_every_table_as_it_is() {
        let docs = read("docs/NODES.md");
        for (node, table) in TABLES {
            let md = table.markdown();
            assert!(docs.contains(&md), "docs/NODES.md lacks {node}'s table as it is now:\n\n{md}");
        }
    }
}
