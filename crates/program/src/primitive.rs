//! The primitive registry: every operation the language knows, with its arity,
//! argument kinds, a one-line description and the TeleCube capability it stands for.
//!
//! The registry is static and complete; which primitives a program may use is
//! decided by a [`crate::PrimitiveSet`] loaded from data.

use std::fmt;

/// Every operation a tree node can hold. `Const` carries its value in the node,
/// `Macro` stands for a named subtree of a primitive set (its body follows it inline).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Op {
    Const,
    Macro,
    // Programming primitives.
    Add,
    Sub,
    If,
    ProgN,
    LT,
    And,
    Not,
    // Hardware-level primitives.
    ExtendArm,
    RetractArm,
    Connect,
    Disconnect,
    SendMessage,
    GetMessage,
    HasNeighbor,
    ReadSensorNeighborDist,
    ReadSensorObjectDist,
    ReadObjectVal,
    ReadReg,
    SetReg,
    OppDir,
    RandDir,
    GetX,
    GetY,
    GetZ,
    // Hand-coded higher-level primitives.
    Move,
    SendPositiveGradient,
    SendNegativeGradient,
    HandleGradient,
    ReadSensorShouldPass,
    ReadSensorIsObject,
    Drop,
    NormalizeDensity,
}

/// What an argument position means, so tools can explain a program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArgKind {
    /// Any value.
    Value,
    /// A truth value (greater than 0 is true; NaN is false).
    Bool,
    /// A direction, decoded by [`crate::decode::direction`].
    Direction,
    /// A register index, decoded over the module's register count.
    Register,
    /// A message type, decoded over the world's message-type count.
    MessageType,
}

/// Where a primitive comes from, as the paper groups them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Numeric constants and macros (not primitives proper).
    Terminal,
    /// Basic programming: Add, Sub, If, ProgN, LT, And, Not.
    Programming,
    /// Mirrors a basic hardware capability of a TeleCube module.
    Hardware,
    /// Hand-coded higher-level behaviour built from hardware capabilities.
    HighLevel,
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Family::Terminal => "terminal",
            Family::Programming => "programming",
            Family::Hardware => "hardware",
            Family::HighLevel => "high-level",
        })
    }
}

/// Static facts about one primitive.
#[derive(Clone, Copy, Debug)]
pub struct PrimitiveInfo {
    pub op: Op,
    /// Canonical CamelCase name.
    pub name: &'static str,
    /// Argument kinds; for `ProgN` this is the kind of every argument.
    pub args: &'static [ArgKind],
    /// Smallest and largest accepted argument count.
    pub min_arity: u8,
    pub max_arity: u8,
    pub family: Family,
    /// The hardware capability this primitive stands for.
    pub capability: &'static str,
    pub description: &'static str,
    /// True when evaluating it can change the module or the world.
    pub side_effects: bool,
}

impl PrimitiveInfo {
    pub fn is_variadic(&self) -> bool {
        self.min_arity != self.max_arity
    }
}

use ArgKind::*;
use Family::*;

const fn info(
    op: Op,
    name: &'static str,
    args: &'static [ArgKind],
    family: Family,
    capability: &'static str,
    description: &'static str,
    side_effects: bool,
) -> PrimitiveInfo {
    PrimitiveInfo {
        op,
        name,
        args,
        min_arity: args.len() as u8,
        max_arity: args.len() as u8,
        family,
        capability,
        description,
        side_effects,
    }
}

/// The largest argument count `ProgN` accepts in program text.
pub const PROGN_MAX_ARITY: u8 = 64;

