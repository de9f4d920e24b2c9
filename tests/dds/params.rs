//! `ros2 param describe` as real rclpy sees it: every parameter of every node
//! has its table's description, range and read-only flag (ros2-client patched
//! for it, patches/README.md: upstream answers "description missing" for all).

use crate::common::{rclpy, rclpy_peer, Proc};
use telecube_ros::params::{Acts, Kind, ParamTable};

#[test]
fn every_parameter_is_described_with_its_range_and_read_only_flag() {
    let Some(python) = rclpy() else { return };
    let domain = 30;
    let _world = Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &["-p", "start_paused:=true"]);
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "modules:=0-1"]);
    let _gp =
        Proc::node(env!("CARGO_BIN_EXE_gp_node"), domain, &["-p", "generations:=1", "-p", "population:=4"]);
    let got = rclpy_peer(
        &python,
        domain,
        "rclpy_describe.py",
        &["/telecube/lattice_world", "/telecube/swarm", "/telecube/gp_node"],
    );
    let tables: [(&str, ParamTable); 3] = [
        ("/telecube/lattice_world", telecube_nodes::world::PARAMS),
        ("/telecube/swarm", telecube_nodes::swarm::PARAMS),
        ("/telecube/gp_node", telecube_nodes::gp::PARAMS),
    ];
    for (node, table) in tables {
        let described = &got[node];
        let sim = &described["use_sim_time"];
        assert!(sim["description"].as_str().unwrap().contains("/clock"), "{node} use_sim_time: {sim}");
        assert_eq!(sim["type"], 1, "{node} use_sim_time is a bool");
        for p in table.params {
            let d = &described[p.name];
            assert_eq!(d["description"], p.description, "{node} {}: {got}", p.name);
            assert_eq!(d["read_only"], p.acts != Acts::Live, "{node} {}", p.name);
            match &p.kind {
                Kind::Integer(_, r) => {
                    assert_eq!(d["type"], 2, "{node} {} is an integer", p.name);
                    assert_eq!(
                        d["integer_range"],
                        serde_json::json!([[r.start(), r.end()]]),
                        "{node} {}",
                        p.name
                    );
                }
                Kind::Number(_, r) => {
                    assert_eq!(d["type"], 3, "{node} {} is a double", p.name);
                    assert_eq!(
                        d["floating_point_range"],
                        serde_json::json!([[r.start(), r.end()]]),
                        "{node} {}",
                        p.name
                    );
                }
                Kind::Text(_) => assert_eq!(d["type"], 4, "{node} {} is a string", p.name),
                Kind::Flag(_) => assert_eq!(d["type"], 1, "{node} {} is a bool", p.name),
            }
        }
    }
}
