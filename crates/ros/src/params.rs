//! Each node's parameters, declared once in a table ([`ParamSpec`]): name,
//! type, default, range, whether it acts at run time, and a description.
//!
//! The table drives everything a parameter goes through: reading the values
//! `--ros-args` and params files gave ([`ParamTable::read`], with the type and
//! range checked), declaring them on the node with their ROS descriptors (so
//! `ros2 param describe` shows the description, the range and read-only for
//! start-up parameters; ros2-client is patched for it, see patches/README.md),
//! and refusing a run-time change of a start-up parameter or a value out of
//! range ([`ParamTable::check`]). A test holds each table against
//! `params/nodes/*.yaml` and docs/NODES.md.
//!
//! Invariant: no parameter name is written outside its node's table but where
//! its value is read (`values.text("task")`), which fails for a name not in it.

use crate::ros_args::Value;
use anyhow::{bail, Result};
use ros2_client::{NodeOptions, NumericRange, ParameterDescriptor, ParameterType, ParameterValue};
use std::collections::BTreeMap;
use std::ops::RangeInclusive;

/// The parameter every ROS 2 node has, for simulated time (`/clock`).
pub const USE_SIM_TIME: &str = "use_sim_time";

/// A parameter's type, default and range.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// Text; a number or boolean given for it is read as its text
    /// (`-p program:=0.0` is the program `0.0`).
    Text(&'static str),
    /// An integer within the range.
    Integer(i64, RangeInclusive<i64>),
    /// A number within the range (integers are accepted).
    Number(f64, RangeInclusive<f64>),
    Flag(bool),
}

/// When a parameter acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Acts {
    /// Read once at start-up: declared read-only, changes refused with a reason.
    AtStartup,
    /// Set at run time and acted on (the node's set action).
    Live,
    /// Set by the node to say what it does (the swarm's `program_source`):
    /// read-only to everyone else, never given.
    Reported,
}

/// One parameter of a node.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: Kind,
    pub acts: Acts,
    pub description: &'static str,
}

/// A node's parameters.
#[derive(Clone, Copy, Debug)]
pub struct ParamTable {
    pub node: &'static str,
    pub params: &'static [ParamSpec],
    /// Said when a start-up parameter's change is refused: what to do instead.
    pub restart_hint: &'static str,
}

/// The values of a node's parameters: every parameter of its table, given or default.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(BTreeMap<&'static str, ParameterValue>);

/// One row of a table: `param("seed", Integer(1, 0..=100), AtStartup, "run seed")`.
pub const fn param(name: &'static str, kind: Kind, acts: Acts, description: &'static str) -> ParamSpec {
    ParamSpec { name, kind, acts, description }
}

impl ParamSpec {
    pub fn default_value(&self) -> ParameterValue {
        match &self.kind {
            Kind::Text(t) => ParameterValue::String(t.to_string()),
            Kind::Integer(i, _) => ParameterValue::Integer(*i),
            Kind::Number(x, _) => ParameterValue::Double(*x),
            Kind::Flag(b) => ParameterValue::Boolean(*b),
        }
    }

    /// The value as this parameter's type, or why it is not one.
    pub fn accept(&self, value: &ParameterValue) -> Result<ParameterValue, String> {
        let name = self.name;
        match (&self.kind, value) {
            (Kind::Text(_), ParameterValue::String(_)) => Ok(value.clone()),
            (Kind::Text(_), ParameterValue::Integer(i)) => Ok(ParameterValue::String(i.to_string())),
            (Kind::Text(_), ParameterValue::Double(d)) => Ok(ParameterValue::String(format!("{d:?}"))),
            (Kind::Text(_), ParameterValue::Boolean(b)) => Ok(ParameterValue::String(b.to_string())),
            (Kind::Integer(_, r), ParameterValue::Integer(i)) if r.contains(i) => Ok(value.clone()),
            (Kind::Integer(_, r), ParameterValue::Integer(i)) => {
                Err(format!("{name} must be an integer from {} to {}, got {i}", r.start(), r.end()))
            }
            (Kind::Number(..), ParameterValue::Integer(i)) => self.accept(&ParameterValue::Double(*i as f64)),
            (Kind::Number(_, r), ParameterValue::Double(x)) if r.contains(x) => Ok(value.clone()),
            (Kind::Number(_, r), ParameterValue::Double(x)) => {
                Err(format!("{name} must be a number from {} to {}, got {x}", r.start(), r.end()))
            }
            (Kind::Flag(_), ParameterValue::Boolean(_)) => Ok(value.clone()),
            (Kind::Text(_), _) => Err(format!("{name} must be a string")),
            (Kind::Integer(..), _) => Err(format!("{name} must be an integer")),
            (Kind::Number(..), _) => Err(format!("{name} must be a number")),
            (Kind::Flag(_), _) => Err(format!("{name} must be true or false")),
        }
    }