/// Every primitive, in registry order (the order `telecube primitives` lists them).
pub static PRIMITIVES: &[PrimitiveInfo] = &[
    info(Op::Add, "Add", &[Value, Value], Programming, "computation", "a + b", false),
    info(Op::Sub, "Sub", &[Value, Value], Programming, "computation", "a - b", false),
    info(
        Op::If,
        "If",
        &[Bool, Value, Value],
        Programming,
        "computation",
        "evaluates the condition (true when > 0), then only the chosen branch",
        false,
    ),
    PrimitiveInfo {
        op: Op::ProgN,
        name: "ProgN",
        args: &[Value],
        min_arity: 2,
        max_arity: PROGN_MAX_ARITY,
        family: Programming,
        capability: "computation",
        description: "evaluates its arguments in order and returns the last",
        side_effects: false,
    },
    info(Op::LT, "LT", &[Value, Value], Programming, "computation", "1.0 when a < b, else 0.0", false),
    info(
        Op::And,
        "And",
        &[Bool, Bool],
        Programming,
        "computation",
        "1.0 when both are > 0; b is evaluated only when a is",
        false,
    ),
    info(Op::Not, "Not", &[Bool], Programming, "computation", "1.0 when a is not > 0 (0, negative or NaN), else 0.0", false),
    info(
        Op::ExtendArm,
        "ExtendArm",
        &[Direction],
        Hardware,
        "arm actuator",
        "extends the arm on a face; pushing against a body slides the module the other way",
        true,
    ),
    info(
        Op::RetractArm,
        "RetractArm",
        &[Direction],
        Hardware,
        "arm actuator",
        "retracts the arm on a face (unlatching it first)",
        true,
    ),
    info(
        Op::Connect,
        "Connect",
        &[Direction],
        Hardware,
        "latch",
        "latches to the adjacent module on a face; true on success",
        true,
    ),
    info(
        Op::Disconnect,
        "Disconnect",
        &[Direction],
        Hardware,
        "latch",
        "releases the latch on a face; true when it was latched",
        true,
    ),
    info(
        Op::SendMessage,
        "SendMessage",
        &[Direction, MessageType, Value],
        Hardware,
        "neighbour link",
        "sends (type, value) to the neighbour on a face, read there next tick; true when a neighbour is there",
        true,
    ),
    info(
        Op::GetMessage,
        "GetMessage",
        &[Direction, MessageType],
        Hardware,
        "neighbour link",
        "the value of the message of a type received from a face last tick, else 0.0",
        false,
    ),
    info(
        Op::HasNeighbor,
        "HasNeighbor",
        &[Direction],
        Hardware,
        "contact sensor",
        "1.0 when a module is adjacent on a face",
        false,
    ),
    info(
        Op::ReadSensorNeighborDist,
        "ReadSensorNeighborDist",
        &[Direction],
        Hardware,
        "proximity sensor",
        "nearness of the closest module along a face: 1.0 adjacent, 0.5 two cells away, 0.0 none",
        false,
    ),
    info(
        Op::ReadSensorObjectDist,
        "ReadSensorObjectDist",
        &[Direction],
        Hardware,
        "proximity sensor",
        "nearness of the closest object along a face: 1.0 adjacent, 0.5 two cells away, 0.0 none",
        false,
    ),
    info(
        Op::ReadObjectVal,
        "ReadObjectVal",
        &[Direction],
        Hardware,
        "object sensor",
        "the value attribute of the closest object sensed along a face, else 0.0",
        false,
    ),
    info(Op::ReadReg, "ReadReg", &[Register], Hardware, "memory", "the value of a register", false),
    info(
        Op::SetReg,
        "SetReg",
        &[Register, Value],
        Hardware,
        "memory",
        "stores a value in a register and returns it",
        true,
    ),
    info(
        Op::OppDir,
        "OppDir",
        &[Direction],
        Hardware,
        "computation",
        "the opposite direction, as the value i/5 of its index",
        false,
    ),
    info(
        Op::RandDir,
        "RandDir",
        &[],
        Hardware,
        "random source",
        "a uniformly random direction, as the value i/5 of its index",
        true,
    ),
    info(Op::GetX, "GetX", &[], Hardware, "position", "the module's X coordinate (cells)", false),
    info(Op::GetY, "GetY", &[], Hardware, "position", "the module's Y coordinate (cells)", false),
    info(Op::GetZ, "GetZ", &[], Hardware, "position", "the module's Z coordinate (cells)", false),
    info(
        Op::Move,
        "Move",
        &[Direction],
        HighLevel,
        "arms + latches",
        "slides one cell along a face if possible (at most one cell per tick); true on success",
        true,
    ),
    info(
        Op::SendPositiveGradient,
        "SendPositiveGradient",
        &[],
        HighLevel,
        "neighbour link",
        "emits a positive gradient that spreads one hop per tick, decaying per hop",
        true,
    ),
    info(
        Op::SendNegativeGradient,
        "SendNegativeGradient",
        &[],
        HighLevel,
        "neighbour link",
        "emits a negative gradient that spreads one hop per tick, decaying per hop",
        true,
    ),
    info(
        Op::HandleGradient,
        "HandleGradient",
        &[],
        HighLevel,
        "neighbour link + arms",
        "moves toward the strongest positive or away from the strongest negative gradient; true when it moved",
        true,
    ),
    info(
        Op::ReadSensorShouldPass,
        "ReadSensorShouldPass",
        &[Direction],
        HighLevel,
        "object sensor",
        "1.0 when an object is sensed along a face and its value is above 0.5",
        false,
    ),
    info(
        Op::ReadSensorIsObject,
        "ReadSensorIsObject",
        &[Direction],
        HighLevel,
        "object sensor",
        "1.0 when an object is adjacent on a face",
        false,
    ),
    info(
        Op::Drop,
        "Drop",
        &[],
        HighLevel,
        "arms + latches",
        "with an object resting on top, moves out from under it; otherwise NormalizeDensity",
        true,
    ),
    info(
        Op::NormalizeDensity,
        "NormalizeDensity",
        &[],
        HighLevel,
        "proximity sensor + arms",
        "moves sideways toward the less crowded side of its neighbourhood; true when it moved",
        true,
    ),
];

/// Alternative spellings accepted on input (lower-cased alias, canonical op).
static ALIASES: &[(&str, Op)] = &[("readsensorobjectshouldpass", Op::ReadSensorShouldPass)];

