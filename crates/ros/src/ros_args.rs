//! The ROS 2 command-line conventions a node honours: everything after
//! `--ros-args` (up to `--`): `-r __ns:=/ns`, `-r __node:=name`, `-p name:=value`,
//! `--params-file FILE` (sections named as rcl matches them against the node's
//! fully qualified name, then `ros__parameters:`), and `--log-level LEVEL`.
//! Parameter values are YAML scalars, as in rcl.

use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;

/// The namespace of a node started without `-r __ns:=`.
pub const DEFAULT_NAMESPACE: &str = "/telecube";

/// A parameter value as the command line or a params file gives it.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
}

impl Value {
    /// Reads a YAML scalar the way rcl does: true/false, integers, floats, else a string.
    /// A number with `_` in it is YAML 1.1's (`1_0` is 10) but not rcl's
    /// (strtol and strtod stop at the `_`): it is a string, as in rcl.
    pub fn parse(text: &str) -> Value {
        if text.contains('_') {
            return Value::String(text.to_string());
        }
        match serde_yaml_ng::from_str::<serde_yaml_ng::Value>(text) {
            Ok(v) => Value::from_yaml(&v).unwrap_or_else(|| Value::String(text.to_string())),
            Err(_) => Value::String(text.to_string()),
        }
    }

    fn from_yaml(v: &serde_yaml_ng::Value) -> Option<Value> {
        use serde_yaml_ng::Value as Y;
        match v {
            Y::Bool(b) => Some(Value::Bool(*b)),
            Y::Number(n) => n.as_i64().map(Value::Integer).or_else(|| n.as_f64().map(Value::Double)),
            Y::String(s) => Some(Value::String(s.clone())),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Integer(i) => Some(*i),
            _ => None,
        }
    }

    /// A number (integers convert).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Double(d) => Some(*d),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }

    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Value::Bool(b) => Some(*b),
            _ => None,
        }
    }
}

/// What `--ros-args` said.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    pub node_name: Option<String>,
    pub namespace: Option<String>,
    /// Topic remappings `from:=to`.
    pub remaps: Vec<(String, String)>,
    /// Parameters: params files first, then `-p` (later wins, as in rcl).
    pub params: BTreeMap<String, Value>,
    pub log_level: Option<String>,
    /// `--enclave`: the SROS2 enclave (`crate::security`).
    pub enclave: Option<String>,
}

impl RosArgs {
    /// The node's fully qualified name (`/telecube/swarm`): its namespace
    /// (`-r __ns:=`, else [`DEFAULT_NAMESPACE`]) and name (`-r __node:=`, else `node`).
    pub fn fully_qualified_name(&self, node: &str) -> String {
        let ns = self.namespace.as_deref().unwrap_or(DEFAULT_NAMESPACE).trim_end_matches('/');
        let ns = if ns.starts_with('/') || ns.is_empty() { ns.to_string() } else { format!("/{ns}") };
        format!("{ns}/{}", self.node_name.as_deref().unwrap_or(node))
    }