    /// The type's name as ROS 2 says it (`ros2 param describe`).
    pub fn type_name(&self) -> &'static str {
        match self.kind {
            Kind::Text(_) => "string",
            Kind::Integer(..) => "integer",
            Kind::Number(..) => "double",
            Kind::Flag(_) => "bool",
        }
    }

    /// What `ros2 param describe` shows.
    pub fn descriptor(&self) -> ParameterDescriptor {
        let (param_type, range) = match &self.kind {
            Kind::Text(_) => (ParameterType::String, NumericRange::NotSpecified),
            Kind::Integer(_, r) => (
                ParameterType::Integer,
                NumericRange::IntegerRange { from_value: *r.start(), to_value: *r.end(), step: 0 },
            ),
            Kind::Number(_, r) => (
                ParameterType::Double,
                NumericRange::FloatingPointRange { from_value: *r.start(), to_value: *r.end(), step: 0.0 },
            ),
            Kind::Flag(_) => (ParameterType::Bool, NumericRange::NotSpecified),
        };
        ParameterDescriptor {
            name: self.name.to_string(),
            param_type,
            description: self.description.to_string(),
            additional_constraints: match self.acts {
                Acts::AtStartup => "read at start-up only".to_string(),
                Acts::Live => "acts at run time".to_string(),
                Acts::Reported => "set by the node".to_string(),
            },
            read_only: self.acts != Acts::Live,
            dynamic_typing: false,
            range,
        }
    }
}

impl ParamTable {
    pub fn spec(&self, name: &str) -> Option<&'static ParamSpec> {
        self.params.iter().find(|p| p.name == name)
    }

    /// Every parameter's value: as given (`-p`, params files, `--name value`),
    /// else its default. A given value of the wrong type or out of range is an
    /// error; a name not in the table is ignored with a warning (ROS itself
    /// sets `use_sim_time`), and a reported one's value with a note.
    pub fn read(&self, given: &BTreeMap<String, Value>) -> Result<Values> {
        for name in given.keys() {
            if self.spec(name).is_none() && name != USE_SIM_TIME {
                log::warn!("{}: ignoring unknown parameter {name}", self.node);
            }
        }
        let mut values = BTreeMap::new();
        // ROS's own: every node has it (ros2-client keeps it); given, it is declared so.
        match given.get(USE_SIM_TIME) {
            Some(Value::Bool(b)) => {
                values.insert(USE_SIM_TIME, ParameterValue::Boolean(*b));
            }
            Some(_) => bail!("parameter {USE_SIM_TIME} must be true or false"),
            None => {}
        }
        for p in self.params {
            let value = match given.get(p.name) {
                // `ros2 param dump` writes it with the rest: a dumped file
                // starts the node again, and the node says what it does anew.
                Some(_) if p.acts == Acts::Reported => {
                    log::info!(
                        "{}: parameter {} is set by the node; the value given is ignored",
                        self.node,
                        p.name
                    );
                    p.default_value()
                }
                None => p.default_value(),
                Some(v) => p.accept(&to_parameter(v)).map_err(|e| anyhow::anyhow!("parameter {e}"))?,
            };
            values.insert(p.name, value);
        }
        Ok(Values(values))
    }

    /// Node options declaring every parameter with `values` and its descriptor.
    pub fn declare(&self, values: &Values, mut options: NodeOptions) -> NodeOptions {
        if let Some(sim) = values.0.get(USE_SIM_TIME) {
            options = options.declare_parameter(USE_SIM_TIME, sim.clone());
        }
        options = options.describe_parameter(use_sim_time_descriptor());
        for p in self.params {
            let value = values.0.get(p.name).cloned().unwrap_or_else(|| p.default_value());
            options = options.declare_parameter(p.name, value).describe_parameter(p.descriptor());
        }
        options
    }

    /// Whether a set of `name` to `value` may go ahead: the type and range
    /// right, and no change of a start-up parameter (`started` holds the
    /// values read at start-up). The node's own validator checks meaning
    /// (a program that parses) after this.
    ///
    /// Every set comes here, a wrong type and an unknown name included (the
    /// node allows undeclared names in ros2-client only so that this check,
    /// which says its refusals, sees them): a set keeps the parameter's type,
    /// as in rclcpp (an integer for a double is refused).
    pub fn check(&self, started: &Values, name: &str, value: &ParameterValue) -> Result<(), String> {
        let Some(spec) = self.spec(name) else {
            if name == USE_SIM_TIME {
                return Ok(()); // ros2-client's own, checked there (a bool)
            }
            return Err(format!("{} has no parameter {name} (ros2 param list shows them)", self.node));
        };
        let given = type_name(value);
        if given != spec.type_name() {
            return Err(format!(
                "{name} is of type {}, setting it to {given} is not allowed",
                spec.type_name()
            ));
        }
        let value = spec.accept(value)?;
        if spec.acts == Acts::AtStartup && started.0.get(name) != Some(&value) {
            return Err(format!("{name} is read at start-up only; {}", self.restart_hint));
        }
        if spec.acts == Acts::Reported {
            return Err(format!("{name} is read-only: the node sets it to say what it does"));
        }
        Ok(())
    }

    /// The table as docs/NODES.md shows it.
    pub fn markdown(&self) -> String {
        let mut md = String::from(
            "| parameter | type | default | range | acts | description |\n|---|---|---|---|---|---|\n",
        );
        for p in self.params {
            let (ty, default, range) = match &p.kind {
                Kind::Text(t) => ("string", format!("`{t:?}`"), String::new()),
                Kind::Integer(i, r) => ("integer", format!("`{i}`"), format!("{} to {}", r.start(), r.end())),
                Kind::Number(x, r) => {
                    ("double", format!("`{x:?}`"), format!("{:?} to {:?}", r.start(), r.end()))
                }
                Kind::Flag(b) => ("bool", format!("`{b}`"), String::new()),
            };
            let acts = match p.acts {
                Acts::AtStartup => "start-up",
                Acts::Live => "live",
                Acts::Reported => "read-only",
            };
            md.push_str(&format!(
                "| `{}` | {ty} | {default} | {range} | {acts} | {} |\n",
                p.name, p.description
            ));
        }
        md
    }
}