impl Op {
    /// Registry facts for a primitive; `None` for `Const` and `Macro`.
    pub fn info(self) -> Option<&'static PrimitiveInfo> {
        PRIMITIVES.iter().find(|p| p.op == self)
    }

    /// Canonical name; constants and macros have none.
    pub fn name(self) -> &'static str {
        self.info().map_or(
            match self {
                Op::Const => "<const>",
                _ => "<macro>",
            },
            |i| i.name,
        )
    }

    /// Looks a primitive up by name in any letter case, aliases included.
    pub fn from_name(name: &str) -> Option<Op> {
        let lower = name.to_ascii_lowercase();
        PRIMITIVES
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(&lower))
            .map(|p| p.op)
            .or_else(|| ALIASES.iter().find(|(a, _)| *a == lower).map(|(_, op)| *op))
    }

    /// Whether this op is one of the registry's primitives.
    pub fn is_primitive(self) -> bool {
        !matches!(self, Op::Const | Op::Macro)
    }
}

/// The registry name closest to `name`, if any is close enough to suggest.
pub fn suggest(name: &str, extra: &[&str]) -> Option<String> {
    let lower = name.to_ascii_lowercase();
    PRIMITIVES
        .iter()
        .map(|p| p.name)
        .chain(extra.iter().copied())
        .map(|cand| (strsim::damerau_levenshtein(&lower, &cand.to_ascii_lowercase()), cand))
        .filter(|(d, cand)| *d <= 2.max(cand.len() / 4))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every primitive `Op`. The match below has no wildcard, so a new `Op`
    /// does not compile until it is listed here, and then the test requires
    /// its registration.
    fn every_primitive_op() -> Vec<Op> {
        let all = vec![
            Op::Add,
            Op::Sub,
            Op::If,
            Op::ProgN,
            Op::LT,
            Op::And,
            Op::Not,
            Op::ExtendArm,
            Op::RetractArm,
            Op::Connect,
            Op::Disconnect,
            Op::SendMessage,
            Op::GetMessage,
            Op::HasNeighbor,
            Op::ReadSensorNeighborDist,
            Op::ReadSensorObjectDist,
            Op::ReadObjectVal,
            Op::ReadReg,
            Op::SetReg,
            Op::OppDir,
            Op::RandDir,
            Op::GetX,
            Op::GetY,
            Op::GetZ,
            Op::Move,
            Op::SendPositiveGradient,
            Op::SendNegativeGradient,
            Op::HandleGradient,
            Op::ReadSensorShouldPass,
            Op::ReadSensorIsObject,
            Op::Drop,
            Op::NormalizeDensity,
        ];
        for op in &all {
            match op {
                Op::Const | Op::Macro => unreachable!("not a primitive"),
                Op::Add
                | Op::Sub
                | Op::If
                | Op::ProgN
                | Op::LT
                | Op::And
                | Op::Not
                | Op::ExtendArm
                | Op::RetractArm
                | Op::Connect
                | Op::Disconnect
                | Op::SendMessage
                | Op::GetMessage
                | Op::HasNeighbor
                | Op::ReadSensorNeighborDist
                | Op::ReadSensorObjectDist
                | Op::ReadObjectVal
                | Op::ReadReg
                | Op::SetReg
                | Op::OppDir
                | Op::RandDir
                | Op::GetX
                | Op::GetY
                | Op::GetZ
                | Op::Move
                | Op::SendPositiveGradient
                | Op::SendNegativeGradient
                | Op::HandleGradient
                | Op::ReadSensorShouldPass
                | Op::ReadSensorIsObject
                | Op::Drop
                | Op::NormalizeDensity => {}
            }
        }
        all
    }

    #[test]
    fn every_op_but_const_and_macro_is_registered_once() {
        let ops = every_primitive_op();
        for op in &ops {
            let entries: Vec<_> = PRIMITIVES.iter().filter(|p| p.op == *op).collect();
            assert_eq!(entries.len(), 1, "{op:?} is registered {} times", entries.len());
            let p = entries[0];
            assert_eq!(Op::from_name(p.name), Some(p.op));
            assert_eq!(Op::from_name(&p.name.to_uppercase()), Some(p.op));
        }
        assert_eq!(PRIMITIVES.len(), ops.len(), "a registry entry for an op that is not a primitive");
        assert!(PRIMITIVES.iter().all(|p| !matches!(p.op, Op::Const | Op::Macro)));
    }

    #[test]
    fn paper_alias_maps_to_should_pass() {
        assert_eq!(Op::from_name("ReadSensorObjectShouldPass"), Some(Op::ReadSensorShouldPass));
    }

    #[test]
    fn suggestion_finds_typos() {
        assert_eq!(suggest("Mvoe", &[]).as_deref(), Some("Move"));
        assert_eq!(suggest("HandelGradient", &[]).as_deref(), Some("HandleGradient"));
        assert_eq!(suggest("Zebra", &[]), None);
    }
}