    /// Parses the whole command line; arguments outside `--ros-args` are returned apart.
    pub fn parse(args: impl IntoIterator<Item = String>, node: &str) -> Result<(RosArgs, Vec<String>)> {
        let mut out = RosArgs::default();
        let mut rest = Vec::new();
        let mut files = Vec::new();
        let mut cli_params = Vec::new();
        let mut it = args.into_iter().peekable();
        let mut in_ros = false;
        while let Some(a) = it.next() {
            if a == "--ros-args" {
                in_ros = true;
                continue;
            }
            if !in_ros {
                rest.push(a);
                continue;
            }
            let mut value = |flag: &str| it.next().with_context(|| format!("{flag} needs a value"));
            match a.as_str() {
                "--" => in_ros = false,
                "-r" | "--remap" => {
                    let v = value(&a)?;
                    let (from, to) =
                        v.split_once(":=").with_context(|| format!("-r {v}: expected from:=to"))?;
                    let from = from.rsplit_once(':').map_or(from, |(n, f)| if n == node { f } else { from });
                    match from {
                        "__ns" => out.namespace = Some(to.to_string()),
                        "__node" | "__name" => out.node_name = Some(to.to_string()),
                        _ => out.remaps.push((from.to_string(), to.to_string())),
                    }
                }
                "-p" | "--param" => {
                    let v = value(&a)?;
                    let (name, val) =
                        v.split_once(":=").with_context(|| format!("-p {v}: expected name:=value"))?;
                    cli_params.push((name.to_string(), Value::parse(val)));
                }
                "--params-file" => files.push(value(&a)?),
                "--log-level" => out.log_level = Some(value(&a)?),
                "-e" | "--enclave" => out.enclave = Some(value(&a)?),
                other => bail!("unknown ROS argument {other:?}"),
            }
        }
        let fqn = out.fully_qualified_name(node);
        for f in files {
            let text = std::fs::read_to_string(&f).with_context(|| format!("cannot read params file {f}"))?;
            out.params.extend(params_file(&text, &fqn).with_context(|| format!("params file {f}"))?);
        }
        out.params.extend(cli_params);
        Ok((out, rest))
    }
}

/// Whether a params file's section `key` applies to the node named `fqn`
/// (`/telecube/swarm`), as ROS 2's client libraries decide (rclcpp's
/// `parameter_map_from`; rclpy alike): a key without a leading `/` gets one (`swarm:` is the node
/// `/swarm`, in no namespace), `/*` stands for one name and `/**` for any
/// number of them (`/**:` every node, `/**/swarm:` a `swarm` in any
/// namespace, `/telecube/*:` every node in `/telecube`), and the whole name must match.
pub fn section_applies(key: &str, fqn: &str) -> bool {
    let key = if key.starts_with('/') { key.to_string() } else { format!("/{key}") };
    // rclcpp turns `/*` into `(/\w+)` and matches the result as a regular
    // expression, so `/**` is `(/\w+)*`. The rest is matched as text here:
    // valid names hold only word characters and `/`, where the two agree.
    let mut pattern = String::from("^");
    let mut rest = key.as_str();
    while !rest.is_empty() {
        if let Some(after) = rest.strip_prefix("/**") {
            pattern.push_str(r"(/\w+)*");
            rest = after;
        } else if let Some(after) = rest.strip_prefix("/*") {
            pattern.push_str(r"(/\w+)");
            rest = after;
        } else {
            let c = rest.chars().next().unwrap_or('/');
            pattern.push_str(&regex::escape(&c.to_string()));
            rest = &rest[c.len_utf8()..];
        }
    }
    pattern.push('$');
    regex::Regex::new(&pattern).is_ok_and(|re| re.is_match(fqn))
}

/// The parameters a params file gives the node named `fqn`: those of every
/// section that applies to it ([`section_applies`]), in the file's order;
/// nested maps flatten with dots.
pub fn params_file(text: &str, fqn: &str) -> Result<BTreeMap<String, Value>> {
    telecube_program::yaml_depth::check_yaml_nesting(text).map_err(anyhow::Error::msg)?;
    let doc: serde_yaml_ng::Value = serde_yaml_ng::from_str(text)?;
    let map = doc.as_mapping().context("a params file is a map of node names")?;
    let mut out = BTreeMap::new();
    for (key, body) in map {
        let key = key.as_str().context("node names are strings")?;
        if !section_applies(key, fqn) {
            continue;
        }
        let params =
            body.get("ros__parameters").with_context(|| format!("{key}: expected a ros__parameters: map"))?;
        flatten("", params, &mut out)?;
    }
    Ok(out)
}