/// `use_sim_time` as every node has it (ros2-client keeps it; rclcpp describes it alike).
fn use_sim_time_descriptor() -> ParameterDescriptor {
    ParameterDescriptor {
        name: USE_SIM_TIME.to_string(),
        param_type: ParameterType::Bool,
        description: "true: the node's clock is simulated time from /clock (the world's); false: wall time"
            .to_string(),
        additional_constraints: "acts at run time".to_string(),
        read_only: false,
        dynamic_typing: false,
        range: NumericRange::NotSpecified,
    }
}

/// A value's type as ROS 2 names it.
fn type_name(value: &ParameterValue) -> &'static str {
    match value {
        ParameterValue::NotSet => "not set",
        ParameterValue::Boolean(_) => "bool",
        ParameterValue::Integer(_) => "integer",
        ParameterValue::Double(_) => "double",
        ParameterValue::String(_) => "string",
        ParameterValue::ByteArray(_) => "byte array",
        ParameterValue::BooleanArray(_) => "bool array",
        ParameterValue::IntegerArray(_) => "integer array",
        ParameterValue::DoubleArray(_) => "double array",
        ParameterValue::StringArray(_) => "string array",
    }
}

fn to_parameter(v: &Value) -> ParameterValue {
    match v {
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Integer(i) => ParameterValue::Integer(*i),
        Value::Double(d) => ParameterValue::Double(*d),
        Value::String(s) => ParameterValue::String(s.clone()),
    }
}

impl Values {
    /// The value of `name`, if the table has it.
    pub fn value(&self, name: &str) -> Option<&ParameterValue> {
        self.0.get(name)
    }

    fn get(&self, name: &str) -> Result<&ParameterValue> {
        match self.0.get(name) {
            Some(v) => Ok(v),
            None => bail!("parameter {name} is not in the node's table"),
        }
    }

    pub fn text(&self, name: &str) -> Result<String> {
        match self.get(name)? {
            ParameterValue::String(s) => Ok(s.clone()),
            _ => bail!("parameter {name} is not text"),
        }
    }

    pub fn integer(&self, name: &str) -> Result<i64> {
        match self.get(name)? {
            ParameterValue::Integer(i) => Ok(*i),
            _ => bail!("parameter {name} is not an integer"),
        }
    }

    /// An integer parameter as the type it counts in (the table's range keeps it in range).
    pub fn count<T: TryFrom<i64>>(&self, name: &str) -> Result<T> {
        let i = self.integer(name)?;
        T::try_from(i).map_err(|_| anyhow::anyhow!("parameter {name} = {i} is out of range"))
    }

    pub fn number(&self, name: &str) -> Result<f64> {
        match self.get(name)? {
            ParameterValue::Double(x) => Ok(*x),
            _ => bail!("parameter {name} is not a number"),
        }
    }

    pub fn seconds(&self, name: &str) -> Result<std::time::Duration> {
        Ok(std::time::Duration::from_secs_f64(self.number(name)?))
    }

    pub fn flag(&self, name: &str) -> Result<bool> {
        match self.get(name)? {
            ParameterValue::Boolean(b) => Ok(*b),
            _ => bail!("parameter {name} is not true or false"),
        }
    }