fn flatten(prefix: &str, v: &serde_yaml_ng::Value, out: &mut BTreeMap<String, Value>) -> Result<()> {
    let map = v.as_mapping().context("ros__parameters must be a map")?;
    for (k, v) in map {
        let k = k.as_str().context("parameter names are strings")?;
        let name = if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
        if v.is_mapping() {
            flatten(&name, v, out)?;
        } else if let Some(value) = Value::from_yaml(v) {
            out.insert(name, value);
        } else {
            bail!("parameter {name}: arrays and nulls are not supported here");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn ros_args_are_parsed_and_the_rest_kept() {
        let (r, rest) = RosArgs::parse(
            args("gp_node --verbose --ros-args -r __ns:=/lab -r gp_node:__node:=breeder -p seed:=7 -p task:=t.yaml -p fast:=true --log-level debug -- extra"),
            "gp_node",
        )
        .unwrap();
        assert_eq!(rest, args("gp_node --verbose extra"));
        assert_eq!(r.namespace.as_deref(), Some("/lab"));
        assert_eq!(r.node_name.as_deref(), Some("breeder"));
        assert_eq!(r.params["seed"], Value::Integer(7));
        assert_eq!(r.params["task"], Value::String("t.yaml".into()));
        assert_eq!(r.params["fast"], Value::Bool(true));
        assert_eq!(r.log_level.as_deref(), Some("debug"));
        assert!(RosArgs::parse(args("x --ros-args -p seed"), "x").is_err());
        assert!(RosArgs::parse(args("x --ros-args --bogus"), "x").is_err());
        // As rcl reads them: `1_0` is text (a wrong type for a number), not 10.
        assert_eq!(Value::parse("1_0"), Value::String("1_0".into()));
        assert_eq!(Value::parse("10"), Value::Integer(10));
        assert_eq!(Value::parse("-2.5"), Value::Double(-2.5));
    }

    #[test]
    fn params_files_select_this_node() {
        let text = "/**:\n  ros__parameters:\n    seed: 3\n/**/gp_node:\n  ros__parameters:\n    gp: {population: 20}\nother:\n  ros__parameters:\n    seed: 9\n";
        let p = params_file(text, "/telecube/gp_node").unwrap();
        assert_eq!(p["seed"], Value::Integer(3));
        assert_eq!(p["gp.population"], Value::Integer(20));
        assert!(params_file("/**/gp_node: {}\n", "/telecube/gp_node").is_err());
        // 100,000 brackets hung a node in the YAML scanner for over 20 s: refused before parsing.
        let deep = format!("/**:\n  ros__parameters:\n    seed: {}\n", "[".repeat(100_000));
        let e = params_file(&deep, "/telecube/gp_node").unwrap_err().to_string();
        assert!(e.contains("100000 brackets deep; the limit is 128"), "{e}");
    }

    #[test]
    fn sections_match_as_in_rcl() {
        // (key, fully qualified name, applies) as rclcpp's parameter_map_from decides.
        for (key, fqn, applies) in [
            ("/**", "/telecube/swarm", true),
            ("/**", "/swarm", true),
            ("swarm", "/swarm", true),
            ("swarm", "/telecube/swarm", false),
            ("/telecube/swarm", "/telecube/swarm", true),
            ("/telecube/swarm", "/lab/swarm", false),
            ("/**/swarm", "/telecube/swarm", true),
            ("/**/swarm", "/a/b/swarm", true),
            ("/**/swarm", "/swarm", true),
            ("/**/swarm", "/telecube/swarm2", false),
            ("/telecube/*", "/telecube/swarm", true),
            ("/telecube/*", "/telecube/a/swarm", false),
            ("/*/swarm", "/telecube/swarm", true),
            ("/*/swarm", "/swarm", false),
        ] {
            assert_eq!(section_applies(key, fqn), applies, "{key} for {fqn}");
        }
        let (renamed, _) =
            RosArgs::parse(args("x --ros-args -r __ns:=/lab -r __node:=breeder"), "gp_node").unwrap();
        assert_eq!(renamed.fully_qualified_name("gp_node"), "/lab/breeder");
        let (plain, _) = RosArgs::parse(args("x"), "gp_node").unwrap();
        assert_eq!(plain.fully_qualified_name("gp_node"), "/telecube/gp_node");
    }
}