    /// The same values with `name` set (a start-up value the node derived, such
    /// as the swarm's module list, so `ros2 param get` shows what it runs).
    pub fn with(mut self, name: &'static str, value: ParameterValue) -> Values {
        self.0.insert(name, value);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE: ParamTable = ParamTable {
        node: "test",
        params: &[
            ParamSpec {
                name: "task",
                kind: Kind::Text("t.yaml"),
                acts: Acts::AtStartup,
                description: "the task",
            },
            ParamSpec {
                name: "seed",
                kind: Kind::Integer(1, 0..=100),
                acts: Acts::AtStartup,
                description: "s",
            },
            ParamSpec {
                name: "rate",
                kind: Kind::Number(0.5, 0.0..=10.0),
                acts: Acts::Live,
                description: "r",
            },
            ParamSpec { name: "on", kind: Kind::Flag(false), acts: Acts::Live, description: "o" },
            ParamSpec { name: "doing", kind: Kind::Text(""), acts: Acts::Reported, description: "d" },
        ],
        restart_hint: "restart it",
    };

    fn given(pairs: &[(&str, Value)]) -> BTreeMap<String, Value> {
        pairs.iter().map(|(n, v)| (n.to_string(), v.clone())).collect()
    }

    #[test]
    fn values_are_read_typed_and_checked_against_the_table() {
        let v = TABLE.read(&given(&[("seed", Value::Integer(7)), ("rate", Value::Integer(2))])).unwrap();
        assert_eq!(v.text("task").unwrap(), "t.yaml");
        assert_eq!(v.count::<u64>("seed").unwrap(), 7);
        assert_eq!(v.number("rate").unwrap(), 2.0, "an integer is a number");
        assert!(!v.flag("on").unwrap());
        assert!(v.text("nonsense").is_err());
        let text = TABLE.read(&given(&[("task", Value::Double(0.0))])).unwrap();
        assert_eq!(text.text("task").unwrap(), "0.0");
        for bad in
            [("seed", Value::Integer(101)), ("rate", Value::Double(-1.0)), ("on", Value::String("x".into()))]
        {
            assert!(TABLE.read(&given(std::slice::from_ref(&bad))).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn startup_parameters_refuse_changes_and_live_ones_their_range() {
        let started = TABLE.read(&BTreeMap::new()).unwrap();
        assert_eq!(
            TABLE.check(&started, "seed", &ParameterValue::Integer(2)),
            Err("seed is read at start-up only; restart it".into())
        );
        assert!(TABLE.check(&started, "seed", &ParameterValue::Integer(1)).is_ok(), "unchanged");
        assert!(TABLE.check(&started, "rate", &ParameterValue::Double(3.0)).is_ok());
        assert!(TABLE.check(&started, "rate", &ParameterValue::Double(30.0)).is_err());
        assert!(TABLE.check(&started, "on", &ParameterValue::Integer(1)).is_err());
        assert_eq!(
            TABLE.check(&started, "rate", &ParameterValue::Integer(3)),
            Err("rate is of type double, setting it to integer is not allowed".into()),
            "a set keeps the type, as in rclcpp"
        );
        assert!(TABLE.check(&started, "task", &ParameterValue::Integer(3)).is_err());
        assert!(TABLE.check(&started, "rate", &ParameterValue::NotSet).is_err(), "no deleting");
        assert!(TABLE
            .check(&started, "nonsense", &ParameterValue::Integer(3))
            .unwrap_err()
            .contains("no parameter"));
        assert!(TABLE.check(&started, "use_sim_time", &ParameterValue::Boolean(true)).is_ok());
        let reported = TABLE.check(&started, "doing", &ParameterValue::String("x".into()));
        assert!(reported.unwrap_err().contains("read-only"));
        let dumped = TABLE.read(&given(&[("doing", Value::String("x".into()))])).unwrap();
        assert_eq!(
            dumped.text("doing").unwrap(),
            "",
            "a reported value given (a dumped file) is the node's own"
        );
        assert!(TABLE.spec("doing").unwrap().descriptor().read_only);
    }

    #[test]
    fn descriptors_carry_description_range_and_read_only() {
        let d = TABLE.spec("seed").unwrap().descriptor();
        assert!(d.read_only && d.description == "s");
        assert_eq!(d.range, NumericRange::IntegerRange { from_value: 0, to_value: 100, step: 0 });
        let d = TABLE.spec("rate").unwrap().descriptor();
        assert!(!d.read_only);
        assert_eq!(d.param_type, ParameterType::Double);
        assert!(TABLE.markdown().contains("| `rate` | double | `0.5` | 0.0 to 10.0 | live | r |"));
    }
}
